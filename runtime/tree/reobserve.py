"""Closed-loop re-observation as tree repair (Eq. 10).

A :class:`ReObserve` decorator watches one SC skill. At camera rate it grounds
the skill's object again and compares the observed anchor with the one the
running plan was made for; past ε it rebuilds that skill's subtree from scratch
(its fresh Ground leaf re-observes) and swaps it in with ``replace_child``. SI
subtrees are never touched.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np
import py_trees
from py_trees.common import Access, Status

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.tree_ir import SkillIR
from vlbc.runtime.perception.anchors import ObjectAnchor, compute_anchor
from vlbc.runtime.tree.context import Repair, RuntimeContext

log = logging.getLogger(__name__)


class ReObserve(py_trees.decorators.Decorator):
    """Re-observe a skill's object and repair its subtree on deviation.

    Args:
        name: node name.
        holder: a one-child sequence holding the skill's subtree (the repair target).
        ctx: the episode context.
        skill: the watched SC skill.
        rebuild: builds a fresh subtree for the skill.
    """

    def __init__(
        self,
        name: str,
        holder: py_trees.composites.Sequence,
        ctx: RuntimeContext,
        skill: SkillIR,
        rebuild: Callable[[], py_trees.behaviour.Behaviour],
    ) -> None:
        super().__init__(name=name, child=holder)
        self.holder = holder
        self.ctx = ctx
        self.skill = skill
        self.rebuild = rebuild
        self.bb = self.attach_blackboard_client(name=f"{skill.name}/{name}", namespace=f"/{skill.name}")
        self.bb.register_key(key="anchor", access=Access.WRITE)
        self.bb.register_key(key="trajectory", access=Access.WRITE)
        self.bb.register_key(key="observed_anchor", access=Access.WRITE)  # for traces and displays

    def initialise(self) -> None:
        self._next_s = self.ctx.io.time_s + self.ctx.options.camera_period_s

    def update(self) -> Status:
        status = self.decorated.status
        if status != Status.RUNNING or not (self.ctx.options.closed_loop and self.ctx.options.repair):
            return status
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
        deviation = float(np.linalg.norm(observed.position_m[:2] - planned.position_m[:2]))
        self.feedback_message = f"deviation {deviation * 1000:.1f} mm"
        if deviation > self.ctx.tree.settings.reobserve_m:
            self._repair(planned, observed, deviation)
        return Status.RUNNING

    def _planned_anchor(self) -> ObjectAnchor | None:
        """The anchor the running plan was made for (None before a plan exists)."""
        if not self.bb.exists("trajectory") or not self.bb.exists("anchor"):
            return None
        anchor: ObjectAnchor = self.bb.anchor
        return anchor

    def _tcp_far_from(self, anchor: ObjectAnchor) -> bool:
        """Whether every arm of the skill is far enough not to occlude the object."""
        for arm in self.skill.arms:
            p_tcp = self.ctx.kinematics[arm].fk(self.ctx.io.arm_q(arm))[:3, 3]
            if np.linalg.norm(p_tcp[:2] - anchor.position_m[:2]) < self.ctx.options.monitor_min_distance_m:
                return False
        return True

    def _observe(self) -> ObjectAnchor:
        obj = self.ctx.tree.object(self.skill.object)
        obs = self.ctx.io.observe()
        mask = self.ctx.io.ground(obj.prompt, obs)
        return compute_anchor(mask, obs, obj.anchor, obj.orientation, prompt=obj.prompt)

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
        old = self.holder.children[0]
        self.holder.replace_child(old, self.rebuild())
        self.holder.stop(Status.INVALID)
        self.bb.unset("trajectory")  # monitoring resumes once the fresh subtree has planned
        self.bb.unset("anchor")
        self.feedback_message = f"repaired: {self.skill.object} moved {deviation * 1000:.0f} mm"
