"""`anchor: quantile` and a skill's `quantile`: loaded, carried into the IR, and every mistake located."""

from __future__ import annotations

from pathlib import Path

import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.dsl import format_dsl, parse_dsl
from vlbc.compiler.errors import SpecError
from vlbc.compiler.spec import AnchorType
from vlbc.compiler.spec_loader import load_spec, validate_document
from vlbc.compiler.tree_ir import quantile_part

SPECS = Path(__file__).resolve().parents[2] / "specs"

CABLE = """\
version: 1
task: coil_cable
description: Lay the cable in a coil.
robot: p2
demo: coil_cable_demo.npz
objects:
  - name: cable
    prompt: the cable
    kind: deformable
    anchor: quantile
  - name: mug
    prompt: the mug
skills:
  - {name: pinch, arm: left, type: state_conditioned, object: cable, quantile: 0.04}
  - {name: lay, arm: left, type: state_conditioned, object: cable, quantile: 0.5}
  - {name: nudge, arm: right, type: state_conditioned, object: mug}
"""


def error_of(tmp_path: Path, text: str) -> SpecError:
    path = tmp_path / "spec.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    return info.value


def line_col(text: str, needle: str) -> tuple[int, int]:
    index = text.index(needle)
    return text.count("\n", 0, index) + 1, index - (text.rfind("\n", 0, index) + 1) + 1


def test_a_quantile_anchored_cable_loads_with_each_skills_quantile(tmp_path: Path) -> None:
    path = tmp_path / "spec.yaml"
    path.write_text(CABLE, encoding="utf-8")
    spec = load_spec(path).spec
    assert spec.object("cable").anchor is AnchorType.QUANTILE
    assert [s.quantile for s in spec.skills] == [0.04, 0.5, None]


def test_a_skill_on_a_quantile_anchored_object_without_a_quantile_is_located_at_its_object(
    tmp_path: Path,
) -> None:
    text = CABLE.replace(", quantile: 0.5}", "}")
    err = error_of(tmp_path, text)
    line, column = line_col(text, "cable}")
    assert (err.location.line, err.location.column) == (line, column)
    assert str(err).startswith(f"{tmp_path / 'spec.yaml'}:{line}:{column}: ")
    assert "names no quantile; expected `quantile:` a number from 0.0" in str(err)


def test_a_quantile_on_an_object_with_another_anchor_is_located_at_the_quantile(tmp_path: Path) -> None:
    text = CABLE.replace("object: mug}", "object: mug, quantile: 0.3}")
    err = error_of(tmp_path, text)
    assert (err.location.line, err.location.column) == line_col(text, "0.3}")
    assert "a quantile only applies to an object declared `anchor: quantile`" in str(err)


@pytest.mark.parametrize("bad", ["1.5", "-0.1"])
def test_a_quantile_outside_0_to_1_is_located_at_its_value(tmp_path: Path, bad: str) -> None:
    text = CABLE.replace("quantile: 0.04", f"quantile: {bad}")
    err = error_of(tmp_path, text)
    assert (err.location.line, err.location.column) == line_col(text, bad + "}")
    assert "quantile" in str(err)


def test_the_dsl_reads_and_writes_a_skills_quantile() -> None:
    text = format_dsl(parse_dsl(format_dsl(_document())).root)
    assert "skill pinch left SC on cable quantile 0.04" in text
    assert 'object cable "the cable" deformable quantile' in text
    spec = validate_document(parse_dsl(text)).spec
    assert [s.quantile for s in spec.skills] == [0.04, 0.5, None]


def _document() -> dict[str, object]:
    import yaml

    loaded: dict[str, object] = yaml.safe_load(CABLE)
    return loaded


def test_the_coil_spec_compiles_each_skills_quantile_and_sees_the_middle_once_per_grasp() -> None:
    tree = compile_spec(load_spec(SPECS / "coil_cable.yaml"))
    skills = {s.name: s for s in tree.skills}
    assert skills["grasp_left"].quantile == 0.04 and skills["grasp_right"].quantile == 0.96
    assert skills["grasp_left"].part == quantile_part(0.04) == "q0_04"  # no dot: a blackboard key
    assert not skills["lay_1_left"].holds_object  # the middle: grounded anew once the end is held
    assert skills["lay_2_left"].holds_object and skills["lay_4_right"].holds_object  # ... once
    assert skills["lay_1_right"].quantile == 0.5
