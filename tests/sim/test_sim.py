"""Simulation: privileged object state, friction grasps, camera rendering."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.robots.description import load_robot
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import PrivilegedAccessError, Simulation, SimulationUnstableError
from vlbc.runtime.sim.tasks.registry import make_task


@pytest.fixture()
def sim() -> Simulation:
    task = make_task("pouring")
    s = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    yield s
    s.close()


def test_object_pose_outside_a_privileged_block_raises(sim: Simulation) -> None:
    with pytest.raises(PrivilegedAccessError, match="perceive objects through the camera"):
        sim.object_pose("bottle")
    with pytest.raises(PrivilegedAccessError):
        sim.move_bodies(["bottle"], np.zeros(3))


def test_only_declared_roles_may_open_privileged_access(sim: Simulation) -> None:
    with pytest.raises(PrivilegedAccessError), sim.privileged("runtime"):
        pass
    with sim.privileged("evaluator"):
        assert sim.object_pose("mug").shape == (4, 4)


def test_camera_gives_depth_of_the_table_and_objects(sim: Simulation) -> None:
    obs = sim.observe("scene")
    assert obs.depth_m.shape == (480, 640)
    centre = obs.depth_m[240, 320]
    assert 0.8 < centre < 1.5


def test_grounder_finds_objects_by_prompt_words_and_names_unknown_ones(sim: Simulation) -> None:
    task = make_task("pouring")
    grounder = SimGrounder(sim, task.labels, "scene")
    obs = sim.observe("scene")
    bottle = grounder.ground("the water bottle", obs)
    mug = grounder.ground("a red cup", obs)
    assert bottle.sum() > 200 and mug.sum() > 200
    assert not np.any(bottle & mug)
    with pytest.raises(ObjectLostError, match="nothing in the scene matches"):
        grounder.ground("the banana", obs)


def test_a_diverging_simulation_is_a_named_error_not_a_silent_reset() -> None:
    task = make_task("pouring")
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.data.qvel[:] = 1e12  # (nv,) far past anything physical
    with pytest.raises(SimulationUnstableError, match="became unstable") as info:
        sim.step(0.02)
    assert info.value.time_s == pytest.approx(0.02)
    sim.close()
