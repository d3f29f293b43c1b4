"""Robot description: arms, base poses, joint chains, limits, gripper, cameras.

Loaded from ``robots/<name>.yaml``; both the MuJoCo model and the pinocchio
models are built from it, so the simulator and the planner share one truth.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from vlbc.compiler.errors import RobotDescriptionError
from vlbc.compiler.geometry import Array, make_transform, rot_x, rot_y, rot_z, rpy_to_matrix

ARM_NAMES = ("left", "right")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Origin(_Model):
    """A frame placement: translation (m) and roll-pitch-yaw (rad)."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def transform(self) -> Array:
        """The placement as a homogeneous transform (4, 4)."""
        return make_transform(np.array(self.xyz), rpy_to_matrix(np.array(self.rpy)))


class JointSpec(_Model):
    """One revolute joint and the body it moves."""

    name: str
    origin: Origin
    axis: tuple[float, float, float]
    limit_rad: tuple[float, float]
    velocity_rad_s: float = Field(gt=0)
    accel_rad_s2: float = Field(gt=0)
    kp: float = Field(gt=0)
    mass_kg: float = Field(gt=0)


class ArmModel(_Model):
    """The kinematic chain shared by both arms."""

    link_radius_m: float
    joints: list[JointSpec] = Field(min_length=1)
    flange: Origin
    tcp_offset_m: float

    @property
    def T_last_tcp(self) -> Array:
        """Tool centre point in the last joint body's frame (4, 4)."""
        T_tcp = make_transform(np.array([0.0, 0.0, self.tcp_offset_m]), np.eye(3))
        return self.flange.transform @ T_tcp


class ArmMount(_Model):
    """Where one arm stands and its home posture."""

    base: Origin
    home_rad: tuple[float, ...]


class GripperSpec(_Model):
    """Parallel-jaw gripper: per-finger travel (m), force (N), pad friction."""

    finger_travel_m: float
    open_m: float
    closed_m: float
    force_n: float
    pad_friction: float


class CameraSpec(_Model):
    """A calibrated pinhole camera looking at ``look_at`` from ``pos``."""

    name: str
    pos: tuple[float, float, float]
    look_at: tuple[float, float, float]
    fovy_deg: float
    width: int
    height: int

    @property
    def T_world_cam(self) -> Array:
        """Camera pose (4, 4), OpenCV convention: z forward, x right, y down."""
        pos = np.array(self.pos)
        forward = np.array(self.look_at) - pos
        forward /= np.linalg.norm(forward)
        up_hint = np.array([0.0, 1.0, 0.0]) if abs(forward[2]) > 0.99 else np.array([0.0, 0.0, 1.0])
        right = np.cross(forward, up_hint)
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        return make_transform(pos, np.column_stack([right, down, forward]))

    @property
    def intrinsics(self) -> Array:
        """Pinhole intrinsics K (3, 3) in pixels."""
        f = 0.5 * self.height / np.tan(np.deg2rad(self.fovy_deg) / 2)
        return np.array([[f, 0.0, self.width / 2], [0.0, f, self.height / 2], [0.0, 0.0, 1.0]])


class RobotDescription(_Model):
    """A whole platform."""

    name: str
    description: str = ""
    control_period_s: float = Field(gt=0)
    arms: dict[str, ArmMount]
    arm_model: ArmModel
    gripper: GripperSpec
    cameras: list[CameraSpec] = Field(min_length=1)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Per-arm joint names, in chain order."""
        return tuple(j.name for j in self.arm_model.joints)

    def arm_joint_names(self, arm: str) -> tuple[str, ...]:
        """Simulator-wide joint names of one arm (``<arm>/<joint>``)."""
        return tuple(f"{arm}/{n}" for n in self.joint_names)

    def camera(self, name: str) -> CameraSpec:
        """The camera called ``name``."""
        for cam in self.cameras:
            if cam.name == name:
                return cam
        raise RobotDescriptionError(self.name, f"no camera '{name}'", [c.name for c in self.cameras])

    @property
    def velocity_limits_rad_s(self) -> Array:
        """Per-joint velocity limits (6,)."""
        return np.array([j.velocity_rad_s for j in self.arm_model.joints])

    @property
    def accel_limits_rad_s2(self) -> Array:
        """Per-joint acceleration limits (6,)."""
        return np.array([j.accel_rad_s2 for j in self.arm_model.joints])

    @property
    def position_limits_rad(self) -> Array:
        """Per-joint position limits (6, 2)."""
        return np.array([j.limit_rad for j in self.arm_model.joints])


def available_robots() -> tuple[str, ...]:
    """Names of the robot descriptions shipped in ``robots/``."""
    root = resources.files("vlbc.robots")
    return tuple(sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml")))


def load_robot(name: str) -> RobotDescription:
    """Load a shipped robot description by name (e.g. ``"p1"``).

    Raises:
        RobotDescriptionError: unknown name or invalid file.
    """
    if name not in available_robots():
        raise RobotDescriptionError(name, "no such robot description", available_robots())
    path = Path(str(resources.files("vlbc.robots").joinpath(f"{name}.yaml")))
    return load_robot_file(path)


def load_robot_file(path: Path) -> RobotDescription:
    """Load a robot description from a YAML file."""
    try:
        data = yaml.safe_load(path.read_text())
        return RobotDescription.model_validate(data)
    except (yaml.YAMLError, ValidationError) as exc:
        raise RobotDescriptionError(path.stem, f"invalid description {path}: {exc}") from None


__all__ = ["ARM_NAMES", "RobotDescription", "available_robots", "load_robot", "rot_x", "rot_y", "rot_z"]
