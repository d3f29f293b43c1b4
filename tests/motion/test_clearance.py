"""Clearance of an arm's links from the other objects: the capsules MuJoCo draws, boxes from
anchors, a round object's grasp turned about its axis until the forearm clears a mug, and the
hand's half turn that keeps a held motion within the wrist roll's limits."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import make_transform, rot_z
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import RobotDescription, load_robot
from vlbc.runtime.motion import branches
from vlbc.runtime.motion.adaptation import vertical_turn
from vlbc.runtime.motion.branches import lines_ahead
from vlbc.runtime.motion.clearance import (
    CLEARANCE_M,
    Obstacle,
    above_table,
    clear_approach,
    closest_contact,
    link_segments,
    obstacle_from_anchor,
    segment_box_distance_m,
    tcp_turn,
    turn_about,
    turn_candidates_rad,
)
from vlbc.runtime.motion.kinematics import ArmKinematics, UnreachablePoseError, ik_path
from vlbc.runtime.motion.mirror import HALF_TURN
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import SceneSpec
from vlbc.runtime.tree.leaves import held_demo_poses

N = 6
# P2's left arm grasping unscrew+pouring's bottle from the +y side as P1's demo does (tool z
# along -y, horizontal; seed 9 of stop 26's Table D): the pre-grasp and the grasp, with the
# mug 13 cm behind the bottle and 25 cm on, under the forearm.
R_SIDE = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
BOTTLE_M = np.array([0.118, -0.166, 0.051])
T_PREGRASP = make_transform(np.array([0.113, -0.138, 0.17]), R_SIDE)
T_GRASP = make_transform(np.array([0.113, -0.158, 0.060]), R_SIDE)
MUG = Obstacle("mug", np.array([0.21, 0.05, 0.0]), np.array([0.30, 0.14, 0.10]))


@pytest.fixture(scope="module")
def p2() -> RobotDescription:
    return load_robot("p2")


@pytest.fixture(scope="module")
def kin(p2: RobotDescription) -> ArmKinematics:
    return ArmKinematics(p2, "left")


@pytest.fixture()
def sim(p2: RobotDescription) -> Iterator[Simulation]:
    sim = Simulation(p2, SceneSpec())
    yield sim
    sim.close()


def test_link_segments_are_the_capsules_mujoco_draws(kin: ArmKinematics, sim: Simulation) -> None:
    q_rad = np.array([0.3, -0.4, -1.6, 0.8, 1.1, -0.5])
    for i, name in enumerate(kin.joint_names):
        sim.data.qpos[sim.model.jnt_qposadr[sim.model.joint(f"left/{name}").id]] = q_rad[i]
    mujoco.mj_forward(sim.model, sim.data)
    for i, (p0, p1, radius_m) in enumerate(link_segments(kin, q_rad)):
        geom = next(
            g
            for g in range(sim.model.ngeom)
            if sim.model.geom_bodyid[g] == sim.model.body(f"left/{kin.joint_names[i]}").id
        )
        centre_m, axis = sim.data.geom_xpos[geom], sim.data.geom_xmat[geom].reshape(3, 3)[:, 2]
        half_m = sim.model.geom_size[geom][1]
        ends = sorted(
            [centre_m - half_m * axis, centre_m + half_m * axis], key=lambda p: float(np.linalg.norm(p - p0))
        )
        np.testing.assert_allclose(ends, [p0, p1], atol=1e-6)
        assert radius_m == pytest.approx(float(sim.model.geom_size[geom][0]))


def test_a_box_stands_on_the_table_around_its_anchor() -> None:
    anchor = ObjectAnchor(np.array([0.2, 0.1, 0.05]), None, np.array([0.08, 0.1, 0.1]), 500)
    box = obstacle_from_anchor("mug", anchor)
    np.testing.assert_allclose(box.lower_m, [0.16, 0.05, 0.0])
    np.testing.assert_allclose(box.upper_m, [0.24, 0.15, 0.10])


def test_segment_distance_is_zero_through_a_box_and_the_gap_beside_it() -> None:
    through = segment_box_distance_m(np.array([0.0, 0.1, 0.05]), np.array([0.5, 0.1, 0.05]), MUG)
    above = segment_box_distance_m(np.array([0.0, 0.1, 0.16]), np.array([0.5, 0.1, 0.16]), MUG)
    assert through == 0.0
    assert above == pytest.approx(0.06)


def test_turns_are_tried_smallest_first_up_to_a_quarter_turn() -> None:
    turns_deg = np.rad2deg(turn_candidates_rad())
    np.testing.assert_allclose(turns_deg[:5], [0, 15, -15, 30, -30])
    assert max(abs(turns_deg)) == pytest.approx(90.0)


def test_the_side_grasp_lays_the_forearm_on_the_mug(kin: ArmKinematics) -> None:
    plan = clear_approach(kin, kin.fk(kin.home_rad), T_PREGRASP, N, kin.home_rad, [T_GRASP], [MUG])
    assert plan.turn_rad == 0.0  # no pivot: no turn may be tried
    assert plan.contact is not None and plan.contact.obstacle == "mug"
    assert plan.contact.distance_m < 0.0


def test_a_round_bottles_grasp_turns_until_the_links_clear_the_mug(kin: ArmKinematics) -> None:
    plan = clear_approach(kin, kin.fk(kin.home_rad), T_PREGRASP, N, kin.home_rad, [T_GRASP], [MUG], BOTTLE_M)
    assert plan.turn_rad != 0.0
    assert plan.contact is not None and plan.contact.distance_m >= CLEARANCE_M
    q_end = plan.path[-1]
    T_reached = kin.fk(q_end)
    np.testing.assert_allclose(T_reached, turn_about(T_PREGRASP, BOTTLE_M, plan.turn_rad), atol=2e-3)
    # the turned pre-grasp keeps its distance from the bottle's axis and its height
    r_demo = np.linalg.norm(T_PREGRASP[:2, 3] - BOTTLE_M[:2])
    assert np.linalg.norm(T_reached[:2, 3] - BOTTLE_M[:2]) == pytest.approx(r_demo, abs=2e-3)
    contact = closest_contact(kin, q_end, [MUG])
    assert contact is not None and contact.distance_m >= CLEARANCE_M


def test_no_obstacles_no_turn(kin: ArmKinematics) -> None:
    plan = clear_approach(kin, kin.fk(kin.home_rad), T_PREGRASP, N, kin.home_rad, [T_GRASP], [], BOTTLE_M)
    assert plan.turn_rad == 0.0 and plan.contact is None


def test_the_turn_in_the_tcp_frame_turns_the_grasp_and_a_vertical_lift_about_the_bottle() -> None:
    turn_rad = 0.5
    T_tcp_turned = np.linalg.inv(T_GRASP) @ vertical_turn(BOTTLE_M, turn_rad) @ T_GRASP
    T_lift = T_GRASP.copy()
    T_lift[2, 3] += 0.09
    for T_world_tcp in (T_GRASP, T_lift):
        np.testing.assert_allclose(
            T_world_tcp @ T_tcp_turned, turn_about(T_world_tcp, BOTTLE_M, turn_rad), atol=1e-12
        )


def test_the_held_motions_are_the_demos_si_poses_while_the_arm_holds_the_object() -> None:
    tree = compile_spec(load_spec(Path(__file__).resolve().parents[2] / "specs" / "unscrew_pouring.yaml"))
    si_holding_bottle = [
        s for s in tree.skills if s.type == "SI" and s.bound_objects.get("left") == "bottle"
    ]  # present_bottle, drop_cap
    expected = sum(len(s.poses["left"]) for s in si_holding_bottle)
    assert len(held_demo_poses(tree, tree.skill("approach_bottle"), "left")) == expected > 0
    # the cap is let go after its first twist: no demo motion holds it before the next approach
    assert held_demo_poses(tree, tree.skill("approach_cap"), "right") == []


def _tool_roll(T_world_tcp: np.ndarray, angle_rad: float) -> np.ndarray:
    """``T_world_tcp`` (4, 4) rolled by ``angle_rad`` about its own approach axis (z)."""
    return T_world_tcp @ make_transform(np.zeros(3), rot_z(angle_rad))


@pytest.fixture(scope="module")
def aloha_right() -> ArmKinematics:
    return ArmKinematics(load_robot("aloha"), "right")


def _aloha_grasp(kin: ArmKinematics) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray]]:
    """ALOHA's right arm over the table: a pre-grasp, the grasp 3 cm below, a lift 5 cm up, and a
    held motion that rolls the tool 1.2 rad about its approach axis (as a pour does), which from
    the grasp's wrist roll (-2.42 rad) runs past its -180 deg limit."""
    T_home = kin.fk(kin.home_rad)
    T_pregrasp = T_home.copy()
    T_pregrasp[:3, 3] += [0.05, 0.0, -0.05]
    T_grasp, T_lift = T_pregrasp.copy(), T_pregrasp.copy()
    T_grasp[2, 3] -= 0.03
    T_lift[2, 3] += 0.02
    held = [_tool_roll(T_lift, -a) for a in np.linspace(0.2, 1.2, 6)]
    return T_pregrasp, T_grasp, T_lift, held


def test_a_held_roll_past_the_wrist_limit_needs_a_flip_from_the_plain_grasp(
    aloha_right: ArmKinematics,
) -> None:
    kin = aloha_right
    T_pregrasp, T_grasp, T_lift, held = _aloha_grasp(kin)
    q_grasp = ik_path(kin, [T_pregrasp, T_grasp, T_lift], kin.home_rad)[-1]
    with pytest.raises(UnreachablePoseError, match="joint flip"):
        ik_path(kin, held, q_grasp)


def test_the_pregrasp_takes_another_branch_from_which_the_held_motion_chains(
    aloha_right: ArmKinematics,
) -> None:
    kin = aloha_right
    T_pregrasp, T_grasp, T_lift, held = _aloha_grasp(kin)
    T_home, ahead = kin.fk(kin.home_rad), [T_grasp, T_lift]
    plan = clear_approach(kin, T_home, T_pregrasp, N, kin.home_rad, ahead, [], None, held)
    assert not plan.half_turn and plan.turn_rad == 0.0 and plan.contact is None
    np.testing.assert_allclose(kin.fk(plan.path[-1]), T_pregrasp, atol=2e-3)
    q_lift = ik_path(kin, lines_ahead(T_pregrasp, ahead, N), plan.path[-1])[-1]
    carried = ik_path(kin, held, q_lift)  # (6, 6): chains from this branch
    assert np.all(np.abs(np.diff(carried, axis=0)) < 0.5)


def test_the_hand_turns_half_a_turn_where_no_branch_keeps_the_held_motion_within_limits(
    aloha_right: ArmKinematics, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(branches, "ik_branches", lambda *args, **kwargs: [])
    kin = aloha_right
    T_pregrasp, T_grasp, T_lift, held = _aloha_grasp(kin)
    T_home, ahead = kin.fk(kin.home_rad), [T_grasp, T_lift]
    plan = clear_approach(kin, T_home, T_pregrasp, N, kin.home_rad, ahead, [], None, held)
    assert plan.half_turn and plan.turn_rad == 0.0 and plan.contact is None
    np.testing.assert_allclose(kin.fk(plan.path[-1]), T_pregrasp @ HALF_TURN, atol=2e-3)
    T_tcp_turned = tcp_turn(T_grasp, None, 0.0, half_turn=True)
    q_lift = ik_path(kin, [T_grasp @ T_tcp_turned, T_lift @ T_tcp_turned], plan.path[-1])[-1]
    carried = ik_path(kin, [T @ T_tcp_turned for T in held], q_lift)  # (6, 6): chains now
    assert np.all(np.abs(np.diff(carried[:, 5])) < 0.5)


def test_a_held_motion_that_chains_keeps_the_plain_grasp(aloha_right: ArmKinematics) -> None:
    kin = aloha_right
    T_pregrasp, T_grasp, T_lift, _ = _aloha_grasp(kin)
    held = [_tool_roll(T_lift, a) for a in np.linspace(0.2, 1.2, 6)]  # towards the wrist's middle
    plan = clear_approach(
        kin, kin.fk(kin.home_rad), T_pregrasp, N, kin.home_rad, [T_grasp, T_lift], [], None, held
    )
    assert not plan.half_turn and plan.turn_rad == 0.0


def test_a_branch_that_lays_the_elbow_on_the_table_is_not_above_it(p2: RobotDescription) -> None:
    right = ArmKinematics(p2, "right")
    q_elbow_down = np.array([-1.95, 1.44, 1.44, -1.04, 1.6, -1.62])  # P2 inserting seed 5's carry, stuck
    assert above_table(right, right.home_rad[None, :])
    assert not above_table(right, np.vstack([right.home_rad, q_elbow_down]))
