"""The `vlbc` command line: exit codes, located errors, the shipped spec."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from vlbc.runtime.cli import main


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


def test_run_without_a_compiled_tree_exits_2(in_tmp: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run"]) == 2
    assert "vlbc compile" in capsys.readouterr().err


def test_schema_is_json_schema_of_the_spec(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert "$schema" in schema and "skills" in schema["properties"]
