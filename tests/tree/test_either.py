"""``arm: either`` at run time: the mirrored tree, and the arm picked on either side of P2's table."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import py_trees
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR, node_ids
from vlbc.robots.description import load_robot
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.motion.mirror import MirrorPlane
from vlbc.runtime.sim.tasks import set_upright
from vlbc.runtime.sim.tasks.base import Placement
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.tree import either
from vlbc.runtime.tree.builder import build_tree, node_id_of
from vlbc.runtime.tree.context import RunOptions, RuntimeContext, skill_pose

SPECS = Path(__file__).resolve().parents[2] / "specs"
P2ContextFactory = Callable[[TreeIR, Placement, RunOptions], RuntimeContext]  # conftest's p2_context
P2 = load_robot("p2")
PLANE = MirrorPlane.between_arms(P2)


@pytest.fixture(scope="module")
def reorient_tree() -> TreeIR:
    return compile_spec(load_spec(SPECS / "reorient.yaml"))


def _placement(tree: TreeIR, mirrored: bool) -> Placement:
    """The task's demo placement, mirrored to the other side or not."""
    placement = make_task(tree.task).demo_placement()
    if mirrored:
        placement = {name: set_upright.mirrored_placement(at) for name, at in placement.items()}
    return placement


@pytest.fixture()
def demo_side(reorient_tree: TreeIR, p2_context: P2ContextFactory) -> RuntimeContext:
    return p2_context(reorient_tree, _placement(reorient_tree, mirrored=False), RunOptions())


@pytest.fixture()
def other_side(reorient_tree: TreeIR, p2_context: P2ContextFactory) -> RuntimeContext:
    return p2_context(reorient_tree, _placement(reorient_tree, mirrored=True), RunOptions())


# --------------------------------------------------------------------------- the mirrored tree


@pytest.mark.parametrize("half_turn", [True, False])
def test_the_mirrored_tree_moves_the_other_arm_through_the_mirrored_demo(
    reorient_tree: TreeIR, half_turn: bool
) -> None:
    mirrored = either.mirrored_tree(reorient_tree, PLANE, "left", half_turn)
    assert mirrored.either is None
    assert {s.arms for s in mirrored.skills} == {("left",)}
    for skill, twin in zip(reorient_tree.skills, mirrored.skills, strict=True):
        assert set(twin.poses) == {"left"} and len(twin.poses["left"]) == len(skill.poses["right"])
        assert set(twin.gripper_events) <= {"left"} and set(twin.bound_objects) == {"left"}
        for i in (0, -1):
            expected = PLANE.tcp_pose(skill_pose(skill, "right", i), half_turn)
            assert np.allclose(skill_pose(twin, "left", i), expected, atol=1e-9)
        back = either.mirrored_skill(twin, PLANE, "left", "right", half_turn)
        assert np.allclose(skill_pose(back, "right", -1), skill_pose(skill, "right", -1), atol=1e-9)
    ids, twin_ids = node_ids(reorient_tree.root), node_ids(mirrored.root)
    assert list(ids) == list(twin_ids)  # the same nodes, so traces and repairs keep their ids
    assert all(n.arms in ((), ("left",)) for n in twin_ids.values())
    assert "left arm" in {n.name for n in twin_ids.values()}
    assert "close left gripper" in {n.name for n in twin_ids.values()}


def test_the_compiled_either_tree_is_its_demo_arms_and_cannot_be_mirrored_onto_it(
    reorient_tree: TreeIR,
) -> None:
    assert reorient_tree.either is not None and reorient_tree.either.demo_arm == "right"
    assert reorient_tree.either.object == "bottle"
    with pytest.raises(ValueError, match="no `either` tree"):
        either.mirrored_tree(reorient_tree, PLANE, "right")


@pytest.mark.parametrize("task", ["reorient", "upright"])
def test_the_demo_is_mirrored_with_the_fingers_half_turn_keeping_the_demos_joint_margins(task: str) -> None:
    tree = compile_spec(load_spec(SPECS / f"{task}.yaml"))
    assert tree.either is not None
    kin = ArmKinematics(P2, either.other_arm(tree.either.demo_arm))
    # reorient: M T M would take joint 6 past its limit; upright: within 5 deg of it
    assert either.pick_half_turn(tree, PLANE, kin, kin.home_rad)


# --------------------------------------------------------------------------- the choice


def test_on_the_demos_side_the_demo_arm_performs_the_demo_as_recorded(demo_side: RuntimeContext) -> None:
    choice, variant = either.choose_arm(demo_side, demo_side.perceive("bottle"), PLANE)
    assert (choice.arm, choice.side, choice.mirrored) == ("right", "right", False)
    assert choice.distance_m < -0.1 and variant.tree is demo_side.tree
    assert "right arm (the demo as recorded)" in choice.describe()


def test_on_the_other_side_the_other_arm_performs_the_demo_mirrored(other_side: RuntimeContext) -> None:
    seen = other_side.perceive("bottle")
    choice, variant = either.choose_arm(other_side, seen, PLANE)
    assert (choice.arm, choice.side, choice.half_turn) == ("left", "left", True)
    assert choice.distance_m > 0.1
    assert {s.arms for s in variant.tree.skills} == {("left",)}
    demo_anchor = variant.demo_anchors["approach_bottle"]
    assert demo_anchor.position_m[1] == pytest.approx(
        -other_side.demo_anchors["approach_bottle"].position_m[1]
    )
    # mirrored scene, mirrored demo: Eq. 7's change is the demo's own, mirrored (nearly none here)
    assert np.linalg.norm(seen.position_m[:2] - demo_anchor.position_m[:2]) < 0.02
    assert "left arm (the demo mirrored, fingers turned half a turn)" in choice.describe()


def test_an_arm_that_cannot_reach_the_object_passes_it_to_the_other(
    other_side: RuntimeContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    reachable = either.unreachable_goal

    def left_short(kin: ArmKinematics, q_now: np.ndarray, goals: list[tuple[str, np.ndarray]]) -> str | None:
        return goals[0][0] if kin.arm == "left" else reachable(kin, q_now, goals)

    monkeypatch.setattr(either, "unreachable_goal", left_short)
    choice, variant = either.choose_arm(other_side, other_side.perceive("bottle"), PLANE)
    assert (choice.arm, choice.side, choice.mirrored) == ("right", "left", False)
    assert choice.reason == "the left arm cannot reach its approach_bottle goal"
    assert variant.tree is other_side.tree


def test_the_choice_leaf_swaps_the_mirrored_stages_into_the_running_tree(other_side: RuntimeContext) -> None:
    tree = build_tree(other_side)
    choose = tree.root.children[0]
    assert isinstance(choose, either.ChooseArm) and node_id_of(choose) == "0.arm"
    compiled = other_side.tree
    tree.tick()
    assert choose.status == py_trees.common.Status.SUCCESS
    assert other_side.arm_choice is not None and other_side.arm_choice.arm == "left"
    assert other_side.tree is not compiled and other_side.tree.skills[0].arms == ("left",)
    fallback = tree.root.children[1]  # the stage inside its other-arm fallback (runtime.tree.armswitch)
    assert node_id_of(fallback) == "0.0.other"
    stage = fallback.children[0].children[0]
    assert node_id_of(stage) == "0.0" and stage.name == "left arm"
    assert choose.feedback_message.startswith("left arm (the demo mirrored")
