"""The no-adaptation baseline: open-loop replay of the whole demo at its own timing."""

from __future__ import annotations

import numpy as np
import py_trees
from py_trees.common import Status

from vlbc.compiler.demo import Demo
from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array
from vlbc.runtime.motion.kinematics import ik_path, progressive_ik
from vlbc.runtime.tree.context import LeafFailure, RuntimeContext


class ReplayDemo(py_trees.behaviour.Behaviour):
    """Replay both arms' demo TCP trajectories and gripper states, blind to the scene.

    Args:
        ctx: the episode context.
        demo: the recorded demonstration.
    """

    def __init__(self, ctx: RuntimeContext, demo: Demo) -> None:
        super().__init__("replay the demo open-loop")
        self.ctx = ctx
        self.demo = demo
        self._q: dict[str, Array] = {}

    def initialise(self) -> None:
        self._t0 = self.ctx.io.time_s
        try:
            self._q = {arm: self._joint_path(arm) for arm in self.ctx.kinematics}
        except VlbcError as exc:
            self.feedback_message = f"planning/IK: {exc}"
            self._q = {}

    def _joint_path(self, arm: str) -> Array:
        kin, q_now = self.ctx.kinematics[arm], self.ctx.io.arm_q(arm)
        poses = [self.demo.ee_transform(arm, i) for i in range(self.demo.n_frames)]
        first = progressive_ik(kin, kin.fk(q_now), poses[0], self.ctx.interpolation_n, q_now)[-1]
        return ik_path(kin, poses, first)  # (T, 6)

    def update(self) -> Status:
        if not self._q:
            failure = LeafFailure(
                "replay", self.name, "planning/IK", self.feedback_message, ("left", "right")
            )
            self.ctx.failures.append(failure)
            return Status.FAILURE
        t = self.ctx.io.time_s - self._t0
        t_s = self.demo.t_s
        for arm, q in self._q.items():
            self.ctx.io.command_arm(arm, np.array([np.interp(t, t_s, q[:, j]) for j in range(q.shape[1])]))
            i = int(np.clip(np.searchsorted(t_s, t), 0, len(t_s) - 1))
            self.ctx.io.set_gripper(arm, bool(self.demo.gripper_closed[arm][i]))
        return Status.RUNNING if t < float(t_s[-1]) else Status.SUCCESS
