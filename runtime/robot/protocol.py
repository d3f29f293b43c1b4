"""The robot boundary: what a platform offers the decision core, and nothing more.

The tree core (leaves, re-observation, adaptation, IK, timing, perception) talks to a
:class:`Robot` (joint state, joint commands, grippers, a clock, calibrated cameras)
and to a :class:`~vlbc.runtime.perception.grounder.Grounder`. A backend implements the
protocol: :class:`vlbc.runtime.sim.robot.MujocoRobot` plays the hardware in the
simulation; a real platform would implement it over its vendor SDK or ROS 2
(``/joint_states``, a trajectory or position command interface, gripper actions,
``camera_info`` + image + depth topics, the node's clock). No method of the protocol
reaches object state: the core knows the world from camera observations only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.geometry import Array
from vlbc.runtime.perception.observation import CameraObservation


@dataclass(frozen=True)
class CameraCalibration:
    """A calibrated pinhole camera (what ROS 2 publishes as ``camera_info`` plus the extrinsics).

    Attributes:
        name: the camera's name in the robot description.
        width: image width in pixels.
        height: image height in pixels.
        K: (3, 3) pinhole intrinsics.
        T_world_cam: (4, 4) camera pose in the world, OpenCV camera convention.
    """

    name: str
    width: int
    height: int
    K: NDArray[np.float64]
    T_world_cam: NDArray[np.float64]


class Robot(Protocol):
    """A bimanual platform as the decision core sees it.

    Joint vectors are in the arm's chain order (the robot description's joints),
    finger positions are per finger in metres with 0 = closed.
    """

    @property
    def arms(self) -> tuple[str, ...]:
        """The arms' names (keys of the robot description's ``arms``)."""
        ...

    @property
    def cameras(self) -> tuple[str, ...]:
        """The calibrated cameras' names."""
        ...

    @property
    def time_s(self) -> float:
        """The robot's clock in seconds since the episode started."""
        ...

    def arm_q(self, arm: str) -> Array:
        """Measured joint positions (n_joints,) of one arm in radians."""
        ...

    def command_arm(self, arm: str, q_rad: Array) -> None:
        """Joint position targets (n_joints,) of one arm in radians."""
        ...

    def set_gripper(self, arm: str, closed: bool) -> None:
        """Command one parallel-jaw gripper fully closed (force-limited) or open."""
        ...

    def finger_positions_m(self, arm: str) -> Array:
        """Measured finger positions (2,) of one gripper in metres (0 = closed)."""
        ...

    def finger_speeds_m_s(self, arm: str) -> Array:
        """Measured finger speeds (2,) of one gripper in m/s."""
        ...

    def calibration(self, camera: str) -> CameraCalibration:
        """The intrinsics and extrinsics of one camera."""
        ...

    def observe(self, camera: str, with_rgb: bool = False) -> CameraObservation:
        """The current frame of one camera: depth (and RGB when asked) with its calibration."""
        ...
