"""The carry's postcondition, judged while it runs: the gripper still holds its object.

After a grasp has been lifted (the :class:`~vlbc.runtime.tree.holdcheck.HoldCheck` judged
that), the object can still leave the hand: it slips out (``--fault slip``), or the arm
knocks it out against something. The fingers then close the rest of the way, onto nothing:
the gripper's own joint state says the object is gone. A :class:`DropCheck` decorator around
every later skill in which an arm carries an object watches those fingers each tick; when an
arm's fingers stand closer than :data:`~vlbc.runtime.tree.leaves.EMPTY_GRASP_M`, it stops the
skill and swaps in the fallback: that arm opens, lifts clear and goes to its ready posture,
approaches the object again where the camera now sees it (its approach re-observed), grasps
and lifts it (the lift's own hold check included), and then the interrupted skill runs again
from the start, planned afresh. Each is a :class:`~vlbc.runtime.tree.context.Repair` with cause
:data:`DROPPED`, bounded by ``RunOptions.grasp_retries`` (with none left, or ``--no-recovery``,
the skill fails as a named grasp failure).

It reads only what the runtime may: the fingers' joint positions (and, through the rebuilt
approach, camera observations).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping

import numpy as np
import py_trees
from py_trees.common import Status

from vlbc.compiler.tree_ir import SkillIR
from vlbc.runtime.tree.context import LeafFailure, Repair, RuntimeContext, xyz
from vlbc.runtime.tree.holdcheck import Note
from vlbc.runtime.tree.leaves import empty_grasp_m

log = logging.getLogger(__name__)

DROPPED = "dropped"
"""The repair cause of an object that left a carrying gripper."""

Regrasp = Callable[[str, int], list[py_trees.behaviour.Behaviour]]
"""Builds the steps that take an arm's object again and lift it: (arm, attempt number)."""


class DropCheck(py_trees.decorators.Decorator):
    """Watch a carrying skill's fingers; take the object again and redo the skill when it falls.

    Args:
        name: node name (a phrase: "check that the right gripper keeps the bottle").
        holder: a one-child sequence holding the skill's subtree (the repair target).
        ctx: the episode context.
        skill: the carrying skill.
        carried: per carrying arm, its object.
        regrasp: builds the steps that take an arm's object again and lift it.
        rebuild: builds a fresh subtree of the skill.
    """

    def __init__(
        self,
        name: str,
        holder: py_trees.composites.Sequence,
        ctx: RuntimeContext,
        skill: SkillIR,
        carried: Mapping[str, str],
        regrasp: Regrasp,
        rebuild: Callable[[], py_trees.behaviour.Behaviour],
    ) -> None:
        super().__init__(name=name, child=holder)
        self.holder = holder
        self.ctx = ctx
        self.skill = skill
        self.carried = dict(carried)
        self.regrasp = regrasp
        self.rebuild = rebuild
        self.attempts = 0
        self.watching = True

    def update(self) -> Status:
        status = self.decorated.status
        if not self.watching or status == Status.FAILURE:
            return status
        dropped = next((arm for arm in self.carried if self._empty(arm)), None)
        if dropped is None:
            return status
        return self._dropped(dropped)

    def _empty(self, arm: str) -> bool:
        return float(np.sum(self.ctx.io.finger_positions_m(arm))) < empty_grasp_m(self.ctx.tree, arm)

    def _dropped(self, arm: str) -> Status:
        obj = self.carried[arm]
        message = f"the {arm} gripper lost {obj} during {self.skill.name}: its fingers closed on nothing"
        if not self._can_retry():
            self.feedback_message = f"execution/grasp: {message}"
            failure = LeafFailure(self.skill.name, self.name, "execution/grasp", message, self.skill.arms)
            self.ctx.failures.append(failure)
            self.holder.stop(Status.INVALID)
            return Status.FAILURE
        self.attempts += 1
        p_tcp = xyz(self.ctx.kinematics[arm].fk(self.ctx.io.arm_q(arm))[:3, 3])
        self.ctx.repairs.append(Repair(self.skill.name, self.ctx.io.time_s, 0.0, p_tcp, p_tcp, DROPPED))
        log.info("take %s again during %s (%d): %s", obj, self.skill.name, self.attempts, message)
        self._swap_in_retry(arm)
        self.feedback_message = f"{message}; taking it again (attempt {self.attempts + 1})"
        return Status.RUNNING

    def _swap_in_retry(self, arm: str) -> None:
        """Take the object again and lift it, then watch again and run the skill anew."""
        steps = [
            *self.regrasp(arm, self.attempts),
            Note("watch the fingers again", self._watch),
            self.rebuild(),
        ]
        name = f"take {self.carried[arm]} again, then {self.skill.name} (attempt {self.attempts + 1})"
        self.holder.stop(Status.INVALID)
        self.holder.replace_child(self.holder.children[0], py_trees.composites.Sequence(name, True, steps))
        self.watching = False

    def _watch(self) -> None:
        """In a retry, once the object is held and lifted again: watch the fingers again."""
        self.watching = True

    def _can_retry(self) -> bool:
        return self.ctx.options.retries_left(self.attempts)
