"""The interference injector: each object disturbed K times, spread out, onto free table spots."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.episode import EpisodeConfig, EpisodeResult, run_episode
from vlbc.runtime.sim.interference import MIN_GAP_S, NoInterferenceError, Workspace
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.registry import make_task, task_names

SPECS = Path(__file__).resolve().parents[2] / "specs"


@pytest.mark.parametrize("name", sorted(task_names()))
def test_every_task_declares_how_each_of_its_objects_may_be_disturbed(name: str) -> None:
    task = make_task(name)
    disturbed = {s.body for s in task.interference}
    carried = {body for s in task.interference for body in s.carried}  # e.g. a cap on its bottle
    labelled = {label.body for label in task.labels}
    assert disturbed <= labelled
    assert labelled <= disturbed | carried, f"never disturbed: {labelled - disturbed - carried}"


def test_the_workspace_keeps_a_footprint_on_the_table_and_its_origin_inside_its_trial_region() -> None:
    space = Workspace.around(ObjectPlacement((0.06, 0.3), 0.0), jitter_m=0.08)
    footprint_xy = np.array([[-0.04, -0.02], [0.04, -0.02], [0.04, 0.02], [-0.04, 0.02]])  # (4, 2)
    assert space.contains(np.array([0.1, 0.3]), footprint_xy + np.array([0.1, 0.3]))
    assert space.contains(np.array([0.1, 0.37]), footprint_xy + np.array([0.1, 0.40]))  # 3 cm from the edge
    assert not space.contains(np.array([0.1, 0.37]), footprint_xy + np.array([0.1, 0.42]))  # off the table
    assert not space.contains(np.array([-0.03, 0.3]), footprint_xy + np.array([-0.03, 0.3]))  # 9 cm out


def test_asking_interference_of_a_task_without_disturbances_is_a_named_error(
    pouring_tree: TreeIR, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(type(make_task("pouring")), "interference", property(lambda self: ()))
    with pytest.raises(NoInterferenceError, match="pouring declares no disturbances") as info:
        run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=104, interference=1))
    assert "handover" in info.value.choices


@pytest.fixture(scope="module")
def twice(pouring_tree: TreeIR) -> EpisodeResult:
    return run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=104, interference=2))


def test_k_interferences_plan_k_strikes_per_object_and_account_for_each(twice: EpisodeResult) -> None:
    bodies = [e.body for e in (*twice.interference_log, *twice.strikes_skipped)]
    assert sorted(bodies) == ["bottle", "bottle", "mug", "mug"]
    assert all(e.skipped for e in twice.strikes_skipped)


def test_strikes_on_one_object_are_spread_out_and_move_it_4_to_8_cm(twice: EpisodeResult) -> None:
    for body in ("bottle", "mug"):
        times_s = [e.time_s for e in twice.interference_log if e.body == body]
        assert all(b - a >= MIN_GAP_S - 1e-9 for a, b in itertools.pairwise(times_s))
    assert all(0.04 <= np.linalg.norm(e.offset_m) <= 0.08 for e in twice.interference_log)
    assert all(e.offset_m[2] == 0.0 for e in twice.interference_log)
    assert max(e.time_s for e in twice.interference_log) > 0.8  # not all bunched at the start


def test_without_interference_nothing_is_struck(pouring_tree: TreeIR) -> None:
    result = run_episode(pouring_tree, EpisodeConfig(perception="oracle", seed=104))
    assert result.strikes == 0 and result.strikes_skipped == ()


def test_one_interference_moves_each_of_place_fork_spoons_long_tools_and_its_mat() -> None:
    """Their bounding circles always overlapped, so 55 of 60 strikes were skipped (stop 25)."""
    tree = compile_spec(load_spec(SPECS / "place_fork_spoon.yaml"))
    result = run_episode(tree, EpisodeConfig(perception="oracle", seed=105, interference=1))
    assert sorted(e.body for e in result.interference_log) == ["fork", "mat", "spoon"]
    assert result.strikes_skipped == ()
