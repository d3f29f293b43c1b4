"""Real episodes of the pouring task: success, honest perception, repairs, the replay baseline."""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.episode import (
    EpisodeConfig,
    EpisodeObserver,
    EpisodeResult,
    EpisodeStart,
    TickReport,
    run_episode,
)
from vlbc.runtime.perception.grounder import Grounder
from vlbc.runtime.robot.protocol import Robot
from vlbc.runtime.sim.physics import PrivilegedAccessError, Simulation, SimulationUnstableError
from vlbc.runtime.sim.tasks.pouring import PouringTask
from vlbc.runtime.tree.context import RunOptions

RUNTIME = Path(__file__).resolve().parents[2] / "runtime"
# Modules that make up the robot's mind: leaves, adaptation, planning, perception.
RUNTIME_MIND = ["tree", "motion", "perception", "robot"]
"""The decision core: it knows the world only through the robot and the grounder."""


def test_vlbiman_pours_most_water_into_the_mug_at_a_new_placement(pouring_tree: TreeIR) -> None:
    result = run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=100))
    assert result.success, result.reason
    assert result.tree_status == "SUCCESS"
    assert result.failure is None


def test_the_result_carries_the_predicates_metrics_of_a_cut_short_episode(
    pouring_tree: TreeIR, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(PouringTask, "time_limit_s", 0.6)  # the tree is cut off before it pours
    monkeypatch.setattr(PouringTask, "settle_s", 0.1)

    result = run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=100))

    assert not result.success and "time limit" in result.reason
    assert result.metrics == {"fraction_in_mug": 0.0}
    assert result.summary()["metrics"] == {"fraction_in_mug": 0.0}


def test_runtime_reads_no_object_state_from_the_simulator(
    pouring_tree: TreeIR, monkeypatch: pytest.MonkeyPatch
) -> None:
    roles: list[str] = []
    original = Simulation.privileged

    @contextmanager
    def evaluator_only(self: Simulation, role: str) -> Iterator[Simulation]:
        roles.append(role)
        if role != "evaluator":
            raise PrivilegedAccessError(f"role '{role}' during a runtime episode")
        with original(self, role) as sim:
            yield sim

    monkeypatch.setattr(Simulation, "privileged", evaluator_only)
    result = run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=101))
    assert result.success, result.reason
    assert set(roles) == {"evaluator"}


@pytest.mark.parametrize("module", RUNTIME_MIND)
def test_runtime_modules_do_not_touch_simulator_state(module: str) -> None:
    paths = sorted((RUNTIME / module).glob("*.py")) if (RUNTIME / module).is_dir() else [RUNTIME / module]
    for path in paths:
        text = path.read_text()
        assert not re.search(
            r"\.(qpos|qvel|xpos|xquat|xmat)\b|object_pose|body_positions|import mujoco", text
        ), path


def test_one_interference_moves_each_object_once_and_the_repaired_pour_succeeds(pouring_tree: TreeIR) -> None:
    result = run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=103, interference=1))
    assert sorted(e.body for e in result.interference_log) == ["bottle", "mug"]
    assert result.strikes_skipped == ()
    offsets_m = [np.linalg.norm(e.offset_m) for e in result.interference_log]
    assert all(0.04 <= d <= 0.08 for d in offsets_m)
    assert result.repairs >= 1
    assert result.repair_log[0].skill == "approach_bottle"
    assert result.repair_log[0].deviation_m > 0.03
    assert result.success, result.reason


def test_open_loop_replay_fails_on_a_new_placement(pouring_tree: TreeIR) -> None:
    result = run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=100, method="replay"))
    assert not result.success


def test_same_seed_gives_the_same_episode(pouring_tree: TreeIR) -> None:
    a = run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=105))
    b = run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=105))
    assert (a.success, a.reason, a.sim_time_s) == (b.success, b.reason, b.sim_time_s)


class _CutOffError(Exception):
    """Raised by a test observer to cut an episode off."""


class _Watcher(EpisodeObserver):
    """Notes every call it gets and cuts the episode off at its third tick."""

    def __init__(self) -> None:
        self.calls: list[str] = []
        self.robots: list[object] = []

    def wrap_grounder(self, grounder: Grounder, tree_ir: TreeIR) -> Grounder:
        self.calls.append("wrap_grounder")
        return grounder

    def begin(self, start: EpisodeStart) -> None:
        self.calls.append(f"begin {start.camera.name} {start.camera.width}x{start.camera.height}")

    def on_sample(self, robot: Robot) -> None:
        self.calls.append("sample")
        self.robots.append(robot)

    def after_tick(self, tick: TickReport) -> None:
        self.calls.append("tick")
        if self.calls.count("tick") == 3:
            raise _CutOffError

    def finish(self, result: EpisodeResult) -> None:
        self.calls.append("finish")

    def close(self) -> None:
        self.calls.append("close")


def test_observers_are_called_in_order_see_only_the_robot_and_are_closed_when_cut_off(
    pouring_tree: TreeIR,
) -> None:
    watchers = [_Watcher(), _Watcher()]
    with pytest.raises(_CutOffError):
        run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=100), observers=watchers)
    first, second = watchers
    assert first.calls == ["wrap_grounder", "begin scene 640x480", *["sample", "tick"] * 3, "close"]
    assert second.calls == [*first.calls[:-2], "close"]  # the first observer cut the third tick short
    robot = first.robots[0]
    assert not isinstance(robot, Simulation)
    assert not any(hasattr(robot, name) for name in ("object_pose", "body_positions", "privileged", "model"))


def test_pouring_succeeds_under_realistic_perception_and_records_mask_errors(
    pouring_tree: TreeIR,
) -> None:
    result = run_episode(pouring_tree, EpisodeConfig(seed=101, perception="realistic"))
    assert result.success, result.reason
    assert set(result.mask_errors) <= {"partial", "missed", "merged", "false_positive"}
    assert result.summary()["mask_errors"] == dict(result.mask_errors)


def test_without_repair_the_moved_object_is_struck_but_no_subtree_is_rebuilt(pouring_tree: TreeIR) -> None:
    config = EpisodeConfig(perception="oracle", seed=103, interference=1, options=RunOptions(repair=False))
    result = run_episode(pouring_tree, config)
    assert result.strikes == 2
    assert result.repairs == 0


def test_an_episode_whose_physics_diverges_ends_as_a_named_failure(
    pouring_tree: TreeIR, monkeypatch: pytest.MonkeyPatch
) -> None:
    step = Simulation.step

    def diverge_at_2_s(self: Simulation, duration_s: float) -> None:
        step(self, duration_s)
        if self.time_s > 2.0:
            raise SimulationUnstableError(self.time_s, 7)

    monkeypatch.setattr(Simulation, "step", diverge_at_2_s)
    result = run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=100))
    assert not result.success
    assert result.failure_class == "simulation/instability"
    assert "became unstable" in result.reason and result.sim_time_s == pytest.approx(2.0, abs=0.05)
