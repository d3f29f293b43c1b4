"""The tutorial's task (docs/tutorial/box_lift/), loaded as a user's plugin: it compiles and lifts."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import make_transform, rot_x
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.tasks.base import Task

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial" / "box_lift"


@pytest.fixture(scope="module")
def box_lift_tree() -> TreeIR:
    return compile_spec(load_spec(TUTORIAL / "box_lift.yaml"))


def test_the_tutorial_spec_compiles_into_five_state_conditioned_skills(box_lift_tree: TreeIR) -> None:
    assert box_lift_tree.task == "box_lift"
    assert [(s.name, s.type, s.arms) for s in box_lift_tree.skills] == [
        ("approach_left", "SC", ("left",)),
        ("approach_right", "SC", ("right",)),
        ("grasp_left", "SC", ("left",)),
        ("grasp_right", "SC", ("right",)),
        ("lift", "SC", ("left", "right")),
    ]
    assert box_lift_tree.skills[2].gripper_events == {"left": "close"}
    assert box_lift_tree.skills[4].holds_object
    assert box_lift_tree.warnings == []


def test_an_id_episode_lifts_the_box_with_both_arms(box_lift: Task, box_lift_tree: TreeIR) -> None:
    result = run_episode(box_lift_tree, EpisodeConfig(perception="oracle", seed=103, setting="id"))
    assert result.success, result.reason
    assert result.reason.startswith("box lifted")


def test_the_id_placements_move_and_turn_the_box(box_lift: Task) -> None:
    rng = np.random.default_rng(0)
    demo = box_lift.demo_placement()["box"]
    placements = [box_lift.sample_placement(rng, "id")["box"] for _ in range(50)]
    dx = np.array([p.xy_m for p in placements]) - np.array(demo.xy_m)
    dyaw = np.array([p.yaw_rad for p in placements]) - demo.yaw_rad
    assert np.abs(dx).max() <= 0.08 and np.abs(dx).max() > 0.06
    assert np.abs(dyaw).max() <= np.deg2rad(30.0) and np.abs(dyaw).max() > np.deg2rad(20.0)


@pytest.mark.parametrize(
    ("rise_m", "tilt_deg", "success"),
    [(0.15, 0.0, True), (0.10, 14.0, True), (0.09, 0.0, False), (0.15, 16.0, False)],
)
def test_success_needs_ten_centimetres_of_rise_and_under_fifteen_degrees_of_tilt(
    box_lift: Task, rise_m: float, tilt_deg: float, success: bool
) -> None:
    module = sys.modules[type(box_lift).__module__]  # the plugin file, as loaded
    start_z_m = 0.04
    T_world_box = make_transform(np.array([0.06, 0.0, start_z_m + rise_m]), rot_x(np.deg2rad(tilt_deg)))
    outcome = module.box_lifted(T_world_box, start_z_m)
    assert outcome.success is success
    assert outcome.metrics["rise_m"] == pytest.approx(rise_m)
    assert outcome.metrics["tilt_deg"] == pytest.approx(tilt_deg)
