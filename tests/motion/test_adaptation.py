"""State-aware adaptation (Eq. 7) and collision compensation (Eq. 9)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from vlbc.compiler.geometry import make_transform, rot_z
from vlbc.runtime.motion.adaptation import adapt_pose, compensate, state_change
from vlbc.runtime.perception.anchors import ObjectAnchor


def _anchor(x: float, y: float, yaw: float | None, height: float = 0.1) -> ObjectAnchor:
    return ObjectAnchor(np.array([x, y, 0.05]), yaw, np.array([0.08, 0.08, height]), 500)


def test_translation_moves_the_demo_goal_by_the_anchor_displacement() -> None:
    change = state_change(_anchor(0.0, 0.0, None), _anchor(0.05, -0.03, None), 0.01)
    T_demo = make_transform(np.array([0.0, -0.1, 0.08]), np.eye(3))
    T_new = adapt_pose(change, T_demo)
    np.testing.assert_allclose(T_new[:3, 3], [0.05, -0.13, 0.08], atol=1e-12)
    np.testing.assert_allclose(T_new[:3, :3], np.eye(3), atol=1e-12)


def test_rotation_turns_the_goal_about_the_demo_anchor() -> None:
    change = state_change(_anchor(0.1, 0.0, 0.0), _anchor(0.1, 0.0, np.pi / 2), 0.01)
    T_demo = make_transform(np.array([0.1, -0.1, 0.05]), np.eye(3))
    T_new = adapt_pose(change, T_demo)
    np.testing.assert_allclose(T_new[:3, 3], [0.2, 0.0, 0.05], atol=1e-12)
    np.testing.assert_allclose(T_new[:3, :3], rot_z(np.pi / 2), atol=1e-12)
    assert np.isclose(change.delta_yaw_rad, np.pi / 2)


def test_yaw_is_ignored_when_orientation_is_not_estimated() -> None:
    change = state_change(_anchor(0.0, 0.0, 0.3), _anchor(0.0, 0.0, None), 0.01)
    assert change.delta_yaw_rad == 0.0


def test_height_change_beyond_epsilon_g_scales_goal_heights() -> None:
    change = state_change(_anchor(0.0, 0.0, None, 0.10), _anchor(0.0, 0.0, None, 0.15), 0.01)
    T_new = adapt_pose(change, make_transform(np.array([0.0, 0.0, 0.06]), np.eye(3)))
    assert np.isclose(T_new[2, 3], 0.09)
    same = state_change(_anchor(0.0, 0.0, None, 0.10), _anchor(0.0, 0.0, None, 0.105), 0.01)
    assert same.height_ratio == 1.0


def test_a_goal_above_a_taller_object_moves_with_its_top() -> None:
    change = state_change(_anchor(0.0, 0.0, None, 0.10), _anchor(0.0, 0.0, None, 0.15), 0.01)
    T_new = adapt_pose(change, make_transform(np.array([0.0, 0.0, 0.13]), np.eye(3)))
    assert np.isclose(T_new[2, 3], 0.18)


def test_a_contact_point_of_a_slightly_taller_object_lifts_goals_by_half_the_height_change() -> None:
    demo = ObjectAnchor(np.array([0.0, 0.0, 0.0]), 0.0, np.array([0.14, 0.016, 0.016]), 500)
    marker = ObjectAnchor(np.array([0.02, 0.0, 0.0]), 0.0, np.array([0.14, 0.022, 0.022]), 500)
    change = state_change(demo, marker, 0.01)
    assert change.height_ratio == 1.0  # within epsilon_g: the same geometry
    T_new = adapt_pose(change, make_transform(np.array([0.0, 0.05, 0.029]), np.eye(3)))
    np.testing.assert_allclose(T_new[:3, 3], [0.02, 0.05, 0.032], atol=1e-12)  # its centre line rose 3 mm


def test_a_centroid_anchor_moves_goals_with_its_own_height_only() -> None:
    demo = ObjectAnchor(np.array([0.0, 0.0, 0.008]), None, np.array([0.05, 0.05, 0.016]), 500)
    taller = ObjectAnchor(np.array([0.0, 0.0, 0.011]), None, np.array([0.05, 0.05, 0.022]), 500)
    change = state_change(demo, taller, 0.01)
    np.testing.assert_allclose(change.delta_pos_m, [0.0, 0.0, 0.003], atol=1e-12)


def test_compensation_backs_off_along_the_horizontal_approach_and_lifts() -> None:
    R = np.column_stack([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # tool z along world +y
    T = compensate(make_transform(np.array([0.1, -0.2, 0.07]), R), base_m=0.02, z_m=0.01)
    np.testing.assert_allclose(T[:3, 3], [0.1, -0.22, 0.08], atol=1e-12)


def test_compensation_of_a_tilted_top_grasp_backs_off_a_full_base_m_along_its_horizontal_part() -> None:
    tilt = np.deg2rad(35.0)
    z = np.array([0.0, np.sin(tilt), -np.cos(tilt)])  # tool z: down, leaning towards world +y
    x = np.array([0.0, np.cos(tilt), np.sin(tilt)])
    R = np.column_stack([x, np.cross(z, x), z])
    T = compensate(make_transform(np.array([0.05, -0.15, 0.11]), R), base_m=0.02, z_m=0.01)
    np.testing.assert_allclose(T[:3, 3], [0.05, -0.17, 0.12], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], R, atol=1e-12)


def test_compensation_of_a_vertical_approach_only_lifts() -> None:
    R_down = np.column_stack([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    T = compensate(make_transform(np.array([0.06, -0.12, 0.2]), R_down), base_m=0.02, z_m=0.01)
    np.testing.assert_allclose(T[:3, 3], [0.06, -0.12, 0.21], atol=1e-12)


def test_a_taller_object_scales_heights_without_counting_its_risen_centroid_twice() -> None:
    demo = ObjectAnchor(np.array([0.0, 0.0, 0.05]), None, np.array([0.08, 0.08, 0.10]), 500)
    taller = ObjectAnchor(np.array([0.02, 0.0, 0.075]), None, np.array([0.08, 0.08, 0.15]), 500)
    change = state_change(demo, taller, 0.01)
    T_new = adapt_pose(change, make_transform(np.array([0.0, -0.1, 0.06]), np.eye(3)))
    np.testing.assert_allclose(T_new[:3, 3], [0.02, -0.1, 0.09], atol=1e-12)


def test_an_anchor_carried_by_a_gripper_moves_and_turns_with_it() -> None:
    from vlbc.runtime.tree.context import carry_anchor

    anchor = ObjectAnchor(np.array([0.1, 0.0, 0.05]), 0.2, np.array([0.04, 0.16, 0.04]), 100)
    turn = make_transform(np.array([0.0, 0.1, 0.0]), rot_z(np.pi / 2))
    moved = carry_anchor(anchor, turn)
    np.testing.assert_allclose(moved.position_m, [0.0, 0.2, 0.05], atol=1e-12)
    assert np.isclose(moved.yaw_rad, 0.2 + np.pi / 2)
    np.testing.assert_allclose(moved.extent_m, [0.16, 0.04, 0.04], atol=1e-12)


def test_tilting_an_object_upright_drops_its_yaw_and_swaps_its_extents() -> None:
    from vlbc.compiler.geometry import rot_x
    from vlbc.runtime.tree.context import carry_anchor

    lying = ObjectAnchor(np.zeros(3), 0.0, np.array([0.06, 0.20, 0.06]), 100)
    upright = carry_anchor(lying, make_transform(np.zeros(3), rot_x(np.pi / 2)))
    assert upright.yaw_rad is None
    np.testing.assert_allclose(upright.extent_m, [0.06, 0.06, 0.20], atol=1e-9)


def test_each_skill_gets_its_objects_demo_anchor_at_the_skill_start(pouring_tree, pouring_demo) -> None:
    from vlbc.runtime.tree.context import demo_anchors

    anchors = demo_anchors(pouring_tree, pouring_demo)
    assert set(anchors) == {s.name for s in pouring_tree.skills}
    start = anchors["approach_mug"].position_m
    np.testing.assert_allclose(anchors["grasp_mug"].position_m, start)  # not carried yet
    lifted = anchors["bring_together"].position_m  # the mug, carried up by lift_mug
    assert 0.13 < lifted[2] - start[2] < 0.17


def test_an_undecided_front_takes_the_smaller_of_the_two_aligning_rotations() -> None:
    demo = _anchor(0.0, 0.0, -np.pi / 2)
    flipped = replace(_anchor(0.0, 0.0, np.radians(103.0)), front_decided=False)  # axis at -77 deg
    change = state_change(demo, flipped, 0.01)
    assert np.isclose(np.degrees(change.delta_yaw_rad), 13.0)


def test_a_decided_front_keeps_a_half_turn() -> None:
    change = state_change(_anchor(0.0, 0.0, -np.pi / 2), _anchor(0.0, 0.0, np.radians(103.0)), 0.01)
    assert np.isclose(np.degrees(change.delta_yaw_rad), -167.0)


def test_an_undecided_demo_front_is_undecided_too() -> None:
    demo = replace(_anchor(0.0, 0.0, 0.0), front_decided=False)
    change = state_change(demo, _anchor(0.0, 0.0, np.radians(-120.0)), 0.01)
    assert np.isclose(np.degrees(change.delta_yaw_rad), 60.0)
