"""The generated MuJoCo model: one source of truth with the kinematics, no attachments."""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

from vlbc.robots.description import RobotDescription, load_robot
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.sim.mjcf import build_mjcf
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.declaration import DeclaredTask
from vlbc.runtime.sim.tasks.registry import make_task, task_names


def test_scene_has_no_weld_or_connect_constraints() -> None:
    task = make_task("pouring")
    xml = build_mjcf(load_robot("p1"), task.build_scene(task.demo_placement()))
    assert not re.search(r"<(weld|connect)\b", xml)
    model = mujoco.MjModel.from_xml_string(xml)
    assert model.neq == 0


def _root_name(model: mujoco.MjModel, body_id: int) -> str:
    return str(model.body(int(model.body_rootid[body_id])).name)


@pytest.mark.parametrize("name", task_names())
def test_welds_only_join_two_parts_of_one_prop_and_never_a_gripper(name: str) -> None:
    """A weld/connect may join two parts of one prop (a thread's nut and its cap), never a robot body."""
    task = make_task(name)
    if not isinstance(task, DeclaredTask):
        pytest.skip("not a declared task")
    model = mujoco.MjModel.from_xml_string(
        build_mjcf(load_robot("p1"), task.build_scene(task.demo_placement()))
    )
    parts = {p.name: {p.name, *p.carries} for p in task.declaration.props}
    for eq in range(model.neq):
        if model.eq_type[eq] not in (mujoco.mjtEq.mjEQ_WELD, mujoco.mjtEq.mjEQ_CONNECT):
            continue
        roots = {_root_name(model, int(model.eq_obj1id[eq])), _root_name(model, int(model.eq_obj2id[eq]))}
        assert "world" not in roots and not any(r.startswith(("left/", "right/")) for r in roots)
        assert any(roots <= group for group in parts.values()), (model.equality(eq).name, roots)


def test_pinocchio_fk_matches_the_simulator_tcp_for_random_postures() -> None:
    desc = load_robot("p1")
    task = make_task("pouring")
    sim = Simulation(desc, task.build_scene(task.demo_placement()))
    rng = np.random.default_rng(3)
    for arm in ("left", "right"):
        kin = ArmKinematics(desc, arm)
        for _ in range(5):
            q = rng.uniform(-2.0, 2.0, 6)
            sim.data.qpos[sim._arm_qadr[arm]] = q
            mujoco.mj_forward(sim.model, sim.data)
            np.testing.assert_allclose(sim.tcp_pose(arm), kin.fk(q), atol=1e-5)
    sim.close()


def test_pouring_scene_holds_fifty_water_particles_inside_the_bottle() -> None:
    task = make_task("pouring")
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(1.0)
    with sim.privileged("evaluator"):
        bottle = sim.object_pose("bottle")[:3, 3]
        water = sim.body_positions(task.particle_names)  # (50, 3)
    assert len(water) == 50
    assert np.all(np.linalg.norm(water[:, :2] - bottle[:2], axis=1) < 0.03)
    assert np.all((water[:, 2] > 0.0) & (water[:, 2] < 0.15))
    sim.close()


def test_a_flange_on_its_joint_builds_a_model_whose_fk_matches_pinocchio() -> None:
    data = load_robot("aloha").model_dump()
    data["arm_model"]["flange"]["xyz"] = (0.0, 0.0, 0.0)  # a zero-length last link
    desc = RobotDescription.model_validate(data)
    task = make_task("pouring")
    sim = Simulation(desc, task.build_scene(task.demo_placement()))
    q = np.array([0.1, -0.5, 0.4, 0.2, 0.3, -0.2])
    sim.data.qpos[sim._arm_qadr["left"]] = q
    mujoco.mj_forward(sim.model, sim.data)
    np.testing.assert_allclose(sim.tcp_pose("left"), ArmKinematics(desc, "left").fk(q), atol=1e-5)
    sim.close()
