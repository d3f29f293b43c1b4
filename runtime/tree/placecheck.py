"""The place's postcondition, judged once every hand has withdrawn: the object rests at its goal.

A place ends with the gripper opening on the object it carried (``gripper_events[arm] ==
"open"`` on the object the arm held since it grasped and lifted it). The object may still
not rest where the tree put it: it tips over or slides off as it is let go, the withdrawing
fingers drag it, or something shoves it (``--fault misplace``). The fingers cannot tell (they
are open); the camera can, once no hand hides the object.

Where the tree put it follows from its own plan: the grasp's planned TCP pose (the end of
its timed trajectory, by forward kinematics) and the object's anchor that grasp was planned
from give the object's position in the gripper; the place's planned TCP pose at the release
(for a state-conditioned place, its Eq. 7 goal, adapted to the object it places on) carries
that position, and the object's extent, to where the object should rest
(:func:`expected_rest`). :func:`judge_rest` compares what the camera sees with it: the anchor
within :data:`PLACE_TOL_XY_M` (or half the narrower side of the demo object's footprint, if
larger) in x and y
and, for an object expected to stand (taller than wide), seen taller than wide. A carry that
turned the object (a lying bottle set upright, a pen put into a cup) is not judged: the anchor
of the object as it lay is another point of it than its anchor standing, and what it stands in
may merge with it (inserting's pen in the cup was seen 51 mm tall and 80 mm wide in a
successful episode), and its grasp could not take it again as it rests.

A :class:`PlaceCheck`, the last child of the tree's root sequence, judges every final place (a
place after which no skill binds the object again) once every skill before it has succeeded,
in the same tick. It grounds only (no
motion, no waits) and grounds after every other grounding of the episode, so an episode whose
places rest at their goals is the episode without the check, to the bit. A misplaced object
is a :class:`~vlbc.runtime.tree.context.Repair` with cause :data:`MISPLACED`, and the fallback
(built by the tree builder) takes it again where the camera now sees it (open, lift clear,
approach, grasp, lift), carries it and places it again, then withdraws as before, after which
the places are judged again; bounded by ``RunOptions.grasp_retries``. With none left, with
``--no-recovery``, or where no fallback can be built (skills of other arms or later ones used
the placed object) the misplacement is a named failure (``execution/grasp``) and the episode ends as it
stands.

It reads only what the runtime may: camera observations through the grounder, and the arm's
planned joint positions (its TCP by forward kinematics).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import py_trees
from py_trees.common import Status

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array, invert_transform
from vlbc.compiler.tree_ir import SkillIR
from vlbc.runtime.motion.timing import TimedTrajectory
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.tree.context import LeafFailure, Repair, RuntimeContext, carry_anchor, xyz
from vlbc.runtime.tree.holdcheck import Note

log = logging.getLogger(__name__)

PLACE_TOL_XY_M = 0.03
"""The seen anchor within this of the expected rest position in x and y: placed at the goal. The
anchors of a released object agree with the carried plan within about 1 cm (measured on the
place tasks' seeds 100-105, docs/architecture.md); 3 cm is off by more than an object's radius
for a bottle or a mug, which a person would call misplaced."""
KEEPS_UP_COS = float(np.cos(np.deg2rad(15.0)))
"""A carry whose TCP rotation tilts the up axis by more than 15 degrees turned the object: the
grasp skill (planned for it as it lay at the grasp) cannot take it again as it rests now."""
HIDDEN_ABOVE_M = 0.05
"""An object seen with its bottom this far above the bottom of its expected rest is not seen
resting: what the camera sees in its mask is something over it (the withdrawn hand still above
it, whose stereo depth fills the mask); it is not judged."""
VIEWS = 3
"""How many times the object is grounded for the judgement (the median anchor is judged): a
segmenter's error in one mask (a leak into the hand above) does not make a misplacement."""
MISPLACED = "misplaced"
"""The repair cause of a placed object that does not rest at its goal."""


@dataclass(frozen=True)
class Place:
    """A final place of the tree: the skill whose end opens ``arm``'s gripper on ``object``.

    Attributes:
        skill: the place skill.
        arm: the releasing arm.
        object: the placed object.
        grasp: the skill whose end closed the gripper on it.
    """

    skill: SkillIR
    arm: str
    object: str
    grasp: SkillIR


@dataclass(frozen=True)
class Rest:
    """How a placed object rests against where it should (metres).

    Attributes:
        expected: the anchor the plan puts it at.
        seen: the anchor the camera sees.
        footprint_m: the narrower side of the object's footprint (the demo's object, as it lay
            at its grasp); None: that of the expected extent.
    """

    expected: ObjectAnchor
    seen: ObjectAnchor
    footprint_m: float | None = None

    @property
    def xy_error_m(self) -> float:
        """How far the seen anchor lies from the expected one in x and y."""
        return float(np.linalg.norm(self.seen.position_m[:2] - self.expected.position_m[:2]))

    @property
    def tol_xy_m(self) -> float:
        """The xy tolerance: :data:`PLACE_TOL_XY_M`, or half the object's narrower footprint side
        when that is larger (off by more than its own radius: misplaced)."""
        footprint_m = (
            self.footprint_m if self.footprint_m is not None else float(min(self.expected.extent_m[:2]))
        )
        return max(PLACE_TOL_XY_M, 0.5 * footprint_m)

    @property
    def upright(self) -> bool:
        """Whether it is expected to stand (taller than its footprint is wide)."""
        return bool(self.expected.extent_m[2] > max(self.expected.extent_m[:2]))

    @property
    def stands(self) -> bool:
        """Whether it stands as expected (always, for an object not expected to stand): it is seen
        taller than its footprint is wide, as expected (a bottle that fell over is seen about as
        tall as its diameter and as wide as its length)."""
        return not self.upright or bool(self.seen.extent_m[2] > max(self.seen.extent_m[:2]))

    @property
    def at_goal(self) -> bool:
        """Whether it rests at its goal: standing if it should, and within :attr:`tol_xy_m`."""
        return self.stands and self.xy_error_m <= self.tol_xy_m

    def describe(self) -> str:
        """The judgement in words (for the trace and the log)."""
        text = (
            f"{self.xy_error_m * 1000:.0f} mm from its goal in x, y (tolerance {self.tol_xy_m * 1000:.0f} mm)"
        )
        if self.upright:
            verb = "stands" if self.stands else "does not stand"
            height_mm, width_mm = self.seen.extent_m[2] * 1000, max(self.seen.extent_m[:2]) * 1000
            text += f", {verb}: seen {height_mm:.0f} mm tall, {width_mm:.0f} mm wide"
        return text


def expected_rest(T_world_grasp: Array, grasp_anchor: ObjectAnchor, T_world_release: Array) -> ObjectAnchor:
    """Where a rigidly held object rests once released: its anchor at the grasp carried by the
    TCP's motion from the grasp pose (4, 4) to the release pose (4, 4)."""
    return carry_anchor(grasp_anchor, T_world_release @ invert_transform(T_world_grasp))


def judge_rest(expected: ObjectAnchor, seen: ObjectAnchor, footprint_m: float | None = None) -> Rest:
    """Compare a placed object's seen anchor with the one expected (see :class:`Rest`)."""
    return Rest(expected, seen, footprint_m)


def _end_q(trajectory: TimedTrajectory, skill: SkillIR, arm: str) -> Array:
    """``arm``'s joint positions (6,) at the end of a skill's timed trajectory (its arms stacked)."""
    i = skill.arms.index(arm)
    q_rad: Array = trajectory.q_rad[-1, 6 * i : 6 * i + 6]
    return q_rad


def _bottom_m(anchor: ObjectAnchor) -> float:
    """The height of an anchor's bottom (its centroid less half its height)."""
    return float(anchor.position_m[2] - 0.5 * anchor.extent_m[2])


def keeps_up(T_world_grasp: Array, T_world_release: Array) -> bool:
    """Whether the TCP's rotation from grasp to release keeps the world's up axis up (to 15 deg)."""
    R = T_world_release[:3, :3] @ T_world_grasp[:3, :3].T
    return bool(R[2, 2] >= KEEPS_UP_COS)


Redo = Callable[[Place, int], "list[py_trees.behaviour.Behaviour] | str"]
"""Builds the steps that take a place's object again, carry it, place it and withdraw (its
argument: the attempt number), or says in words why no such fallback exists."""


class PlaceCheck(py_trees.decorators.Decorator):
    """Once every skill succeeded, check that every placed object rests at its goal; place it again when not.

    Args:
        name: node name (a phrase).
        holder: a one-child sequence holding a leaf that succeeds at once (the repair target:
            a fallback replaces it).
        ctx: the episode context.
        places: gives the tree's final places (asked at each judgement: an ``either`` tree's
            skills change when it mirrors them for the other arm).
        redo: builds a place's fallback, or why there is none.
    """

    def __init__(
        self,
        name: str,
        holder: py_trees.composites.Sequence,
        ctx: RuntimeContext,
        places: Callable[[], Sequence[Place]],
        redo: Redo,
    ) -> None:
        super().__init__(name=name, child=holder)
        self.holder = holder
        self.ctx = ctx
        self.places = places
        self.redo = redo
        self.attempts = 0

    def update(self) -> Status:
        status = self.decorated.status
        if status != Status.SUCCESS:
            return status
        notes = []
        for place in self.places():
            rest, note = self._judge(place)
            notes.append(note)
            if rest is not None and not rest.at_goal:
                return self._misplaced(place, rest)
        self.feedback_message = "; ".join(notes)
        return Status.SUCCESS

    def _judge(self, place: Place) -> tuple[Rest | None, str]:
        """A place's judgement (None: not judged) and a note of it."""
        planned = self._planned(place)
        if planned is None:
            return None, f"{place.object}: not judged (no plan of {place.grasp.name} and {place.skill.name})"
        T_grasp, anchor, T_release = planned
        if not keeps_up(T_grasp, T_release):
            # Its anchor as it lay is another point of it than standing, and what it stands in
            # may merge with it: inserting's pen in the cup was seen 51 mm tall, 80 mm wide
            # (realistic seed 100, a success), so "does not stand" would be a false alarm.
            return None, f"{place.object}: not judged (turned by the carry)"
        seen = self._seen(place.object)
        if isinstance(seen, str):
            return None, f"{place.object}: not judged ({seen})"
        expected = self._demo_sized(place, expected_rest(T_grasp, anchor, T_release), T_grasp, T_release)
        above_m = _bottom_m(seen) - _bottom_m(expected)
        if above_m > HIDDEN_ABOVE_M:
            return (
                None,
                f"{place.object}: not judged (seen {above_m * 1000:.0f} mm above its expected rest: hidden)",
            )
        demo = self.ctx.demo_anchors.get(place.grasp.name)
        footprint_m = float(min(demo.extent_m[:2])) if demo is not None else None
        rest = judge_rest(expected, seen, footprint_m)
        log.debug(
            "place check %s: %s (expected %s, seen %s)",
            place.skill.name,
            rest.describe(),
            rest.expected.position_m,
            rest.seen.position_m,
        )
        return rest, f"{place.object} {rest.describe()}"

    def _demo_sized(
        self, place: Place, expected: ObjectAnchor, T_grasp: Array, T_release: Array
    ) -> ObjectAnchor:
        """The expected rest with the extent of the demo's object at its grasp, turned as the carry
        turned it (the runtime's view at the grasp may merge the object with what it lies on: a
        fork seen with the mat under it looked 15 cm wide); as it is without a demo anchor."""
        demo = self.ctx.demo_anchors.get(place.grasp.name)
        if demo is None:
            return expected
        R = T_release[:3, :3] @ T_grasp[:3, :3].T
        return replace(expected, extent_m=np.abs(R) @ demo.extent_m)

    def _seen(self, obj: str) -> ObjectAnchor | str:
        """The object's anchor from :data:`VIEWS` groundings of the current frame (the median of
        their positions and extents), or why it is not seen (fewer than half the views found it)."""
        views, errors = [], []
        for _ in range(VIEWS):
            try:
                views.append(self.ctx.perceive(obj))
            except VlbcError as exc:
                errors.append(str(exc))
        if 2 * len(views) <= VIEWS:
            return errors[0]
        for view in views:
            log.debug("place check view of %s: %s, extent %s", obj, view.position_m, view.extent_m)
        position_m = np.median([v.position_m for v in views], axis=0)
        extent_m = np.median([v.extent_m for v in views], axis=0)
        return ObjectAnchor(position_m, None, extent_m, min(v.n_points for v in views))

    def _planned(self, place: Place) -> tuple[Array, ObjectAnchor, Array] | None:
        """The grasp's planned TCP pose, the anchor it was planned from and the place's planned
        release pose (None: a skill of the place has not been planned)."""
        bb = py_trees.blackboard.Blackboard
        keys = (
            f"/{place.grasp.name}/trajectory",
            f"/{place.grasp.name}/anchor",
            f"/{place.skill.name}/trajectory",
        )
        if not all(bb.exists(k) for k in keys):
            return None
        trajectories = ((bb.get(keys[0]), place.grasp), (bb.get(keys[2]), place.skill))
        grasp_q, release_q = (_end_q(t, s, place.arm) for t, s in trajectories)
        kin = self.ctx.kinematics[place.arm]
        return kin.fk(grasp_q), bb.get(keys[1]), kin.fk(release_q)

    def _misplaced(self, place: Place, rest: Rest) -> Status:
        message = f"{place.object} does not rest where {place.skill.name} put it: {rest.describe()}"
        fallback = self._fallback(place)
        if isinstance(fallback, str):
            why = f"{message} ({fallback})"
            self.feedback_message = f"execution/grasp: {why}"
            failure = LeafFailure(place.skill.name, self.name, "execution/grasp", why, (place.arm,))
            self.ctx.failures.append(failure)
            return Status.FAILURE
        self.attempts += 1
        repair = Repair(
            place.skill.name,
            self.ctx.io.time_s,
            rest.xy_error_m,
            xyz(rest.expected.position_m),
            xyz(rest.seen.position_m),
            MISPLACED,
        )
        self.ctx.repairs.append(repair)
        log.info("place %s again (%d): %s", place.object, self.attempts, message)
        steps = [*fallback, Note("judge the places again", lambda: None)]
        name = f"take {place.object} again and place it (attempt {self.attempts + 1})"
        self.holder.replace_child(self.holder.children[0], py_trees.composites.Sequence(name, True, steps))
        self.holder.stop(Status.INVALID)
        self.feedback_message = f"{message}; placing it again (attempt {self.attempts + 1})"
        return Status.RUNNING

    def _fallback(self, place: Place) -> list[py_trees.behaviour.Behaviour] | str:
        """The steps that place the object again, or why there are none."""
        if not self._can_retry():
            return "no recovery left"
        return self.redo(place, self.attempts + 1)

    def _can_retry(self) -> bool:
        return self.ctx.options.retries_left(self.attempts)
