"""Closed-loop re-observation as tree repair (Eq. 10).

A :class:`ReObserve` decorator watches one SC skill. At camera rate it grounds
the skill's object again and compares the observed anchor with the one the
running plan was made for; past ε it rebuilds that skill's subtree from scratch
(its fresh Ground leaf re-observes) and swaps it in with ``replace_child``. SI
subtrees are never touched.

A grasp skill's decorator also repairs the grasp itself (:class:`GraspRetry`): when its
gripper closes on nothing, or when the grasp's own grounding finds the object farther from
where the approach left the gripper than the pre-grasp clearance, it swaps in a retry
(open the gripper, lift clear, approach again, grasp again), a bounded number of times.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import py_trees
from py_trees.common import Access, Status

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.tree_ir import SkillIR
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.tree.context import LeafFailure, Repair, RuntimeContext, xyz
from vlbc.runtime.tree.leaves import seen_taller

log = logging.getLogger(__name__)

EMPTY_GRASP = "closed on nothing"
"""The Gripper leaf's message for an empty close (a failure a retry answers)."""
MIN_SEEN_FRACTION = 0.6
"""A re-observation that sees fewer of the object's points than this share of the planned
anchor's is not trusted: an arm reaching between the camera and the object (P2's head camera
looks over the arms) hid most of it, and the rest put the anchor centimetres off (reorient on
P2: 1700 points down to 100-250 and up to 52 false repairs an episode)."""
EDGE_GRASP = "closed on an edge"
"""The Gripper leaf's message for a close far narrower than the demo's (a failure a retry answers)."""


@dataclass(frozen=True)
class GraspRetry:
    """How a grasp skill is tried again.

    Attributes:
        build: builds the retry subtree (open, lift clear, approach again, grasp again); its
            argument is the attempt number (1, 2, ...).
        approach_skill: the skill whose approach left the gripper at the pre-grasp pose (its
            anchor is compared with the grasp's fresh one), None when the grasp has none.
        clearance_m: the pre-grasp clearance; a grasp whose object moved farther since the
            approach is re-approached before it closes.
    """

    build: Callable[[int], py_trees.behaviour.Behaviour]
    approach_skill: str | None
    clearance_m: float


def missed_grasp_cause(failure: LeafFailure) -> str | None:
    """The repair cause of a gripper that missed its object ("empty grasp", "edge grasp"), else None."""
    if EMPTY_GRASP in failure.message:
        return "empty grasp"
    return "edge grasp" if EDGE_GRASP in failure.message else None


class ReObserve(py_trees.decorators.Decorator):
    """Re-observe a skill's object and repair its subtree on deviation.

    Args:
        name: node name.
        holder: a one-child sequence holding the skill's subtree (the repair target).
        ctx: the episode context.
        skill: the watched SC skill.
        rebuild: builds a fresh subtree for the skill.
        retry: how the skill's grasp is tried again (grasp skills only).
    """

    def __init__(
        self,
        name: str,
        holder: py_trees.composites.Sequence,
        ctx: RuntimeContext,
        skill: SkillIR,
        rebuild: Callable[[], py_trees.behaviour.Behaviour],
        retry: GraspRetry | None = None,
    ) -> None:
        super().__init__(name=name, child=holder)
        self.holder = holder
        self.ctx = ctx
        self.skill = skill
        self.rebuild = rebuild
        self.retry = retry
        self.attempts = 0
        self._approach_checked = False
        self.bb = self.attach_blackboard_client(name=f"{skill.name}/{name}", namespace=f"/{skill.name}")
        self.bb.register_key(key="anchor", access=Access.WRITE)
        self.bb.register_key(key="trajectory", access=Access.WRITE)
        self.bb.register_key(key="observed_anchor", access=Access.WRITE)  # for traces and displays
        if retry is not None and retry.approach_skill is not None:
            self._approach_key = f"/{retry.approach_skill}/anchor"
            self.bb.register_key(key=self._approach_key, access=Access.READ)

    def initialise(self) -> None:
        self._next_s = self.ctx.io.time_s + self.ctx.options.camera_period_s

    def update(self) -> Status:
        status = self.decorated.status
        if not (self.ctx.options.closed_loop and self.ctx.options.repair):
            return status
        if status == Status.FAILURE and self._retryable_failure() is not None and self._can_retry():
            self._retry_after_failure()
            return Status.RUNNING
        if status != Status.RUNNING:
            return status
        if self._moved_since_approach():
            return Status.RUNNING
        if self.ctx.io.time_s + 1e-9 < self._next_s:
            return Status.RUNNING
        self._next_s += self.ctx.options.camera_period_s
        planned = self._planned_anchor()
        if planned is None or not self._tcp_far_from(planned):
            return Status.RUNNING
        try:
            observed = self._observe()
        except VlbcError as exc:
            self.feedback_message = f"re-observation skipped: {exc}"
            return Status.RUNNING
        self.bb.observed_anchor = observed
        if observed.n_points < planned.seen_fraction(MIN_SEEN_FRACTION) * planned.n_points:
            seen = f"{observed.n_points} of the plan's {planned.n_points} points"
            self.feedback_message = f"re-observation skipped: {self.skill.object} mostly hidden ({seen})"
            return Status.RUNNING
        if self.skill.part is None and seen_taller(observed, planned):
            # Ground keeps the clear view of such a view, so a repair would plan on the same anchor
            # again (zip_penbag, seed 102: the left hand over the bag's end, 11 cm from its centroid,
            # lent it stereo points; its grasp was rebuilt 210 times, 3.5 cm each, until the time limit)
            self.feedback_message = (
                f"re-observation skipped: {self.skill.object} seen taller (something over it)"
            )
            return Status.RUNNING
        deviation = float(np.linalg.norm(observed.position_m[:2] - planned.position_m[:2]))
        self.feedback_message = f"deviation {deviation * 1000:.1f} mm"
        if deviation > self.ctx.tree.settings.reobserve_m:
            self._repair(planned, observed, deviation)
        return Status.RUNNING

    def _can_retry(self) -> bool:
        return self.retry is not None and self.attempts < self.ctx.options.grasp_retries

    def _retryable_failure(self) -> LeafFailure | None:
        """The latest failure when a retry answers it: this skill's gripper closed on nothing, or
        its grasp path could not be planned from where the approach left the gripper."""
        last = self.ctx.failures[-1] if self.ctx.failures else None
        if last is None or last.skill != self.skill.name:
            return None
        no_path = last.failure_class == "planning/IK" and self.retry is not None and self.retry.approach_skill
        return last if missed_grasp_cause(last) is not None or no_path else None

    def _retry_after_failure(self) -> None:
        failure = self._retryable_failure()
        assert failure is not None
        self.ctx.failures.remove(failure)  # answered by the retry; it counts if the retry fails
        anchor: ObjectAnchor | None = self.bb.anchor if self.bb.exists("anchor") else None
        at = xyz(anchor.position_m if anchor is not None else np.full(3, np.nan))
        cause = missed_grasp_cause(failure) or "no grasp path"
        self._swap_in_retry(Repair(self.skill.name, self.ctx.io.time_s, 0.0, at, at, cause))

    def _moved_since_approach(self) -> bool:
        """Once per plan: re-approach when the grasp's grounding is past the clearance from the approach's."""
        if self._approach_checked or self.retry is None or self.retry.approach_skill is None:
            return False
        planned = self._planned_anchor()
        if planned is None or not self.bb.exists(self._approach_key):
            return False
        self._approach_checked = True
        approached: ObjectAnchor = self.bb.get(self._approach_key)
        deviation = float(np.linalg.norm(planned.position_m[:2] - approached.position_m[:2]))
        if deviation <= self.retry.clearance_m or not self._can_retry():
            return False
        cause = "moved before the grasp"
        where = (xyz(approached.position_m), xyz(planned.position_m))
        self._swap_in_retry(Repair(self.skill.name, self.ctx.io.time_s, deviation, *where, cause))
        return True

    def _swap_in_retry(self, repair: Repair) -> None:
        assert self.retry is not None
        self.attempts += 1
        self.ctx.repairs.append(repair)
        log.info("retry %s (%d) at %.2f s: %s", self.skill.name, self.attempts, repair.time_s, repair.cause)
        self._swap(self.retry.build(self.attempts))
        attempt = self.attempts + 1
        self.feedback_message = f"trying {self.skill.name} again ({repair.cause}), attempt {attempt}"

    def _swap(self, subtree: py_trees.behaviour.Behaviour) -> None:
        """Swap in a fresh subtree; monitoring resumes once it has planned."""
        self.holder.replace_child(self.holder.children[0], subtree)
        self.holder.stop(Status.INVALID)
        self.bb.unset("trajectory")
        self.bb.unset("anchor")
        self._approach_checked = False

    def _planned_anchor(self) -> ObjectAnchor | None:
        """The anchor the running plan was made for (None before a plan exists)."""
        if not self.bb.exists("trajectory") or not self.bb.exists("anchor"):
            return None
        anchor: ObjectAnchor = self.bb.anchor
        return anchor

    def _tcp_far_from(self, anchor: ObjectAnchor) -> bool:
        """Whether every arm of the skill is far enough not to occlude the object (every arm of the
        robot for a towel's corner: either hand over it hides it, and a pinch moves it)."""
        arms = self.skill.arms if self.skill.part is None else tuple(self.ctx.kinematics)
        for arm in arms:
            p_tcp = self.ctx.kinematics[arm].fk(self.ctx.io.arm_q(arm))[:3, 3]
            if np.linalg.norm(p_tcp[:2] - anchor.position_m[:2]) < self.ctx.options.monitor_min_distance_m:
                return False
        return True

    def _observe(self) -> ObjectAnchor:
        return self.ctx.perceive_for(self.skill)

    def _repair(self, planned: ObjectAnchor, observed: ObjectAnchor, deviation: float) -> None:
        repair = Repair(
            skill=self.skill.name,
            time_s=self.ctx.io.time_s,
            deviation_m=deviation,
            planned_m=tuple(float(v) for v in planned.position_m),
            observed_m=tuple(float(v) for v in observed.position_m),
        )
        self.ctx.repairs.append(repair)
        log.info(
            "repair %s at %.2f s: %s moved %.1f mm",
            self.skill.name,
            repair.time_s,
            self.skill.object,
            deviation * 1000,
        )
        self._swap(self.rebuild())
        self.feedback_message = f"repaired: {self.skill.object} moved {deviation * 1000:.0f} mm"
