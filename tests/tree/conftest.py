"""The pouring demo scene and episode contexts on it, shared by the leaf and decorator tests."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import py_trees
import pytest

from vlbc.compiler.demo import load_demo
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.robot.io import RobotIO
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.robot import MujocoRobot
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.tree.context import RunOptions, RuntimeContext, demo_anchors

ContextFactory = Callable[[RunOptions], RuntimeContext]


@pytest.fixture()
def sim() -> Iterator[Simulation]:
    """The pouring task's demo scene on P1 (oracle perception)."""
    task = make_task("pouring")
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    yield sim
    sim.close()


@pytest.fixture()
def make_context(pouring_tree: TreeIR, sim: Simulation) -> ContextFactory:
    """Builds an episode context of the pouring tree on ``sim`` with the given run options."""

    def make(options: RunOptions) -> RuntimeContext:
        desc = sim.description
        py_trees.blackboard.Blackboard.clear()
        return RuntimeContext(
            io=RobotIO(MujocoRobot(sim), SimGrounder(sim, make_task("pouring").labels, "scene"), "scene"),
            tree=pouring_tree,
            description=desc,
            kinematics={a: ArmKinematics(desc, a) for a in desc.arms},
            demo_anchors=demo_anchors(pouring_tree, load_demo(Path(pouring_tree.demo_path))),
            options=options,
        )

    return make


@pytest.fixture()
def ctx(make_context: ContextFactory) -> RuntimeContext:
    """An episode context of the pouring tree with the default run options."""
    return make_context(RunOptions())
