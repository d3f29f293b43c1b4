"""The grasp's postcondition after the lift: an object left behind is a named failure or a retry."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from vlbc.compiler.tree_ir import node_ids
from vlbc.runtime.perception.anchors import ObjectAnchor, ObjectPoints
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.tree import leaves
from vlbc.runtime.tree.builder import build_behaviour
from vlbc.runtime.tree.context import RunOptions, RuntimeContext, skill_pose
from vlbc.runtime.tree.holdcheck import HoldCheck, Rise, implausible_height_m

ContextFactory = Callable[[RunOptions], RuntimeContext]  # the make_context fixture (conftest.py)


def _lift(ctx: RuntimeContext) -> py_trees.behaviour.Behaviour:
    node_id, node = next((i, n) for i, n in node_ids(ctx.tree.root).items() if n.skill == "lift_bottle")
    return build_behaviour(node, ctx, node_id)


def _open_hand_at_the_bottle(ctx: RuntimeContext, sim: Simulation) -> None:
    """The grasp measured (its state change on the blackboard), the open hand around the bottle."""
    grasp = ctx.tree.skill("grasp_bottle")
    for leaf in (leaves.Ground("ground", ctx, grasp), leaves.Adapt("adapt", ctx, grasp)):
        leaf.tick_once()
        assert leaf.status == Status.SUCCESS
    kin, q_rad = ctx.kinematics["right"], sim.arm_q("right")
    T_grasp = skill_pose(grasp, "right", -1)
    T_back = T_grasp.copy()
    T_back[:3, 3] -= 0.10 * T_grasp[:3, 2]
    for T_goal in (T_back, T_grasp):
        q_rad = kin.ik(T_goal, q_rad).q_rad
        sim.command_arm("right", q_rad)
        sim.step(1.5)


def _run(node: py_trees.behaviour.Behaviour, sim: Simulation, until_s: float) -> Status:
    t_end_s = sim.time_s + until_s
    node.tick_once()
    while node.status == Status.RUNNING and sim.time_s < t_end_s:
        sim.step(0.02)
        node.tick_once()
    return node.status


def test_the_first_lift_after_a_grasp_checks_its_object_and_other_skills_do_not(ctx: RuntimeContext) -> None:
    subtrees = {}  # each skill's whole subtree: the first of its nodes, depth first
    for node_id, node in node_ids(ctx.tree.root).items():
        if node.skill is not None and node.skill not in subtrees:
            subtrees[node.skill] = (node_id, node)
    built = {skill: build_behaviour(node, ctx, i) for skill, (i, node) in subtrees.items()}
    assert isinstance(built["lift_bottle"], HoldCheck) and isinstance(built["lift_mug"], HoldCheck)
    assert built["lift_bottle"].name == "check that bottle came up"
    assert not isinstance(built["approach_bottle"], HoldCheck)
    assert not isinstance(built["pour"], HoldCheck)  # both arms, and nothing freshly grasped


def test_a_lift_that_leaves_the_bottle_behind_is_a_named_grasp_failure(
    make_context: ContextFactory, sim: Simulation
) -> None:
    ctx = make_context(RunOptions(grasp_retries=0))
    _open_hand_at_the_bottle(ctx, sim)  # the fingers never close: the lift rises without it
    lift = _lift(ctx)
    assert _run(lift, sim, until_s=10.0) == Status.FAILURE
    failure = ctx.failures[-1]
    assert failure.failure_class == "execution/grasp" and failure.skill == "lift_bottle"
    assert "bottle did not come up with the right gripper" in failure.message


def test_with_retries_a_bottle_left_behind_is_grasped_again_and_lifted(
    make_context: ContextFactory, sim: Simulation
) -> None:
    ctx = make_context(RunOptions(grasp_retries=1))
    _open_hand_at_the_bottle(ctx, sim)
    lift = _lift(ctx)
    assert isinstance(lift, HoldCheck)
    assert _run(lift, sim, until_s=40.0) == Status.SUCCESS, lift.feedback_message
    assert [r.cause for r in ctx.repairs] == ["slipped"]
    assert lift.holder.children[0].name == "take bottle again and lift (attempt 2)"
    assert lift.feedback_message.startswith("bottle rose") and not ctx.failures
    with sim.privileged("evaluator"):
        assert sim.object_pose("bottle")[2, 3] > 0.1  # held up, off the table


def test_an_object_is_held_when_it_rose_with_the_gripper_or_too_little_was_lifted_to_tell() -> None:
    assert Rise(tcp_m=0.12, object_m=0.11).held
    assert not Rise(tcp_m=0.12, object_m=0.004).held
    assert Rise(tcp_m=0.01, object_m=0.0).held


def _seen_with_an_occluded_lens(ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch, above_m: float) -> None:
    """The object's points from now on stand ``above_m`` higher than they are (as when one lens
    sees only the arm over the object and stereo gives them the arm's depth)."""
    perceive = ctx.perceive_points

    def lifted(name: str) -> ObjectPoints:
        points = perceive(name)
        return replace(points, heights=points.heights + np.array([0.0, 0.0, above_m]))

    monkeypatch.setattr(ctx, "perceive_points", lifted)


def test_an_object_seen_far_above_its_rest_is_judged_by_the_fingers_that_hold_it(
    make_context: ContextFactory, sim: Simulation, monkeypatch: pytest.MonkeyPatch
) -> None:
    ctx = make_context(RunOptions(grasp_retries=0))
    _open_hand_at_the_bottle(ctx, sim)
    sim.set_gripper("right", True)
    sim.step(1.0)
    _seen_with_an_occluded_lens(ctx, monkeypatch, above_m=0.30)
    lift = _lift(ctx)
    assert _run(lift, sim, until_s=10.0) == Status.SUCCESS, lift.feedback_message
    assert "judged by the right fingers" in lift.feedback_message and not ctx.repairs
    with sim.privileged("evaluator"):
        assert sim.object_pose("bottle")[2, 3] > 0.1  # it was held: the fingers were right


def test_an_object_seen_far_above_its_rest_with_open_fingers_did_not_come_up(
    make_context: ContextFactory, sim: Simulation, monkeypatch: pytest.MonkeyPatch
) -> None:
    ctx = make_context(RunOptions(grasp_retries=0))
    _open_hand_at_the_bottle(ctx, sim)  # the fingers never close
    _seen_with_an_occluded_lens(ctx, monkeypatch, above_m=0.30)
    assert _run(_lift(ctx), sim, until_s=10.0) == Status.FAILURE
    assert "bottle is not in the right gripper" in ctx.failures[-1].message


def test_points_are_implausible_above_half_again_the_demo_top_and_never_without_a_demo_anchor() -> None:
    mug = ObjectAnchor(np.array([0.0, 0.2, 0.056]), None, np.array([0.12, 0.09, 0.112]), 500)
    assert implausible_height_m(mug) == pytest.approx(0.112 + 0.056)
    low = ObjectAnchor(np.array([0.0, 0.2, 0.01]), None, np.array([0.12, 0.09, 0.02]), 500)
    assert implausible_height_m(low) == pytest.approx(0.02 + 0.03)  # at least 3 cm over its top
    assert implausible_height_m(None) == float("inf")


def test_fingers_closed_on_nothing_fail_the_lift_whatever_the_camera_sees(
    make_context: ContextFactory, sim: Simulation
) -> None:
    ctx = make_context(RunOptions(grasp_retries=0))
    _open_hand_at_the_bottle(ctx, sim)
    sim.set_gripper("right", True)  # the bottle is not between the pads: they close on nothing
    kin, q_rad = ctx.kinematics["right"], sim.arm_q("right")
    T_out = kin.fk(q_rad)
    T_out[:3, 3] -= 0.10 * T_out[:3, 2]  # back out of the bottle's way before closing
    sim.command_arm("right", kin.ik(T_out, q_rad).q_rad)
    sim.step(1.5)
    assert float(np.sum(sim.finger_positions_m("right"))) < leaves.EMPTY_GRASP_M
    lift = _lift(ctx)
    assert _run(lift, sim, until_s=10.0) == Status.FAILURE
    assert "bottle is not in the right gripper: fingers at 0 mm" in ctx.failures[-1].message


def test_the_lift_knows_the_demo_opening_of_the_grasp_before_it(ctx: RuntimeContext) -> None:
    grasp, lift = ctx.tree.skill("grasp_bottle"), ctx.tree.skill("lift_bottle")
    assert leaves.grasp_opening_m(ctx.tree, lift, "right") == pytest.approx(grasp.grasp_opening_m["right"])
    assert leaves.grasp_opening_m(ctx.tree, ctx.tree.skills[0], "right") is None
