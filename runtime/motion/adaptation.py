"""State-aware adaptation (Eq. 7) and dynamic collision compensation (Eq. 9)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array, make_transform, rot_z, wrap_angle_rad
from vlbc.runtime.perception.anchors import ObjectAnchor

TABLE_PLANE_TOL_M = 1e-6
"""An anchor this close to the table plane is a contact point (a centroid lies inside its object)."""


@dataclass(frozen=True)
class StateChange:
    """The object-state change Δs between the demo and now.

    Attributes:
        delta_pos_m: anchor displacement Δx (3,); vertical part zero when the height changed
            beyond ε_g (the size change then scales heights about the table).
        delta_yaw_rad: principal-axis rotation Δθ (0 when orientation is not estimated).
        height_ratio: new / demo object height (1 when within the geometry tolerance).
        demo_height_m: the object's height in the demo.
        T_delta: the rigid change (4, 4): rotate by Δθ about the demo anchor, then translate by Δx.
    """

    delta_pos_m: Array
    delta_yaw_rad: float
    height_ratio: float
    T_delta: Array
    demo_height_m: float = 0.0

    @property
    def magnitude_m(self) -> float:
        """Horizontal displacement of the anchor."""
        return float(np.linalg.norm(self.delta_pos_m[:2]))


def _on_table(anchor: ObjectAnchor, table_z_m: float) -> bool:
    """Whether the anchor is a point on the table plane (a contact point), not inside the object."""
    return abs(float(anchor.position_m[2]) - table_z_m) <= TABLE_PLANE_TOL_M


def yaw_change_rad(demo: ObjectAnchor, new: ObjectAnchor) -> float:
    """Δθ in (-pi, pi]; in [-pi/2, pi/2] when either anchor's front end is undecided.

    An undecided front (see :class:`~vlbc.runtime.perception.anchors.ObjectAnchor`) leaves the
    axis's sense open, so of the two rotations that align the axes the smaller is taken.
    """
    assert demo.yaw_rad is not None and new.yaw_rad is not None
    dyaw = wrap_angle_rad(new.yaw_rad - demo.yaw_rad)
    if demo.front_decided and new.front_decided:
        return dyaw
    return float(dyaw - np.pi * np.round(dyaw / np.pi))


def state_change(
    demo: ObjectAnchor,
    new: ObjectAnchor,
    geometry_tol_m: float,
    use_yaw: bool = True,
    table_z_m: float = 0.0,
) -> StateChange:
    """Δs = s_new − s_demo for a rigid object from its two anchors.

    Within ε_g the goals move with the anchor, and a contact point on the table (which stays on
    the table whatever the object's height) is lifted by half the height change: goals move with
    the middle of the object's height, as they do with a centroid, whose height is that middle
    (e.g. a pen lying 3 mm higher on its centre line is grasped 3 mm higher).

    Args:
        demo: the anchor in the demo's first frame.
        new: the anchor observed now.
        geometry_tol_m: ε_g; a height change below it counts as the same geometry.
        use_yaw: apply Δθ when both anchors carry an orientation.
        table_z_m: height of the table plane.
    """
    dyaw = 0.0
    if use_yaw and demo.yaw_rad is not None and new.yaw_rad is not None:
        dyaw = yaw_change_rad(demo, new)
    dpos = new.position_m - demo.position_m  # (3,)
    dh = float(new.extent_m[2] - demo.extent_m[2])
    ratio = float(new.extent_m[2] / demo.extent_m[2]) if abs(dh) > geometry_tol_m else 1.0
    if ratio != 1.0:
        dpos[2] = 0.0  # the anchor rose with the size; heights are scaled about the table instead
    elif _on_table(demo, table_z_m) and _on_table(new, table_z_m):
        dpos[2] = 0.5 * dh  # the middle of the object's height, not its contact with the table
    T_about = make_transform(demo.position_m, rot_z(dyaw)) @ make_transform(-demo.position_m, np.eye(3))
    T_delta = make_transform(dpos, np.eye(3)) @ T_about
    return StateChange(dpos, dyaw, ratio, T_delta, float(demo.extent_m[2]))


def vertical_turn(pivot_m: Array, angle_rad: float) -> Array:
    """The rigid turn (4, 4) by ``angle_rad`` about the vertical axis through ``pivot_m`` (3,)."""
    pivot = np.array([pivot_m[0], pivot_m[1], 0.0])
    return make_transform(pivot, rot_z(angle_rad)) @ make_transform(-pivot, np.eye(3))


def adapt_pose(change: StateChange, T_world_tcp_demo: Array, table_z_m: float = 0.0) -> Array:
    """A demonstrated TCP pose moved with the object (Eq. 7), heights adapted to its size.

    A goal within the object's demo height (a grasp on its side) scales with the height;
    a goal above it (over its top) moves with its top.
    """
    T = change.T_delta @ T_world_tcp_demo
    above_m = T[2, 3] - table_z_m
    h_demo = change.demo_height_m
    if above_m <= h_demo or h_demo <= 0.0:
        T[2, 3] = table_z_m + above_m * change.height_ratio
    else:
        T[2, 3] = table_z_m + above_m + h_demo * (change.height_ratio - 1.0)
    return T


def compensate(T_world_goal: Array, base_m: float, z_m: float) -> Array:
    """Eq. 9: pull a pre-grasp goal back along its horizontal approach and lift it.

    The approach direction is the tool z axis projected on the table plane; the
    goal moves ``base_m`` against it (towards the robot) and ``z_m`` up.
    """
    approach = T_world_goal[:3, 2].copy()
    approach[2] = 0.0
    norm = float(np.linalg.norm(approach))
    u_parallel = -approach / norm if norm > 1e-6 else np.zeros(3)
    T = T_world_goal.copy()
    T[:3, 3] += base_m * u_parallel + z_m * np.array([0.0, 0.0, 1.0])
    return T
