"""What every leaf of a running tree shares: robot I/O, models, demo anchors, options, logs."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from vlbc.compiler.demo import Demo
from vlbc.compiler.geometry import Array, pose_to_transform
from vlbc.compiler.tree_ir import SkillIR, TreeIR
from vlbc.runtime.kinematics import ArmKinematics
from vlbc.runtime.perception.anchors import ObjectAnchor, compute_anchor
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.robot_description import RobotDescription
from vlbc.runtime.robot_io import RobotIO


@dataclass(frozen=True)
class RunOptions:
    """Method switches (the full method by default; ablations turn parts off).

    Attributes:
        closed_loop: re-observe SC skills and repair on deviation (Eq. 10).
        interpolation_n: override of the spec's n (Eq. 8); None keeps the spec's.
        collision_compensation: apply Eq. 9 to pre-grasp goals.
        state_aware: adapt with orientation and size (Eq. 7); False: position-only rigid transform.
        speed_scale: fraction of the robot's joint velocity/acceleration limits used for timing.
        camera_period_s: re-observation period (camera rate).
        monitor_min_distance_m: re-observation pauses once the TCP is this close to the anchor
            (the gripper then occludes the object).
        mask_noise_px: simulated segmentation noise of the grounder.
    """

    closed_loop: bool = True
    interpolation_n: int | None = None
    collision_compensation: bool = True
    state_aware: bool = True
    speed_scale: float = 0.5
    camera_period_s: float = 0.2
    monitor_min_distance_m: float = 0.09
    mask_noise_px: int = 0


@dataclass(frozen=True)
class Repair:
    """One re-composition: which SC subtree was rebuilt, when, and why."""

    skill: str
    time_s: float
    deviation_m: float
    planned_m: tuple[float, float, float]
    observed_m: tuple[float, float, float]


FAILURE_CLASSES = ("perception", "planning/IK", "execution/grasp", "dual-arm coordination", "recovery")
"""Why an episode failed (the rows of the failure table of ``vlbc eval``)."""


@dataclass(frozen=True)
class LeafFailure:
    """A leaf that returned FAILURE: where, which class of failure, and what happened."""

    skill: str
    node: str
    failure_class: str
    message: str
    arms: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.skill} / {self.node}: {self.failure_class}: {self.message}"


@dataclass
class RuntimeContext:
    """Shared state of one episode's tree."""

    io: RobotIO
    tree: TreeIR
    description: RobotDescription
    kinematics: Mapping[str, ArmKinematics]
    demo_anchors: Mapping[str, ObjectAnchor]
    options: RunOptions
    repairs: list[Repair] = field(default_factory=list)
    failures: list[LeafFailure] = field(default_factory=list)

    @property
    def interpolation_n(self) -> int:
        """Progressive-IK density n in force."""
        return self.options.interpolation_n or self.tree.settings.interpolation_n

    def velocity_limits(self, arms: tuple[str, ...]) -> Array:
        """Scaled joint velocity limits over the given arms' joints."""
        return np.tile(self.description.velocity_limits_rad_s, len(arms)) * self.options.speed_scale

    def accel_limits(self, arms: tuple[str, ...]) -> Array:
        """Scaled joint acceleration limits over the given arms' joints."""
        return np.tile(self.description.accel_limits_rad_s2, len(arms)) * self.options.speed_scale


def skill_pose(skill: SkillIR, arm: str, index: int) -> Array:
    """Demo TCP pose (4, 4) of a skill's segment frame (negative index from the end)."""
    sample = skill.poses[arm][index]
    return pose_to_transform(np.array(sample.pos_m), np.array(sample.quat_wxyz))


def demo_anchors(tree: TreeIR, demo: Demo) -> dict[str, ObjectAnchor]:
    """The anchors of every task object in the demo's first frame."""
    f0 = demo.frame0
    obs = CameraObservation(depth_m=f0.depth_m, K=f0.K, T_world_cam=f0.T_world_cam, time_s=0.0)
    return {
        o.name: compute_anchor(f0.masks[o.name], obs, o.anchor, o.orientation, prompt=o.prompt)
        for o in tree.objects
    }
