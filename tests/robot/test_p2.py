"""Platform P2 (robots/p2.yaml): a torso with two xMate CR7-class arms and a head stereo camera.

One description builds both models: MuJoCo's TCP equals pinocchio's forward kinematics on
both arms. The arms reach, top-down, the table area the P1 tasks use; from their homes they
replay the six shared tasks' P1 demos without a flip; the head camera sees the table centre
past the arms at home.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vlbc.compiler.demo import load_demo
from vlbc.compiler.geometry import make_transform, rot_z
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import RobotDescription, load_robot
from vlbc.runtime.motion.kinematics import ArmKinematics, UnreachablePoseError, ik_path
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import SceneSpec
from vlbc.runtime.sim.tasks.registry import make_task, task_names
from vlbc.specs import __file__ as specs_init

SHARED_TASKS = ("plugpen", "inserting", "unscrew", "pouring", "handover", "unscrew_pouring")
"""The tasks the paper runs on both platforms (their demo files' stems)."""
R_TOP_DOWN = np.diag([1.0, -1.0, -1.0])  # tool z (approach) down


@pytest.fixture(scope="module")
def p2() -> RobotDescription:
    return load_robot("p2")


@pytest.fixture(scope="module")
def kinematics(p2: RobotDescription) -> dict[str, ArmKinematics]:
    return {arm: ArmKinematics(p2, arm) for arm in p2.arms}


@pytest.fixture()
def sim(p2: RobotDescription) -> Iterator[Simulation]:
    sim = Simulation(p2, SceneSpec())
    yield sim
    sim.close()


def test_the_arms_hang_from_the_torso_side_by_side_facing_the_table(p2: RobotDescription) -> None:
    left, right = p2.T_world_base("left"), p2.T_world_base("right")
    np.testing.assert_allclose(left[:3, 3], [-0.62, 0.2, 0.5])
    np.testing.assert_allclose(right[:3, 3], [-0.62, -0.2, 0.5])
    for T_world_base in (left, right):
        np.testing.assert_allclose(T_world_base[:3, 2], [1.0, 0.0, 0.0], atol=1e-9)  # base z to the table


def test_an_arm_reaches_988_mm_from_its_shoulder_joint_to_the_flange(
    kinematics: dict[str, ArmKinematics], p2: RobotDescription
) -> None:
    kin = kinematics["left"]
    T_flange_tcp = make_transform(np.array([0.0, 0.0, p2.gripper.tcp_offset_m]), np.eye(3))
    p_flange_m = (kin.fk(np.zeros(6)) @ np.linalg.inv(T_flange_tcp))[:3, 3]
    p_shoulder_m = kin.frame_pose(np.zeros(6), "joint2_link")[:3, 3]
    assert np.linalg.norm(p_flange_m - p_shoulder_m) == pytest.approx(0.988, abs=1e-3)


def _p1_task_names() -> list[str]:
    """The tasks whose shipped specs run on P1 (a P2 task's placements are P2's own choice)."""
    specs = (load_spec(path).spec for path in Path(specs_init).parent.glob("*.yaml"))
    on_p1 = {spec.task for spec in specs if spec.robot == "p1"}
    return sorted(name for name in task_names() if name in on_p1)


def _p1_task_area_m() -> tuple[tuple[float, float], tuple[float, float]]:
    """The x and y range (m) of every P1 task's trial placements (centres +- jitter)."""
    xs, ys = [], []
    for name in _p1_task_names():
        task = make_task(name)
        for placement in task.trial_centres().values():
            xs += [placement.xy_m[0] - task.jitter_m, placement.xy_m[0] + task.jitter_m]
            ys += [placement.xy_m[1] - task.jitter_m, placement.xy_m[1] + task.jitter_m]
    return (min(xs), max(xs)), (min(ys), max(ys))


def test_every_point_of_the_p1_tasks_table_area_is_reachable_top_down_by_an_arm(
    kinematics: dict[str, ArmKinematics],
) -> None:
    (x_lo, x_hi), (y_lo, y_hi) = _p1_task_area_m()
    assert x_hi - x_lo > 0.3 and y_hi - y_lo > 0.5  # the area is the tasks', not a point
    unreachable = []
    for x in np.linspace(x_lo, x_hi, 5):
        for y in np.linspace(y_lo, y_hi, 6):
            for z in (0.03, 0.15, 0.30):
                for yaw in (0.0, np.pi / 2):
                    T_goal = make_transform(np.array([x, y, z]), rot_z(yaw) @ R_TOP_DOWN)
                    if not any(_reaches(kin, T_goal) for kin in kinematics.values()):
                        unreachable.append((round(x, 2), round(y, 2), z, yaw))
    assert unreachable == []


def _reaches(kin: ArmKinematics, T_goal: np.ndarray) -> bool:
    try:
        kin.ik(T_goal, kin.home_rad)
    except UnreachablePoseError:
        return False
    return True


@pytest.mark.parametrize("task", SHARED_TASKS)
def test_both_arms_follow_a_shared_tasks_p1_demo_from_home_without_a_flip(
    task: str, kinematics: dict[str, ArmKinematics]
) -> None:
    demo = load_demo(Path(specs_init).parent / f"{task}_demo.npz")
    assert demo.robot == "p1"
    for arm, kin in kinematics.items():
        poses = [demo.ee_transform(arm, i) for i in range(0, demo.n_frames, 2)]
        q = ik_path(kin, poses, kin.home_rad)  # raises on an unreachable pose or a flip
        assert np.all(q >= kin.lower_rad) and np.all(q <= kin.upper_rad)


def test_the_head_stereo_pair_keeps_p1s_camera_names(p2: RobotDescription) -> None:
    pair = p2.stereo_partner("scene")
    assert pair is not None
    right, baseline_m = pair
    assert (right.name, baseline_m) == ("scene_right", pytest.approx(0.12))
    T_world_cam = p2.camera("scene").T_world_cam
    assert T_world_cam[2, 3] == pytest.approx(0.95) and T_world_cam[2, 2] < -0.8  # high, looking down


def test_the_head_camera_sees_the_table_and_a_tasks_objects_past_the_arms_at_home(
    p2: RobotDescription,
) -> None:
    task = make_task("pouring")
    sim = Simulation(p2, task.build_scene(task.demo_placement()))
    mujoco.mj_forward(sim.model, sim.data)
    ids = sim.render_body_ids("scene")  # (H, W) root body per pixel
    cam = p2.camera("scene")
    names = {int(b): mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_BODY, int(b)) for b in np.unique(ids)}
    counts = {names[b]: int((ids == b).sum()) for b in names}
    sim.close()
    assert counts["bottle"] > 1000 and counts["mug"] > 1000
    (x_lo, x_hi), (y_lo, y_hi) = _p1_task_area_m()
    corners = np.array([[x, y, 0.0, 1.0] for x in (x_lo, x_hi) for y in (y_lo, y_hi)])
    p_cam = (np.linalg.inv(cam.T_world_cam) @ corners.T)[:3]  # (3, 4)
    uv = (cam.intrinsics @ p_cam)[:2] / p_cam[2]  # (2, 4) pixels
    assert np.all((uv >= 0) & (uv < [[cam.width], [cam.height]]))  # the task area is in view
    u0, v0 = np.floor(uv.min(axis=1)).astype(int)
    u1, v1 = np.ceil(uv.max(axis=1)).astype(int)
    robot_ids = [b for b, name in names.items() if name and name.startswith(("left/", "right/"))]
    assert len(robot_ids) == 2  # both arms are in the image, at its sides
    in_area = np.isin(ids[v0:v1, u0:u1], robot_ids)
    assert in_area.mean() < 0.02  # but they stay out of the view of the task area


def test_the_torso_box_stands_in_mujoco_where_its_frame_puts_it(
    p2: RobotDescription, sim: Simulation
) -> None:
    [torso] = p2.body_boxes
    geom = sim.data.geom(f"body/{torso.name}")
    np.testing.assert_allclose(geom.xpos, [-0.72, 0.0, -0.05], atol=1e-9)
    np.testing.assert_allclose(sim.model.geom(f"body/{torso.name}").size, torso.half_m)
    assert geom.xpos[2] - torso.half_m[2] == pytest.approx(-0.75)  # on the floor


def test_a_body_box_on_an_unknown_frame_is_refused_naming_the_frames(p2: RobotDescription) -> None:
    data = p2.model_dump()
    data["body_boxes"][0]["parent"] = "chest"
    with pytest.raises(ValueError, match="unknown parent frame 'chest' \\(frames: world, torso\\)"):
        RobotDescription.model_validate(data)
