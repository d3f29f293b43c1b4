"""IK branches of a pre-grasp pose: the approach ends where the grasp and the lift can follow."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import Array, make_transform
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import load_robot
from vlbc.runtime.motion.branches import approach_for, chains, ik_branches, lines_ahead
from vlbc.runtime.motion.kinematics import ArmKinematics, approach_path
from vlbc.runtime.tree.leaves import skills_ahead

SPECS = Path(__file__).resolve().parents[2] / "specs"
N = 6

# P2's right arm grasping a lying mug's handle 28 cm out on its side, leaning 30 deg (upright's
# mirrored demo, adapted to the mug): the pre-grasp, the grasp and the 9 cm lift.
_R = np.array([[-0.795, 0.396, -0.459], [0.343, 0.918, 0.198], [0.5, 0.0, -0.866]])
_U, _, _Vt = np.linalg.svd(_R)
R_TOOL = _U @ _Vt
T_PREGRASP = make_transform(np.array([0.0609, -0.3259, 0.2893]), R_TOOL)
T_GRASP = make_transform(np.array([-0.0493, -0.2782, 0.1061]), R_TOOL)
T_LIFT = make_transform(np.array([-0.0492, -0.2782, 0.1959]), R_TOOL)


@pytest.fixture(scope="module")
def kin() -> ArmKinematics:
    return ArmKinematics(load_robot("p2"), "right")


def _reaches(kin: ArmKinematics, q_rad: Array, T_goal: Array) -> bool:
    return bool(np.linalg.norm(kin.fk(q_rad)[:3, 3] - T_goal[:3, 3]) < 2e-3)


def test_from_the_natural_branch_the_lift_turns_the_elbow_over(kin: ArmKinematics) -> None:
    q_home = kin.home_rad
    natural = approach_path(kin, kin.fk(q_home), T_PREGRASP, N, q_home)
    assert not chains(kin, natural[-1], lines_ahead(T_PREGRASP, [T_GRASP, T_LIFT], N))
    assert chains(kin, natural[-1], lines_ahead(T_PREGRASP, [T_GRASP], N))  # the grasp alone is fine


def test_the_approach_ends_on_a_branch_from_which_the_grasp_and_the_lift_chain(kin: ArmKinematics) -> None:
    q_home = kin.home_rad
    path = approach_for(kin, kin.fk(q_home), T_PREGRASP, N, q_home, [T_GRASP, T_LIFT])
    assert path.shape == (N, 6) and _reaches(kin, path[-1], T_PREGRASP)
    assert chains(kin, path[-1], lines_ahead(T_PREGRASP, [T_GRASP, T_LIFT], N))
    assert np.all(path >= kin.lower_rad) and np.all(path <= kin.upper_rad)


def test_where_the_lines_ahead_chain_the_approach_is_the_straight_one(kin: ArmKinematics) -> None:
    q_home = kin.home_rad
    natural = approach_path(kin, kin.fk(q_home), T_PREGRASP, N, q_home)
    kept = approach_for(kin, kin.fk(q_home), T_PREGRASP, N, q_home, [T_GRASP])
    np.testing.assert_array_equal(kept, natural)


def test_branches_are_distinct_solutions_nearest_first_and_the_same_each_call(kin: ArmKinematics) -> None:
    q_home = kin.home_rad
    branches = ik_branches(kin, T_PREGRASP, q_home)
    assert len(branches) >= 3 and all(_reaches(kin, q, T_PREGRASP) for q in branches)
    distances = [float(np.abs(q - q_home).max()) for q in branches]
    assert distances == sorted(distances)
    assert all(np.abs(a - b).max() > 0.2 for i, a in enumerate(branches) for b in branches[:i])
    np.testing.assert_array_equal(np.array(branches), np.array(ik_branches(kin, T_PREGRASP, q_home)))


def test_the_skills_ahead_are_the_same_arms_grasp_and_lift_passing_over_the_other_arm() -> None:
    upright = compile_spec(load_spec(SPECS / "upright.yaml"))
    ahead = skills_ahead(upright, upright.skill("approach_mug"), "left")
    assert [s.name for s in ahead] == ["grasp_mug", "lift_mug"]
    towel = compile_spec(load_spec(SPECS / "fold_towel.yaml"))
    ahead = skills_ahead(towel, towel.skill("approach_right"), "right")
    assert [s.name for s in ahead] == ["grasp_right", "lift_right"]  # the left arm's skills passed over
    assert skills_ahead(towel, towel.skill("lift_right"), "right") == []  # the far corner's skills next


def test_a_branch_the_check_refuses_is_passed_over(kin: ArmKinematics) -> None:
    q_home = kin.home_rad
    natural = approach_path(kin, kin.fk(q_home), T_PREGRASP, N, q_home)
    refused = approach_for(
        kin, kin.fk(q_home), T_PREGRASP, N, q_home, [T_GRASP, T_LIFT], keep=lambda path: False
    )
    np.testing.assert_array_equal(refused, natural)  # no branch kept: the natural approach, as before


def test_a_held_motion_that_chains_only_from_another_branch_picks_that_branch(kin: ArmKinematics) -> None:
    q_home = kin.home_rad
    natural = approach_path(kin, kin.fk(q_home), T_PREGRASP, N, q_home)
    # the grasp alone chains from the natural branch, the lift held after it does not
    path = approach_for(kin, kin.fk(q_home), T_PREGRASP, N, q_home, [T_GRASP], then=[T_LIFT])
    assert not np.array_equal(path, natural) and _reaches(kin, path[-1], T_PREGRASP)
    assert chains(kin, path[-1], [*lines_ahead(T_PREGRASP, [T_GRASP], N), T_LIFT])
