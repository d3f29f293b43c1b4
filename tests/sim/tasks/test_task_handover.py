"""The handover task: scene, demo/spec compilation, one real episode, the success predicate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.handover import SPOONS, HandoverTask
from vlbc.runtime.sim.tasks.registry import make_task

SPEC = Path(__file__).resolve().parents[3] / "specs" / "handover.yaml"


@pytest.fixture(scope="module")
def handover_tree() -> TreeIR:
    return compile_spec(load_spec(SPEC))


def test_registry_builds_the_handover_task() -> None:
    assert isinstance(make_task("handover"), HandoverTask)


def test_spoon_is_visible_to_the_scene_camera_and_heavy_enough() -> None:
    task = HandoverTask()
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(0.3)
    obs = sim.observe("scene")
    mask = SimGrounder(sim, task.labels, "scene").ground("the spoon", obs)
    sim.close()
    assert mask.sum() > 200
    for shape in SPOONS.values():
        assert shape.head_mass_kg + shape.handle_mass_kg >= 0.05
        assert shape.handle_width_m >= 0.015 and shape.handle_height_m >= 0.015


def test_ood_instances_differ_from_the_demo_spoon_by_a_quarter_or_in_shape() -> None:
    demo = SPOONS["demo"]
    for name, shape in SPOONS.items():
        if name == "demo":
            continue
        ratios = [
            getattr(shape, f) / getattr(demo, f)
            for f in ("head_width_m", "handle_length_m", "handle_width_m", "head_length_m")
        ]
        assert shape.head != demo.head or max(abs(r - 1.0) for r in ratios) >= 0.25, name


def test_demo_compiles_to_the_declared_skills_with_the_handover_grip_order(handover_tree: TreeIR) -> None:
    skills = {s.name: s for s in handover_tree.skills}
    assert list(skills) == [
        "approach_spoon",
        "grasp_spoon",
        "lift_spoon",
        "bring_together",
        "handover",
        "retreat_right",
        "carry_spoon",
        "place_spoon",
        "withdraw_left",
    ]
    assert [s.type for s in handover_tree.skills] == ["SC"] * 3 + ["SI"] * 6
    assert skills["grasp_spoon"].gripper_events == {"right": "close"}
    assert skills["handover"].gripper_events == {"left": "close", "right": "open"}
    assert skills["place_spoon"].gripper_events == {"left": "open"}
    assert skills["lift_spoon"].holds_object
    assert skills["approach_spoon"].pregrasp and skills["approach_spoon"].monitored


def test_vlbiman_hands_the_spoon_over_and_places_it_at_a_new_placement(handover_tree: TreeIR) -> None:
    result = run_episode(handover_tree, EpisodeConfig(perception="oracle", seed=100))
    assert result.success, result.reason
    assert result.tree_status == "SUCCESS"
    assert result.failure is None


def test_success_predicate_rejects_a_spoon_that_was_not_moved() -> None:
    task = HandoverTask()
    placement = task.sample_placement(np.random.default_rng(3), "id")
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(1.0)
    outcome = task.evaluate(sim, placement)
    sim.close()
    assert not outcome.success
    assert outcome.metrics["distance_m"] > 0.2
