"""`vlbc fmt` converts specs between YAML and the DSL and checks their canonical form."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from vlbc.compiler.fmt import format_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.runtime.cli import main

SPECS = Path(__file__).resolve().parents[2] / "specs"


@pytest.fixture()
def folder(tmp_path: Path) -> Path:
    """The shipped YAML specs (and their includes) in a scratch folder."""
    for path in SPECS.glob("*.yaml"):
        shutil.copy(path, tmp_path / path.name)
    return tmp_path


def test_fmt_converts_yaml_to_dsl_next_to_the_spec_by_default(folder: Path) -> None:
    assert main(["fmt", str(folder / "pouring.yaml")]) == 0

    written = folder / "pouring.vlb"
    assert written.read_text(encoding="utf-8").startswith("version 1\ntask pouring ")
    assert load_spec(written).spec == load_spec(folder / "pouring.yaml").spec


def test_fmt_converts_dsl_to_yaml_at_the_given_output(folder: Path) -> None:
    main(["fmt", str(folder / "unscrew_pouring.yaml"), "-o", str(folder / "long.vlb")])

    assert main(["fmt", str(folder / "long.vlb"), "--to", "yaml", "-o", str(folder / "back.yaml")]) == 0

    back = folder / "back.yaml"
    assert "  - use: unscrew.approach_bottle\n" in back.read_text(encoding="utf-8")
    assert load_spec(back).spec == load_spec(folder / "unscrew_pouring.yaml").spec


def test_fmt_writes_to_stdout_for_a_dash(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["fmt", str(folder / "handover.yaml"), "-o", "-"]) == 0

    assert capsys.readouterr().out == format_spec(folder / "handover.yaml", "dsl")


def test_fmt_to_the_files_own_syntax_rewrites_it_in_canonical_form(folder: Path) -> None:
    spec = folder / "pressing.yaml"
    before = load_spec(spec).spec

    assert main(["fmt", str(spec), "--to", "yaml"]) == 0

    assert "#" not in spec.read_text(encoding="utf-8")  # comments are not kept
    assert load_spec(spec).spec == before
    assert main(["fmt", str(spec), "--check"]) == 0


def test_check_exits_0_for_a_canonical_file_and_1_with_a_diff_otherwise(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    main(["fmt", str(folder / "pouring.yaml")])
    dsl = folder / "pouring.vlb"
    assert main(["fmt", str(dsl), "--check"]) == 0

    dsl.write_text(dsl.read_text(encoding="utf-8").replace("robot p1", "robot   p1"), encoding="utf-8")
    capsys.readouterr()

    assert main(["fmt", str(dsl), "--check"]) == 1
    out = capsys.readouterr().out
    assert "-robot   p1\n+robot p1\n" in out and "not in canonical form" in out
    assert main(["fmt", str(folder / "pouring.yaml"), "--check"]) == 1  # its comments are not canonical


def test_check_writes_nothing(folder: Path) -> None:
    main(["fmt", str(folder / "pouring.yaml"), "--check"])

    assert not (folder / "pouring.vlb").exists()


def test_fmt_refuses_to_overwrite_a_different_file_of_the_other_syntax(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    main(["fmt", str(folder / "pouring.yaml")])
    original = (folder / "pouring.yaml").read_text(encoding="utf-8")

    assert main(["fmt", str(folder / "pouring.vlb")]) == 2

    assert "error: " in capsys.readouterr().err
    assert (folder / "pouring.yaml").read_text(encoding="utf-8") == original
    assert main(["fmt", str(folder / "pouring.vlb"), "-o", str(folder / "pouring.yaml")]) == 0


def test_fmt_of_an_invalid_spec_exits_2_with_a_located_error(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = folder / "bad.vlb"
    bad.write_text('task pouring\ndemo "d.npz"\nobject cup "a cup" rigd\n', encoding="utf-8")

    assert main(["fmt", str(bad)]) == 2

    assert capsys.readouterr().err.startswith(f"error: {bad}:3:20: syntax error: unexpected name 'rigd'")
    assert not (folder / "bad.yaml").exists()


def test_check_against_the_other_syntax_is_a_usage_error(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["fmt", str(folder / "pouring.yaml"), "--check", "--to", "dsl"]) == 2

    assert "valid choices: yaml" in capsys.readouterr().err
