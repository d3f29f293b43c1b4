"""The teacher's step library: grasp frames are rotations of the declared geometry, sequences in order."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.compiler.geometry import make_transform
from vlbc.runtime.sim.tasks import demo_steps as steps


def _is_rotation(R: np.ndarray) -> bool:
    return bool(np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0))


@pytest.mark.parametrize("lean_deg", [-120.0, -30.0, 0.0, 45.0, 170.0])
def test_a_leaning_grasp_approaches_down_towards_the_lean_with_horizontal_fingers(lean_deg: float) -> None:
    lean = np.array([np.cos(np.deg2rad(lean_deg)), np.sin(np.deg2rad(lean_deg))])
    R = steps.leaning_grasp_rotation(lean, np.deg2rad(35.0))
    assert _is_rotation(R)
    approach, fingers = R[:, 2], R[:, 1]
    assert np.degrees(np.arccos(-approach[2])) == pytest.approx(35.0)  # 35 deg from straight down
    assert approach[:2] @ lean > 0  # leaning towards lean_xy
    assert fingers[2] == 0.0 and fingers[0] >= 0.0  # across the object, the home wrist branch
    assert fingers[:2] @ lean == pytest.approx(0.0)


def test_side_and_top_down_grasps_are_rotations_along_their_approach() -> None:
    R_side = steps.side_grasp_rotation(np.array([0.0, 2.0, 0.0]))
    assert _is_rotation(R_side) and R_side[:, 2] == pytest.approx([0.0, 1.0, 0.0])
    R_top = steps.top_down_rotation(np.deg2rad(30.0))
    assert _is_rotation(R_top) and R_top[:, 2] == pytest.approx([0.0, 0.0, -1.0])
    assert np.arctan2(R_top[1, 1], R_top[0, 1]) == pytest.approx(np.deg2rad(30.0))


def test_backed_off_moves_back_along_the_approach_and_the_axis_is_horizontal() -> None:
    R = steps.top_down_rotation(0.0)
    T = steps.backed_off(np.array([0.1, 0.2, 0.05]), R, 0.08)
    assert T[:3, 3] == pytest.approx([0.1, 0.2, 0.13]) and np.array_equal(T[:3, :3], R)
    T_obj = make_transform(np.zeros(3), np.array([[0.6, -0.8, 0.0], [0.8, 0.6, 0.0], [0.0, 0.0, 1.0]]))
    assert steps.horizontal_axis(T_obj) == pytest.approx([0.6, 0.8])


def test_sequences_rest_between_moves_and_grip_the_grasping_arms() -> None:
    pose = np.eye(4)
    seq = steps.approach_and_grasp({"left": pose, "right": pose}, {"right": pose}, 2.0, 1.2)
    assert [type(s).__name__ for s in seq] == ["Hold", "MoveTo", "Hold", "MoveTo", "Hold", "Grip"]
    assert seq[1].duration_s == 2.0 and seq[3].duration_s == 1.2  # type: ignore[union-attr]
    assert seq[-1] == steps.Grip({"right": True}, 0.8)
    moved = steps.move_and_hold({"left": pose}, 1.4, 0.3)
    assert moved == [steps.MoveTo({"left": pose}, 1.4), steps.Hold(0.3)]
    released = steps.release_and_retreat({"left": pose})
    assert [type(s).__name__ for s in released] == ["Grip", "MoveTo", "Hold"]
    assert released[0] == steps.Grip({"left": False}, 0.8)
