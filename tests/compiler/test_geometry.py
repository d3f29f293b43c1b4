"""The rotation helpers agree with scipy's Rotation and Slerp (the reference they mirror)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from vlbc.compiler.geometry import (
    matrix_to_quat,
    quat_slerp,
    quat_to_matrix,
    rot_x,
    rot_y,
    rot_z,
    rotation_angle_rad,
    rpy_to_matrix,
)

TOL = 1e-12
QUATS_WXYZ = Rotation.random(200, rng=np.random.default_rng(7)).as_quat(scalar_first=True)  # (200, 4)


@pytest.mark.parametrize("q_wxyz", QUATS_WXYZ[:50])
def test_quaternion_and_matrix_match_scipy(q_wxyz: np.ndarray) -> None:
    R = Rotation.from_quat(q_wxyz, scalar_first=True).as_matrix()

    np.testing.assert_allclose(quat_to_matrix(q_wxyz), R, atol=TOL)
    np.testing.assert_allclose(quat_to_matrix(3.0 * q_wxyz), R, atol=TOL)  # normalised first
    expected = Rotation.from_matrix(R).as_quat(canonical=True, scalar_first=True)
    np.testing.assert_allclose(matrix_to_quat(R), expected, atol=TOL)


def test_elementary_rotations_and_rpy_match_scipy() -> None:
    rng = np.random.default_rng(3)
    for angle in rng.uniform(-np.pi, np.pi, 20):
        for axis, rot in (("x", rot_x), ("y", rot_y), ("z", rot_z)):
            np.testing.assert_allclose(rot(angle), Rotation.from_euler(axis, angle).as_matrix(), atol=TOL)
    for rpy_rad in rng.uniform(-np.pi, np.pi, (20, 3)):
        expected = Rotation.from_euler("xyz", rpy_rad).as_matrix()  # extrinsic x-y-z: Rz @ Ry @ Rx
        np.testing.assert_allclose(rpy_to_matrix(rpy_rad), expected, atol=TOL)


def test_slerp_matches_scipy_including_nearby_and_opposite_hemisphere_quaternions() -> None:
    rng = np.random.default_rng(5)
    q1s = QUATS_WXYZ[100:150].copy()
    q1s[:10] = QUATS_WXYZ[:10] + 1e-5 * rng.normal(size=(10, 4))  # the linear branch (dot > 0.9995)
    q1s[10:20] *= -1.0  # the shortest arc flips the sign
    for q0, q1 in zip(QUATS_WXYZ[:50], q1s, strict=True):
        q1 = q1 / np.linalg.norm(q1)
        keys = Rotation.from_quat(np.stack([q0, q1]), scalar_first=True)
        for s in (0.0, 0.25, 0.5, 0.9, 1.0):
            expected = Slerp([0.0, 1.0], keys)(s).as_matrix()
            np.testing.assert_allclose(quat_to_matrix(quat_slerp(q0, q1, s)), expected, atol=1e-9)


def test_rotation_angle_is_the_geodesic_distance() -> None:
    R_a = rot_z(0.3) @ rot_x(-1.1)
    assert rotation_angle_rad(R_a, R_a @ rot_y(0.7)) == pytest.approx(0.7, abs=TOL)
    assert rotation_angle_rad(R_a, R_a) == pytest.approx(0.0, abs=TOL)
    assert rotation_angle_rad(np.eye(3), rot_x(np.pi)) == pytest.approx(np.pi, abs=TOL)
