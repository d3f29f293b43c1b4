"""What the runtime may know and do: the robot's own state, its commands, its camera.

Tree leaves, adaptation and planning see the world only through this facade over a
:class:`~vlbc.runtime.robot.protocol.Robot` and a
:class:`~vlbc.runtime.perception.grounder.Grounder`: joint and finger positions, the
robot's clock, camera observations and the grounder's masks. Object poses are not
reachable from here, and nothing here knows which backend plays the robot.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.geometry import Array
from vlbc.runtime.perception.grounder import Grounder
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.robot.protocol import Robot


class RobotIO:
    """The robot's sensors and actuators.

    Args:
        robot: the platform (a simulated or a real backend).
        grounder: the vision-language grounder.
        camera: name of the calibrated third-person camera.
        with_rgb: whether the observations carry the RGB image (a grounder that looks at
            colour, e.g. Florence-2 + SAM2, needs it).
        aside_grounder: the grounder of the objects a plan looks at besides its skill's own (its
            obstacles); None: ``grounder``. A simulated segmenter's errors are seeded draws, and
            its own stream keeps the skills' groundings as they were.
    """

    def __init__(
        self,
        robot: Robot,
        grounder: Grounder,
        camera: str,
        with_rgb: bool = False,
        aside_grounder: Grounder | None = None,
    ) -> None:
        self._robot = robot
        self._grounder = grounder
        self._aside_grounder = aside_grounder if aside_grounder is not None else grounder
        self.camera = camera
        self.with_rgb = with_rgb
        self._cached: CameraObservation | None = None

    @property
    def time_s(self) -> float:
        """The robot's clock."""
        return self._robot.time_s

    def arm_q(self, arm: str) -> Array:
        """Measured joint positions (6,)."""
        return self._robot.arm_q(arm)

    def command_arm(self, arm: str, q_rad: Array) -> None:
        """Joint position targets (6,)."""
        self._robot.command_arm(arm, q_rad)

    def set_gripper(self, arm: str, closed: bool) -> None:
        """Command a gripper."""
        self._robot.set_gripper(arm, closed)

    def finger_positions_m(self, arm: str) -> Array:
        """Measured finger positions (2,)."""
        return self._robot.finger_positions_m(arm)

    def finger_speeds_m_s(self, arm: str) -> Array:
        """Measured finger speeds (2,)."""
        return self._robot.finger_speeds_m_s(arm)

    def observe(self) -> CameraObservation:
        """The current depth frame (one render per robot clock instant)."""
        if self._cached is None or self._cached.time_s != self.time_s:
            self._cached = self._robot.observe(self.camera, with_rgb=self.with_rgb)
        return self._cached

    def ground(self, prompt: str, observation: CameraObservation) -> NDArray[np.bool_]:
        """The grounder's mask (H, W) for a prompt in an observation."""
        return self._grounder.ground(prompt, observation)

    def ground_aside(self, prompt: str, observation: CameraObservation) -> NDArray[np.bool_]:
        """The mask (H, W) of an object a plan looks at besides its skill's own (an obstacle)."""
        return self._aside_grounder.ground(prompt, observation)
