"""Platform ALOHA-class (robots/aloha.yaml): two vx300s-class arms facing each other over the table.

One description builds both models: MuJoCo's TCP equals pinocchio's forward kinematics on
both arms, and the chain is the vx300s URDF's (the pinch point at q = 0, the joint limits).
From their homes both arms follow five of the six shared tasks' P1 demos without a flip;
pouring's needs the right wrist past the URDF's +-pi wrist_rotate limit and fails with the
named planning error. The camera sees the objects past the arms at
home, and a P1 handover runs on the platform from its P1 demo.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.demo import load_demo
from vlbc.compiler.geometry import make_transform
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import RobotDescription, load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.motion.kinematics import ArmKinematics, UnreachablePoseError, ik_path
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import SceneSpec
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.specs import __file__ as specs_init

SPECS = Path(specs_init).parent
SHARED_TASKS = ("plugpen", "inserting", "unscrew", "pouring", "handover", "unscrew_pouring")
"""The tasks the paper runs on both of its platforms (their demo files' stems)."""
TRANSFERRING_TASKS = ("plugpen", "inserting", "unscrew", "handover", "unscrew_pouring")
"""The shared P1 tasks whose demos the ALOHA-class arms follow."""
VX300S_LIMITS_RAD = {  # the vx300s URDF's joint limits
    "waist": (-3.14158, 3.14158),
    "shoulder": (-1.85005, 1.25664),
    "elbow": (-1.76278, 1.6057),
    "forearm_roll": (-3.14158, 3.14158),
    "wrist_angle": (-1.8675, 2.23402),
    "wrist_rotate": (-3.14158, 3.14158),
}


@pytest.fixture(scope="module")
def aloha() -> RobotDescription:
    return load_robot("aloha")


@pytest.fixture(scope="module")
def kinematics(aloha: RobotDescription) -> dict[str, ArmKinematics]:
    return {arm: ArmKinematics(aloha, arm) for arm in aloha.arms}


@pytest.fixture()
def sim(aloha: RobotDescription) -> Iterator[Simulation]:
    sim = Simulation(aloha, SceneSpec())
    yield sim
    sim.close()


def test_at_zero_the_tcp_is_the_vx300s_pinch_point_with_the_tool_along_the_forearm(
    aloha: RobotDescription, kinematics: dict[str, ArmKinematics]
) -> None:
    for arm, kin in kinematics.items():
        T_base_tcp = np.linalg.inv(aloha.T_world_base(arm)) @ kin.fk(np.zeros(6))
        # shoulder 0.12705 m up; elbow 0.05955 forward, 0.3 up; then 0.3 + 0.069744 + 0.1 m forward
        np.testing.assert_allclose(T_base_tcp[:3, 3], [0.529294, 0.0, 0.42705], atol=1e-9)
        np.testing.assert_allclose(T_base_tcp[:3, 2], [1.0, 0.0, 0.0], atol=1e-9)  # approach: base x


def test_the_joint_limits_are_the_vx300s_urdfs(aloha: RobotDescription) -> None:
    assert {j.name: j.limit_rad for j in aloha.arm_model.joints} == VX300S_LIMITS_RAD


def test_the_arms_face_each_other_0_938_m_apart_across_the_table(aloha: RobotDescription) -> None:
    left, right = aloha.T_world_base("left"), aloha.T_world_base("right")
    np.testing.assert_allclose(left[:3, 3], [-0.15, 0.469, 0.0])
    np.testing.assert_allclose(right[:3, 3], [-0.15, -0.469, 0.0])
    assert np.linalg.norm(left[:3, 3] - right[:3, 3]) == pytest.approx(0.938)
    np.testing.assert_allclose(left[:3, 0], [0.0, -1.0, 0.0], atol=1e-9)  # base x at the other arm
    np.testing.assert_allclose(right[:3, 0], [0.0, 1.0, 0.0], atol=1e-9)


def test_the_homes_hold_p1s_home_tcp_positions(
    kinematics: dict[str, ArmKinematics],
) -> None:
    p1 = load_robot("p1")
    for arm, kin in kinematics.items():
        p1_kin = ArmKinematics(p1, arm)
        T_p1_home, T_home = p1_kin.fk(p1_kin.home_rad), kin.fk(kin.home_rad)
        np.testing.assert_allclose(T_home[:3, 3], T_p1_home[:3, 3], atol=2e-3)
        np.testing.assert_allclose(T_home[:3, :3], T_p1_home[:3, :3], atol=5e-3)


@pytest.mark.parametrize("task", TRANSFERRING_TASKS)
def test_both_arms_follow_a_transferring_tasks_p1_demo_from_home_without_a_flip(
    task: str, kinematics: dict[str, ArmKinematics]
) -> None:
    demo = load_demo(SPECS / f"{task}_demo.npz")
    assert demo.robot == "p1"
    for arm, kin in kinematics.items():
        poses = [demo.ee_transform(arm, i) for i in range(0, demo.n_frames, 2)]
        q = ik_path(kin, poses, kin.home_rad)  # raises on an unreachable pose or a flip
        assert np.all(q >= kin.lower_rad) and np.all(q <= kin.upper_rad)


@pytest.mark.parametrize("task", TRANSFERRING_TASKS)
def test_each_arms_first_pick_is_reachable_at_the_corners_of_its_objects_trial_square(
    task: str, kinematics: dict[str, ArmKinematics]
) -> None:
    demo = load_demo(SPECS / f"{task}_demo.npz")
    spec_task = make_task(load_spec(SPECS / f"{task}.yaml").spec.task)  # unscrew_pouring: unscrew+pouring
    demo_xy = {name: np.array(p.xy_m) for name, p in spec_task.demo_placement().items()}
    centre_xy = {name: np.array(p.xy_m) for name, p in spec_task.trial_centres().items()}
    unreachable = []
    for arm, kin in kinematics.items():
        closed = np.flatnonzero(demo.gripper_closed[arm])  # the frames the gripper is closed
        if closed.size == 0:
            continue
        T_pick = demo.ee_transform(arm, int(closed[0]))  # where it first closes: the pick
        obj = min(demo_xy, key=lambda name: float(np.linalg.norm(demo_xy[name] - T_pick[:2, 3])))
        j = spec_task.jitter_m
        for dx, dy in ((j, 0.0), (-j, 0.0), (0.0, j), (0.0, -j)):
            p_goal_m = T_pick[:3, 3] + [*(centre_xy[obj] - demo_xy[obj] + [dx, dy]), 0.0]
            try:
                kin.ik(make_transform(p_goal_m, T_pick[:3, :3]), kin.home_rad)
            except UnreachablePoseError:
                unreachable.append((arm, obj, dx, dy))
    assert unreachable == []


def test_pourings_demo_needs_the_right_wrist_past_its_limit_and_fails_by_name(
    kinematics: dict[str, ArmKinematics],
) -> None:
    demo = load_demo(SPECS / "pouring_demo.npz")
    kin = kinematics["right"]
    poses = [demo.ee_transform("right", i) for i in range(0, demo.n_frames, 2)]
    with pytest.raises(UnreachablePoseError, match=r"right arm .*wrist_rotate would jump"):
        ik_path(kin, poses, kin.home_rad)


def test_the_stereo_pair_keeps_p1s_camera_names_and_pose(aloha: RobotDescription) -> None:
    pair = aloha.stereo_partner("scene")
    assert pair is not None
    right, baseline_m = pair
    assert (right.name, baseline_m) == ("scene_right", pytest.approx(0.12))
    T_p1_cam = load_robot("p1").camera("scene").T_world_cam
    np.testing.assert_allclose(aloha.camera("scene").T_world_cam, T_p1_cam)


@pytest.mark.parametrize("task", SHARED_TASKS)
def test_the_camera_sees_each_tasks_objects_past_the_arms_at_home(task: str, aloha: RobotDescription) -> None:
    spec_task = make_task(load_spec(SPECS / f"{task}.yaml").spec.task)
    sim = Simulation(aloha, spec_task.build_scene(spec_task.demo_placement()))
    mujoco.mj_forward(sim.model, sim.data)
    ids = sim.render_body_ids("scene")  # (H, W) root body per pixel
    names = {int(b): mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_BODY, int(b)) for b in np.unique(ids)}
    sim.close()
    robot_ids = [b for b, name in names.items() if name and name.startswith(("left/", "right/"))]
    assert len(robot_ids) == 2  # both arms are in the image
    for obj in spec_task.demo_placement():
        [obj_id] = [b for b, name in names.items() if name == obj]
        vs, us = np.nonzero(ids == obj_id)
        assert vs.size > 100, obj  # a pen cap: about 200 pixels
        # the pixels around the object show no arm
        around = ids[max(vs.min() - 10, 0) : vs.max() + 10, max(us.min() - 10, 0) : us.max() + 10]
        assert not np.isin(around, robot_ids).any(), obj


def test_a_p1_handover_runs_on_aloha_from_its_p1_demo() -> None:
    tree = compile_spec(load_spec(SPECS / "handover.yaml"))
    assert tree.robot == "p1"
    result = run_episode(tree, EpisodeConfig(seed=100, robot="aloha"))
    assert result.success, result.reason
