"""Footprints on the table: convex hulls and the distances the injector keeps."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.runtime.sim.footprint import convex_hull_xy, point_distance_m, polygon_distance_m

SQUARE_XY = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])  # (4, 2)


def _signed_area(poly_xy: np.ndarray) -> float:
    x, y = poly_xy[:, 0], poly_xy[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_the_hull_drops_interior_and_collinear_points_and_runs_counter_clockwise() -> None:
    points = np.concatenate([SQUARE_XY, [[0.5, 0.5], [0.5, 0.0], [0.2, 0.7]]])
    hull = convex_hull_xy(points)
    assert sorted(map(tuple, hull)) == sorted(map(tuple, SQUARE_XY))
    assert _signed_area(hull) == pytest.approx(1.0)


def test_the_hull_of_repeated_points_is_that_point() -> None:
    assert convex_hull_xy(np.array([[0.3, 0.2], [0.3, 0.2]])).shape == (1, 2)


def test_separated_squares_are_as_far_apart_as_their_gap() -> None:
    assert polygon_distance_m(SQUARE_XY, SQUARE_XY + np.array([1.5, 0.0])) == pytest.approx(0.5)
    diagonal_m = np.hypot(0.3, 0.4)
    assert polygon_distance_m(SQUARE_XY, SQUARE_XY + np.array([1.3, 1.4])) == pytest.approx(diagonal_m)


def test_overlapping_or_nested_polygons_are_at_distance_zero() -> None:
    assert polygon_distance_m(SQUARE_XY, SQUARE_XY + np.array([0.5, 0.5])) == 0.0
    assert polygon_distance_m(SQUARE_XY, 0.25 + 0.5 * SQUARE_XY) == 0.0


def test_a_long_thin_tool_beside_a_square_is_not_judged_by_its_bounding_circle() -> None:
    fork_xy = np.array([[0.0, 1.1], [0.18, 1.1], [0.18, 1.12], [0.0, 1.12]])  # 18 cm long, 2 cm wide
    assert polygon_distance_m(fork_xy, SQUARE_XY) == pytest.approx(0.1)


def test_a_point_is_at_distance_zero_inside_and_at_its_gap_outside() -> None:
    assert point_distance_m(np.array([0.5, 0.5]), SQUARE_XY) == 0.0
    assert point_distance_m(np.array([1.0, 1.5]), SQUARE_XY) == pytest.approx(0.5)
