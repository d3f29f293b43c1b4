"""Mirroring one arm's motion for the other arm of a bimanual platform (``arm: either``).

A bimanual platform's arms are mounted mirror-symmetric about a vertical plane (P2's
shoulders at y = +-0.2 m: the plane y = 0). A TCP pose ``T`` demonstrated by one arm is
mirrored for the other as ``M T M Rz(pi)``: ``M`` (4, 4) reflects the world about the plane
(on P2 ``diag(1, -1, 1, 1)``), so ``M T M`` has the mirrored position and the rotation
``S R S`` (``S`` the 3x3 reflection), a proper rotation (det +1) whose closing axis (tool y)
is the mirror of the demo's with its sense reversed; the half turn about the tool's approach
axis (z) puts it back (tool x and y both turn, z stays): a parallel gripper cannot tell its two
fingers apart, so the pose grasps as the demo's did. On P2 the result is exactly the other
arm's TCP pose at the negated joint angles (``fk_left(-q) == mirror(fk_right(q))``, tested),
so every demonstrated joint path has a mirror within the same (symmetric) joint limits, with
the same margins; ``M T M`` alone is ``fk_left(-q1..-q5, pi - q6)``, past joint 6's 175 deg
limit where the demo's wrist roll stays under 5 deg (reorient's right arm: -23..39 deg).
P2's homes, though, are each other's ``M T M`` mirrors (joint 6 at 39 and 141 deg), so with the
half turn the first approach also turns the wrist by about half a turn;
:func:`vlbc.runtime.tree.either.pick_half_turn` chooses per episode (the larger least
joint-limit margin along the mirrored demo: the half turn for all four P2 tasks).

Object anchors mirror alike: position reflected, yaw as the reflected direction, extents
(along the world axes) reordered by the reflection.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from vlbc.compiler.geometry import Array, rot_z, wrap_angle_rad
from vlbc.robots.description import RobotDescription
from vlbc.runtime.perception.anchors import ObjectAnchor

HALF_TURN = np.eye(4)
HALF_TURN[:3, :3] = rot_z(np.pi)
"""A half turn about the tool's approach axis (z): it swaps a parallel gripper's fingers."""


@dataclass(frozen=True)
class MirrorPlane:
    """A plane ``normal . p == offset_m`` in the world about which the two arms are mirrored.

    Attributes:
        normal: unit normal (3,), pointing from the right arm's side to the left arm's.
        offset_m: the plane's signed distance from the world origin along ``normal``.
    """

    normal: Array
    offset_m: float

    @classmethod
    def between_arms(
        cls, description: RobotDescription, left: str = "left", right: str = "right"
    ) -> MirrorPlane:
        """The plane halfway between two arms' bases, normal to the line joining them.

        Args:
            description: the platform (P2: the plane y = 0).
            left: the arm on the normal's side.
            right: the other arm.
        """
        p_left_m = description.T_world_base(left)[:3, 3]
        p_right_m = description.T_world_base(right)[:3, 3]
        normal = (p_left_m - p_right_m) / np.linalg.norm(p_left_m - p_right_m)
        return cls(normal, float(normal @ (0.5 * (p_left_m + p_right_m))))

    @property
    def reflection(self) -> Array:
        """The reflection ``M`` (4, 4) about the plane (its own inverse)."""
        n = self.normal
        M = np.eye(4)
        M[:3, :3] -= 2.0 * np.outer(n, n)
        M[:3, 3] = 2.0 * self.offset_m * n
        return M

    def signed_distance_m(self, p_world_m: Array) -> float:
        """How far a point (3,) lies on the normal's side of the plane (negative: the other side)."""
        return float(self.normal @ np.asarray(p_world_m, dtype=float) - self.offset_m)

    def point(self, p_world_m: Array) -> Array:
        """A point (3,) reflected about the plane."""
        M = self.reflection
        return M[:3, :3] @ np.asarray(p_world_m, dtype=float) + M[:3, 3]

    def direction(self, v_world: Array) -> Array:
        """A direction (3,) reflected about the plane."""
        return self.reflection[:3, :3] @ np.asarray(v_world, dtype=float)

    def yaw_rad(self, yaw_rad: float) -> float:
        """The yaw about world z of a horizontal direction, reflected (P2: ``-yaw``)."""
        v = self.direction(np.array([np.cos(yaw_rad), np.sin(yaw_rad), 0.0]))
        return wrap_angle_rad(float(np.arctan2(v[1], v[0])))

    def tcp_pose(self, T_world_tcp: Array, half_turn: bool = True) -> Array:
        """A parallel gripper's TCP pose (4, 4) mirrored for the other arm: ``M T M Rz(pi)``
        (``M T M`` without the half turn)."""
        M = self.reflection
        T = M @ np.asarray(T_world_tcp, dtype=float) @ M
        return T @ HALF_TURN if half_turn else T

    def anchor(self, anchor: ObjectAnchor) -> ObjectAnchor:
        """An object's anchor as the mirrored scene shows it: position, yaw and extents reflected."""
        yaw = None if anchor.yaw_rad is None else self.yaw_rad(anchor.yaw_rad)
        extent_m = np.abs(self.reflection[:3, :3]) @ anchor.extent_m  # (3,) exact for an axis-aligned plane
        view = None if anchor.mask_view is None else self.anchor(anchor.mask_view)
        position_m = self.point(anchor.position_m)
        return replace(anchor, position_m=position_m, yaw_rad=yaw, extent_m=extent_m, mask_view=view)
