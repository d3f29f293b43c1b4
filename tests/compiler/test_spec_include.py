"""Long-horizon specs reuse the objects and skills of primary specs with include/use."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from vlbc.compiler.errors import SourceLocation, SpecError
from vlbc.compiler.spec import SkillType
from vlbc.compiler.spec_limits import MAX_INCLUDE_DEPTH
from vlbc.compiler.spec_loader import load_spec

LONG = """version: 1
task: pouring
include:
  pouring: pouring.yaml
demo: pouring_demo.npz
objects:
  - use: pouring.bottle
  - {use: pouring.mug, prompt: the big red mug}
skills:
  - use: pouring.approach_bottle
  - {use: pouring.pour, type: state_conditioned}
"""


@pytest.fixture()
def folder(tmp_path: Path, pouring_spec_path: Path) -> Path:
    shutil.copy(pouring_spec_path, tmp_path / "pouring.yaml")
    return tmp_path


def test_used_declarations_are_copied_with_overrides(folder: Path) -> None:
    (folder / "long.yaml").write_text(LONG)
    spec = load_spec(folder / "long.yaml").spec
    assert spec.object_names == ("bottle", "mug")
    assert spec.object("mug").prompt == "the big red mug"
    assert spec.object("mug").orientation is True
    assert [s.name for s in spec.skills] == ["approach_bottle", "pour"]
    assert spec.skills[0].arm.value == "right" and spec.skills[0].segment == "auto"
    assert spec.skills[1].type is SkillType.STATE_CONDITIONED


def test_unknown_skill_lists_what_the_included_spec_declares(folder: Path) -> None:
    (folder / "long.yaml").write_text(LONG.replace("pouring.approach_bottle", "pouring.approach_bottel"))
    with pytest.raises(
        SpecError, match=r"long.yaml:10:10: pouring.yaml declares no skill 'approach_bottel'"
    ) as err:
        load_spec(folder / "long.yaml")
    assert "pouring.approach_bottle" in err.value.choices


def test_unknown_alias_lists_the_includes(folder: Path) -> None:
    (folder / "long.yaml").write_text(LONG.replace("use: pouring.bottle", "use: pour.bottle"))
    with pytest.raises(SpecError, match="unknown include 'pour'") as err:
        load_spec(folder / "long.yaml")
    assert err.value.choices == ("pouring",)


def test_include_cycles_are_rejected(tmp_path: Path) -> None:
    (tmp_path / "a.yaml").write_text(LONG.replace("pouring.yaml", "b.yaml"))
    (tmp_path / "b.yaml").write_text(LONG.replace("pouring.yaml", "a.yaml"))
    with pytest.raises(SpecError, match="include cycle"):
        load_spec(tmp_path / "a.yaml")


def test_an_include_chain_past_the_limit_is_located_at_the_include_that_passes_it(
    folder: Path,
) -> None:
    n_specs = 200  # deep enough to exhaust Python's recursion limit without the include limit
    for i in range(n_specs):
        target = f"s{i + 1}.yaml" if i + 1 < n_specs else "pouring.yaml"
        (folder / f"s{i}.yaml").write_text(LONG.replace("pouring.yaml", target))

    with pytest.raises(SpecError) as err:
        load_spec(folder / "s0.yaml")

    last = MAX_INCLUDE_DEPTH - 1  # s0 is level 1: s15 is the last that may include
    text = (folder / f"s{last}.yaml").read_text()
    line = text.count("\n", 0, text.index(f"s{last + 1}.yaml")) + 1
    assert err.value.location == SourceLocation(str(folder / f"s{last}.yaml"), line, 12)
    assert f"the limit is {MAX_INCLUDE_DEPTH} levels" in err.value.problem
    assert f"level {MAX_INCLUDE_DEPTH + 1} of includes (s0.yaml -> ... -> s{last}.yaml)" in err.value.problem
