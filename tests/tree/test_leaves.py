"""Leaves turn planning, perception and grasp problems into named FAILURE statuses."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from vlbc.compiler.geometry import make_transform
from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.tree import leaves
from vlbc.runtime.tree.context import RuntimeContext, skill_pose


def _tick(node: py_trees.behaviour.Behaviour) -> Status:
    node.tick_once()
    return node.status


def test_ground_then_adapt_finds_the_bottle_where_it_stands(ctx: RuntimeContext) -> None:
    skill = ctx.tree.skill("approach_bottle")
    ground, adapt = leaves.Ground("ground bottle", ctx, skill), leaves.Adapt("adapt", ctx, skill)
    assert _tick(ground) == Status.SUCCESS
    assert _tick(adapt) == Status.SUCCESS
    # the demo scene: the bottle has not moved, so the adapted goal is the demo's
    assert np.linalg.norm(adapt.bb.change.delta_pos_m[:2]) < 0.005


def test_ground_keeps_the_objects_first_seen_size_and_resting_height(
    ctx: RuntimeContext, sim: Simulation
) -> None:
    skill = ctx.tree.skill("approach_bottle")
    first = leaves.Ground("ground bottle", ctx, skill)
    assert _tick(first) == Status.SUCCESS
    seen = first.bb.anchor
    with sim.privileged("interference"):  # the bottle slides 6 cm: another view of the same bottle
        sim.move_bodies(["bottle"], np.array([0.0, -0.06, 0.0]))
    sim.step(0.1)  # a new camera frame
    later = leaves.Ground("ground bottle again", ctx, skill)
    assert _tick(later) == Status.SUCCESS
    moved = later.bb.anchor
    assert moved.position_m[1] - seen.position_m[1] == pytest.approx(-0.06, abs=0.003)
    assert np.array_equal(moved.extent_m, seen.extent_m)
    assert moved.position_m[2] == seen.position_m[2]


def _seen_as(ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch, anchor: ObjectAnchor) -> None:
    monkeypatch.setattr(ctx, "perceive_for", lambda skill: anchor)


@pytest.mark.parametrize(
    ("taller", "seen_fraction", "why"),
    [(1.25, 1.0, "25 % taller than at first"), (1.0, 0.7, "of its")],
)
def test_ground_keeps_the_last_clear_view_of_an_object_that_something_is_over(
    ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch, taller: float, seen_fraction: float, why: str
) -> None:
    skill = ctx.tree.skill("approach_bottle")
    first = leaves.Ground("ground bottle", ctx, skill)
    assert _tick(first) == Status.SUCCESS
    clear = first.bb.anchor
    extent_m = clear.extent_m * np.array([1.0, 1.0, taller])
    occluded = ObjectAnchor(
        clear.position_m + np.array([0.015, 0.0, 0.5 * (taller - 1.0) * clear.extent_m[2]]),
        clear.yaw_rad,
        extent_m,
        int(seen_fraction * clear.n_points),
    )
    _seen_as(ctx, monkeypatch, occluded)  # a held tool over the bottle: taller, or mostly hidden
    later = leaves.Ground("ground bottle under the tool", ctx, skill)
    assert _tick(later) == Status.SUCCESS
    assert np.array_equal(later.bb.anchor.position_m, clear.position_m)
    assert why in later.feedback_message and "last clear view kept" in later.feedback_message


def _upper_part(clear: ObjectAnchor, fraction: float, rise_m: float = 0.0) -> ObjectAnchor:
    """A view of the clear view's top ``fraction`` only (its top raised by ``rise_m``)."""
    h_m = clear.extent_m[2]
    centre = clear.position_m + np.array([0.005, 0.0, 0.5 * (1.0 - fraction) * h_m + rise_m])
    extent_m = clear.extent_m * np.array([1.0, 1.0, fraction])
    return ObjectAnchor(centre, clear.yaw_rad, extent_m, clear.n_points)


def _ground_after_a_clear_view(
    ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch, view: Callable[[ObjectAnchor], ObjectAnchor]
) -> tuple[ObjectAnchor, ObjectAnchor, leaves.Ground]:
    """Ground the bottle once (its clear view), then again on ``view(clear)``: (clear, seen, leaf)."""
    skill = ctx.tree.skill("approach_bottle")
    first = leaves.Ground("ground bottle", ctx, skill)
    assert _tick(first) == Status.SUCCESS
    clear = first.bb.anchor
    seen = view(clear)
    _seen_as(ctx, monkeypatch, seen)
    later = leaves.Ground("ground bottle again", ctx, skill)
    assert _tick(later) == Status.SUCCESS
    return clear, seen, later


def test_ground_keeps_the_last_clear_view_of_an_object_whose_lower_part_is_hidden(
    ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    # an arm before its lower half: its upper 45 % seen
    clear, _, later = _ground_after_a_clear_view(ctx, monkeypatch, lambda clear: _upper_part(clear, 0.45))
    assert np.array_equal(later.bb.anchor.position_m, clear.position_m)
    assert "lower part hidden" in later.feedback_message


def _cap_on_top(clear: ObjectAnchor) -> ObjectAnchor:
    """Something small on top of the clear view's object: its top quarter, 0.4 x 0.5 as wide."""
    top = _upper_part(clear, 0.25)
    return ObjectAnchor(top.position_m, top.yaw_rad, top.extent_m * np.array([0.4, 0.5, 1.0]), top.n_points)


@pytest.mark.parametrize(
    "view",
    [_cap_on_top, lambda clear: _upper_part(clear, 1.0, rise_m=0.05)],  # narrower; or 5 cm higher: it rose
    ids=["narrower", "risen"],
)
def test_ground_trusts_a_view_off_the_table_that_is_not_a_hidden_bottom(
    ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch, view: Callable[[ObjectAnchor], ObjectAnchor]
) -> None:
    _, seen, later = _ground_after_a_clear_view(ctx, monkeypatch, view)
    assert np.array_equal(later.bb.anchor.position_m, seen.position_m)
    assert "last clear view kept" not in later.feedback_message


def test_ground_trusts_a_clear_view_again_after_an_occluded_one(
    ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = ctx.tree.skill("approach_bottle")
    first = leaves.Ground("ground bottle", ctx, skill)
    assert _tick(first) == Status.SUCCESS
    clear = first.bb.anchor
    moved = ObjectAnchor(
        clear.position_m + np.array([0.0, 0.04, 0.0]), clear.yaw_rad, clear.extent_m, clear.n_points
    )
    _seen_as(ctx, monkeypatch, moved)
    later = leaves.Ground("ground bottle again", ctx, skill)
    assert _tick(later) == Status.SUCCESS
    assert later.bb.anchor.position_m[1] == pytest.approx(clear.position_m[1] + 0.04)


def test_ground_trusts_a_smaller_view_off_the_clear_views_footprint(
    ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = ctx.tree.skill("approach_bottle")
    first = leaves.Ground("ground bottle", ctx, skill)
    assert _tick(first) == Status.SUCCESS
    clear = first.bb.anchor
    elsewhere = ObjectAnchor(  # fewer points, 10 cm off: not a hidden part of the clear view
        clear.position_m + np.array([0.0, 0.10, 0.0]), clear.yaw_rad, clear.extent_m, clear.n_points // 2
    )
    _seen_as(ctx, monkeypatch, elsewhere)
    later = leaves.Ground("ground bottle again", ctx, skill)
    assert _tick(later) == Status.SUCCESS
    assert later.bb.anchor.position_m[1] == pytest.approx(clear.position_m[1] + 0.10)
    assert "last clear view kept" not in later.feedback_message


def test_forgetting_the_clear_views_takes_the_next_view_as_seen(
    ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = ctx.tree.skill("approach_bottle")
    first = leaves.Ground("ground bottle", ctx, skill)
    assert _tick(first) == Status.SUCCESS
    merged = first.bb.anchor  # as if merged with a neighbour: the reference every later view misses
    alone = ObjectAnchor(
        merged.position_m + np.array([0.01, 0.0, 0.0]),
        merged.yaw_rad,
        merged.extent_m * np.array([0.5, 1.0, 0.9]),
        merged.n_points // 2,
    )
    _seen_as(ctx, monkeypatch, alone)
    leaves.forget_clear_views(skill.object)  # a grasp planned on it missed
    later = leaves.Ground("ground bottle again", ctx, skill)
    assert _tick(later) == Status.SUCCESS
    assert np.array_equal(later.bb.anchor.position_m, alone.position_m)
    assert np.array_equal(later.bb.anchor.extent_m, alone.extent_m)


def test_unreachable_goal_is_a_planning_failure_naming_the_arm(ctx: RuntimeContext) -> None:
    skill = ctx.tree.skill("approach_bottle")
    plan = leaves.PlanApproach("plan approach", ctx, skill)
    plan.bb.register_key("goal", access=py_trees.common.Access.WRITE)
    plan.bb.goal = {"right": make_transform(np.array([2.0, 2.0, 1.0]), np.eye(3))}
    assert _tick(plan) == Status.FAILURE
    assert plan.feedback_message.startswith("planning/IK: right arm cannot reach")
    assert ctx.failures and ctx.failures[0].skill == "approach_bottle"
    assert ctx.failures[0].failure_class == "planning/IK"


def test_an_object_the_grounder_cannot_find_is_a_perception_failure_after_looking_again(
    ctx: RuntimeContext, sim: Simulation
) -> None:
    skill = ctx.tree.skill("approach_bottle")
    ctx.tree = ctx.tree.model_copy(
        update={"objects": [o.model_copy(update={"prompt": "the teapot"}) for o in ctx.tree.objects]}
    )
    ground = leaves.Ground("ground bottle", ctx, skill)
    t0_s, status = sim.time_s, _tick(ground)
    assert status == Status.RUNNING and ground.feedback_message.startswith("looking for bottle again")
    while status == Status.RUNNING:
        sim.step(0.02)
        status = _tick(ground)
    assert status == Status.FAILURE
    assert ground.feedback_message.startswith("perception: object 'the teapot' lost")
    assert sim.time_s - t0_s == pytest.approx(leaves.LOST_PATIENCE_S, abs=0.25)


def test_an_object_hidden_by_the_skills_own_hand_keeps_its_last_clear_view(
    ctx: RuntimeContext, sim: Simulation, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = ctx.tree.skill("approach_bottle")
    first = leaves.Ground("ground bottle", ctx, skill)
    assert _tick(first) == Status.SUCCESS
    clear = first.bb.anchor
    arm = skill.arms[0]
    p_tcp = ctx.kinematics[arm].fk(ctx.io.arm_q(arm))[:3, 3]
    hand_over = replace(clear, position_m=np.array([p_tcp[0] + 0.05, p_tcp[1], clear.position_m[2]]))
    first.bb.set("/objects/bottle/clear_view/0", hand_over)  # as if the bottle stood 5 cm from the hand

    def unseen(skill: object) -> ObjectAnchor:
        raise ObjectLostError("the bottle", "the object is not visible from the camera")

    monkeypatch.setattr(ctx, "perceive_for", unseen)
    later = leaves.Ground("ground bottle under the hand", ctx, skill)
    status = _tick(later)
    while status == Status.RUNNING:
        sim.step(0.02)
        status = _tick(later)
    assert status == Status.SUCCESS and np.array_equal(later.bb.anchor.position_m, hand_over.position_m)
    assert f"the {arm} hand 5 cm from it" in later.feedback_message


def test_closing_on_nothing_is_a_grasp_failure(ctx: RuntimeContext, sim: Simulation) -> None:
    skill = ctx.tree.skill("grasp_bottle")
    grip = leaves.Gripper("close right gripper", ctx, skill, "right", closed=True)
    status = Status.RUNNING
    while status == Status.RUNNING:
        status = _tick(grip)
        sim.step(0.02)
    assert status == Status.FAILURE
    assert "closed on nothing" in grip.feedback_message


def _close_at(ctx: RuntimeContext, sim: Simulation, T_world_tcp: np.ndarray) -> leaves.Gripper:
    """Drive the right TCP to ``T_world_tcp``, from 10 cm back along its approach, and close there."""
    ground = leaves.Ground("ground bottle", ctx, ctx.tree.skill("grasp_bottle"))
    assert _tick(ground) == Status.SUCCESS  # the anchor the close compares the bottle's look with
    kin = ctx.kinematics["right"]
    T_back = T_world_tcp.copy()
    T_back[:3, 3] -= 0.10 * T_world_tcp[:3, 2]
    q_rad = sim.arm_q("right")
    for T_goal in (T_back, T_world_tcp):
        q_rad = kin.ik(T_goal, q_rad).q_rad
        sim.command_arm("right", q_rad)
        sim.step(1.5)
    grip = leaves.Gripper("close right gripper", ctx, ctx.tree.skill("grasp_bottle"), "right", closed=True)
    status = Status.RUNNING
    while status == Status.RUNNING:
        status = _tick(grip)
        sim.step(0.02)
    return grip


def test_the_demo_grasp_records_how_far_apart_its_fingers_stood(pouring_tree: TreeIR) -> None:
    opening_m = pouring_tree.skill("grasp_bottle").grasp_opening_m["right"]
    assert opening_m == pytest.approx(0.066, abs=0.004)  # the 60 mm bottle between the pads
    assert pouring_tree.skill("approach_bottle").grasp_opening_m == {}


def test_closing_at_the_demo_grasp_holds_the_bottle(ctx: RuntimeContext, sim: Simulation) -> None:
    grip = _close_at(ctx, sim, skill_pose(ctx.tree.skill("grasp_bottle"), "right", -1))
    assert grip.status == Status.SUCCESS, grip.feedback_message
    assert not ctx.failures


def test_closing_on_the_bottles_edge_is_a_grasp_failure_naming_both_openings(
    ctx: RuntimeContext, sim: Simulation
) -> None:
    T_world_tcp = skill_pose(ctx.tree.skill("grasp_bottle"), "right", -1)
    # the bottle pushed 53 mm away along the approach and 20 mm across: the pads meet its near edge
    T_world_tcp[:3, 3] -= 0.053 * T_world_tcp[:3, 2] + 0.020 * T_world_tcp[:3, 1]
    grip = _close_at(ctx, sim, T_world_tcp)
    assert grip.status == Status.FAILURE
    assert "closed on an edge" in grip.feedback_message and "expected 53 mm or more" in grip.feedback_message
    assert ctx.failures[-1].failure_class == "execution/grasp"


def test_an_edge_grasp_is_judged_on_wide_grasps_strictly_when_the_object_looks_like_the_demos() -> None:
    assert leaves.edge_grasp_below_m(0.066) == pytest.approx(0.0528)  # 80 % of the demo's opening
    assert leaves.edge_grasp_below_m(0.066, looks_like_demo=False) == pytest.approx(0.0396)  # 0.6 of it
    assert leaves.edge_grasp_below_m(0.066, looks_like_demo=False) > 0.035  # a lying bottle's neck
    assert leaves.edge_grasp_below_m(0.045, looks_like_demo=False) == pytest.approx(0.027)
    assert leaves.edge_grasp_below_m(0.016) is None  # a pen: only the empty close is judged


def test_an_object_looks_like_the_demos_when_each_extent_is_within_twelve_percent() -> None:
    demo = ObjectAnchor(np.zeros(3), None, np.array([0.06, 0.06, 0.20]), 500)
    assert leaves.looks_like(demo, ObjectAnchor(np.ones(3), None, np.array([0.064, 0.057, 0.21]), 400))
    slim = ObjectAnchor(np.zeros(3), None, np.array([0.045, 0.045, 0.20]), 400)  # a novel, slimmer bottle
    assert not leaves.looks_like(demo, slim)


def test_retreat_lifts_the_tcp_straight_up_then_returns_to_the_ready_posture(ctx: RuntimeContext) -> None:
    skill = ctx.tree.skill("grasp_bottle")
    retreat = leaves.PlanRetreat("plan lift clear", ctx, skill)
    assert _tick(retreat) == Status.SUCCESS
    kin, n = ctx.kinematics["right"], ctx.interpolation_n
    path = retreat.bb.waypoints["right"]  # (2 n + 1, 6)
    p_start_m, p_lifted_m = kin.fk(path[0])[:3, 3], kin.fk(path[n])[:3, 3]
    assert p_lifted_m[2] - p_start_m[2] == pytest.approx(ctx.options.retreat_m, abs=1e-3)
    assert np.linalg.norm(p_lifted_m[:2] - p_start_m[:2]) < 1e-3
    assert len(path) == 2 * n + 1
    np.testing.assert_allclose(path[-1], kin.home_rad, atol=1e-9)


def test_a_half_turned_grasp_turns_the_goals_ahead_and_the_motions_holding_the_object(
    pouring_tree: TreeIR,
) -> None:
    T_tcp_turned = np.diag([-1.0, -1.0, 1.0, 1.0])  # the hand's half turn about its approach axis
    turn = leaves.ObjectTurn("bottle", "approach_bottle", "right", 0.0, T_tcp_turned, half_turn=True)
    for name in ("grasp_bottle", "lift_bottle", "pour"):
        np.testing.assert_array_equal(
            leaves.hand_turn(pouring_tree, turn, pouring_tree.skill(name), "right"), T_tcp_turned
        )
    assert leaves.hand_turn(pouring_tree, turn, pouring_tree.skill("pour"), "left") is None
    unturned = turn._replace(half_turn=False, T_tcp_turned=np.eye(4))
    assert leaves.hand_turn(pouring_tree, unturned, pouring_tree.skill("pour"), "right") is None


def test_adapt_turns_the_lift_of_a_held_object_with_its_grasps_half_turn(ctx: RuntimeContext) -> None:
    approach = ctx.tree.skill("approach_bottle")
    assert _tick(leaves.Ground("ground bottle", ctx, approach)) == Status.SUCCESS
    assert _tick(leaves.Adapt("adapt approach", ctx, approach)) == Status.SUCCESS
    T_half = np.diag([-1.0, -1.0, 1.0, 1.0])
    turn = leaves.ObjectTurn("bottle", "approach_bottle", "right", 0.0, T_half, half_turn=True)
    ctx_bb = py_trees.blackboard.Client(name="test")
    ctx_bb.register_key(key=leaves.turn_key("bottle"), access=py_trees.common.Access.WRITE)
    ctx_bb.set(leaves.turn_key("bottle"), turn)
    lift = leaves.Adapt("adapt lift", ctx, ctx.tree.skill("lift_bottle"))
    assert _tick(lift) == Status.SUCCESS
    T_unturned = leaves.adapt_pose(lift.bb.change, skill_pose(ctx.tree.skill("lift_bottle"), "right", -1))
    np.testing.assert_allclose(lift.bb.goal["right"], T_unturned @ T_half, atol=1e-12)
