"""``arm: either`` in specs: validated with located errors, and compiled to the demo arm's tree."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.display import render_unicode
from vlbc.compiler.errors import DecompositionError, SpecError
from vlbc.compiler.fmt import format_spec
from vlbc.compiler.spec import Arm
from vlbc.compiler.spec_loader import load_spec, parse_spec_text

SPECS = Path(__file__).resolve().parents[2] / "specs"
REORIENT = SPECS / "reorient.yaml"
TEXT = REORIENT.read_text()


def _error(text: str, path: Path = REORIENT) -> SpecError:
    with pytest.raises(SpecError) as info:
        parse_spec_text(text, str(path))
    return info.value


def test_the_set_upright_specs_declare_every_skill_either() -> None:
    for name in ("reorient", "upright", "flatting", "flipping"):
        spec = load_spec(SPECS / f"{name}.yaml").spec
        assert {s.arm for s in spec.skills} == {Arm.EITHER}, name


def test_an_explicit_arm_beside_either_skills_on_the_same_object_is_a_located_error() -> None:
    text = TEXT.replace("{name: turn_bottle, arm: either", "{name: turn_bottle, arm: right")
    err = _error(text)
    offset = text.index("right", text.index("{name: turn_bottle"))
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    assert (err.location.line, err.location.column) == (line, column)
    assert str(err).startswith(f"{REORIENT}:{line}:{column}: skills[3].arm: ")
    assert "'turn_bottle' names the right arm" in str(err)
    assert "on the same object (bottle)" in str(err)
    assert "expected `arm: either` on every skill" in str(err) and "valid choices here: either" in str(err)


def test_after_between_either_skills_lists_no_valid_choice() -> None:
    text = TEXT.replace(
        "{name: lift_bottle, arm: either, ", "{name: lift_bottle, arm: either, after: grasp_bottle, "
    )
    err = _error(text)
    assert "same arm (either)" in str(err) and "none (no skill of the other arm" in str(err)


def test_the_dsl_reads_and_writes_either() -> None:
    dsl = format_spec(REORIENT, "dsl")
    assert "skill approach_bottle either SC on bottle" in dsl
    assert parse_spec_text(dsl, str(SPECS / "reorient.vlb")).spec.skills[0].arm is Arm.EITHER


def test_an_either_spec_compiles_to_its_demo_arms_tree_with_the_choice_declared() -> None:
    tree = compile_spec(load_spec(REORIENT))
    assert tree.either is not None
    assert (tree.either.demo_arm, tree.either.object) == ("right", "bottle")
    assert {s.arms for s in tree.skills} == {("right",)}
    assert tree.skills[1].gripper_events == {"right": "close"}
    drawing = render_unicode(tree).splitlines()
    assert drawing[1].startswith("arm: either · drawn for the demo's right arm")


def test_an_either_spec_whose_demo_moves_both_arms_is_a_decomposition_error(tmp_path: Path) -> None:
    pouring = (SPECS / "pouring.yaml").read_text()
    text = re.sub(r"arm: (left|right|both)", "arm: either", pouring)
    path = tmp_path / "pouring.yaml"
    path.write_text(text.replace("demo: pouring_demo.npz", f"demo: {SPECS / 'pouring_demo.npz'}"))
    with pytest.raises(DecompositionError, match="must move exactly one arm; this one moves both"):
        compile_spec(load_spec(path))
