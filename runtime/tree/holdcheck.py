"""The grasp's postcondition, judged after the lift: the object came up with the gripper.

A gripper can close on an object and still not hold it: struck while the hand hid it, the
object sits off-centre between the pads, the fingers stop on a chord far from the middle, and
the lift leaves it behind. The fingers' opening cannot tell (they did close on something), but
the camera can once the hand has risen: a :class:`HoldCheck` decorator around the first skill
that lifts a freshly grasped object perceives the object before and after that skill and
compares its rise with the TCP's. When the object stayed behind it swaps in a retry (open the
gripper, lift clear, approach again, grasp again, lift again), a bounded number of times
(``RunOptions.grasp_retries``), each a :class:`~vlbc.runtime.tree.context.Repair` with cause
``"slipped"``; with none left the skill fails as a named grasp failure.

Stereo can fail to see the grasped object at all: with the hand over it, one lens may see only
the arm (P2's right arm before its head camera's right lens), and the object's points then take
the arm's depth, tens of centimetres above where it rests. Where the object's points at the
lift's start stand higher than :data:`~vlbc.runtime.perception.anchors.IMPLAUSIBLE_ABOVE_FRACTION`
above its demo top at that point (and at least
:data:`~vlbc.runtime.perception.anchors.IMPLAUSIBLE_ABOVE_M`; :func:`implausible_height_m`),
they are not the object's, and the check judges
by the fingers instead: they stopped on something and still stand apart after the lift
(between :func:`~vlbc.runtime.tree.leaves.empty_grasp_m` and
:func:`~vlbc.runtime.tree.leaves.open_gripper_m`), as a gripper that lost its object would
have closed onto nothing. Whatever the camera sees, fingers closed onto nothing after the lift
(under :func:`~vlbc.runtime.tree.leaves.empty_grasp_m`) hold nothing, and fingers far narrower
than the demo's grasp hold another part of the object (:meth:`HoldCheck._fingers_empty`).

It reads only what the runtime may: camera observations through the grounder and the arm's
joint state (its TCP by forward kinematics, its fingers' positions).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import py_trees
from py_trees.common import Status

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array
from vlbc.compiler.tree_ir import SkillIR
from vlbc.runtime.perception.anchors import implausible_height_m
from vlbc.runtime.tree.context import LeafFailure, Repair, RuntimeContext, xyz
from vlbc.runtime.tree.leaves import edge_grasp_below_m, empty_grasp_m, grasp_opening_m, open_gripper_m

log = logging.getLogger(__name__)

MIN_LIFT_M = 0.03
"""A skill whose demo raises the TCP less than this is not a lift: nothing is judged."""
MIN_RISE_FRACTION = 0.5
"""The object must rise at least this share of the TCP's rise to count as held."""
SLIPPED = "slipped"
"""The repair cause of a grasp whose object stayed behind."""


@dataclass(frozen=True)
class Rise:
    """How far the TCP and the object rose over the checked skill (metres)."""

    tcp_m: float
    object_m: float

    @property
    def held(self) -> bool:
        """Whether the object came up with the gripper (or too little was lifted to tell)."""
        return self.tcp_m < MIN_LIFT_M or self.object_m >= MIN_RISE_FRACTION * self.tcp_m


def demo_rise_m(skill: SkillIR, arm: str) -> float:
    """How far the demo's TCP rose from the skill's first frame to its last."""
    poses = skill.poses[arm]
    return poses[-1].pos_m[2] - poses[0].pos_m[2]


class HoldCheck(py_trees.decorators.Decorator):
    """Check after a lift that its object came up with the gripper; retry the grasp when not.

    Args:
        name: node name (a phrase: "check that the bottle came up").
        holder: a one-child sequence holding the lift's subtree (the repair target).
        ctx: the episode context.
        skill: the lift skill (one arm, holding its object).
        regrasp: builds the steps that take the object again (open, lift clear, approach,
            grasp); its argument is the attempt number (1, 2, ...).
        rebuild: builds a fresh subtree of the lift.
    """

    def __init__(
        self,
        name: str,
        holder: py_trees.composites.Sequence,
        ctx: RuntimeContext,
        skill: SkillIR,
        regrasp: Callable[[int], list[py_trees.behaviour.Behaviour]],
        rebuild: Callable[[], py_trees.behaviour.Behaviour],
    ) -> None:
        super().__init__(name=name, child=holder)
        self.holder = holder
        self.ctx = ctx
        self.skill = skill
        self.arm = skill.arms[0]
        self.regrasp = regrasp
        self.rebuild = rebuild
        self.attempts = 0
        self._start: tuple[float, float] | None = None  # (TCP, object) heights when the lift began

    def initialise(self) -> None:
        self.mark_start()

    def mark_start(self) -> None:
        """Measure the TCP's and the object's heights as the lift begins."""
        self._start = self._heights()

    def update(self) -> Status:
        status = self.decorated.status
        if status != Status.SUCCESS or self._start is None:
            return status
        emptied = self._fingers_empty()
        if emptied is not None:
            return self._slipped(Rise(0.0, 0.0), emptied)
        now = self._heights()
        if now is None:
            self.feedback_message = f"{self.skill.object} not seen after the lift: not judged"
            return Status.SUCCESS
        rise = Rise(now[0] - self._start[0], now[1] - self._start[1])
        log.debug("hold check %s: start %s, now %s", self.skill.name, self._start, now)
        bound_m = implausible_height_m(self.ctx.demo_anchors.get(self.skill.name))
        if self._start[1] > bound_m:
            return self._judged_by_fingers(rise, self._start[1], bound_m)
        if rise.held:
            self.feedback_message = f"{self.skill.object} rose {rise.object_m * 1000:.0f} mm with the gripper"
            return Status.SUCCESS
        return self._slipped(rise)

    def _heights(self) -> tuple[float, float] | None:
        """The TCP's height and the median height of the object's trusted points now (None: the
        object is not seen). Points, not the anchor: a contact-point anchor stays on the table."""
        try:
            points = self.ctx.perceive_points(self.skill.object)
        except VlbcError:
            return None
        return float(self._tcp_m()[2]), float(np.median(points.heights[:, 2]))

    def _fingers_empty(self) -> str | None:
        """Why the gripper does not hold its object as grasped after the lift, judged by its
        fingers alone (None: they stand as a grasp of it would). Fingers closed onto nothing
        hold nothing; fingers far narrower than the demo's grasp (:func:`~vlbc.runtime.tree.
        leaves.edge_grasp_below_m`, as for an object that looks different) hold another part of
        it. The close itself cannot always tell: held back by the table, the pads can stop about
        open on nothing and close once the lift frees them (reorient on P2: a strike pushed the
        lying bottle 7 cm along its axis from under the hovering hand; the pads met the table at
        108 mm, the lift closed them on its neck, 35 mm, where the demo's held its body at 66,
        and the turn then set it down on its side)."""
        gap_m = float(np.sum(self.ctx.io.finger_positions_m(self.arm)))
        if gap_m < empty_grasp_m(self.ctx.tree, self.arm):
            return f"{self.skill.object} is not in the {self.arm} gripper: fingers at {gap_m * 1000:.0f} mm"
        demo_m = grasp_opening_m(self.ctx.tree, self.skill, self.arm)
        below_m = None if demo_m is None else edge_grasp_below_m(demo_m, looks_like_demo=False)
        if below_m is None or gap_m >= below_m:
            return None
        return (
            f"the {self.arm} gripper holds {self.skill.object} elsewhere than grasped: its fingers stand "
            f"{gap_m * 1000:.0f} mm apart after the lift, the demo's {demo_m * 1000:.0f}"
        )

    def _judged_by_fingers(self, rise: Rise, start_m: float, bound_m: float) -> Status:
        """The object's points at the start were not its own: held if the fingers still hold something."""
        gap_m = float(np.sum(self.ctx.io.finger_positions_m(self.arm)))
        why = (
            f"{self.skill.object}'s points stood {start_m * 1000:.0f} mm high as the lift began (a resting "
            f"{self.skill.object} reaches {bound_m * 1000:.0f} at most): judged by the {self.arm} fingers, "
            f"{gap_m * 1000:.0f} mm apart"
        )
        if empty_grasp_m(self.ctx.tree, self.arm) <= gap_m < open_gripper_m(self.ctx.description):
            self.feedback_message = why
            return Status.SUCCESS
        return self._slipped(rise, f"{self.skill.object} is not in the {self.arm} gripper: {why}")

    def _tcp_m(self) -> Array:
        return self.ctx.kinematics[self.arm].fk(self.ctx.io.arm_q(self.arm))[:3, 3]

    def _slipped(self, rise: Rise, message: str | None = None) -> Status:
        message = message or (
            f"{self.skill.object} did not come up with the {self.arm} gripper: it rose "
            f"{rise.object_m * 1000:.0f} mm while the gripper rose {rise.tcp_m * 1000:.0f} mm"
        )
        if not self._can_retry():
            self.feedback_message = f"execution/grasp: {message}"
            failure = LeafFailure(self.skill.name, self.name, "execution/grasp", message, self.skill.arms)
            self.ctx.failures.append(failure)
            return Status.FAILURE
        self.attempts += 1
        p_tcp = xyz(self._tcp_m())
        self.ctx.repairs.append(
            Repair(self.skill.name, self.ctx.io.time_s, rise.tcp_m, p_tcp, p_tcp, SLIPPED)
        )
        log.info("retry the grasp before %s (%d): %s", self.skill.name, self.attempts, message)
        self._swap_in_retry()
        self.feedback_message = f"{message}; trying the grasp again (attempt {self.attempts + 1})"
        return Status.RUNNING

    def _swap_in_retry(self) -> None:
        """Open, lift clear, approach and grasp again, then measure the start again and lift again."""
        steps = [
            *self.regrasp(self.attempts),
            Note("note where the lift begins", self.mark_start),
            self.rebuild(),
        ]
        name = f"take {self.skill.object} again and lift (attempt {self.attempts + 1})"
        self.holder.replace_child(self.holder.children[0], py_trees.composites.Sequence(name, True, steps))
        self.holder.stop(Status.INVALID)
        self._start = None

    def _can_retry(self) -> bool:
        return self.ctx.options.retries_left(self.attempts)


class Note(py_trees.behaviour.Behaviour):
    """A step of a retry that tells its check where the retry stands (``action``), then succeeds:
    the hold check measures the lift's start heights, the drop check watches the fingers again."""

    def __init__(self, name: str, action: Callable[[], None]) -> None:
        super().__init__(name)
        self.action = action

    def update(self) -> Status:
        self.action()
        return Status.SUCCESS
