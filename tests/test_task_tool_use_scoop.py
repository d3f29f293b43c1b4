"""The tool-use scoop task: scene, demo/spec compilation, the success predicate (one episode: xfail)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.episode import EpisodeConfig, run_episode
from vlbc.runtime.robot_description import load_robot
from vlbc.runtime.sim import Simulation
from vlbc.runtime.tasks.registry import make_task
from vlbc.runtime.tasks.tool_use_scoop import N_PARTICLES, SOURCE_BOWLS, ScoopTask, particles_inside

SPEC = Path(__file__).resolve().parents[1] / "specs" / "tool_use_scoop.yaml"


@pytest.fixture(scope="module")
def scoop_tree() -> TreeIR:
    return compile_spec(load_spec(SPEC))


def test_registry_builds_the_scoop_task() -> None:
    assert isinstance(make_task("tool-use-scoop"), ScoopTask)


def test_beads_settle_inside_the_source_bowl() -> None:
    task = ScoopTask()
    placement = task.demo_placement()
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(1.0)
    with sim.privileged("evaluator"):
        points = sim.body_positions(task.particle_names)
        T_source = sim.object_pose("source_bowl")
    sim.close()
    inside = particles_inside(points, T_source, SOURCE_BOWLS["demo"])
    assert int(inside.sum()) == N_PARTICLES


def test_demo_compiles_to_the_declared_skills(scoop_tree: TreeIR) -> None:
    skills = {s.name: s for s in scoop_tree.skills}
    assert list(skills) == [
        "approach_spoon",
        "grasp_spoon",
        "lift_spoon",
        "reach_source",
        "dip",
        "push",
        "tilt_back",
        "scoop_up",
        "carry",
        "dump",
    ]
    assert skills["grasp_spoon"].gripper_events == {"right": "close"}
    assert skills["lift_spoon"].holds_object
    assert not skills["dip"].holds_object  # adapts to the observed source bowl
    assert not skills["dump"].holds_object  # adapts to the observed target bowl


@pytest.mark.slow
@pytest.mark.xfail(reason="the scoop does not yet carry beads into the target bowl", strict=False)
def test_vlbiman_scoops_beads_into_the_target_bowl(scoop_tree: TreeIR) -> None:
    result = run_episode(scoop_tree, EpisodeConfig(seed=0))
    assert result.success, result.reason


def test_success_predicate_rejects_the_untouched_scene() -> None:
    task = ScoopTask()
    placement = task.sample_placement(np.random.default_rng(3), "id")
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(1.0)
    outcome = task.evaluate(sim, placement)
    sim.close()
    assert outcome.success is False
    assert outcome.metrics["particles_in_target"] == 0.0
