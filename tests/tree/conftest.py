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
from vlbc.runtime.sim.tasks.base import Placement
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.tree.context import RunOptions, RuntimeContext, demo_anchors

ContextFactory = Callable[[RunOptions], RuntimeContext]


P2ContextFactory = Callable[[TreeIR, Placement, RunOptions], RuntimeContext]


def _context(sim: Simulation, tree: TreeIR, options: RunOptions) -> RuntimeContext:
    """An episode context of ``tree`` on ``sim`` (a fresh blackboard, the task's labels)."""
    desc = sim.description
    py_trees.blackboard.Blackboard.clear()
    return RuntimeContext(
        io=RobotIO(MujocoRobot(sim), SimGrounder(sim, make_task(tree.task).labels, "scene"), "scene"),
        tree=tree,
        description=desc,
        kinematics={a: ArmKinematics(desc, a) for a in desc.arms},
        demo_anchors=demo_anchors(tree, load_demo(Path(tree.demo_path))),
        options=options,
    )


@pytest.fixture()
def p2_sims() -> Iterator[list[Simulation]]:
    """The simulations :func:`p2_context` built, in order; closed after the test."""
    sims: list[Simulation] = []
    yield sims
    for sim in sims:
        sim.close()


@pytest.fixture()
def p2_context(p2_sims: list[Simulation]) -> P2ContextFactory:
    """Builds episode contexts of a P2 tree on its task's scene with the objects at a placement
    (oracle perception, settled 0.3 s); their simulations are :func:`p2_sims`'."""
    p2 = load_robot("p2")

    def make(tree: TreeIR, placement: Placement, options: RunOptions) -> RuntimeContext:
        task = make_task(tree.task)
        p2_sims.append(sim := Simulation(p2, task.build_scene(placement)))
        sim.step(0.3)
        return _context(sim, tree, options)

    return make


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
        return _context(sim, pouring_tree, options)

    return make


@pytest.fixture()
def ctx(make_context: ContextFactory) -> RuntimeContext:
    """An episode context of the pouring tree with the default run options."""
    return make_context(RunOptions())
