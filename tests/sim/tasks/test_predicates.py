"""The shared placing/releasing checks of the success predicates (vlbc.runtime.sim.tasks.predicates)."""

from __future__ import annotations

import numpy as np

from vlbc.compiler.geometry import make_transform, rot_x
from vlbc.robots.description import load_robot
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.handover import HandoverTask
from vlbc.runtime.sim.tasks.predicates import arms_touching, resting_flat


def test_resting_flat_needs_the_object_low_and_level() -> None:
    assert resting_flat(make_transform(np.array([0.1, 0.2, 0.005]), np.eye(3)), 0.01, 10.0)
    assert not resting_flat(make_transform(np.array([0.1, 0.2, 0.03]), np.eye(3)), 0.01, 10.0)
    assert not resting_flat(make_transform(np.zeros(3), rot_x(np.deg2rad(15.0))), 0.01, 10.0)
    assert resting_flat(make_transform(np.zeros(3), rot_x(np.deg2rad(5.0))), 0.01, 10.0)


def test_no_arm_touches_the_spoon_lying_on_the_table_at_the_start() -> None:
    task = HandoverTask()
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(0.3)
    with sim.privileged("evaluator"):
        touching = arms_touching(sim, "spoon")
    sim.close()
    assert touching == ()
