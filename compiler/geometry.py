"""Rigid-body helpers shared by the compiler and the runtime.

Conventions: positions in metres, quaternions scalar-first ``(w, x, y, z)`` as in
MuJoCo, homogeneous transforms ``T_a_b`` (4, 4) mapping points in frame ``b`` to
frame ``a``.

The quaternion, matrix, roll-pitch-yaw and slerp helpers agree with
:class:`scipy.spatial.transform.Rotation` and :class:`~scipy.spatial.transform.Slerp`
to ~1e-15 (tests/compiler/test_geometry.py checks it) but stay written out: they
feed the demo poses, IK targets, robot model and scene quaternions, and scipy's
different rounding in the last bit changes simulated episodes (pouring seed 3: 45
instead of 44 particles poured) and the compiled scenes of the published results.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

Array = NDArray[np.float64]


def quat_to_matrix(quat_wxyz: Array) -> Array:
    """Rotation matrix (3, 3) of a unit quaternion (4,) ``(w, x, y, z)``."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=float) / np.linalg.norm(quat_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(R: Array) -> Array:
    """Unit quaternion (4,) ``(w, x, y, z)`` with ``w >= 0`` of a rotation matrix (3, 3)."""
    m = np.asarray(R, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    quat = np.asarray(q) / np.linalg.norm(q)
    return quat if quat[0] >= 0 else -quat


def rpy_to_matrix(rpy_rad: Array) -> Array:
    """Rotation (3, 3) from roll-pitch-yaw (URDF convention: ``Rz(y) @ Ry(p) @ Rx(r)``)."""
    r, p, y = rpy_rad
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def rot_x(angle_rad: float) -> Array:
    """Rotation (3, 3) about x."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(angle_rad: float) -> Array:
    """Rotation (3, 3) about y."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rot_z(angle_rad: float) -> Array:
    """Rotation (3, 3) about z."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def make_transform(pos_m: Array, R: Array) -> Array:
    """Homogeneous transform (4, 4) from a position (3,) and a rotation (3, 3)."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = pos_m
    return T


def pose_to_transform(pos_m: Array, quat_wxyz: Array) -> Array:
    """Homogeneous transform (4, 4) from a position (3,) and a quaternion (4,)."""
    return make_transform(pos_m, quat_to_matrix(quat_wxyz))


def invert_transform(T: Array) -> Array:
    """Inverse of a rigid transform (4, 4)."""
    R, p = T[:3, :3], T[:3, 3]
    return make_transform(-R.T @ p, R.T)


def quat_slerp(q0_wxyz: Array, q1_wxyz: Array, s: float) -> Array:
    """Spherical linear interpolation between two unit quaternions, ``s`` in [0, 1]."""
    q0 = np.asarray(q0_wxyz, dtype=float)
    q1 = np.asarray(q1_wxyz, dtype=float)
    dot = float(np.dot(q0, q1))
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 0.9995:
        q = q0 + s * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    return (np.sin((1 - s) * theta) * q0 + np.sin(s * theta) * q1) / np.sin(theta)


def rotation_angle_rad(R_a: Array, R_b: Array) -> float:
    """Geodesic angle between two rotations (3, 3), in radians."""
    return float(Rotation.from_matrix(R_a.T @ R_b).magnitude())


def tilt_rad(T_world_body: Array) -> float:
    """Angle (rad) between the body's z axis and the world vertical (0 = upright)."""
    return float(np.arccos(np.clip(T_world_body[2, 2], -1.0, 1.0)))


def wrap_angle_rad(angle_rad: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return float(np.arctan2(np.sin(angle_rad), np.cos(angle_rad)))
