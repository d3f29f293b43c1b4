"""The `vlbc` command line: exit codes, located errors, the shipped spec."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from episode_fakes import FakeEpisodes, install

from vlbc.compiler.demo import Demo, load_demo, save_demo
from vlbc.compiler.tree_ir import TREE_VERSION, TreeIR
from vlbc.runtime.cli import main
from vlbc.runtime.sim import demo_recorder
from vlbc.runtime.sim.tasks.base import Outcome, Task
from vlbc.runtime.sim.tasks.registry import make_task

TUTORIAL_DEMO = Path(__file__).resolve().parents[1] / "docs" / "tutorial" / "box_lift" / "box_lift_demo.npz"


@pytest.fixture()
def in_tmp(tmp_path: Path) -> Path:
    cwd = os.getcwd()
    os.chdir(tmp_path)
    yield tmp_path
    os.chdir(cwd)


def test_compile_writes_the_tree_and_remembers_it_for_run(
    in_tmp: Path, pouring_spec_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["compile", str(pouring_spec_path)]) == 0
    out = capsys.readouterr().out
    assert "approach_bottle (SC)" in out and "pour (SI)" in out
    tree = in_tmp / ".vlbc" / "pouring.tree.json"
    assert json.loads(tree.read_text())["format"] == "vlbc-tree"
    assert Path((in_tmp / ".vlbc" / "last_tree").read_text()) == tree.resolve()
    assert main(["show"]) == 0
    assert "re-observe bottle" in capsys.readouterr().out


def test_bad_spec_exits_2_with_a_located_message(in_tmp: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (in_tmp / "bad.yaml").write_text("version: 1\ntask: pouring\ndemo: d.npz\nobjects: []\nskills: []\n")
    assert main(["compile", "bad.yaml"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "bad.yaml:4:" in err


def test_missing_demo_is_a_named_error_not_a_traceback(
    in_tmp: Path, pouring_spec_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (in_tmp / "pouring.yaml").write_text(pouring_spec_path.read_text())
    assert main(["compile", "pouring.yaml"]) == 2
    assert "bad demo file" in capsys.readouterr().err


def test_realistic_run_of_a_demo_without_its_stereo_pair_exits_2_naming_the_fix(
    in_tmp: Path, pouring_spec_path: Path, pouring_demo: Demo, capsys: pytest.CaptureFixture[str]
) -> None:
    (in_tmp / "pouring.yaml").write_text(pouring_spec_path.read_text())
    mono = dataclasses.replace(pouring_demo.frame0, right_rgb=None, stereo_baseline_m=None)
    save_demo(in_tmp / "pouring_demo.npz", dataclasses.replace(pouring_demo, frame0=mono))
    assert main(["run", "pouring.yaml", "--perception", "realistic", "--seed", "100"]) == 2
    err = capsys.readouterr().err
    assert "frame0_right_rgb" in err and "vlbc demo record" in err


def test_realistic_perception_is_the_default_and_the_oracle_an_ablation() -> None:
    from vlbc.runtime.cli import build_parser
    from vlbc.runtime.evaluation.episode import EpisodeConfig

    assert build_parser().parse_args(["run"]).perception == "realistic"
    assert build_parser().parse_args(["eval", "specs/pouring.yaml"]).perception == "realistic"
    assert EpisodeConfig().perception == "realistic"


def test_run_without_a_compiled_tree_exits_2(in_tmp: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run"]) == 2
    assert "vlbc compile" in capsys.readouterr().err


def test_schema_is_json_schema_of_the_spec(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert "$schema" in schema and "skills" in schema["properties"]


@pytest.fixture()
def fake_episodes(monkeypatch: pytest.MonkeyPatch) -> FakeEpisodes:
    return install(monkeypatch, FakeEpisodes())


def _broken_tree(in_tmp: Path, pouring_tree: TreeIR) -> Path:
    data = json.loads(pouring_tree.model_dump_json())
    gripper = next(n for n in _nodes(data["root"]) if n["kind"] == "gripper")
    gripper["arms"] = []
    path = in_tmp / "broken.tree.json"
    path.write_text(json.dumps(data))
    return path


def _nodes(node: dict[str, Any]) -> Iterator[dict[str, Any]]:
    yield node
    for child in node["children"]:
        yield from _nodes(child)


def test_run_of_a_tree_that_cannot_run_exits_2_before_any_episode(
    in_tmp: Path, pouring_tree: TreeIR, fake_episodes: FakeEpisodes, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", str(_broken_tree(in_tmp, pouring_tree)), "--seed", "100"]) == 2
    assert "a gripper leaf acts on exactly one arm" in capsys.readouterr().err
    assert fake_episodes.seeds_run == []


def test_run_of_a_tree_of_another_ir_version_says_recompile_before_any_episode(
    in_tmp: Path, pouring_tree: TreeIR, fake_episodes: FakeEpisodes, capsys: pytest.CaptureFixture[str]
) -> None:
    data = json.loads(pouring_tree.model_dump_json())
    data["version"] = TREE_VERSION + 1
    old = in_tmp / "old.tree.json"
    old.write_text(json.dumps(data))

    assert main(["run", str(old), "--seed", "100"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {old}: bad tree file: tree version {TREE_VERSION + 1}")
    assert f"recompile with this vlbc (`vlbc compile {pouring_tree.spec_path}`)" in err
    assert fake_episodes.seeds_run == []


def test_run_of_a_spec_compiles_it_on_the_fly(
    pouring_spec_path: Path, fake_episodes: FakeEpisodes, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", str(pouring_spec_path), "--seed", "100"]) == 0
    assert f"compiled {pouring_spec_path}" in capsys.readouterr().out
    assert fake_episodes.seeds_run == [100]


def test_run_writes_the_episodes_record_with_its_config_as_eval_records_it(
    in_tmp: Path, pouring_spec_path: Path, fake_episodes: FakeEpisodes, capsys: pytest.CaptureFixture[str]
) -> None:
    config = ["--seed", "101", "--setting", "ood", "--grasp-retries", "2"]
    assert main(["run", str(pouring_spec_path), *config, "--json", "out/run.json"]) == 1
    assert "wrote out/run.json" in capsys.readouterr().out
    assert main(["eval", str(pouring_spec_path), *config, "--trials", "1", "--json", "eval.json"]) == 0

    record = json.loads((in_tmp / "out" / "run.json").read_text())
    [cell] = json.loads((in_tmp / "eval.json").read_text())["cells"]

    assert (record["task"], record["setting"], record["method"], record["perception"]) == (
        "pouring",
        "ood",
        "vlbiman",
        "realistic",
    )
    assert (record["seed"], record["options"]["grasp_retries"], record["interference"]) == (101, 2, 0)
    assert (record["success"], record["metrics"]) == (False, {"fake_fraction": 0.101})
    assert {k: record[k] for k in cell["episodes"][0]} == cell["episodes"][0]
    assert all(record[k] == cell[k] for k in ("options", "environment"))
    assert sorted(p.name for p in (in_tmp / "out").iterdir()) == ["run.json"]  # no partial file left


def test_show_of_a_spec_compiles_it_on_the_fly(
    pouring_spec_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["show", str(pouring_spec_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("pouring (p1) · 8 skills") and "re-observe mug (eps 10 mm)" in out


def test_grasp_retries_reach_the_run_options(pouring_spec_path: Path) -> None:
    from vlbc.runtime.cli import _options, build_parser

    args = build_parser().parse_args(["run", str(pouring_spec_path), "--grasp-retries", "0"])
    assert _options(args).grasp_retries == 0
    assert _options(build_parser().parse_args(["run", str(pouring_spec_path)])).grasp_retries == 4


@pytest.mark.parametrize(
    "command",
    [
        ["compile", "{spec}", "-o", "afile/tree.json"],
        ["eval", "{spec}", "--trials", "1", "--seed", "100", "--json", "afile/out.json"],
        ["eval", "{spec}", "--trials", "1", "--seed", "100", "--csv", "afile/out.csv"],
        ["eval", "{spec}", "--trials", "1", "--seed", "100", "--markdown", "afile/tables.md"],
        ["run", "{spec}", "--seed", "100", "--video", "afile/run.mp4"],
        ["run", "{spec}", "--seed", "100", "--trace", "afile/run.jsonl"],
        ["run", "{spec}", "--seed", "100", "--json", "afile/run.json"],
        ["run", "{spec}", "--seed", "100", "--anchor-images", "afile/pictures"],
    ],
)
def test_an_unwritable_output_path_exits_2_before_any_work(
    in_tmp: Path,
    pouring_spec_path: Path,
    fake_episodes: FakeEpisodes,
    capsys: pytest.CaptureFixture[str],
    command: list[str],
) -> None:
    (in_tmp / "afile").write_text("a file where a folder is needed")
    argv = [a.format(spec=pouring_spec_path) for a in command]

    assert main(argv) == 2

    captured = capsys.readouterr()
    assert "cannot write" in captured.err
    assert fake_episodes.seeds_run == [] and "compiled" not in captured.out and "wrote" not in captured.out


def test_view_to_a_path_under_a_file_exits_2(in_tmp: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (in_tmp / "afile").write_text("x")
    (in_tmp / "run.jsonl").write_text("")
    assert main(["view", "run.jsonl", "-o", "afile/page.html"]) == 2
    assert "afile/page.html: cannot write: 'afile' is a file" in capsys.readouterr().err


def test_eval_whose_stdout_reader_went_away_still_writes_its_results(
    tmp_path: Path, pouring_spec_path: Path
) -> None:
    script = (
        "import sys\n"
        "sys.path.insert(0, sys.argv[1])\n"
        "import pytest\n"
        "from episode_fakes import FakeEpisodes, install\n"
        "install(pytest.MonkeyPatch(), FakeEpisodes())\n"
        "from vlbc.runtime.cli import main\n"
        "sys.exit(main(sys.argv[2:]))\n"
    )
    out = tmp_path / "out.json"
    read_end, write_end = os.pipe()
    os.close(read_end)  # like `| head -1` once it has its line
    args = ["eval", str(pouring_spec_path), "--trials", "2", "--seed", "100", "--json", str(out)]
    done = subprocess.run(
        [sys.executable, "-c", script, str(Path(__file__).parent), *args],
        stdout=write_end,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
        check=False,
    )
    os.close(write_end)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert json.loads(out.read_text())["cells"][0]["trials"] == 2


def test_table_of_a_spec_or_of_unrelated_json_exits_2_naming_the_file(
    in_tmp: Path, pouring_spec_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (in_tmp / "other.json").write_text(json.dumps({"name": "not a result"}))
    (in_tmp / "spec.json").write_text("version: 1\ntask: pouring\n")
    (in_tmp / "future.json").write_text(json.dumps({"schema_version": 3, "cells": []}))
    (in_tmp / "number.json").write_text("7")

    assert main(["table", str(pouring_spec_path)]) == 2
    assert "this is a task spec" in capsys.readouterr().err
    assert main(["table", "other.json"]) == 2
    assert "other.json: not an eval result: the record lacks task" in capsys.readouterr().err
    assert main(["table", "spec.json"]) == 2
    assert "spec.json: not an eval result: invalid JSON at 1:1" in capsys.readouterr().err
    assert main(["table", "future.json"]) == 2
    assert "future.json: not an eval result: schema_version 3 is not one this vlbc reads" in (
        capsys.readouterr().err
    )
    assert main(["table", "number.json"]) == 2
    assert 'number.json: not an eval result: it is a JSON int, expected an object {"schema_version": 2' in (
        capsys.readouterr().err
    )


@pytest.mark.parametrize("settings", ["id", "id,ood"])
def test_the_eval_json_has_one_shape_for_one_cell_or_many_and_table_reads_it(
    in_tmp: Path,
    pouring_spec_path: Path,
    fake_episodes: FakeEpisodes,
    capsys: pytest.CaptureFixture[str],
    settings: str,
) -> None:
    args = ["eval", str(pouring_spec_path), "--trials", "2", "--seed", "100", "--setting", settings]
    assert main([*args, "--json", "out.json", "--quiet"]) == 0
    capsys.readouterr()

    document = json.loads((in_tmp / "out.json").read_text())

    assert set(document) == {"schema_version", "cells"} and document["schema_version"] == 2
    assert [(c["task"], c["setting"], c["trials"], c["successes"]) for c in document["cells"]] == [
        ("pouring", setting, 2, 1) for setting in settings.split(",")
    ]
    assert main(["table", "out.json"]) == 0
    assert "| pouring | 1/2 |" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("flag", "value", "valid"),
    [
        ("--trials", "0", ">= 1"),
        ("--trials", "-3", ">= 1"),
        ("--workers", "0", ">= 1"),
        ("--workers", "-1", ">= 1"),
        ("--interference", "-1", ">= 0"),
    ],
)
def test_a_count_out_of_range_exits_2_with_the_valid_range(
    pouring_spec_path: Path,
    fake_episodes: FakeEpisodes,
    capsys: pytest.CaptureFixture[str],
    flag: str,
    value: str,
    valid: str,
) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["eval", str(pouring_spec_path), "--seed", "100", "--trials", "1", flag, value])

    assert exit_.value.code == 2
    assert f"argument {flag}: {value} is out of range; valid: an integer {valid}" in capsys.readouterr().err
    assert fake_episodes.seeds_run == []


def test_an_empty_folder_of_specs_exits_2(in_tmp: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (in_tmp / "empty").mkdir()
    assert main(["eval", "empty", "--trials", "1"]) == 2
    assert "empty: no task spec (*.yaml) in this folder" in capsys.readouterr().err


def test_ood_on_a_task_without_novel_instances_exits_2_before_any_episode(
    monkeypatch: pytest.MonkeyPatch,
    pouring_spec_path: Path,
    fake_episodes: FakeEpisodes,
    capsys: pytest.CaptureFixture[str],
) -> None:
    task = make_task("pouring")
    demo_only = {name: {"demo": variants["demo"]} for name, variants in task.instances.items()}
    monkeypatch.setattr(type(task), "instances", demo_only)

    assert main(["eval", str(pouring_spec_path), "--setting", "ood", "--trials", "1", "--seed", "100"]) == 2

    err = capsys.readouterr().err
    assert "task 'pouring' has no novel (OOD) instance of bottle, mug" in err
    assert "valid settings for this task: id" in err
    assert fake_episodes.seeds_run == []


def test_demo_record_prints_the_verdict_of_the_tasks_predicate_on_the_teachers_run(
    in_tmp: Path, box_lift: Task, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["demo", "record", "box_lift", "-o", "box_lift_demo.npz"]) == 0

    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("teacher: SUCCESS: box lifted: centre ")
    assert out[1].startswith("wrote box_lift_demo.npz: ")
    recorded, shipped = load_demo(in_tmp / "box_lift_demo.npz"), load_demo(TUTORIAL_DEMO)
    assert recorded.n_frames == shipped.n_frames
    for arm in ("left", "right"):
        np.testing.assert_allclose(recorded.ee_pos_m[arm], shipped.ee_pos_m[arm], atol=1e-3)


def test_a_failing_teacher_is_exit_1_with_the_verdict_and_its_demo_is_still_written(
    in_tmp: Path, monkeypatch: pytest.MonkeyPatch, pouring_demo: Demo, capsys: pytest.CaptureFixture[str]
) -> None:
    verdict = Outcome(False, "fake: 3/50 particles in the mug", {"fraction_in_mug": 0.06})
    judged = demo_recorder.JudgedDemo(pouring_demo, verdict)
    monkeypatch.setattr(demo_recorder, "record_judged_demo", lambda *_, **__: judged)

    assert main(["demo", "record", "pouring", "-o", "demo.npz"]) == 1

    captured = capsys.readouterr()
    assert captured.out.splitlines()[0] == "teacher: FAILURE: fake: 3/50 particles in the mug"
    assert "fails pouring's success predicate; the demo was written to demo.npz" in captured.err
    assert load_demo(in_tmp / "demo.npz").n_frames == pouring_demo.n_frames


def test_version_prints_the_installed_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith("vlbc ")


def test_an_interrupted_eval_says_where_its_episodes_are_and_resume_finishes_it(
    in_tmp: Path, monkeypatch: pytest.MonkeyPatch, pouring_spec_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["eval", str(pouring_spec_path), "--trials", "3", "--seed", "100", "--json", "out.json"]
    install(monkeypatch, FakeEpisodes(interrupt_at=102))

    assert main(args) == 130
    err = capsys.readouterr().err
    assert "interrupted after 2/3 episodes" in err and "out.episodes.jsonl" in err and "--resume" in err
    assert not (in_tmp / "out.json").exists()

    fake = install(monkeypatch, FakeEpisodes())
    assert main([*args, "--resume", "--quiet"]) == 0
    assert fake.seeds_run == [102]
    cells = json.loads((in_tmp / "out.json").read_text())["cells"]
    assert [e["seed"] for e in cells[0]["episodes"]] == [100, 101, 102]
    assert "[1/" not in capsys.readouterr().err  # --quiet: no progress


def test_every_command_has_a_description_and_every_argument_help() -> None:
    import argparse

    from vlbc.runtime.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    described = {c.dest for c in sub._choices_actions if c.help}
    assert described == set(sub.choices), f"commands without a description: {set(sub.choices) - described}"
    missing = [
        f"{name} {action.dest}"
        for name, parser in sub.choices.items()
        for action in parser._actions
        if not isinstance(action, argparse._HelpAction | argparse._SubParsersAction) and not action.help
    ]
    assert missing == []
