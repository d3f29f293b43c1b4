"""Mirroring a TCP pose or an anchor for the other arm: the maths and P2's kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.compiler.geometry import make_transform, rot_x, rot_y, rot_z
from vlbc.robots.description import load_robot
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.motion.mirror import MirrorPlane
from vlbc.runtime.perception.anchors import ObjectAnchor

P2 = load_robot("p2")
PLANE = MirrorPlane.between_arms(P2)


def _pose(rng: np.random.Generator) -> np.ndarray:
    R = (
        rot_z(rng.uniform(-np.pi, np.pi))
        @ rot_y(rng.uniform(-np.pi, np.pi))
        @ rot_x(rng.uniform(-np.pi, np.pi))
    )
    return make_transform(rng.uniform(-0.5, 0.5, 3), R)


def test_p2s_arms_mirror_about_the_table_centre_line() -> None:
    assert np.allclose(PLANE.normal, [0.0, 1.0, 0.0]) and PLANE.offset_m == pytest.approx(0.0)
    assert np.allclose(PLANE.reflection, np.diag([1.0, -1.0, 1.0, 1.0]))
    assert PLANE.signed_distance_m(np.array([0.1, 0.2, 0.0])) == pytest.approx(0.2)


@pytest.mark.parametrize("half_turn", [True, False])
def test_mirroring_twice_gives_the_pose_back_and_keeps_rotations_proper(half_turn: bool) -> None:
    rng = np.random.default_rng(100)
    for _ in range(20):
        T = _pose(rng)
        mirrored = PLANE.tcp_pose(T, half_turn)
        R = mirrored[:3, :3]
        assert np.linalg.det(R) == pytest.approx(1.0)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.allclose(mirrored[:3, 3], T[:3, 3] * [1.0, -1.0, 1.0])
        assert np.allclose(PLANE.tcp_pose(mirrored, half_turn), T, atol=1e-12)


def test_the_mirrored_approach_is_the_demos_and_the_fingers_close_along_the_mirrored_line() -> None:
    T = make_transform(np.array([0.1, -0.2, 0.1]), rot_z(0.4) @ rot_x(2.8))
    for half_turn in (True, False):
        mirrored = PLANE.tcp_pose(T, half_turn)
        assert np.allclose(mirrored[:3, 2], T[:3, 2] * [1.0, -1.0, 1.0])  # approach (tool z) mirrored
        closing = mirrored[:3, 1]  # a parallel gripper closes along tool y, in either sense
        assert abs(float(closing @ (T[:3, 1] * [1.0, -1.0, 1.0]))) == pytest.approx(1.0)


def test_on_p2_the_mirrored_pose_is_the_other_arms_at_the_negated_joints() -> None:
    left, right = ArmKinematics(P2, "left"), ArmKinematics(P2, "right")
    rng = np.random.default_rng(101)
    for _ in range(10):
        q = rng.uniform(-2.5, 2.5, 6)
        assert np.allclose(left.fk(-q), PLANE.tcp_pose(right.fk(q)), atol=1e-9)
        assert np.allclose(right.fk(-q), PLANE.tcp_pose(left.fk(q)), atol=1e-9)
        wrist = np.r_[-q[:5], np.pi - q[5]]  # without the half turn, joint 6 turns the other way
        assert np.allclose(left.fk(wrist), PLANE.tcp_pose(right.fk(q), half_turn=False), atol=1e-9)


def test_a_pose_the_right_arm_reaches_mirrored_is_reached_by_the_left_arm() -> None:
    left, right = ArmKinematics(P2, "left"), ArmKinematics(P2, "right")
    q = right.home_rad + np.array([0.3, -0.2, 0.25, 0.1, -0.3, 0.4])
    goal = PLANE.tcp_pose(right.fk(q))
    solution = left.ik(goal, left.home_rad)
    assert np.allclose(left.fk(solution.q_rad)[:3, 3], goal[:3, 3], atol=1e-3)


def test_an_anchor_mirrors_its_position_and_yaw_and_keeps_its_extents() -> None:
    anchor = ObjectAnchor(np.array([-0.1, -0.18, 0.03]), 1.2, np.array([0.2, 0.1, 0.06]), 900, True)
    mirrored = PLANE.anchor(anchor)
    assert np.allclose(mirrored.position_m, [-0.1, 0.18, 0.03])
    assert mirrored.yaw_rad == pytest.approx(-1.2)
    assert np.allclose(mirrored.extent_m, anchor.extent_m)
    assert mirrored.n_points == 900 and mirrored.front_decided
    assert PLANE.anchor(ObjectAnchor(np.zeros(3), None, np.ones(3), 1)).yaw_rad is None
