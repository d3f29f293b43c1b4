"""Alg. 2's principal curve through a cable's own crossings (runtime/perception/cable_curve.py)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from skimage.morphology import skeletonize

from vlbc.runtime.perception.cable_curve import (
    Port,
    junction_regions,
    pair_ports,
    principal_curve,
    stroke_width_px,
)
from vlbc.runtime.perception.deformable import (
    largest_component,
    linear_quantiles,
    principal_path,
    smooth_mask,
)

H, W = 480, 640


def _draw(curve_xy: NDArray[np.float64], thickness_px: int = 7) -> NDArray[np.bool_]:
    img = np.zeros((H, W), np.uint8)
    cv2.polylines(img, [np.round(curve_xy).astype(np.int32)], False, 1, thickness=thickness_px)
    return img.astype(bool)


def _arc(curve_xy: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve_xy, axis=0), axis=1))])


def _loop_curve() -> NDArray[np.float64]:
    """A cable with one loop that crosses itself once (a prolate trochoid's loop), 180 px across."""
    t = np.linspace(-np.pi, np.pi, 600)
    return np.column_stack([320 + 40 * t - 90 * np.sin(t), 240 - 90 * np.cos(t)])


def _coil_curve() -> NDArray[np.float64]:
    """A cable laid in two loops, each crossing the cable once (two turns of a prolate trochoid)."""
    t = np.linspace(-np.pi, 3 * np.pi, 900)
    return np.column_stack([200 + 20 * t - 80 * np.sin(t), 240 - 80 * np.cos(t)])


def _skeleton(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    cable = largest_component(smooth_mask(mask))
    return np.asarray(skeletonize(cable, method="zhang"))


def _uncovered_fraction(curve_xy: NDArray[np.float64], found_xy: NDArray[np.float64]) -> float:
    """The fraction of the true curve's points farther than 5 px from the found one."""
    distance_px, _ = cKDTree(found_xy).query(curve_xy)
    return float(np.mean(distance_px > 5.0))


@pytest.mark.parametrize("curve", [_loop_curve(), _coil_curve()], ids=["loop", "coil"])
def test_principal_curve_goes_through_the_crossings_and_covers_the_whole_cable(
    curve: NDArray[np.float64],
) -> None:
    mask = _draw(curve)
    cable = largest_component(smooth_mask(mask))
    found = principal_curve(cable, _skeleton(mask))
    assert _uncovered_fraction(curve, found) < 0.1
    assert abs(_arc(found)[-1] - _arc(curve)[-1]) < 0.08 * _arc(curve)[-1]  # pixel steps add ~5 %
    assert _uncovered_fraction(curve, principal_path(_skeleton(mask))) > 0.4  # the diameter cuts the loops


@pytest.mark.parametrize("curve", [_loop_curve(), _coil_curve()], ids=["loop", "coil"])
def test_linear_quantiles_of_a_crossing_cable_lie_at_their_arc_length_fractions(
    curve: NDArray[np.float64],
) -> None:
    points = linear_quantiles(_draw(curve), 8, endpoint=True)  # (8, 2)
    if np.linalg.norm(points[0] - curve[0]) > np.linalg.norm(points[0] - curve[-1]):
        curve = curve[::-1]
    arc = _arc(curve)
    expected = np.array([curve[np.argmin(np.abs(arc - f * arc[-1]))] for f in np.linspace(0, 1, 8)])
    assert np.linalg.norm(points - expected, axis=1).max() < 12.0


def test_a_straight_cable_has_no_junction_and_the_same_curve_as_its_diameter() -> None:
    mask = _draw(np.array([[60.0, 400.0], [580.0, 80.0]]))
    skeleton = _skeleton(mask)
    labels, centres = junction_regions(skeleton, 7)
    assert labels.max() == 0 and len(centres) == 0
    cable = largest_component(smooth_mask(mask))
    assert np.array_equal(principal_curve(cable, skeleton), principal_path(skeleton))


def test_stroke_width_is_the_drawn_thickness() -> None:
    mask = _draw(_coil_curve(), thickness_px=9)
    assert stroke_width_px(mask, _skeleton(mask)) == pytest.approx(9.0, abs=2.0)


def _port(segment: int, direction_xy: tuple[float, float]) -> Port:
    return Port(segment, 0, 0, np.array(direction_xy) / np.linalg.norm(direction_xy))


def test_pair_ports_pairs_the_strands_that_continue_straight_through_a_crossing() -> None:
    # an X: strand 0-2 runs left to right, strand 1-3 at 60 degrees to it
    ports = [_port(0, (1, 0)), _port(1, (0.5, 0.87)), _port(2, (-1, 0)), _port(3, (-0.5, -0.87))]
    pairs = {frozenset((a.segment, b.segment)) for a, b in pair_ports(ports)}
    assert pairs == {frozenset((0, 2)), frozenset((1, 3))}


def test_pair_ports_leaves_the_end_that_stops_in_a_junction_unpaired() -> None:
    ports = [_port(0, (1, 0)), _port(1, (-1, 0.05)), _port(2, (0, 1))]
    pairs = pair_ports(ports)
    assert len(pairs) == 1
    assert {pairs[0][0].segment, pairs[0][1].segment} == {0, 1}
