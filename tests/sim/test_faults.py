"""Declared execution faults: ``--fault slip`` makes the carried object slip out once, ``--fault misplace``
shoves a placed one; either is taken again."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.cli import main
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.faults import MisplaceFault, SlipFault, UnknownFaultError, make_fault
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.tree.context import RunOptions
from vlbc.runtime.tree.dropcheck import DROPPED
from vlbc.runtime.tree.placecheck import MISPLACED

SPECS = Path(__file__).resolve().parents[2] / "specs"


@pytest.fixture(scope="module")
def inserting_tree() -> TreeIR:
    return compile_spec(load_spec(SPECS / "inserting.yaml"))


def test_an_unknown_fault_is_refused_naming_the_valid_ones() -> None:
    with pytest.raises(UnknownFaultError, match="unknown fault 'wobble'; valid choices: slip"):
        make_fault("wobble", ["cup"], ["left", "right"], np.random.default_rng(0))


def test_vlbc_run_with_an_unknown_fault_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(SPECS / "inserting.yaml"), "--fault", "wobble"]) == 2
    assert "valid choices: slip" in capsys.readouterr().err


def test_nothing_slips_while_no_object_is_carried() -> None:
    task = make_task("inserting")
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    fault = SlipFault([label.body for label in task.labels], ("left", "right"), np.random.default_rng(100))
    for _ in range(100):
        fault.update(sim)
        sim.step(0.02)
    sim.close()
    assert fault.events == []


def test_the_carried_cup_slips_out_once_and_the_tree_takes_it_again(inserting_tree: TreeIR) -> None:
    result = run_episode(inserting_tree, EpisodeConfig(seed=100, perception="oracle", fault="slip"))

    assert [(f.fault, f.body, f.arm) for f in result.fault_log] == [("slip", "cup", "left")]
    assert DROPPED in [r.cause for r in result.repair_log]
    assert result.success, result.reason
    assert result.summary()["faults"][0]["body"] == "cup"


def test_without_recovery_the_slipped_cup_is_a_named_recovery_failure(inserting_tree: TreeIR) -> None:
    config = EpisodeConfig(seed=100, perception="oracle", fault="slip", options=RunOptions(grasp_retries=0))

    result = run_episode(inserting_tree, config)

    assert not result.success
    assert result.failure_class == "recovery"
    assert result.failure is not None and "the left gripper lost cup" in result.failure


@pytest.fixture(scope="module")
def cutlery_tree() -> TreeIR:
    return compile_spec(load_spec(SPECS / "place_fork_spoon.yaml"))


def test_nothing_is_shoved_while_no_object_was_carried() -> None:
    task = make_task("place_bottle_mug")
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    fault = MisplaceFault(
        [label.body for label in task.labels], ("left", "right"), np.random.default_rng(100)
    )
    for _ in range(50):
        fault.update(sim)
        sim.step(0.02)
    sim.close()
    assert fault.events == []


def test_the_shoved_fork_is_seen_off_its_goal_taken_again_and_placed_again(cutlery_tree: TreeIR) -> None:
    result = run_episode(cutlery_tree, EpisodeConfig(seed=101, perception="oracle", fault="misplace"))

    assert [(f.fault, f.body, f.arm) for f in result.fault_log] == [("misplace", "fork", "right")]
    misplaced = [r for r in result.repair_log if r.cause == MISPLACED]
    assert [r.skill for r in misplaced] == ["place_fork"]
    assert misplaced[0].deviation_m > 0.06  # shoved 10 cm, seen 8 cm from its goal
    assert result.success, result.reason


def test_without_recovery_the_shoved_fork_is_a_named_recovery_failure(cutlery_tree: TreeIR) -> None:
    config = EpisodeConfig(
        seed=101, perception="oracle", fault="misplace", options=RunOptions(grasp_retries=0)
    )

    result = run_episode(cutlery_tree, config)

    assert not result.success
    assert result.failure_class == "recovery"
    assert MISPLACED not in [r.cause for r in result.repair_log]
    assert result.failure is not None and "fork does not rest where place_fork put it" in result.failure
    assert "(no recovery left)" in result.failure
