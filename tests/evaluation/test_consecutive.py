"""`vlbc eval --consecutive N`: trials one after another in one scene, the robot never reset."""

from __future__ import annotations

import itertools
import json
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.cli import main
from vlbc.runtime.evaluation import consecutive
from vlbc.runtime.evaluation.consecutive import (
    ConsecutiveArgumentError,
    ConsecutiveReport,
    check_consecutive_arguments,
    run_consecutive,
    trials_csv,
)
from vlbc.runtime.evaluation.consecutive_plot import HEIGHT_PX, WIDTH_PX, PlotWriteError, write_plot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim import put_back as put_back_module
from vlbc.runtime.sim.physics import SceneLayoutError, Simulation
from vlbc.runtime.sim.tasks.registry import make_task

SPECS = Path(__file__).resolve().parents[2] / "specs"
CONFIG = EpisodeConfig(seed=100, interference=1)
"""Realistic perception (the default), one disturbance of the bottle per trial."""


@pytest.fixture(scope="module")
def reorient_tree() -> TreeIR:
    return compile_spec(load_spec(SPECS / "reorient.yaml"))


class _PoseSpy:
    """Records the bottle's true pose before and after each put-back (as the evaluator reads it)."""

    def __init__(self) -> None:
        self.before: list[np.ndarray] = []
        self.after: list[np.ndarray] = []
        self.original = put_back_module.put_back

    def __call__(self, sim: Simulation, *args: Any, **kwargs: Any) -> Any:
        with sim.privileged("evaluator"):
            self.before.append(sim.object_pose("bottle"))
        out = self.original(sim, *args, **kwargs)
        with sim.privileged("evaluator"):
            self.after.append(sim.object_pose("bottle"))
        return out


@pytest.fixture(scope="module")
def run3(reorient_tree: TreeIR) -> tuple[ConsecutiveReport, _PoseSpy]:
    spy = _PoseSpy()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(consecutive, "put_back", spy)
        report = run_consecutive(reorient_tree, CONFIG, 3)
    return report, spy


def _comparable(report: ConsecutiveReport) -> list[dict[str, Any]]:
    """The trials' records without what depends on the machine (wall time, memory)."""
    return [{k: v for k, v in t.summary().items() if k not in ("wall_s", "rss_mb")} for t in report.trials]


def test_each_trial_starts_the_robot_where_the_last_one_left_it(
    run3: tuple[ConsecutiveReport, _PoseSpy],
) -> None:
    report, _ = run3
    home = {arm: mount.home_rad for arm, mount in load_robot("p2").arms.items()}
    first = report.trials[0]
    for arm, q_home in home.items():
        assert first.q_start_rad[arm] == pytest.approx(q_home, abs=1e-3)
    for before, trial in itertools.pairwise(report.trials):
        assert trial.q_start_rad == before.q_end_rad  # exactly: the put-back touches no robot joint
        assert not trial.restarted
    moved = max(np.linalg.norm(np.subtract(report.trials[1].q_start_rad[a], home[a])) for a in home)
    assert moved > 0.5  # the second trial did not start at home (the arm that did the first: either)


def test_the_objects_are_put_back_at_a_new_placement_between_trials(
    run3: tuple[ConsecutiveReport, _PoseSpy],
) -> None:
    report, spy = run3
    task = make_task("reorient")
    first = task.sample_placement(np.random.default_rng(100), "id")["bottle"]
    placements = [first, *(t.put_back.placement["bottle"] for t in report.trials[1:] if t.put_back)]
    assert len(placements) == 3
    for a, b in itertools.pairwise(placements):
        assert np.linalg.norm(np.subtract(a.xy_m, b.xy_m)) > 0.01
    for before, after, placed in zip(spy.before, spy.after, placements[1:], strict=True):
        assert np.linalg.norm(before[:3, 3] - after[:3, 3]) > 0.01  # the bottle really moved
        assert np.allclose(after[:2, 3], placed.xy_m, atol=0.02)
        assert abs(after[2, 2]) < 0.2  # lying on its side again, as trials start it
    assert all(t.put_back.clearance_m >= put_back_module.CLEARANCE_M for t in report.trials[1:] if t.put_back)


def test_each_trial_is_judged_and_disturbed_as_a_lone_episode(
    run3: tuple[ConsecutiveReport, _PoseSpy],
) -> None:
    report, _ = run3
    assert report.successes == sum(t.result.success for t in report.trials)
    assert all(t.result.reason for t in report.trials)
    assert sum(t.result.strikes for t in report.trials) > 0
    assert [t.result.seed for t in report.trials] == [100, 101, 102]
    assert all(t.rss_mb > 0 for t in report.trials)


def test_the_first_trial_is_the_lone_episode_of_its_seed(
    run3: tuple[ConsecutiveReport, _PoseSpy], reorient_tree: TreeIR
) -> None:
    lone = run_episode(reorient_tree, CONFIG)
    first = run3[0].trials[0].result
    assert (first.success, first.reason, first.sim_time_s, first.strikes) == (
        lone.success,
        lone.reason,
        lone.sim_time_s,
        lone.strikes,
    )


def test_the_same_seed_gives_the_same_trials(
    run3: tuple[ConsecutiveReport, _PoseSpy], reorient_tree: TreeIR
) -> None:
    again = run_consecutive(reorient_tree, CONFIG, 3)
    assert _comparable(again) == _comparable(run3[0])


def test_a_diverged_trial_restarts_the_scene_with_the_robot_at_home(
    reorient_tree: TreeIR, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = consecutive.play_episode

    def first_diverges(ep: Any, wall0: float) -> Any:
        result = original(ep, wall0)
        return replace(result, success=False, diverged=True) if result.seed == 104 else result

    monkeypatch.setattr(consecutive, "play_episode", first_diverges)
    report = run_consecutive(reorient_tree, replace(CONFIG, seed=104, interference=0), 2)
    home = load_robot("p2").arms["right"].home_rad
    assert report.trials[1].restarted and report.trials[1].put_back is None
    assert report.trials[1].q_start_rad["right"] == pytest.approx(home)
    assert report.soak()["restarts"] == 1


def test_the_cell_csv_and_plot_record_every_trial(
    run3: tuple[ConsecutiveReport, _PoseSpy], tmp_path: Path
) -> None:
    cell = run3[0].to_json()
    assert cell["consecutive"] == cell["trials"] == 3
    assert len(cell["running_success_rate"]) == 3 and "environment" in cell
    rows = trials_csv(cell).splitlines()
    assert len(rows) == 4 and rows[0].startswith("trial,seed,success")
    write_plot(tmp_path / "run.png", cell)
    image = cv2.imread(str(tmp_path / "run.png"))
    assert image.shape == (HEIGHT_PX, WIDTH_PX, 3)
    with pytest.raises(PlotWriteError, match=r"\.png"):
        write_plot(tmp_path / "missing" / "run.png", cell)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"specs": ["a.yaml", "b.yaml"]}, "exactly one spec file"),
        ({"cells": 2}, "no comma list"),
        ({"workers": 2}, "--workers 1"),
        ({"resume": True}, "same seed gives the same trials"),
        ({"trials": 5}, "--consecutive N alone"),
    ],
)
def test_bad_combinations_are_named_errors_saying_what_is_valid(
    arguments: Mapping[str, Any], message: str
) -> None:
    given: dict[str, Any] = {"specs": ["a.yaml"], "cells": 1, "workers": 1, "resume": False, "trials": None}
    given.update(arguments)
    with pytest.raises(ConsecutiveArgumentError, match="valid: ") as info:
        check_consecutive_arguments(**given)
    assert message in str(info.value)


def test_the_cli_refuses_consecutive_with_workers_before_running_anything(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run.json"
    args = ["eval", str(SPECS / "reorient.yaml"), "--consecutive", "2", "--workers", "2", "--json", str(out)]
    assert main(args) == 2
    assert "--consecutive with --workers 2" in capsys.readouterr().err
    assert not out.exists()
    assert main(["eval", str(SPECS / "reorient.yaml"), "--plot", str(tmp_path / "p.png")]) == 2
    assert "only a consecutive run draws a plot" in capsys.readouterr().err


def test_the_cli_writes_the_eval_json_csv_and_plot_of_a_consecutive_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run.json"
    args = ["eval", str(SPECS / "reorient.yaml"), "--consecutive", "2", "--seed", "103", "--json", str(out)]
    assert main([*args, "--csv", str(tmp_path / "run.csv")]) == 0
    printed = capsys.readouterr().out
    assert "trial   2 seed  103" not in printed and "trial   2 seed  104" in printed
    assert "consecutive=2:" in printed and "resident memory:" in printed
    cell = json.loads(out.read_text())["cells"][0]
    assert cell["consecutive"] == 2 and [e["trial"] for e in cell["episodes"]] == [1, 2]
    assert (tmp_path / "run.png").is_file() and (tmp_path / "run.csv").is_file()
    assert len((tmp_path / "run.episodes.jsonl").read_text().splitlines()) == 2


def test_put_back_refuses_a_scene_of_other_objects() -> None:
    task, other = make_task("reorient"), make_task("upright")
    placement = task.sample_placement(np.random.default_rng(105), "id")
    sim = Simulation(load_robot("p2"), task.build_scene(placement))
    try:
        with pytest.raises(SceneLayoutError, match="same objects"), sim.privileged("put_back"):
            sim.place_objects(other.build_scene(other.sample_placement(np.random.default_rng(105), "id")))
    finally:
        sim.close()


def test_put_back_gives_up_with_a_named_error_when_no_placement_is_clear_of_the_robot(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(put_back_module, "CLEARANCE_M", 5.0)  # nothing on the table is 5 m from the arms
    monkeypatch.setattr(put_back_module, "MAX_DRAWS", 3)
    task = make_task("reorient")
    placement = task.sample_placement(np.random.default_rng(105), "id")
    sim = Simulation(load_robot("p2"), task.build_scene(placement))
    try:
        with pytest.raises(put_back_module.PutBackError, match="none of 3 drawn placements"):
            put_back_module.put_back(sim, task, placement, np.random.default_rng(106), "id")
    finally:
        sim.close()


def test_a_tree_starts_from_the_ready_posture_only_when_an_arm_is_away_from_it(reorient_tree: TreeIR) -> None:
    from vlbc.runtime.evaluation.episode import _setup
    from vlbc.runtime.tree.builder import build_tree, start_from_ready

    ep = _setup(reorient_tree, replace(CONFIG, seed=105), None, ())
    try:
        assert start_from_ready(ep.ctx) == []
        assert ep.tree.root.name == reorient_tree.root.name  # a lone episode: the compiled tree alone
        ep.sim.data.qpos[ep.sim._arm_qadr["right"][1]] += 0.3  # the right arm left where a trial ended
        tree = build_tree(ep.ctx)
        assert tree.root.name == "start from the ready posture"
        names = [child.name for child in tree.root.children]
        assert names[0] == "open right gripper" and names[1].startswith("plan lift")
    finally:
        ep.sim.close()
