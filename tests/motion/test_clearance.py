"""Clearance of an arm's links from the other objects: the capsules MuJoCo draws, boxes from
anchors, and a round object's grasp turned about its axis until the forearm clears a mug."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import make_transform
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import RobotDescription, load_robot
from vlbc.runtime.motion.adaptation import vertical_turn
from vlbc.runtime.motion.clearance import (
    CLEARANCE_M,
    Obstacle,
    clear_approach,
    closest_contact,
    link_segments,
    obstacle_from_anchor,
    segment_box_distance_m,
    turn_about,
    turn_candidates_rad,
)
from vlbc.runtime.motion.kinematics import ArmKinematics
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
