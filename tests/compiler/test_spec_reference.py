"""The generated spec reference: complete, and the committed docs/spec_reference.md is current."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from vlbc.compiler.spec import Arm, ObjectKind, TaskSpec, Tolerances
from vlbc.compiler.spec_reference import reachable, reference_markdown, type_text

REFERENCE = Path(__file__).resolve().parents[2] / "docs" / "spec_reference.md"


def test_committed_reference_equals_the_generated_text() -> None:
    assert REFERENCE.read_text(encoding="utf-8") == reference_markdown(), (
        "docs/spec_reference.md is stale; regenerate it with "
        "`python -m vlbc.compiler.spec_reference > docs/spec_reference.md`"
    )


def test_module_prints_the_reference() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "vlbc.compiler.spec_reference"], capture_output=True, text=True, check=True
    )
    assert done.stdout == reference_markdown()


def test_every_model_and_field_is_documented_with_a_description() -> None:
    text = reference_markdown()
    models, enums = reachable()
    assert {m.__name__ for m in models} == {
        "TaskSpec",
        "ObjectSpec",
        "SkillSpec",
        "SegmentOverride",
        "Tolerances",
        "Compensation",
    }
    for model in models:
        assert f"## {model.__name__}\n" in text
        for name, info in model.model_fields.items():
            assert info.description, f"{model.__name__}.{name} has no Field(description=...)"
            assert f"| `{name}` |" in text
    for choices in enums:
        assert f"Valid choices: {', '.join(f'`{m.value}`' for m in choices)}." in text


def test_types_spell_out_choices_and_link_nested_models() -> None:
    assert type_text(ObjectKind) == "`rigid` \\| `articulated` \\| `deformable`"
    assert type_text(Arm).count("`") == 8  # left, right, both, either
    assert type_text(TaskSpec.model_fields["skills"].annotation) == "list of [`SkillSpec`](#skillspec)"
    assert type_text(TaskSpec.model_fields["tolerances"].annotation) == "[`Tolerances`](#tolerances)"


def test_defaults_and_constraints_are_listed() -> None:
    text = reference_markdown()
    assert "| `interpolation_n` | integer | `6` | ≥ 1, ≤ 50 |" in text
    assert "| `demo` | string | required | at least 1 character |" in text
    assert f"`{{reobserve_m: {Tolerances().reobserve_m}, geometry_m: {Tolerances().geometry_m}}}`" in text
