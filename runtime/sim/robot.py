"""The MuJoCo backend of the robot boundary: the simulated platform as a :class:`Robot`.

:class:`MujocoRobot` holds its :class:`~vlbc.runtime.sim.physics.Simulation` privately
and forwards only what the real hardware would offer (joint state, commands, grippers,
clock, calibrated cameras), so whatever holds the robot holds no handle on object state.

Its depth comes either from the renderer's depth buffer (the oracle) or, as on the real
P1, from stereo matching of the rig's left and right colour images
(:class:`~vlbc.runtime.perception.stereo.StereoMatcher`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.perception.stereo import StereoMatcher, StereoParams, StereoRig
from vlbc.runtime.robot.protocol import CameraCalibration
from vlbc.runtime.sim.lighting import SensorNoise
from vlbc.runtime.sim.physics import Simulation

__all__ = ["MujocoRobot", "NoStereoPairError"]


class NoStereoPairError(VlbcError):
    """Stereo depth was asked of a camera that is not the left camera of a stereo pair.

    Args:
        camera: the camera asked for.
        robot: the robot description's name.
        choices: the left cameras of the description's stereo pairs.
    """

    def __init__(self, camera: str, robot: str, choices: tuple[str, ...]) -> None:
        self.camera = camera
        self.choices = choices
        pairs = ", ".join(choices) if choices else "none: add `stereo: {left, right}` to a camera rig"
        super().__init__(
            f"robot {robot}: camera '{camera}' has no stereo partner for realistic depth"
            f" (stereo pairs: {pairs})"
        )


class MujocoRobot:
    """A :class:`~vlbc.runtime.robot.protocol.Robot` played by the simulation.

    Args:
        sim: the simulation; its physics is stepped by whoever runs the world (the episode).
        stereo: depth by stereo matching with these parameters; None: the renderer's exact depth.
        noise: the cameras' sensor noise, added to every colour frame (None: none).
        noise_rng: the noise's generator (required with ``noise``).
    """

    def __init__(
        self,
        sim: Simulation,
        stereo: StereoParams | None = None,
        noise: SensorNoise | None = None,
        noise_rng: np.random.Generator | None = None,
    ) -> None:
        self._sim = sim
        self._stereo = stereo
        self._noise = noise
        self._noise_rng = noise_rng if noise_rng is not None else np.random.default_rng(0)
        self._matchers: dict[str, tuple[str, StereoMatcher]] = {}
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
        """A depth frame (and RGB when asked) with the camera's calibration.

        Raises:
            NoStereoPairError: stereo depth is on and ``camera`` is not a stereo pair's left camera.
        """
        if self._stereo is None:
            observation = self._sim.observe(camera, with_rgb=with_rgb)
            if observation.rgb is None or self._noise is None:
                return observation
            return replace(observation, rgb=self._sensed(observation.rgb))
        right, matcher = self._matcher(camera, self._stereo)
        left_rgb = self._sensed(self._sim.render_rgb(camera))
        right_rgb = self._sensed(self._sim.render_rgb(right))
        calibration = self.calibration(camera)
        return CameraObservation(
            depth_m=matcher.depth_m(left_rgb, right_rgb),
            K=calibration.K,
            T_world_cam=calibration.T_world_cam,
            time_s=self.time_s,
            rgb=left_rgb if with_rgb else None,
            stereo_errors=matcher.depth_errors,
        )

    def _sensed(self, rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """A rendered frame as the sensor records it (with its noise, if it has any)."""
        return rgb if self._noise is None else self._noise.apply(rgb, self._noise_rng)

    def _matcher(self, camera: str, params: StereoParams) -> tuple[str, StereoMatcher]:
        """The right camera's name and the matcher of the pair whose left camera is ``camera``."""
        if camera not in self._matchers:
            description = self._sim.description
            pair = description.stereo_partner(camera)
            if pair is None:
                lefts = tuple(r.stereo.left for r in description.camera_rigs if r.stereo is not None)
                raise NoStereoPairError(camera, description.name, lefts)
            right, baseline_m = pair
            rig = StereoRig(K=self.calibration(camera).K, baseline_m=baseline_m)
            self._matchers[camera] = (right.name, StereoMatcher(rig, params))
        return self._matchers[camera]
