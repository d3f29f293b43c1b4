"""Robot descriptions as data: another platform's mounts, rigs and gripper build both models.

The ALOHA-class fixture (tests/robot/fixtures/aloha_pair.yaml) mounts two arms of
another chain facing each other on a named frame, with a top camera and a stereo
pair; a humanoid-class variant hangs the same arms from a torso frame, rolled onto
its sides. For each, MuJoCo's TCP (the compiled MJCF) equals pinocchio's forward
kinematics, and the simulated cameras sit where the description calibrates them.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vlbc.compiler.errors import VlbcError
from vlbc.robots.description import (
    CameraRig,
    RobotDescription,
    RobotDescriptionError,
    load_robot,
    load_robot_file,
)
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.robot import MujocoRobot
from vlbc.runtime.sim.scene import SceneSpec
from vlbc.runtime.sim.tasks.handover import HandoverTask

FIXTURES = Path(__file__).parent / "fixtures"


def aloha() -> RobotDescription:
    return load_robot_file(FIXTURES / "aloha_pair.yaml")


def torso_mounted() -> RobotDescription:
    """The ALOHA arms on a humanoid-class torso: shoulders on a chest frame on a torso frame."""
    data = aloha().model_dump()
    data["name"] = "torso_pair"
    data["frames"] = {
        "torso": {"xyz": (-0.45, 0.0, 0.35), "rpy": (0.0, 0.1, 0.0)},
        "chest": {"parent": "torso", "xyz": (0.0, 0.0, 0.25), "rpy": (0.0, 0.0, 0.05)},
    }
    for arm, sign in (("left", 1.0), ("right", -1.0)):
        data["arms"][arm]["base"] = {
            "parent": "chest",
            "xyz": (0.0, sign * 0.2, 0.0),
            "rpy": (-sign * 1.2, 0.0, 0.0),
        }
    return RobotDescription.model_validate(data)


@pytest.fixture(params=["aloha_pair", "torso_pair"])
def platform(request: pytest.FixtureRequest) -> Iterator[tuple[RobotDescription, Simulation]]:
    desc = aloha() if request.param == "aloha_pair" else torso_mounted()
    sim = Simulation(desc, SceneSpec())
    yield desc, sim
    sim.close()


def _max_fk_gap(desc: RobotDescription, sim: Simulation, seed: int, n: int) -> float:
    """The largest |MuJoCo TCP pose - pinocchio FK| entry over ``n`` random postures per arm."""
    rng = np.random.default_rng(seed)
    gap = 0.0
    for arm in desc.arms:
        kin = ArmKinematics(desc, arm)
        for _ in range(n):
            q = rng.uniform(kin.lower_rad, kin.upper_rad)  # (6,)
            sim.data.qpos[sim._arm_qadr[arm]] = q
            mujoco.mj_forward(sim.model, sim.data)
            gap = max(gap, float(np.abs(sim.tcp_pose(arm) - kin.fk(q)).max()))
    return gap


def test_mujoco_tcp_equals_pinocchio_fk_on_another_platform(
    platform: tuple[RobotDescription, Simulation],
) -> None:
    desc, sim = platform
    assert _max_fk_gap(desc, sim, seed=7, n=5) <= 1e-5


def test_the_arms_stand_where_their_mounts_put_them(platform: tuple[RobotDescription, Simulation]) -> None:
    desc, sim = platform
    for arm in desc.arms:
        base = sim.data.body(f"{arm}/base")
        np.testing.assert_allclose(base.xpos, desc.T_world_base(arm)[:3, 3], atol=1e-5)  # MJCF: 6 digits
        np.testing.assert_allclose(base.xmat.reshape(3, 3), desc.T_world_base(arm)[:3, :3], atol=1e-5)
        np.testing.assert_allclose(ArmKinematics(desc, arm).T_world_base, desc.T_world_base(arm))


def test_simulated_cameras_sit_where_the_rigs_calibrate_them(
    platform: tuple[RobotDescription, Simulation],
) -> None:
    _, sim = platform
    robot = MujocoRobot(sim)
    assert robot.cameras == ("top", "front_left", "front_right")
    for name in robot.cameras:
        calibration = robot.calibration(name)
        cam = sim.data.cam(name)
        np.testing.assert_allclose(cam.xpos, calibration.T_world_cam[:3, 3], atol=1e-5)
        R_cv = cam.xmat.reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])  # MuJoCo's -z view to OpenCV's +z
        np.testing.assert_allclose(R_cv, calibration.T_world_cam[:3, :3], atol=1e-5)
        assert robot.observe(name).depth_m.shape == (calibration.height, calibration.width)
    left, right = (robot.calibration(n).T_world_cam for n in ("front_left", "front_right"))
    baseline = np.linalg.inv(left) @ right  # (4, 4) the right camera in the left one
    np.testing.assert_allclose(baseline[:3, 3], [0.06, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(baseline[:3, :3], np.eye(3), atol=1e-12)


def test_the_gripper_type_sets_the_tcp_and_the_finger_stroke() -> None:
    desc = aloha()
    sim = Simulation(desc, SceneSpec())
    try:
        np.testing.assert_allclose(desc.T_last_tcp[:3, 3], [0.02 + 0.11, 0.0, 0.0], atol=1e-4)
        np.testing.assert_allclose(sim.finger_positions_m("left"), [0.037, 0.037])
        assert sim.model.jnt_range[sim.model.joint("left/finger_a").id][1] == pytest.approx(0.037)
    finally:
        sim.close()


def test_p1_has_one_third_person_stereo_pair_on_world_mounts() -> None:
    p1 = load_robot("p1")
    assert [c.name for c in p1.cameras] == ["scene", "scene_right"] and p1.frames == {}
    assert all(mount.base.parent == "world" for mount in p1.arms.values())
    right, baseline_m = p1.stereo_partner("scene") or (None, 0.0)
    assert right is not None and right.name == "scene_right" and baseline_m == pytest.approx(0.12)
    T_left, T_right = p1.camera("scene").T_world_cam, right.T_world_cam
    np.testing.assert_allclose(T_left[:3, :3], T_right[:3, :3])
    np.testing.assert_allclose(
        T_left[:3, :3].T @ (T_right[:3, 3] - T_left[:3, 3]), [0.12, 0.0, 0.0], atol=1e-12
    )
    assert p1.stereo_partner("scene_right") is None


def project_px(T_world_cam: np.ndarray, K: np.ndarray, p_world_m: tuple[float, float, float]) -> np.ndarray:
    """Pixel (u right, v down) of a world point in a pinhole camera."""
    p_cam = np.linalg.inv(T_world_cam) @ np.array([*p_world_m, 1.0])
    uvw = K @ p_cam[:3]
    return uvw[:2] / uvw[2]


def test_p1_scene_camera_sees_world_plus_y_to_the_right_and_plus_x_downwards() -> None:
    cam = load_robot("p1").camera("scene")
    K, T = cam.intrinsics, cam.T_world_cam
    centre_px = project_px(T, K, (0.02, 0.0, 0.0))  # the rig's look_at point
    np.testing.assert_allclose(centre_px, [cam.width / 2, cam.height / 2], atol=1e-6)
    towards_left_arm = project_px(T, K, (0.02, 0.10, 0.0)) - centre_px  # world +y
    towards_camera = project_px(T, K, (0.12, 0.0, 0.0)) - centre_px  # world +x
    assert towards_left_arm[0] > 30 and abs(towards_left_arm[1]) < 1e-6  # image right
    assert towards_camera[1] > 20 and abs(towards_camera[0]) < 1e-6  # image down
    np.testing.assert_allclose(T[:3, 0], [0.0, 1.0, 0.0], atol=1e-12)  # image x = world +y


def test_p1_rendered_scene_shows_an_object_on_the_right_arm_side_left_of_centre() -> None:
    task = HandoverTask()  # the spoon lies at world y = -0.15, in front of the right arm
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    try:
        sim.step(0.1)
        mask = SimGrounder(sim, task.labels, "scene").ground("the spoon", sim.observe("scene"))
    finally:
        sim.close()
    columns = np.nonzero(mask)[1]
    assert columns.size > 200 and columns.mean() < 320 - 30


def test_a_stereo_pair_that_is_not_rectified_is_refused() -> None:
    rig = load_robot("p1").model_dump()["camera_rigs"][0]
    rig["cameras"][1]["offset"] = {"xyz": [0.12, 0.01, 0.0], "rpy": [0.0, 0.0, 0.0]}
    with pytest.raises(ValueError, match="rectified pair"):
        CameraRig.model_validate(rig)


def _with(update: dict[str, object]) -> dict[str, object]:
    return {**aloha().model_dump(), **update}


@pytest.mark.parametrize(
    ("update", "words"),
    [
        ({"frames": {"torso": {"parent": "pelvis"}}}, ["unknown parent frame 'pelvis'", "world"]),
        (
            {"frames": {"table_frame": {"parent": "a"}, "a": {"parent": "b"}, "b": {"parent": "a"}}},
            ["a <- b <- a"],
        ),
        ({"arms": {"middle": aloha().model_dump()["arms"]["left"]}}, ["middle", "left, right"]),
    ],
)
def test_a_bad_description_names_what_is_wrong(update: dict[str, object], words: list[str]) -> None:
    with pytest.raises(ValueError) as excinfo:
        RobotDescription.model_validate(_with(update))
    assert all(w in str(excinfo.value) for w in words)


def test_description_errors_live_with_the_description_under_the_one_root(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("name: broken\ncamera_rigs: []\n")
    with pytest.raises(RobotDescriptionError) as excinfo:
        load_robot_file(path)
    assert isinstance(excinfo.value, VlbcError) and excinfo.value.name == "broken"
    with pytest.raises(RobotDescriptionError, match="valid choices: top, front_left, front_right"):
        aloha().camera("wrist")


@pytest.mark.parametrize("name", ["p2", "aloha"])  # P1's: tests/sim/test_mjcf.py (within 1e-5)
def test_a_shipped_robots_mujoco_tcp_equals_pinocchio_fk_within_1e_6_m_on_both_arms(name: str) -> None:
    desc = load_robot(name)
    sim = Simulation(desc, SceneSpec())
    gap = _max_fk_gap(desc, sim, seed=100, n=20)  # position (m) and rotation-matrix entries
    sim.close()
    assert gap < 1e-6
