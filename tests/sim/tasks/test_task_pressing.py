"""The pressing task: its articulated pump bottle, its spec and demo, and one real episode."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import Placement
from vlbc.runtime.sim.tasks.pressing import CUPS, PRESS_THRESHOLD_M, PUMPS, PressingTask
from vlbc.runtime.sim.tasks.registry import make_task

SPEC = Path(__file__).resolve().parents[3] / "specs" / "pressing.yaml"


@pytest.fixture(scope="module")
def task() -> PressingTask:
    made = make_task("pressing")
    assert isinstance(made, PressingTask)
    return made


@pytest.fixture(scope="module")
def tree() -> TreeIR:
    return compile_spec(load_spec(SPEC))


def _head_travel_m(sim: Simulation) -> float:
    return -float(sim.data.joint("pump/head").qpos[0])


def _with_variants(task: PressingTask, pump: str, cup: str) -> Placement:
    demo = task.demo_placement()
    return {"pump": replace(demo["pump"], variant=pump), "cup": replace(demo["cup"], variant=cup)}


@pytest.mark.parametrize(
    ("pump", "cup"), [("demo", "demo"), ("wide", "wide"), ("slim", "tall"), ("square", "short")]
)
def test_scene_builds_with_the_bottle_standing_and_the_head_up(
    task: PressingTask, pump: str, cup: str
) -> None:
    placement = _with_variants(task, pump, cup)
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(0.5)
    with sim.privileged("evaluator"):
        T_pump = sim.object_pose("pump")
    assert T_pump[2, 2] > np.cos(np.deg2rad(2.0))  # upright
    assert np.linalg.norm(T_pump[:2, 3] - placement["pump"].xy_m) < 0.002
    assert abs(_head_travel_m(sim)) < 0.002
    outcome = task.evaluate(sim, placement)
    assert not outcome.success  # nothing pressed, no cup under the nozzle
    sim.close()


def test_head_presses_past_the_threshold_under_10_newtons_and_springs_back_when_released(
    task: PressingTask,
) -> None:
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(0.3)
    head = sim.model.body("pump/head").id
    sim.data.xfrc_applied[head] = [0.0, 0.0, -10.0, 0.0, 0.0, 0.0]
    sim.step(1.0)
    assert _head_travel_m(sim) > PRESS_THRESHOLD_M
    sim.data.xfrc_applied[head] = 0.0
    sim.step(1.0)
    assert abs(_head_travel_m(sim)) < 0.002
    sim.close()


def test_novel_instances_differ_by_at_least_a_quarter_or_in_shape() -> None:
    demo_pump, demo_cup = PUMPS["demo"], CUPS["demo"]
    for shape in (s for k, s in PUMPS.items() if k != "demo"):
        change = max(abs(shape.height_scale - 1.0), abs(shape.radius_m / demo_pump.radius_m - 1.0))
        assert change >= 0.25 or shape.square != demo_pump.square
    for cup in (s for k, s in CUPS.items() if k != "demo"):
        change = max(abs(cup.height_m / demo_cup.height_m - 1.0), abs(cup.radius_m / demo_cup.radius_m - 1.0))
        assert change >= 0.25
    assert len(PUMPS) >= 4 and len(CUPS) >= 4


def test_demo_compiles_to_cup_and_cap_grasps_then_a_two_arm_press(tree: TreeIR) -> None:
    skills = {s.name: s for s in tree.skills}
    assert list(skills) == [
        "approach_cup",
        "approach_head",
        "grasp_cup",
        "grasp_head",
        "lift_cup",
        "place_cup_under_nozzle",
        "press",
    ]
    assert all(s.type == "SC" for s in tree.skills)
    assert skills["grasp_cup"].gripper_events == {"left": "close"}
    assert skills["grasp_head"].gripper_events == {"right": "close"}
    assert skills["approach_cup"].pregrasp and skills["approach_head"].pregrasp
    place = skills["place_cup_under_nozzle"]
    assert place.object == "pump" and place.bound_objects == {"left": "cup"} and not place.holds_object
    press = skills["press"]
    assert press.arms == ("left", "right") and press.holds_object
    assert press.bound_objects == {"left": "cup", "right": "pump"}
    assert [child.kind for child in tree.root.children] == ["parallel", "sequence"]  # the press waits


def test_one_id_episode_presses_the_pump_with_the_cup_under_the_nozzle(tree: TreeIR) -> None:
    result = run_episode(tree, EpisodeConfig(perception="oracle", seed=100, setting="id"))
    assert result.success, result.reason
    assert result.failure is None


@pytest.mark.parametrize(("seed", "pump"), [(104, "short"), (105, "tall")])
def test_vlbiman_presses_a_pump_of_novel_height(tree: TreeIR, seed: int, pump: str) -> None:
    drawn = PressingTask().sample_placement(np.random.default_rng(seed), "ood")
    assert drawn["pump"].variant == pump  # its head and nozzle 4 cm lower / higher than the demo's
    result = run_episode(tree, EpisodeConfig(perception="oracle", seed=seed, setting="ood"))
    assert result.success, result.reason
