"""Tests of the pinocchio arm kinematics, IK and progressive IK (runtime/kinematics.py)."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array, invert_transform, make_transform, rot_x, rotation_angle_rad
from vlbc.robots.description import RobotDescription, load_robot
from vlbc.runtime.motion.kinematics import (
    ArmKinematics,
    UnreachablePoseError,
    approach_path,
    ik_path,
    interpolate_poses,
    progressive_ik,
)


@pytest.fixture(scope="module")
def robot() -> RobotDescription:
    return load_robot("p1")


@pytest.fixture(scope="module", params=["left", "right"])
def kin(request: pytest.FixtureRequest, robot: RobotDescription) -> ArmKinematics:
    return ArmKinematics(robot, request.param)


def _axis_rotation(axis: Array, angle_rad: float) -> Array:
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + np.sin(angle_rad) * K + (1.0 - np.cos(angle_rad)) * K @ K


def _nested_bodies_fk(robot: RobotDescription, arm: str, q_rad: Array) -> Array:
    """Reference FK composing the description like nested MJCF bodies (4, 4)."""
    T = robot.T_world_base(arm)
    for spec, q in zip(robot.arm_model.joints, q_rad, strict=True):
        T = T @ spec.origin.transform @ make_transform(np.zeros(3), _axis_rotation(np.array(spec.axis), q))
    return T @ robot.T_last_tcp


def _random_q(kin: ArmKinematics, rng: np.random.Generator) -> Array:
    return rng.uniform(0.9 * kin.lower_rad, 0.9 * kin.upper_rad)


def test_model_has_six_joints_with_description_limits(kin: ArmKinematics, robot: RobotDescription) -> None:
    assert kin.n_joints == 6
    np.testing.assert_allclose(kin.lower_rad, robot.position_limits_rad[:, 0])
    np.testing.assert_allclose(kin.upper_rad, robot.position_limits_rad[:, 1])
    np.testing.assert_allclose(kin.velocity_limits_rad_s, robot.velocity_limits_rad_s)
    np.testing.assert_allclose(kin.home_rad, robot.arms[kin.arm].home_rad)


def test_fk_of_home_is_finite_and_within_1m_of_base(kin: ArmKinematics) -> None:
    T_world_tcp = kin.fk(kin.home_rad)
    assert T_world_tcp.shape == (4, 4)
    assert np.all(np.isfinite(T_world_tcp))
    np.testing.assert_allclose(T_world_tcp[:3, :3] @ T_world_tcp[:3, :3].T, np.eye(3), atol=1e-9)
    assert np.linalg.norm(T_world_tcp[:3, 3] - kin.T_world_base[:3, 3]) < 1.0


def test_fk_matches_nested_body_composition_of_the_description(
    kin: ArmKinematics, robot: RobotDescription
) -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = _random_q(kin, rng)
        np.testing.assert_allclose(kin.fk(q), _nested_bodies_fk(robot, kin.arm, q), atol=1e-9)


def test_arms_fk_differ_exactly_by_their_base_transforms(robot: RobotDescription) -> None:
    left, right = ArmKinematics(robot, "left"), ArmKinematics(robot, "right")
    T_left_base, T_right_base = left.T_world_base, right.T_world_base
    # The bases sit on opposite sides of the table (y > 0 and y < 0) and face each other.
    assert T_left_base[1, 3] > 0.3 and T_right_base[1, 3] < -0.3
    assert T_left_base[1, 3] == pytest.approx(-T_right_base[1, 3])
    assert T_left_base[:3, 0] @ T_right_base[:3, 0] == pytest.approx(-1.0, abs=1e-6)
    T_left_right = T_left_base @ invert_transform(T_right_base)
    for q in (left.home_rad, right.home_rad):
        np.testing.assert_allclose(left.fk(q), T_left_right @ right.fk(q), atol=1e-9)
        assert np.linalg.norm(left.fk(q)[:3, 3] - right.fk(q)[:3, 3]) > 0.1


def test_home_tcp_lies_on_its_own_side_of_the_table(robot: RobotDescription) -> None:
    left, right = ArmKinematics(robot, "left"), ArmKinematics(robot, "right")
    y_left_m = left.fk(left.home_rad)[1, 3]
    y_right_m = right.fk(right.home_rad)[1, 3]
    assert y_left_m > y_right_m


def test_jacobian_matches_finite_differences_of_fk(kin: ArmKinematics) -> None:
    rng = np.random.default_rng(3)
    q = _random_q(kin, rng)
    J = kin.jacobian(q)
    assert J.shape == (6, 6)
    eps = 1e-6
    T0 = kin.fk(q)
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = eps
        T1 = kin.fk(q + dq)
        np.testing.assert_allclose(J[:3, i], (T1[:3, 3] - T0[:3, 3]) / eps, atol=1e-5)
        dR = T1[:3, :3] @ T0[:3, :3].T
        w = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / (2 * eps)
        np.testing.assert_allclose(J[3:, i], w, atol=1e-5)


def test_ik_recovers_fk_pose_of_20_random_configurations_within_1mm_and_0_01rad(kin: ArmKinematics) -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        q_true = _random_q(kin, rng)
        T_goal = kin.fk(q_true)
        seed = q_true + rng.normal(0.0, 0.2, 6)
        sol = kin.ik(T_goal, seed)
        T_got = kin.fk(sol.q_rad)
        assert np.linalg.norm(T_got[:3, 3] - T_goal[:3, 3]) <= 1e-3
        assert rotation_angle_rad(T_got[:3, :3], T_goal[:3, :3]) <= 1e-2
        assert sol.pos_error_m <= 1e-3 and sol.rot_error_rad <= 1e-2


def test_ik_solutions_respect_joint_limits(kin: ArmKinematics) -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        q_true = rng.uniform(kin.lower_rad, kin.upper_rad)
        q_true[rng.integers(6)] = kin.upper_rad[0] * rng.choice([-1.0, 1.0])  # one joint at its limit
        q_true = np.clip(q_true, kin.lower_rad, kin.upper_rad)
        seed = np.clip(q_true + rng.normal(0.0, 0.5, 6), -10.0, 10.0)
        sol = kin.ik(kin.fk(q_true), seed)
        assert np.all(sol.q_rad >= kin.lower_rad) and np.all(sol.q_rad <= kin.upper_rad)


def test_ik_from_a_nearby_seed_reaches_each_of_50_random_poses(kin: ArmKinematics) -> None:
    rng = np.random.default_rng(2)
    for _ in range(50):
        q = _random_q(kin, rng)
        T_goal = kin.fk(q)
        q_ik = kin.ik(T_goal, q + rng.normal(0.0, 0.05, 6))
        assert np.allclose(kin.fk(q_ik.q_rad)[:3, 3], T_goal[:3, 3], atol=1e-4)


def test_ik_of_a_pose_2m_away_raises_unreachable_naming_the_arm(kin: ArmKinematics) -> None:
    T_goal = kin.fk(kin.home_rad)
    T_goal[:3, 3] += 2.0 * np.array([1.0, 0.0, 0.0])
    with pytest.raises(UnreachablePoseError) as info:
        kin.ik(T_goal, kin.home_rad)
    err = info.value
    assert isinstance(err, VlbcError)
    assert f"{kin.arm} arm" in str(err)
    assert err.arm == kin.arm
    assert err.pos_error_m > 0.5
    np.testing.assert_allclose(err.target_pos_m, T_goal[:3, 3])


def test_interpolate_poses_returns_n_poses_ending_exactly_at_goal(kin: ArmKinematics) -> None:
    T_start = kin.fk(kin.home_rad)
    T_goal = T_start.copy()
    T_goal[:3, 3] += [0.1, -0.2, 0.05]
    T_goal[:3, :3] = T_goal[:3, :3] @ rot_x(0.6)
    poses = interpolate_poses(T_start, T_goal, 8)
    assert len(poses) == 8
    np.testing.assert_array_equal(poses[-1], T_goal)
    step_m = np.linalg.norm(T_goal[:3, 3] - T_start[:3, 3]) / 8
    assert np.linalg.norm(poses[0][:3, 3] - T_start[:3, 3]) == pytest.approx(step_m)
    assert rotation_angle_rad(poses[0][:3, :3], T_start[:3, :3]) == pytest.approx(0.6 / 8, abs=1e-6)
    one = interpolate_poses(T_start, T_goal, 1)
    assert len(one) == 1
    np.testing.assert_array_equal(one[0], T_goal)
    with pytest.raises(ValueError):
        interpolate_poses(T_start, T_goal, 0)


def test_progressive_ik_returns_n_by_6_ending_at_the_goal_along_a_straight_line(kin: ArmKinematics) -> None:
    q_start = kin.home_rad
    T_start = kin.fk(q_start)
    T_goal = T_start.copy()
    T_goal[:3, 3] += [0.12, 0.0, 0.08]
    T_goal[:3, :3] = T_goal[:3, :3] @ rot_x(0.3)
    Q = progressive_ik(kin, T_start, T_goal, 15, q_start)
    assert Q.shape == (15, 6)
    T_end = kin.fk(Q[-1])
    assert np.linalg.norm(T_end[:3, 3] - T_goal[:3, 3]) <= 1e-3
    assert rotation_angle_rad(T_end[:3, :3], T_goal[:3, :3]) <= 1e-2
    assert np.abs(np.diff(np.vstack([q_start, Q]), axis=0)).max() < 0.3  # no flips
    line = (T_goal[:3, 3] - T_start[:3, 3]) / np.linalg.norm(T_goal[:3, 3] - T_start[:3, 3])
    for q in Q:
        d = kin.fk(q)[:3, 3] - T_start[:3, 3]
        assert np.linalg.norm(d - (d @ line) * line) <= 1.5e-3


def test_progressive_ik_names_the_failing_waypoint(kin: ArmKinematics) -> None:
    T_start = kin.fk(kin.home_rad)
    T_goal = T_start.copy()
    T_goal[:3, 3] += [0.0, 0.0, 2.5]
    with pytest.raises(UnreachablePoseError) as info:
        progressive_ik(kin, T_start, T_goal, 10, kin.home_rad)
    assert info.value.waypoint is not None and 0 < info.value.waypoint < 10
    assert f"waypoint index {info.value.waypoint} of 10" in str(info.value)


def test_ik_path_follows_a_pose_sequence_without_joint_flips(kin: ArmKinematics) -> None:
    rng = np.random.default_rng(4)
    q = kin.home_rad
    direction = rng.normal(0.0, 0.5, 6)
    q_path = [q + s * direction for s in np.linspace(0.1, 1.0, 12)]
    poses = [kin.fk(np.clip(qi, kin.lower_rad, kin.upper_rad)) for qi in q_path]
    Q = ik_path(kin, poses, q)
    assert Q.shape == (12, 6)
    for T, qi in zip(poses, Q, strict=True):
        assert np.linalg.norm(kin.fk(qi)[:3, 3] - T[:3, 3]) <= 1e-3
    assert np.abs(np.diff(np.vstack([q, Q]), axis=0)).max() <= 1.0


def test_unknown_arm_is_rejected(robot: RobotDescription) -> None:
    with pytest.raises(KeyError, match="middle"):
        ArmKinematics(robot, "middle")


def test_ik_restart_seeds_are_deterministic_within_limits_and_start_from_the_given_seed(
    kin: ArmKinematics,
) -> None:
    q_init = kin.home_rad + 0.1
    seeds = list(kin._seeds(q_init, kin.home_rad, 20))
    assert len(seeds) == 21 and np.array_equal(seeds[0], q_init)
    assert all(np.all(s >= kin.lower_rad) and np.all(s <= kin.upper_rad) for s in seeds[1:])
    again = list(kin._seeds(q_init, kin.home_rad, 20))
    assert all(np.array_equal(a, b) for a, b in zip(seeds, again, strict=True))
    assert all(
        np.array_equal(a, b) for a, b in zip(seeds[:4], kin._seeds(q_init, kin.home_rad, 3), strict=True)
    )


_STRETCHED_RIGHT_Q = np.array([-0.331, -0.503, 0.011, 0.808, 0.316, 0.071])
"""P1's right arm almost straight (elbow 0.011 rad): unscrew seed 6's hand after a retry."""


def _cap_pregrasp_pose() -> Array:
    R_down = np.array([[0.961, 0.276, 0.0], [0.276, -0.961, 0.0], [0.0, 0.0, -1.0]])
    U, _, Vt = np.linalg.svd(R_down)
    return make_transform(np.array([0.069, -0.204, 0.2]), U @ Vt)


def test_approach_from_a_stretched_arm_goes_through_joint_space_to_the_goal(robot: RobotDescription) -> None:
    kin = ArmKinematics(robot, "right")
    T_goal = _cap_pregrasp_pose()
    with pytest.raises(UnreachablePoseError) as info:
        progressive_ik(kin, kin.fk(_STRETCHED_RIGHT_Q), T_goal, 6, _STRETCHED_RIGHT_Q)
    assert info.value.waypoint is not None and info.value.waypoint < 5  # an intermediate pose
    path = approach_path(kin, kin.fk(_STRETCHED_RIGHT_Q), T_goal, 6, _STRETCHED_RIGHT_Q)  # (6, 6)
    assert path.shape == (6, 6)
    assert np.linalg.norm(kin.fk(path[-1])[:3, 3] - T_goal[:3, 3]) < 1e-3


def test_approach_to_an_unreachable_goal_still_raises(robot: RobotDescription) -> None:
    kin = ArmKinematics(robot, "right")
    T_goal = make_transform(np.array([0.069, -0.204, 2.0]), np.eye(3))
    with pytest.raises(UnreachablePoseError):
        approach_path(kin, kin.fk(_STRETCHED_RIGHT_Q), T_goal, 6, _STRETCHED_RIGHT_Q)
