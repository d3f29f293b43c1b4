"""Alg. 2 (linear prior) on a rendered cable: quantile anchors from the grounder's mask."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.robots.description import load_robot
from vlbc.runtime.perception.anchors import compute_anchor
from vlbc.runtime.perception.deformable import linear_state
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.cables import CABLES, Bend, cable, flat_vertices_m
from vlbc.runtime.sim.scene import SceneSpec
from vlbc.runtime.sim.tasks.base import GroundingLabel
from vlbc.runtime.sim.tasks.coil_cable import point_at

LABELS = (GroundingLabel("cable", ("cable",)),)


def _seen(xy_m: tuple[float, float], yaw_rad: float, bend: Bend | None) -> tuple[np.ndarray, object, object]:
    scene = SceneSpec(bodies=(cable("cable", xy_m, yaw_rad, CABLES.demo, bend),), integrator="discrete")
    sim = Simulation(load_robot("p2"), scene)
    try:
        sim.step(0.3)
        obs = sim.observe("scene")
        mask = SimGrounder(sim, LABELS, "scene").ground("the cable", obs)
    finally:
        sim.close()
    truth = flat_vertices_m(xy_m, yaw_rad, CABLES.demo, bend)
    return truth if truth[0, 1] > truth[-1, 1] else truth[::-1], mask, obs


@pytest.mark.parametrize(
    "xy_m, yaw_deg, bend",
    [
        ((0.0, 0.0), -90.0, None),
        ((0.03, -0.02), -75.0, Bend(1.5, 0.2)),
        ((-0.02, 0.03), 80.0, Bend(-1.8, -0.3)),
    ],
)
def test_quantile_points_of_a_rendered_cable_lie_within_15_mm_of_the_true_ones(
    xy_m: tuple[float, float], yaw_deg: float, bend: Bend | None
) -> None:
    truth, mask, obs = _seen(xy_m, float(np.deg2rad(yaw_deg)), bend)
    state = linear_state(mask, obs)
    assert abs(state.length_m - CABLES.demo.length_m) < 0.03
    for q in (0.04, 0.5, 0.96):
        seen = compute_anchor(mask, obs, "quantile", False, quantile=q)
        true_point, true_tangent = point_at(truth, q)
        assert np.linalg.norm(seen.position_m[:2] - true_point[:2]) < 0.015, q
        assert seen.position_m[2] == 0.0  # a contact point on the table
        true_yaw = np.arctan2(true_tangent[1], true_tangent[0])
        assert seen.yaw_rad is not None
        assert abs((seen.yaw_rad - true_yaw + np.pi) % (2 * np.pi) - np.pi) < np.deg2rad(12.0), q


def test_quantile_0_is_the_end_on_the_robots_left_whichever_way_the_cable_was_built() -> None:
    for yaw_deg in (-90.0, 90.0):
        _, mask, obs = _seen((0.0, 0.0), float(np.deg2rad(yaw_deg)), None)
        state = linear_state(mask, obs)
        assert state.path_m[0, 1] > 0.15 and state.path_m[-1, 1] < -0.15


def test_a_quantile_anchor_needs_a_quantile_in_0_to_1() -> None:
    _, mask, obs = _seen((0.0, 0.0), -np.pi / 2, None)
    for bad in (None, 1.2):
        with pytest.raises(ValueError, match="quantile in \\[0, 1\\]"):
            compute_anchor(mask, obs, "quantile", False, quantile=bad)
