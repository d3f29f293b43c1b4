"""Alg. 2 on a rendered towel: its corners from the grounder's mask and the depth image."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.robots.description import load_robot
from vlbc.runtime.perception.deformable import CORNER_ROLES, rectangle_state
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.towels import TOWELS, flat_corners_m
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.fold_towel import CORNERS, FoldTowelTask

TRUE_ROLE = {"near_right": CORNERS["near_right"], "near_left": CORNERS["near_left"]} | {
    "far_right": CORNERS["far_right"],
    "far_left": CORNERS["far_left"],
}


@pytest.mark.parametrize("xy_m, yaw_deg", [((0.05, 0.0), 0.0), ((0.08, -0.04), 18.0), ((0.02, 0.03), -15.0)])
def test_towel_corners_from_its_rendered_mask_lie_within_15_mm_of_the_true_ones(
    xy_m: tuple[float, float], yaw_deg: float
) -> None:
    task = FoldTowelTask()
    placement = {"towel": ObjectPlacement(xy_m, float(np.deg2rad(yaw_deg)))}
    sim = Simulation(load_robot("p2"), task.build_scene(placement))
    try:
        sim.step(0.3)
        obs = sim.observe("scene")
        mask = SimGrounder(sim, task.labels, "scene").ground("the towel", obs)
        seen = rectangle_state(mask, obs)
    finally:
        sim.close()
    truth = flat_corners_m(xy_m, float(np.deg2rad(yaw_deg)), TOWELS.demo)
    for role in CORNER_ROLES:
        error_m = np.linalg.norm(seen.corners_m[role][:2] - truth[TRUE_ROLE[role]][:2])
        assert error_m < 0.015, (role, seen.corners_m[role], truth[TRUE_ROLE[role]])
    assert abs(np.rad2deg(seen.yaw_rad) - yaw_deg) < 3.0
