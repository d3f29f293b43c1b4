"""The tool-use funnel task: its scene, its compiled demo, a real episode and its success predicate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import make_transform
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.funnel import FUNNELS, funnel_rest_z
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.sim.tasks.tool_use_funnel import (
    BOTTLE_WALL_M,
    BOTTLES,
    MUGS,
    N_PARTICLES,
    FunnelTask,
    judge,
)

SPEC = Path(__file__).resolve().parents[3] / "specs" / "tool_use_funnel.yaml"


@pytest.fixture(scope="module")
def funnel_tree() -> TreeIR:
    return compile_spec(load_spec(SPEC))


def _placement(funnel: str = "demo", bottle: str = "demo", mug: str = "demo") -> dict[str, ObjectPlacement]:
    demo = FunnelTask().demo_placement()
    variants = {"funnel": funnel, "bottle": bottle, "mug": mug}
    return {k: ObjectPlacement(v.xy_m, v.yaw_rad, variants[k]) for k, v in demo.items()}


def test_registry_makes_the_funnel_task() -> None:
    assert isinstance(make_task("tool-use-funnel"), FunnelTask)


@pytest.mark.parametrize(("funnel", "bottle", "mug"), [("demo", "demo", "demo"), ("narrow", "wide", "tall")])
def test_scene_settles_with_the_funnel_in_its_holder_and_the_camera_sees_all(
    funnel: str, bottle: str, mug: str
) -> None:
    task = FunnelTask()
    placement = _placement(funnel, bottle, mug)
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(0.5)
    with sim.privileged("evaluator"):
        T_funnel, T_bottle = sim.object_pose("funnel"), sim.object_pose("bottle")
        water = sim.body_positions(task.particle_names)
    grounder = SimGrounder(sim, task.labels, "scene")
    obs = sim.observe("scene")
    visible = {w: int(grounder.ground(w, obs).sum()) for w in ("the funnel", "the bottle", "the mug")}
    sim.close()
    assert T_funnel[2, 2] > 0.99  # the funnel hangs upright in its holder
    assert np.linalg.norm(T_funnel[:2, 3] - placement["funnel"].xy_m) < 0.01
    assert T_bottle[2, 2] > 0.999
    assert np.all(np.linalg.norm(water[:, :2] - placement["mug"].xy_m, axis=1) < MUGS[mug].radius_m)
    assert min(visible.values()) > 100, visible


def test_novel_instances_differ_from_the_demo_by_a_quarter_or_in_shape() -> None:
    def differs(a: float, b: float) -> bool:
        return abs(a / b - 1.0) >= 0.25 - 1e-9

    f0, b0 = FUNNELS["demo"], BOTTLES["demo"]
    for name, f in FUNNELS.items():
        if name != "demo":
            assert differs(f.spout_radius_m, f0.spout_radius_m) or differs(
                f.spout_length_m, f0.spout_length_m
            ), name
    for name, b in BOTTLES.items():
        if name != "demo":
            assert differs(b.height_m, b0.height_m) or differs(b.radius_m, b0.radius_m) or b.sides != b0.sides
    assert min(len(FUNNELS), len(BOTTLES), len(MUGS)) >= 4


def test_demo_compiles_to_grasps_a_placement_on_the_bottle_and_a_pour(funnel_tree: TreeIR) -> None:
    skills = funnel_tree.skills
    assert [s.name for s in skills] == [
        "approach_funnel",
        "approach_mug",
        "grasp_funnel",
        "grasp_mug",
        "lift_funnel",
        "lift_mug",
        "carry_funnel",
        "place_funnel",
        "retreat_and_bring_mug",
        "pour",
    ]
    assert all(s.type == "SC" for s in skills)
    assert funnel_tree.skill("grasp_funnel").gripper_events == {"right": "close"}
    assert funnel_tree.skill("place_funnel").gripper_events == {"right": "open"}
    assert funnel_tree.skill("lift_funnel").holds_object
    # the held funnel and the held mug follow the bottle, wherever it stands
    for name in ("carry_funnel", "place_funnel", "pour"):
        assert funnel_tree.skill(name).object == "bottle"
        assert not funnel_tree.skill(name).holds_object
    assert funnel_tree.skill("carry_funnel").bound_objects == {"right": "funnel"}
    assert funnel_tree.skill("retreat_and_bring_mug").arms == ("left", "right")


def test_vlbiman_puts_the_funnel_on_the_bottle_and_pours_through_it(funnel_tree: TreeIR) -> None:
    result = run_episode(funnel_tree, EpisodeConfig(perception="oracle", seed=100))
    assert result.success, result.reason
    assert result.tree_status == "SUCCESS"
    assert result.failure is None
    assert "funnel on the bottle" in result.reason


def test_predicate_rejects_the_untouched_scene() -> None:
    task = FunnelTask()
    placement = task.demo_placement()
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(task.settle_s)
    outcome = task.evaluate(sim, placement)
    sim.close()
    assert not outcome.success
    assert outcome.metrics["funnel_on_bottle"] == 0.0
    assert outcome.metrics["fraction_in_bottle"] == 0.0
    assert isinstance(outcome.success, bool)
    assert all(isinstance(v, float) for v in outcome.metrics.values())


def test_predicate_needs_the_funnel_on_the_mouth_and_half_the_water_inside() -> None:
    funnel, bottle = FUNNELS["demo"], BOTTLES["demo"]
    T_bottle = make_transform(np.array([0.08, 0.0, 0.0]), np.eye(3))
    seated = make_transform(np.array([0.08, 0.0, funnel_rest_z(funnel, bottle, BOTTLE_WALL_M)]), np.eye(3))
    inside = np.tile([0.08, 0.0, 0.05], (N_PARTICLES, 1))
    spilled = np.tile([0.25, 0.0, 0.005], (N_PARTICLES, 1))
    half = np.vstack([inside[: N_PARTICLES // 2], spilled[N_PARTICLES // 2 :]])
    assert judge(seated, T_bottle, inside, funnel, bottle).success
    assert judge(seated, T_bottle, half, funnel, bottle).success  # 50 % is enough
    assert not judge(seated, T_bottle, spilled, funnel, bottle).success
    beside = make_transform(np.array([0.08, -0.12, 0.0]), np.eye(3))  # funnel on the table
    assert not judge(beside, T_bottle, inside, funnel, bottle).success
