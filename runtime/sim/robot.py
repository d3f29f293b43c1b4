"""The MuJoCo backend of the robot boundary: the simulated platform as a :class:`Robot`.

:class:`MujocoRobot` holds its :class:`~vlbc.runtime.sim.physics.Simulation` privately
and forwards only what the real hardware would offer (joint state, commands, grippers,
clock, calibrated cameras), so whatever holds the robot holds no handle on object state.
"""

from __future__ import annotations

from vlbc.compiler.geometry import Array
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.robot.protocol import CameraCalibration
from vlbc.runtime.sim.physics import Simulation

__all__ = ["MujocoRobot"]


class MujocoRobot:
    """A :class:`~vlbc.runtime.robot.protocol.Robot` played by the simulation.

    Args:
        sim: the simulation; its physics is stepped by whoever runs the world (the episode).
    """

    def __init__(self, sim: Simulation) -> None:
        self._sim = sim
        description = sim.description
        self._arms = tuple(description.arms)
        self._cameras = tuple(c.name for c in description.cameras)
        self._calibrations = {
            c.name: CameraCalibration(c.name, c.width, c.height, c.intrinsics, c.T_world_cam)
            for c in description.cameras
        }

    @property
    def arms(self) -> tuple[str, ...]:
        """The arms' names."""
        return self._arms

    @property
    def cameras(self) -> tuple[str, ...]:
        """The calibrated cameras' names."""
        return self._cameras

    @property
    def time_s(self) -> float:
        """Simulated time."""
        return self._sim.time_s

    def arm_q(self, arm: str) -> Array:
        """Measured joint positions (n_joints,)."""
        return self._sim.arm_q(arm)

    def command_arm(self, arm: str, q_rad: Array) -> None:
        """Joint position targets (n_joints,)."""
        self._sim.command_arm(arm, q_rad)

    def set_gripper(self, arm: str, closed: bool) -> None:
        """Command a gripper open or closed."""
        self._sim.set_gripper(arm, closed)

    def finger_positions_m(self, arm: str) -> Array:
        """Measured finger positions (2,)."""
        return self._sim.finger_positions_m(arm)

    def finger_speeds_m_s(self, arm: str) -> Array:
        """Measured finger speeds (2,)."""
        return self._sim.finger_speeds_m_s(arm)

    def calibration(self, camera: str) -> CameraCalibration:
        """The description's calibration of a camera (the simulated camera is built from it)."""
        if camera not in self._calibrations:
            self._sim.description.camera(camera)  # raises, naming the cameras there are
        return self._calibrations[camera]

    def observe(self, camera: str, with_rgb: bool = False) -> CameraObservation:
        """A rendered depth frame (and RGB when asked) with the camera's calibration."""
        return self._sim.observe(camera, with_rgb=with_rgb)
