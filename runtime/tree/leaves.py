"""Behaviour-tree leaves: ground, adapt, compensate, plan, retreat, time, follow, gripper.

Leaves of one skill talk through the skill's blackboard namespace
(``/<skill>/anchor``, ``/<skill>/goal``, ``/<skill>/waypoints``,
``/<skill>/trajectory``). Planning and perception failures become FAILURE with
a feedback message naming the failure class; they never raise out of a tick.
"""

from __future__ import annotations

from dataclasses import replace
from typing import NamedTuple

import numpy as np
import py_trees
from py_trees.common import Access, Status

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array
from vlbc.compiler.tree_ir import SkillIR, TreeIR
from vlbc.robots.description import RobotDescription
from vlbc.runtime.motion.adaptation import StateChange, adapt_pose, compensate, state_change
from vlbc.runtime.motion.clearance import ClearApproach, clear_approach, clears, tcp_turn
from vlbc.runtime.motion.kinematics import ArmKinematics, approach_path, ik_path, joint_line, progressive_ik
from vlbc.runtime.motion.timing import TimedTrajectory, time_path
from vlbc.runtime.perception.anchors import ObjectAnchor, rests_on_table
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.tree.context import (
    ClearanceTurn,
    LeafFailure,
    RuntimeContext,
    is_round,
    skill_pose,
    times_held_before,
)

TRACKING_TOL_RAD = 0.02
SETTLE_TIMEOUT_S = 1.0
LOST_PATIENCE_S = 1.0
GRIPPER_MIN_S = 0.3
GRIPPER_MAX_S = 1.2
EMPTY_GRASP_M = 0.004
HELD_STILL_M = 0.01  # an arm whose TCP moved less has not moved what it holds (Ground._whole_held_still)
CORNER_HIDDEN_M = 0.12  # a hand this close to a towel's corner (horizontally) hides it, or a resting object
EMPTY_GRASP_FRACTION = 0.4  # of the demo's opening, when that is thin: a pinched towel (4-5 mm)
EDGE_GRASP_FRACTION = 0.8  # of the demo's opening, on the demo's object: the pads met a chord off its middle
EDGE_GRASP_FRACTION_OTHER = 0.6  # on an object that looks different (a novel instance, another side)
EDGE_GRASP_MARGIN_M = 0.015  # ... and at least this much narrower than the demo's opening
EDGE_GRASP_MIN_WIDTH_M = 0.04  # grasps the demo's fingers held narrower are not judged (a pen, a handle)
SAME_SIZE_TOL = 0.12  # extents within this share of the demo's: the object looks like the demo's
TABLE_Z_M = 0.0
OCCLUDED_TALLER_FRACTION = 0.15  # a resting object seen this much taller than at first: something is over it
OCCLUDED_SEEN_FRACTION = 0.8  # ... or seen with fewer than this share of its last clear view's points
OCCLUDED_FOOTPRINT_MARGIN_M = 0.015  # ... while its centroid lies within the clear view's footprint (+ this)
HIDDEN_BOTTOM_WIDTH_FRACTION = 0.6  # a view off the table this wide (of the clear one) with its top in place


class SkillLeaf(py_trees.behaviour.Behaviour):
    """A leaf acting for one skill, with that skill's blackboard namespace.

    Args:
        name: the node's name (a phrase).
        ctx: the episode's shared context.
        skill: the skill it acts for.
    """

    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()

    def __init__(self, name: str, ctx: RuntimeContext, skill: SkillIR) -> None:
        super().__init__(name)
        self.ctx = ctx
        self.skill = skill
        self.bb = self.attach_blackboard_client(name=f"{skill.name}/{name}", namespace=f"/{skill.name}")
        for key in self.reads:
            self.bb.register_key(key=key, access=Access.READ)
        for key in self.writes:
            self.bb.register_key(key=key, access=Access.WRITE)

    def fail(self, failure_class: str, error: Exception | str) -> Status:
        """Record a named failure and return FAILURE."""
        self.feedback_message = f"{failure_class}: {error}"
        failure = LeafFailure(self.skill.name, self.name, failure_class, str(error), self.skill.arms)
        self.ctx.failures.append(failure)
        return Status.FAILURE

    def update(self) -> Status:
        """One tick; VlbcErrors become named failures."""
        try:
            return self.act()
        except VlbcError as exc:
            return self.fail(self.failure_class, exc)

    failure_class = "execution/grasp"

    def act(self) -> Status:
        """The leaf's work for one tick."""
        raise NotImplementedError


def forget_clear_views(object_name: str) -> None:
    """Forget an object's clear views and first size (every hold count's), so that its next
    grounding is taken as seen.

    A grasp that missed says the anchor it was planned on was wrong: the clear view it came
    from may have been a segment merged with a neighbour (inserting with clutter, seed 6: the
    cup with the yellow block before it, 17 x 14 cm), against which every later view of the
    cup alone looks occluded, so each retry went back to the merged view's centroid. An object
    taken again after it was placed rests on another support than when they were seen (a fork
    on the mat looked 18 % taller than on the table, and its approach kept the clear view of
    where it first lay).
    """
    prefixes = (f"/objects/{object_name}/clear_view/", f"/objects/{object_name}/extent/")
    storage = py_trees.blackboard.Blackboard.storage
    corner_views = [
        k for k in storage if k.startswith(f"/objects/{object_name}/") and "/clear_view/corner" in k
    ]
    for key in [k for k in storage if k.startswith(prefixes)] + corner_views:
        py_trees.blackboard.Blackboard.unset(key)


def within_footprint(seen: ObjectAnchor, clear: ObjectAnchor) -> bool:
    """Whether ``seen``'s centroid lies within ``clear``'s footprint (its x-y box about its
    centroid), widened by :data:`OCCLUDED_FOOTPRINT_MARGIN_M`."""
    offset_m = np.abs(seen.position_m[:2] - clear.position_m[:2])  # (2,)
    return bool(np.all(offset_m <= 0.5 * clear.extent_m[:2] + OCCLUDED_FOOTPRINT_MARGIN_M))


def bottom_hidden(seen: ObjectAnchor, clear: ObjectAnchor) -> bool:
    """Whether a view off the table shows a resting object's top where its clear view had it, on
    that view's footprint and about as wide: its lower part is hidden (an arm or a held object
    before it), it did not rise. Its top within :data:`OCCLUDED_TALLER_FRACTION` of its height,
    its width at least :data:`HIDDEN_BOTTOM_WIDTH_FRACTION` of the clear view's along x and y
    (a narrower view is something smaller: unscrew's cap, seen 24 x 41 mm on its bottle after
    a first view merged with the bottle, 69 x 67 mm, is the cap, not the merged view's top)."""
    top_seen_m = float(seen.position_m[2] + 0.5 * seen.extent_m[2])
    top_clear_m = float(clear.position_m[2] + 0.5 * clear.extent_m[2])
    same_top = abs(top_seen_m - top_clear_m) <= OCCLUDED_TALLER_FRACTION * float(clear.extent_m[2])
    as_wide = bool(np.all(seen.extent_m[:2] >= HIDDEN_BOTTOM_WIDTH_FRACTION * clear.extent_m[:2]))
    return same_top and as_wide and within_footprint(seen, clear)


def seen_taller(seen: ObjectAnchor, clear: ObjectAnchor) -> bool:
    """Whether a resting object's ``clear`` view is followed by a ``seen`` one more than
    :data:`OCCLUDED_TALLER_FRACTION` taller: something is over it (an arm, a held object)."""
    return (
        rests_on_table(clear) and float(seen.extent_m[2] / clear.extent_m[2]) - 1.0 > OCCLUDED_TALLER_FRACTION
    )


def object_part(skill: SkillIR) -> str:
    """The blackboard name of what a skill's object anchor is: the object, or its corner
    (``towel/near_right``) for an object anchored at its corners, or its quantile point
    (``cable/q0.5``)."""
    return skill.object if skill.part is None else f"{skill.object}/{skill.part}"


class Ground(SkillLeaf):
    """Observe, ground the skill's object by its prompt, and extract its anchor.

    Without the closed loop (ablation) the object is perceived once, at its first
    Ground, and every later skill reuses that anchor. An object the camera does not see
    (hidden by an arm passing over it) is looked for again at camera rate for
    ``LOST_PATIENCE_S`` before the object counts as lost.
    """

    writes = ("anchor",)
    failure_class = "perception"

    def __init__(self, name: str, ctx: RuntimeContext, skill: SkillIR) -> None:
        super().__init__(name, ctx, skill)
        held_before = times_held_before(ctx.tree, skill)
        part = object_part(skill)
        self._object_key = f"/objects/{part}/anchor"
        self._extent_key = f"/objects/{part}/extent/{held_before}"
        # a towel's corner keeps its clear view through its holds (a hand over it hides it)
        self._clear_key = f"/objects/{part}/clear_view/{held_before if skill.part is None else 'corner'}"
        self._tcps_key = f"/objects/{part}/seen_with_tcps_m"  # per arm, its TCP (3,) at the last view
        for key in (self._object_key, self._extent_key, self._clear_key, self._tcps_key):
            self.bb.register_key(key=key, access=Access.WRITE)

    def initialise(self) -> None:
        self._t0 = self._next_s = self.ctx.io.time_s

    def act(self) -> Status:
        obj = self.ctx.tree.object(self.skill.object)
        if not self.ctx.options.closed_loop and self.bb.exists(self._object_key):
            self.bb.anchor = self.bb.get(self._object_key)
            self.feedback_message = f"{obj.name}: first observation reused (open loop)"
            return Status.SUCCESS
        if self.ctx.io.time_s + 1e-9 < self._next_s:
            return Status.RUNNING
        try:
            return self._ground()
        except ObjectLostError as exc:
            if self.ctx.io.time_s - self._t0 >= LOST_PATIENCE_S:
                why = self._hidden_by_hand() or self._whole_held_still()
                if why:
                    return self._keep_clear_view(f"not seen, {why}")
                raise
            self._next_s = self.ctx.io.time_s + self.ctx.options.camera_period_s
            self.feedback_message = f"looking for {obj.name} again: {exc}"
            return Status.RUNNING

    def _ground(self) -> Status:
        seen = self.ctx.perceive_for(self.skill)
        occluded = self._occlusion(seen)
        if occluded:
            anchor: ObjectAnchor = self.bb.get(self._clear_key)
            self.feedback_message = f"{self.skill.object}: {occluded}; its last clear view kept"
        else:
            anchor = self._first_size(seen)
            if rests_on_table(seen) or self.skill.part is not None:
                self.bb.set(self._clear_key, anchor)
            self.feedback_message = f"{self.skill.object} at {np.round(anchor.position_m, 3).tolist()}"
        self.bb.anchor = anchor
        self.bb.set(self._object_key, anchor)
        self.bb.set(self._tcps_key, self._tcps_m())
        return Status.SUCCESS

    def _tcps_m(self) -> dict[str, Array]:
        """Each arm's TCP position (3,) now, from its joint state."""
        return {arm: kin.fk(self.ctx.io.arm_q(arm))[:3, 3] for arm, kin in self.ctx.kinematics.items()}

    def _whole_held_still(self) -> str:
        """For a part of another object (a bottle's cap): which arms besides the skill's stand where
        they stood at its last view, within :data:`HELD_STILL_M` (empty: not a part, never seen, or
        one of them moved, and the whole they may hold with it).

        A part moves with its whole or by the skill's own hand: with the other arms still, its last
        view stands in while it is hidden. On P2 the right arm coming for unscrew's cap passes
        between it and the head camera before its hand is over it (cross-embodiment seed 3).
        """
        if self.ctx.tree.object(self.skill.object).part_of is None or not self.bb.exists(self._tcps_key):
            return ""
        then_m: dict[str, Array] = self.bb.get(self._tcps_key)
        others = [arm for arm in self.ctx.kinematics if arm not in self.skill.arms]
        now_m = self._tcps_m()
        if not others or any(np.linalg.norm(now_m[a] - then_m[a]) > HELD_STILL_M for a in others):
            return ""
        return f"the {' and '.join(others)} arm still since it was last seen"

    def _hidden_by_hand(self) -> str:
        """Which of the skill's hands stands over the object's last view (empty: none, or no
        view): its own joint state says it hides the object (P2's right hand over a lying
        mug at the grasp left nothing of it in the head camera's image, upright seeds 2, 5, 7)."""
        key = self._last_view_key()
        if key is None:
            return ""
        last: ObjectAnchor = self.bb.get(key)
        for arm in self.skill.arms:
            p_tcp = self.ctx.kinematics[arm].fk(self.ctx.io.arm_q(arm))[:3, 3]
            near_m = float(np.linalg.norm(p_tcp[:2] - last.position_m[:2]))
            if near_m < CORNER_HIDDEN_M:
                return f"the {arm} hand {near_m * 100:.0f} cm from it"
        return ""

    def _last_view_key(self) -> str | None:
        """Where the view that stands in for a hidden object is: its last clear view; for a part of
        a held whole (a bottle's cap), which is never seen resting, its last anchor. The hand
        that releases unscrew's cap after a twist, and comes down on it again, stands between it
        and P2's head camera (cross-embodiment seeds 2, 4). None: the object has no such view."""
        if self.bb.exists(self._clear_key):
            return self._clear_key
        part = self.ctx.tree.object(self.skill.object).part_of is not None
        return self._object_key if part and self.bb.exists(self._object_key) else None

    def _keep_clear_view(self, why: str) -> Status:
        """Take the object's last clear view (:meth:`_last_view_key`) as this skill's anchor."""
        key = self._last_view_key()
        assert key is not None  # _hidden_by_hand found it
        anchor: ObjectAnchor = self.bb.get(key)
        self.feedback_message = f"{self.skill.object}: {why}; its last clear view kept"
        self.bb.anchor = anchor
        self.bb.set(self._object_key, anchor)
        return Status.SUCCESS

    def _occlusion(self, seen: ObjectAnchor) -> str:
        """Why this view of a resting object is not clear (empty: it is, or there is no earlier one).

        A held tool or an arm over a resting object hides part of it and lends it points of its
        own: the scoop's spoon over the white bowl (seed 100) made the bowl look 25 % taller
        and moved its centroid 10-15 mm, and the dip then put the spoon's lip on the bowl's
        wall. A rigid resting object keeps its height, so a view in which it looks
        :data:`OCCLUDED_TALLER_FRACTION` taller than at first, or shows fewer than
        :data:`OCCLUDED_SEEN_FRACTION` of its last clear view's points, is not trusted; the
        last clear anchor stands in (the paper's partial occlusion: execution goes on and
        adapts again once the object is seen clearly).
        A view with fewer points is a hidden part only where it lies on the clear view's
        footprint (the centroid of part of an object lies within the object's box): one
        elsewhere says the object moved, or that the "clear" view was not the object alone. In
        inserting with clutter (seed 1) the first view merged the cup with the block before it
        (19 cm wide, 1770 points); every later view of the cup alone, 20 cm away with 1240
        points, was judged occluded and the approach went on to the merged view's centroid.
        A view off the table whose top is where the clear view's was (:func:`bottom_hidden`)
        shows the object's upper part only: in pressing under uneven light (seed 21) the left
        arm carrying the cup hid the pump's lower half, the pump was seen 74 mm tall from 95 mm
        up (169 mm at first), Eq. 7 scaled the head's grasp by 0.44 and the right arm took the
        bottle by its body 7 cm high instead of its head.
        """
        if self.skill.part is not None:  # a towel's corner, a cable's quantile point
            return self._corner_occlusion(seen)
        if not self.bb.exists(self._clear_key):
            return ""
        clear: ObjectAnchor = self.bb.get(self._clear_key)
        if not rests_on_table(seen):
            if not bottom_hidden(seen, clear):
                return ""
            bottom_mm = 1000 * (seen.position_m[2] - 0.5 * seen.extent_m[2])
            return f"seen from {bottom_mm:.0f} mm up only, its top where it was (its lower part hidden)"
        taller = seen.extent_m[2] / clear.extent_m[2] - 1.0
        if taller > OCCLUDED_TALLER_FRACTION:
            return f"seen {100 * taller:.0f} % taller than at first (something is over it)"
        if seen.n_points < clear.seen_fraction(OCCLUDED_SEEN_FRACTION) * clear.n_points and within_footprint(
            seen, clear
        ):
            return f"{seen.n_points} of its {clear.n_points} points seen"
        return ""

    def _corner_occlusion(self, seen: ObjectAnchor) -> str:
        """Why this view of a towel's corner is not trusted (empty: it is, or there is no earlier one).

        A hand within :data:`CORNER_HIDDEN_M` of the corner (as seen now or as last seen clearly)
        hides it from the head camera and lends its outline to the towel's: the convex hull's
        corner then lies 4-5 cm off (the right hand over its pinch moved the near-right corner
        5 cm inwards in the demo's own frames). The last clear view stands in.
        """
        if not self.bb.exists(self._clear_key):
            return ""
        clear: ObjectAnchor = self.bb.get(self._clear_key)
        for arm, kin in self.ctx.kinematics.items():
            p_tcp = kin.fk(self.ctx.io.arm_q(arm))[:3, 3]
            near = min(np.linalg.norm(p_tcp[:2] - a.position_m[:2]) for a in (seen, clear))
            if near < CORNER_HIDDEN_M:
                return f"the {arm} hand {near * 100:.0f} cm from the corner"
        return ""

    def _first_size(self, anchor: ObjectAnchor) -> ObjectAnchor:
        """The anchor with the object's size as first seen in the episode.

        A rigid object resting on the table keeps its size, and its first sighting there comes
        before any arm or held tool is near it; later views are not as clean: the scoop's spoon
        hovering over the white bowl dragged the bowl's stereo top 11 mm up, and Eq. 7 then
        scaled the dip's heights by 1.36. Its centroid stays at the middle of that height
        (contact-point anchors, which lie on the table plane, are left as seen). Once a
        gripper held the object (and may have turned it), its next resting sighting sets its
        size anew (see :func:`~vlbc.runtime.tree.context.times_held_before`).
        An object seen off the table (held by the other arm, as reorient+unscrew's cap on the
        presented bottle) is measured afresh each time: keeping the cap's size from the
        approach's view made 6 of 6 of its episodes fail (seeds 0-2).
        The demo's anchors keep the demo's first-frame size likewise (see
        :func:`~vlbc.runtime.tree.context.demo_anchors`).
        """
        if not rests_on_table(anchor):
            return anchor
        if not self.bb.exists(self._extent_key):
            self.bb.set(self._extent_key, anchor.extent_m)
            return anchor
        extent_m: Array = self.bb.get(self._extent_key)  # (3,)
        position_m = anchor.position_m.copy()
        position_m[2] = TABLE_Z_M + 0.5 * extent_m[2]  # a resting centroid: the middle of its height
        return replace(anchor, position_m=position_m, extent_m=extent_m)


class ObjectTurn(NamedTuple):
    """A round object's grasp turned about its axis by a pre-grasp approach for its links'
    clearance (:func:`~vlbc.runtime.motion.clearance.clear_approach`).

    Attributes:
        object: the object.
        skill: the approach that turned.
        arm: its arm.
        turn_rad: the turn about the object's vertical axis.
        T_tcp_turned: the turn in the grasp's TCP frame (4, 4): every later goal of the arm on the
            object (the grasp, the lift, the demo's motions while it holds the object) is
            ``T_world_tcp @ T_tcp_turned``; the object then sits where the demo had it, and the
            hand stands turned about it.
        half_turn: whether the hand is also turned half a turn about its approach axis (the
            fingers swapped) so that the demo's held motion keeps within the joint limits.
    """

    object: str
    skill: str
    arm: str
    turn_rad: float
    T_tcp_turned: Array
    half_turn: bool = False


def turn_key(object_name: str) -> str:
    """The blackboard key of an object's :class:`ObjectTurn`."""
    return f"/objects/{object_name}/turn"


def hand_turn(tree: TreeIR, turn: ObjectTurn, skill: SkillIR, arm: str) -> Array | None:
    """``turn``'s :attr:`~ObjectTurn.T_tcp_turned` where it applies to ``arm``'s goals in
    ``skill`` (a skill ahead of the turned approach, or one in which the arm holds the object),
    else None."""
    if turn.arm != arm or (turn.turn_rad == 0.0 and not turn.half_turn):
        return None
    approach = next(s for s in tree.skills if s.name == turn.skill)
    ahead = {s.name for s in skills_ahead(tree, approach, arm)}
    holds = skill.bound_objects.get(arm) == turn.object
    return turn.T_tcp_turned if skill.name in ahead or holds else None


class Adapt(SkillLeaf):
    """Eq. 7: move the demo goal with the object's state change.

    A skill whose arm already holds its object reuses the change measured before
    the grasp (the object moves with the gripper since), so it needs no grounding.
    """

    reads = ("anchor",)
    writes = ("goal", "change")

    def __init__(self, name: str, ctx: RuntimeContext, skill: SkillIR) -> None:
        super().__init__(name, ctx, skill)
        self._object_key = f"/objects/{object_part(skill)}/change"
        self.bb.register_key(key=self._object_key, access=Access.WRITE)
        self._turn_keys = {arm: turn_key(skill.bound_objects.get(arm) or skill.object) for arm in skill.arms}
        for key in set(self._turn_keys.values()):
            self.bb.register_key(key=key, access=Access.READ)

    def _change(self) -> StateChange:
        if self.skill.holds_object:
            change: StateChange = self.bb.get(self._object_key)
            return change
        demo = self.ctx.demo_anchors[self.skill.name].like(self.bb.anchor)
        aware = self.ctx.options.state_aware
        tol = self.ctx.tree.settings.geometry_m if aware else np.inf
        change = state_change(demo, self.bb.anchor, tol, use_yaw=aware)
        self.bb.set(self._object_key, change)
        return change

    def _turned(self, arm: str, T_world_goal: Array) -> Array:
        """A goal (4, 4) with the hand turned as the approach to the object it holds (or will
        grasp) turned it: about a round object, or half a turn about its approach axis."""
        key = self._turn_keys[arm]
        if not self.bb.exists(key):
            return T_world_goal
        T_tcp_turned = hand_turn(self.ctx.tree, self.bb.get(key), self.skill, arm)
        return T_world_goal if T_tcp_turned is None else T_world_goal @ T_tcp_turned

    def act(self) -> Status:
        change = self._change()
        self.bb.change = change
        self.bb.goal = {
            a: self._turned(a, adapt_pose(change, skill_pose(self.skill, a, -1))) for a in self.skill.arms
        }
        dx = np.round(change.delta_pos_m, 3).tolist()
        self.feedback_message = f"dx={dx} m, dtheta={np.rad2deg(change.delta_yaw_rad):.1f} deg"
        return Status.SUCCESS


class Compensate(SkillLeaf):
    """Eq. 9: proximal and vertical clearance for a pre-grasp goal."""

    reads = ("goal",)
    writes = ("goal",)

    def act(self) -> Status:
        if self.ctx.options.collision_compensation:
            s = self.ctx.tree.settings
            self.bb.goal = {
                a: compensate(T, s.compensation_base_m, s.compensation_z_m) for a, T in self.bb.goal.items()
            }
            self.feedback_message = (
                f"+{s.compensation_base_m * 1000:.0f} mm back, +{s.compensation_z_m * 1000:.0f} mm up"
            )
        return Status.SUCCESS


class PlanApproach(SkillLeaf):
    """Eq. 8: n interpolated Cartesian waypoints from the current TCP to the goal, IK each.

    A pre-grasp approach whose straight line only passes through a joint flip goes through
    joint space instead (:func:`~vlbc.runtime.motion.kinematics.approach_path`), and one whose
    end would leave the grasp and the lift ahead (:func:`skills_ahead`) no path without a flip
    ends on another IK branch (:func:`~vlbc.runtime.motion.branches.approach_for`).
    """

    reads = ("goal", "change")
    writes = ("waypoints",)
    failure_class = "planning/IK"

    def __init__(self, name: str, ctx: RuntimeContext, skill: SkillIR) -> None:
        super().__init__(name, ctx, skill)
        self._turn_key = turn_key(skill.object)
        self.bb.register_key(key=self._turn_key, access=Access.WRITE)
        self._anchor_key = f"/objects/{object_part(skill)}/anchor"  # where Ground left it
        self.bb.register_key(key=self._anchor_key, access=Access.READ)

    def act(self) -> Status:
        n = self.ctx.interpolation_n
        waypoints, notes = {}, []
        for arm in self.skill.arms:
            kin, q_now = self.ctx.kinematics[arm], self.ctx.io.arm_q(arm)
            T_now, T_goal = kin.fk(q_now), self.bb.goal[arm]
            if self.skill.pregrasp:
                path, note = self._pregrasp_path(arm, kin, T_now, q_now)  # (n, 6)
                notes += [note] if note else []
            else:
                path = progressive_ik(kin, T_now, T_goal, n, q_now)  # (n, 6)
            waypoints[arm] = np.vstack([q_now, path])
        self.bb.waypoints = waypoints
        self.feedback_message = "; ".join([f"{n} waypoints", *notes])
        return Status.SUCCESS

    def _pregrasp_path(self, arm: str, kin: ArmKinematics, T_now: Array, q_now: Array) -> tuple[Array, str]:
        """The approach (n, 6) to the pre-grasp goal, its links clear of the other objects where
        Eq. 9 is on (a round object's grasp turned about its axis where that clears them), the
        hand turned half a turn where only that keeps the demo's held motion within the joint
        limits (the turns are kept for the skills ahead), and a note of the turn."""
        n, T_goal, ahead = self.ctx.interpolation_n, self.bb.goal[arm], self._goals_ahead(arm)
        compensate = self.ctx.options.collision_compensation
        obj = self.ctx.tree.object(self.skill.object)
        whole = self.skill.part is None
        turnable = compensate and is_round(obj) and whole and self.bb.exists(self._anchor_key)
        pivot_m = self.bb.get(self._anchor_key).position_m if turnable else None
        obstacles = self.ctx.obstacles_for(self.skill) if compensate else []
        held = held_demo_poses(self.ctx.tree, self.skill, arm) if whole else []
        plan = clear_approach(kin, T_now, T_goal, n, q_now, ahead, obstacles, pivot_m, held)
        T_grasp = ahead[0] if ahead else T_goal
        T_tcp_turned = tcp_turn(T_grasp, pivot_m, plan.turn_rad, plan.half_turn)
        turn = ObjectTurn(
            self.skill.object, self.skill.name, arm, plan.turn_rad, T_tcp_turned, plan.half_turn
        )
        self.bb.set(self._turn_key, turn)
        self._record(plan)
        return plan.path, _turn_note(plan, obj.name)

    def _record(self, plan: ClearApproach) -> None:
        """Keep a turned grasp, or an approach no turn clears, in the episode's record."""
        clear = clears(plan.contact)
        if plan.turn_rad == 0.0 and not plan.half_turn and (plan.contact is None or clear):
            return
        turn = ClearanceTurn(
            self.skill.name,
            round(self.ctx.io.time_s, 3),
            round(float(np.rad2deg(plan.turn_rad)), 1),
            clear,
            plan.contact.obstacle if plan.contact is not None else None,
            round(plan.contact.distance_m * 1000, 1) if plan.contact is not None else None,
            plan.half_turn,
        )
        self.ctx.clearance_turns.append(turn)

    def _goals_ahead(self, arm: str) -> list[Array]:
        """The goals (4, 4) of the skills ahead for ``arm``, moved by this skill's change."""
        ahead = skills_ahead(self.ctx.tree, self.skill, arm)
        if not ahead or not self.bb.exists("change"):
            return []
        return [adapt_pose(self.bb.change, skill_pose(s, arm, -1)) for s in ahead]


def _turn_note(plan: ClearApproach, object_name: str) -> str:
    """The approach's feedback on its turn: none, the turn and half turn taken, or the closest
    contact that no turn clears."""
    if not clears(plan.contact):
        assert plan.contact is not None
        link, gap_mm = plan.contact.link + 1, plan.contact.distance_m * 1000
        return f"link {link} {gap_mm:.0f} mm from the {plan.contact.obstacle}: no turn clears"
    notes = [f"grasp turned {np.rad2deg(plan.turn_rad):+.0f} deg about the {object_name} for clearance"]
    notes = notes if plan.turn_rad != 0.0 else []
    if plan.half_turn:
        notes.append("hand turned half a turn: the held motion keeps within the joint limits")
    return "; ".join(notes)


def held_demo_poses(tree: TreeIR, approach: SkillIR, arm: str) -> list[Array]:
    """The demo's TCP poses (4, 4) of ``arm``'s state-invariant skills after ``approach`` while
    it holds the approach's object, up to the skill that releases it (the motions a turned grasp
    turns with it: :class:`ObjectTurn`)."""
    names = [s.name for s in tree.skills]
    poses: list[Array] = []
    holding = False
    for s in tree.skills[names.index(approach.name) + 1 :]:
        if arm not in s.arms:
            continue
        if s.bound_objects.get(arm) != approach.object:
            if holding:
                break  # released
            continue  # the grasp, before the hold
        holding = True
        if s.type == "SI":
            poses.extend(skill_pose(s, arm, i) for i in range(len(s.poses[arm])))
    return poses


AHEAD_SKILLS = 2
"""How many skills past a pre-grasp approach its branch is chosen for (the grasp and the lift)."""


def _anchor_point(skill: SkillIR) -> tuple[str | None, str | None, float | None, str | None]:
    """What a skill is anchored at: its object and the corner, quantile or part it names."""
    return (skill.object, skill.corner, skill.quantile, skill.part)


def skills_ahead(tree: TreeIR, skill: SkillIR, arm: str) -> list[SkillIR]:
    """The state-conditioned skills that ``arm`` performs right after ``skill`` on the same object
    and the same anchor point (corner, quantile, part), at most :data:`AHEAD_SKILLS`; another
    arm's skills between them are passed over."""
    names = [s.name for s in tree.skills]
    ahead: list[SkillIR] = []
    for s in tree.skills[names.index(skill.name) + 1 :]:
        if arm not in s.arms:
            continue
        same = (s.object, s.corner, s.quantile, s.part) == (
            skill.object,
            skill.corner,
            skill.quantile,
            skill.part,
        )
        if s.type != "SC" or not same or len(ahead) == AHEAD_SKILLS:
            break
        ahead.append(s)
    return ahead


class PlanRetreat(SkillLeaf):
    """Before a retry: lift each arm's TCP straight up by ``retreat_m``, then back to its ready posture.

    Where the straight lift only exists through a joint flip (a hand at the top of its reach),
    the lifted pose is reached through joint space (the hand is open and above the object).

    The ready (home) posture takes the arm out of the camera's view of the object, so the
    approach that follows grounds it unoccluded.
    """

    writes = ("waypoints",)
    failure_class = "planning/IK"

    def act(self) -> Status:
        n, lift_m = self.ctx.interpolation_n, self.ctx.options.retreat_m
        waypoints = {}
        for arm in self.skill.arms:
            kin, q_now = self.ctx.kinematics[arm], self.ctx.io.arm_q(arm)
            T_world_tcp = kin.fk(q_now)
            T_world_goal = T_world_tcp.copy()
            T_world_goal[2, 3] += lift_m
            lift = approach_path(kin, T_world_tcp, T_world_goal, n, q_now)  # (n, 6); joint space past a flip
            waypoints[arm] = np.vstack([q_now, lift, joint_line(lift[-1], kin.home_rad, n)])
        self.bb.waypoints = waypoints
        self.feedback_message = f"lift {lift_m * 1000:.0f} mm, then the ready posture"
        return Status.SUCCESS


class PlanReplay(SkillLeaf):
    """SI skills: bridge from the actual pose to the segment start, then the demo segment."""

    writes = ("waypoints",)
    failure_class = "planning/IK"

    def __init__(self, name: str, ctx: RuntimeContext, skill: SkillIR) -> None:
        super().__init__(name, ctx, skill)
        self._turn_keys = {arm: turn_key(held) for arm, held in skill.bound_objects.items() if held}
        for key in self._turn_keys.values():
            self.bb.register_key(key=key, access=Access.READ)

    def _pose(self, arm: str, index: int) -> Array:
        """The demo's pose (4, 4) of the segment's frame ``index``, the hand turned about a round
        object it holds where its approach turned the grasp (:class:`ObjectTurn`)."""
        T_world_tcp = skill_pose(self.skill, arm, index)
        key = self._turn_keys.get(arm)
        if key is None or not self.bb.exists(key):
            return T_world_tcp
        T_tcp_turned = hand_turn(self.ctx.tree, self.bb.get(key), self.skill, arm)
        return T_world_tcp if T_tcp_turned is None else T_world_tcp @ T_tcp_turned

    def act(self) -> Status:
        n = self.ctx.interpolation_n
        waypoints = {}
        for arm in self.skill.arms:
            kin, q_now = self.ctx.kinematics[arm], self.ctx.io.arm_q(arm)
            bridge = progressive_ik(kin, kin.fk(q_now), self._pose(arm, 0), n, q_now)  # (n, 6)
            demo_poses = [self._pose(arm, i) for i in range(1, len(self.skill.poses[arm]))]
            replay = ik_path(kin, demo_poses, bridge[-1]) if demo_poses else np.empty((0, 6))
            waypoints[arm] = np.vstack([q_now, bridge, replay])
        self.bb.waypoints = waypoints
        self.feedback_message = f"bridge {n} + {len(self.skill.poses[self.skill.arms[0]]) - 1} demo frames"
        return Status.SUCCESS


class TimeTrajectory(SkillLeaf):
    """TOPP-RA under the joint limits; both arms of a both-arm skill are timed together."""

    reads = ("waypoints",)
    writes = ("trajectory",)
    failure_class = "planning/IK"

    def act(self) -> Status:
        arms = self.skill.arms
        stacked = np.hstack([self.bb.waypoints[a] for a in arms])  # (m, 6 * len(arms))
        dt = self.ctx.description.control_period_s
        traj = time_path(stacked, self.ctx.velocity_limits(arms), self.ctx.accel_limits(arms), dt)
        traj = traj.stretched(self.skill.min_duration_s, dt)  # pace: demonstrated
        self.bb.trajectory = traj
        self.feedback_message = f"{traj.duration_s:.2f} s"
        return Status.SUCCESS


class Follow(SkillLeaf):
    """Stream the timed joint trajectory to the arms, then wait for them to settle."""

    reads = ("trajectory",)

    def initialise(self) -> None:
        self._t0 = self.ctx.io.time_s

    def act(self) -> Status:
        traj: TimedTrajectory = self.bb.trajectory
        t = self.ctx.io.time_s - self._t0
        q = traj.sample(t)
        for i, arm in enumerate(self.skill.arms):
            self.ctx.io.command_arm(arm, q[6 * i : 6 * i + 6])
        if t < traj.duration_s:
            return Status.RUNNING
        return self._settled(q, t - traj.duration_s)

    def _settled(self, q_final: Array, overtime_s: float) -> Status:
        measured = np.hstack([self.ctx.io.arm_q(a) for a in self.skill.arms])
        error = float(np.max(np.abs(measured - q_final)))
        if error < TRACKING_TOL_RAD or overtime_s > SETTLE_TIMEOUT_S:
            self.feedback_message = f"done, tracking error {error:.3f} rad"
            return Status.SUCCESS
        return Status.RUNNING


def edge_grasp_below_m(demo_opening_m: float, looks_like_demo: bool = True) -> float | None:
    """The finger opening below which a close counts as a grasp of the object's edge.

    Judged only where the demo's fingers stood at least ``EDGE_GRASP_MIN_WIDTH_M`` apart (a
    bottle, a mug, a cap; a pen, a handle or a wall is judged by its empty close only). On an
    object that looks like the demo's, an opening under ``EDGE_GRASP_FRACTION`` of the demo's
    means the pads met a chord well off its middle (on a 60 mm bottle, ~15 mm or more off),
    which friction may not hold; on one that looks different (a novel instance, or seen from
    another side, whose width across the jaws the extents cannot tell) only an opening under
    ``EDGE_GRASP_FRACTION_OTHER`` of the demo's and ``EDGE_GRASP_MARGIN_M`` narrower is (a
    lying bottle's neck, 35 mm, against its body's 66).

    Returns:
        The threshold in metres, or None when the grasp is too narrow to judge.
    """
    if demo_opening_m < EDGE_GRASP_MIN_WIDTH_M:
        return None
    if looks_like_demo:
        return EDGE_GRASP_FRACTION * demo_opening_m
    return min(EDGE_GRASP_FRACTION_OTHER * demo_opening_m, demo_opening_m - EDGE_GRASP_MARGIN_M)


def grasp_opening_m(tree: TreeIR, skill: SkillIR, arm: str) -> float | None:
    """The demo's finger opening at the last close of ``arm`` up to ``skill`` (the grasp a lift
    follows), None when it never closed before."""
    names = [s.name for s in tree.skills]
    for earlier in reversed(tree.skills[: names.index(skill.name) + 1]):
        if arm in earlier.grasp_opening_m:
            return float(earlier.grasp_opening_m[arm])
    return None


def looks_like(demo: ObjectAnchor, now: ObjectAnchor, tol: float = SAME_SIZE_TOL) -> bool:
    """Whether an object's extents along x, y and z are each within ``tol`` of the demo's."""
    return bool(np.all(np.abs(now.extent_m - demo.extent_m) <= tol * demo.extent_m))


OPEN_FRACTION = 0.9
"""Fingers standing at least this share of the gripper's full opening apart hold nothing: it is open."""


def open_gripper_m(description: RobotDescription) -> float:
    """The finger opening (the sum of both strokes) at or above which a gripper stands open."""
    return OPEN_FRACTION * 2.0 * description.gripper.open_m


def empty_grasp_m(tree: TreeIR, arm: str) -> float:
    """The finger opening below which ``arm``'s gripper holds nothing: :data:`EMPTY_GRASP_M`, or
    :data:`EMPTY_GRASP_FRACTION` of the narrowest opening the demo pinched a deformable object
    with, where that is smaller (the pads pinching a towel stood 4.7 mm apart in its demo).
    Rigid objects keep :data:`EMPTY_GRASP_M`."""
    openings = [
        s.grasp_opening_m[arm]
        for s in tree.skills
        if arm in s.grasp_opening_m and tree.object(s.object).kind == "deformable"
    ]
    return min([EMPTY_GRASP_M, *(EMPTY_GRASP_FRACTION * o for o in openings)])


class Gripper(SkillLeaf):
    """Open or close one gripper and wait for the fingers.

    A close fails as a grasp when the fingers met nothing (``EMPTY_GRASP_M``) or when they
    stand far narrower than the demo's did on the same skill (see :func:`edge_grasp_below_m`):
    they closed on the object's edge, e.g. when it was pushed while the hand hid it. The
    skill's ``anchor``, when its Ground wrote one, tells whether the object looks like the
    demo's; it is an optional read (not in the IR's reads: a gripper of an SI skill has none).
    """

    failure_class = "execution/grasp"

    def __init__(self, name: str, ctx: RuntimeContext, skill: SkillIR, arm: str, closed: bool) -> None:
        super().__init__(name, ctx, skill)
        self.arm = arm
        self.closed = closed
        self.bb.register_key(key="anchor", access=Access.READ)

    def initialise(self) -> None:
        self._t0 = self.ctx.io.time_s
        self.ctx.io.set_gripper(self.arm, self.closed)

    def act(self) -> Status:
        elapsed = self.ctx.io.time_s - self._t0
        still = float(np.max(np.abs(self.ctx.io.finger_speeds_m_s(self.arm)))) < 1e-3
        if elapsed < GRIPPER_MIN_S or (not still and elapsed < GRIPPER_MAX_S):
            return Status.RUNNING
        opening = float(np.sum(self.ctx.io.finger_positions_m(self.arm)))
        if self.closed and opening < empty_grasp_m(self.ctx.tree, self.arm):
            return self.fail(self.failure_class, f"the {self.arm} gripper closed on nothing")
        below_m = self._edge_below_m()
        if below_m is not None and opening < below_m:
            message = f"the {self.arm} gripper closed on an edge: fingers {opening * 1000:.0f} mm apart"
            return self.fail(self.failure_class, f"{message}, expected {below_m * 1000:.0f} mm or more")
        self.feedback_message = f"fingers {opening * 1000:.0f} mm apart"
        return Status.SUCCESS

    def _edge_below_m(self) -> float | None:
        """The edge-grasp threshold of this close (None: an open, or a grasp not judged)."""
        demo_m = self.skill.grasp_opening_m.get(self.arm) if self.closed else None
        if demo_m is None:
            return None
        demo_anchor = self.ctx.demo_anchors.get(self.skill.name)
        if demo_anchor is None or not self.bb.exists("anchor"):
            return edge_grasp_below_m(demo_m, looks_like_demo=False)
        return edge_grasp_below_m(demo_m, looks_like(demo_anchor, self.bb.anchor))
