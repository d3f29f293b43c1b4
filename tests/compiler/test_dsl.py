"""The .vlb DSL reads into the same spec as YAML, with located syntax and semantic errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.dsl import format_dsl, number_text, parse_dsl, quote
from vlbc.compiler.errors import SpecError
from vlbc.compiler.fmt import canonical_document, format_spec, format_yaml
from vlbc.compiler.spec import Arm, SegmentOverride, SkillType
from vlbc.compiler.spec_limits import MAX_SPEC_BYTES, MAX_STRING_CHARS
from vlbc.compiler.spec_loader import (
    load_spec,
    parse_document,
    parse_spec_text,
    read_document,
    validate_document,
)

SPECS = Path(__file__).resolve().parents[2] / "specs"
SPEC_FILES = sorted(SPECS.glob("*.yaml"))

POURING = """\
version 1
task pouring "Pour the water from the bottle into the mug."
robot p1
demo "pouring_demo.npz"

object bottle "the water bottle" rigid centroid
object mug "the red mug" rigid centroid oriented

skill approach_bottle right SC on bottle
skill approach_mug left SC on mug
skill pour both SI on mug segment 9.0 to 12.5

tolerances reobserve_m 0.01 geometry_m 0.01
interpolation_n 6
compensation base_m 0.02 z_m 0.01
"""


def dsl_error(text: str, path: str = "spec.vlb") -> SpecError:
    with pytest.raises(SpecError) as info:
        parse_spec_text(text, str(SPECS / path))
    return info.value


def position_of(text: str, needle: str, occurrence: int = 1) -> tuple[int, int]:
    """1-based line and column of the ``occurrence``-th ``needle`` in ``text``."""
    index = -1
    for _ in range(occurrence):
        index = text.index(needle, index + 1)
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def located_at(error: SpecError, text: str, needle: str, occurrence: int = 1) -> bool:
    return (error.location.line, error.location.column) == position_of(text, needle, occurrence)


def to_dsl(path: Path) -> str:
    return format_spec(path, "dsl")


# --------------------------------------------------------------------------- the same spec


def test_dsl_reads_every_field_into_the_spec_models() -> None:
    spec = parse_spec_text(POURING, str(SPECS / "pouring.vlb")).spec

    assert spec.task == "pouring"
    assert spec.description == "Pour the water from the bottle into the mug."
    assert spec.object("mug").orientation is True
    assert spec.object("bottle").orientation is False
    assert spec.skills[0].arm is Arm.RIGHT and spec.skills[0].type is SkillType.STATE_CONDITIONED
    assert spec.skills[2].segment == SegmentOverride(start_s=9.0, end_s=12.5)
    assert spec.tolerances.reobserve_m == 0.01 and spec.compensation.z_m == 0.01


@pytest.mark.parametrize("path", SPEC_FILES, ids=lambda p: p.stem)
def test_every_shipped_spec_round_trips_through_the_dsl_to_an_equal_model(path: Path) -> None:
    dsl_text = to_dsl(path)

    from_dsl = parse_spec_text(dsl_text, str(path.with_suffix(".vlb")))

    assert from_dsl.spec == load_spec(path).spec


@pytest.mark.parametrize("path", SPEC_FILES, ids=lambda p: p.stem)
def test_yaml_to_dsl_to_yaml_gives_the_same_canonical_text(path: Path) -> None:
    canonical_yaml = format_spec(path, "yaml")
    document = parse_dsl(to_dsl(path), str(path.with_suffix(".vlb")))

    again = format_yaml(canonical_document(document, validate_document(document).spec))

    assert again == canonical_yaml
    assert parse_spec_text(canonical_yaml, str(path)).spec == load_spec(path).spec


@pytest.mark.parametrize("path", SPEC_FILES, ids=lambda p: p.stem)
def test_canonical_dsl_is_a_fixed_point(path: Path) -> None:
    dsl_text = to_dsl(path)
    document = parse_dsl(dsl_text, str(path.with_suffix(".vlb")))

    assert format_dsl(canonical_document(document, validate_document(document).spec)) == dsl_text


@pytest.fixture(scope="module")
def dsl_specs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with every shipped spec as YAML and as DSL, and the demos."""
    folder = tmp_path_factory.mktemp("dsl_specs")
    for path in SPECS.iterdir():
        if path.suffix in (".yaml", ".npz"):
            shutil.copy(path, folder / path.name)
    for path in SPEC_FILES:
        (folder / f"{path.stem}.vlb").write_text(to_dsl(path), encoding="utf-8")
    return folder


@pytest.mark.parametrize("path", SPEC_FILES, ids=lambda p: p.stem)
def test_a_dsl_spec_compiles_to_the_same_tree_as_its_yaml(dsl_specs: Path, path: Path) -> None:
    from_yaml = compile_spec(load_spec(dsl_specs / path.name))
    from_dsl = compile_spec(load_spec(dsl_specs / f"{path.stem}.vlb"))

    varying = {"source_hash", "spec_path"}
    assert from_dsl.model_dump(exclude=varying) == from_yaml.model_dump(exclude=varying)


def test_the_shipped_pouring_dsl_equals_the_yaml_and_is_canonical() -> None:
    dsl_path = SPECS / "pouring.vlb"

    assert load_spec(dsl_path).spec == load_spec(SPECS / "pouring.yaml").spec
    assert format_spec(dsl_path, "dsl") == dsl_path.read_text(encoding="utf-8")


def test_a_yaml_spec_may_include_a_dsl_spec(dsl_specs: Path) -> None:
    text = (dsl_specs / "unscrew_pouring.yaml").read_text().replace("pouring.yaml", "pouring.vlb")
    (dsl_specs / "via_dsl.yaml").write_text(text, encoding="utf-8")

    via_dsl = load_spec(dsl_specs / "via_dsl.yaml")

    via_yaml = load_spec(dsl_specs / "unscrew_pouring.yaml")
    assert via_dsl.spec.include["pouring"] == "pouring.vlb"
    assert via_dsl.spec.model_dump(exclude={"include"}) == via_yaml.spec.model_dump(exclude={"include"})


def test_reuse_with_overrides_and_rename_reads_as_use_entries() -> None:
    text = POURING.replace("object mug", 'include pouring "pouring.yaml"\nobject mug') + (
        'object pouring.bottle as jug "the big jug" unoriented\n'
        "skill pouring.lift_mug as lift_again segment 1.0 to 2.0\n"
    )
    document = parse_dsl(text, str(SPECS / "x.vlb"))

    assert isinstance(document.root, dict)
    assert document.root["objects"][2] == {
        "use": "pouring.bottle",
        "name": "jug",
        "prompt": "the big jug",
        "orientation": False,
    }
    spec = validate_document(document).spec
    assert spec.skills[-1].name == "lift_again" and spec.skills[-1].arm is Arm.LEFT
    assert spec.skills[-1].segment == SegmentOverride(start_s=1.0, end_s=2.0)


def test_keywords_are_valid_names_where_a_name_is_expected() -> None:
    text = POURING.replace("skill approach_bottle right SC on bottle", "skill left left SC on left")
    text = text.replace("object bottle", 'object left "the left thing"\nobject bottle')

    spec = parse_spec_text(text, str(SPECS / "x.vlb")).spec

    assert spec.skills[0].name == "left" and spec.skills[0].object == "left"


def test_comments_blank_lines_and_line_continuations_are_ignored() -> None:
    text = POURING.replace("compensation base_m 0.02 z_m 0.01", "compensation base_m 0.02 \\\n    z_m 0.03")
    text = "# a comment\n\n" + text.replace("rigid centroid oriented", "rigid centroid oriented  # handle")

    spec = parse_spec_text(text, str(SPECS / "x.vlb")).spec

    assert spec.compensation.z_m == 0.03 and spec.object("mug").orientation is True


@pytest.mark.parametrize(
    "text", ['say "hi"\\', "tab\there\nnew line", "é ☃ 😀", "\x00\x7f\u2028\ufeff", "\ud800"]
)
def test_quoted_strings_read_back_exactly(text: str) -> None:
    line = f"task pouring {quote(text)}\n"

    document = parse_dsl(line, "x.vlb")

    assert isinstance(document.root, dict) and document.root["description"] == text


@pytest.mark.parametrize("value", [0.01, 1e-05, 1e20, 2.0, 0.1 + 0.2, 5e-324, 7])
def test_numbers_are_written_so_that_dsl_and_yaml_read_them_back_exactly(value: float) -> None:
    text = number_text(value)

    document = parse_dsl(f"interpolation_n {text}\n", "x.vlb")
    yaml_root = parse_document(f"interpolation_n: {text}\n", "x.yaml").root

    assert isinstance(document.root, dict) and document.root["interpolation_n"] == value
    assert isinstance(yaml_root, dict) and yaml_root["interpolation_n"] == value
    assert type(yaml_root["interpolation_n"]) is type(value)


def test_read_document_keeps_use_entries_unexpanded() -> None:
    root = read_document(SPECS / "reorient_unscrew.yaml").root

    assert isinstance(root, dict) and root["objects"] == [
        {"use": "unscrew.bottle", "orientation": True},
        {"use": "unscrew.bottle_cap"},
    ]


# --------------------------------------------------------------------------- syntax errors


@pytest.mark.parametrize(
    ("old", "new", "needle", "expected"),
    [
        ("right SC on bottle", "right SC bottle", "bottle\n", "'on'"),
        ("rigid centroid oriented", "rigid centroid orientd", "orientd", "'oriented'"),
        ("9.0 to 12.5", "9.0 12.5", "12.5", "'to'"),
        ("reobserve_m 0.01", "reobserv_m 0.01", "reobserv_m", "'reobserve_m'"),
        ("object mug", "objct mug", "objct", "'object'"),
        ("interpolation_n 6", "interpolation_n six", "six", "a number"),
        ("robot p1", "robot", "\ndemo", "a name"),
        ('"the water bottle"', '"the water bottle', '"the water', 'a "quoted string"'),
        ("right SC on bottle", "right SC on bottle ]", "]", "the end of the line"),
    ],
)
def test_a_syntax_error_names_its_line_column_and_the_expected_tokens(
    old: str, new: str, needle: str, expected: str
) -> None:
    text = POURING.replace(old, new, 1)

    error = dsl_error(text)

    line, column = position_of(text, needle)
    if needle.startswith("\n"):  # the error is at the end of the previous line
        line, column = position_of(text, "robot")[0], len("robot") + 1
    assert (error.location.line, error.location.column) == (line, column)
    assert str(error).startswith(f"{SPECS / 'spec.vlb'}:{line}:{column}: syntax error: unexpected")
    assert expected in error.expected


def test_a_misspelled_keyword_gets_a_suggestion() -> None:
    error = dsl_error(POURING.replace("right SC on bottle", "right state_conditioned on bottle", 1))

    assert "did you mean 'SC'?" in error.problem


def test_an_empty_dsl_file_is_a_located_error() -> None:
    error = dsl_error("# only a comment\n")

    assert (error.location.line, error.location.column) == (1, 1)
    assert "empty" in error.problem


@pytest.mark.parametrize(
    ("old", "new", "needle", "occurrence"),
    [
        ("robot p1", "robot p1\nrobot p2", "robot", 2),
        ("oriented", "oriented unoriented", "unoriented", 1),
        ("on mug segment", "on mug on bottle segment", "on bottle segment", 1),
        ("geometry_m 0.01", "geometry_m 0.01 geometry_m 0.02", "geometry_m", 2),
    ],
)
def test_a_field_given_twice_is_located_at_the_second(
    old: str, new: str, needle: str, occurrence: int
) -> None:
    text = POURING.replace(old, new, 1)

    error = dsl_error(text)

    assert located_at(error, text, needle, occurrence)
    assert "given twice" in error.problem


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ('"the water bottle"', '"' + "w" * (MAX_STRING_CHARS + 1) + '"'),  # a prompt
        ("object mug", "object " + "m" * (MAX_STRING_CHARS + 1)),  # a bare name
    ],
)
def test_a_string_longer_than_the_limit_is_located_at_its_token(old: str, new: str) -> None:
    text = POURING.replace(old, new, 1)

    error = dsl_error(text)

    assert located_at(error, text, new.removeprefix("object "))
    assert f"a string of {MAX_STRING_CHARS + 1:,} characters, longer than the limit" in error.problem


def test_a_huge_dsl_text_is_refused_before_parsing_naming_the_limit() -> None:
    text = POURING + "# " + "x" * 100_000_000 + "\n"

    error = dsl_error(text)

    line = POURING.count("\n") + 1
    assert (error.location.line, error.location.column) == (line, MAX_SPEC_BYTES - len(POURING) + 1)
    assert f"larger than {MAX_SPEC_BYTES:,} bytes (1 MB)" in error.problem


def test_an_invalid_escape_is_located_at_the_backslash() -> None:
    text = POURING.replace('"the water bottle"', '"the \\q bottle"')

    error = dsl_error(text)

    assert located_at(error, text, "\\q")


# --------------------------------------------------------------------------- semantic errors


@pytest.mark.parametrize(
    ("old", "new", "needle", "problem"),
    [
        ("on mug segment", "on mugg segment", "mugg", "unknown object 'mugg'; did you mean 'mug'?"),
        ("9.0 to 12.5", "9.0 to 2.5", "2.5", "must be greater than start_s"),
        ("interpolation_n 6", "interpolation_n 60", "60", "out of range"),
        ("reobserve_m 0.01", "reobserve_m -1", "-1", "out of range"),
        ("task pouring", "task Pouring", "Pouring", "invalid name"),
        ("skill approach_mug", "skill approach_bottle", "approach_bottle", "duplicate skill name"),
        ('"the red mug"', '""', '""', "empty string"),
        ('object mug "the red mug"', "object mug", "object mug", "missing required field 'prompt'"),
    ],
)
def test_a_semantic_error_is_located_at_the_dsl_token(old: str, new: str, needle: str, problem: str) -> None:
    text = POURING.replace(old, new, 1)

    error = dsl_error(text)

    occurrence = 2 if needle == "approach_bottle" else 1
    assert located_at(error, text, needle, occurrence)
    assert problem in error.problem


def test_an_unknown_reused_name_is_located_at_the_reference() -> None:
    text = POURING + 'include pouring "pouring.yaml"\nobject pouring.mugg\n'

    error = dsl_error(text)

    assert located_at(error, text, "pouring.mugg")
    assert "pouring.mug" in error.choices


def test_an_unknown_include_alias_lists_the_includes() -> None:
    text = POURING + 'include pouring "pouring.yaml"\nskill pourin.pour\n'

    error = dsl_error(text)

    assert located_at(error, text, "pourin.pour")
    assert error.choices == ("pouring",)


# --------------------------------------------------------------------------- after:


def test_after_reads_one_name_or_a_comma_separated_list() -> None:
    text = POURING.replace(
        "skill approach_mug left SC on mug",
        "skill approach_mug left SC on mug after approach_bottle\nskill grasp_bottle right SC on bottle\n"
        "skill grasp_mug left SC after approach_bottle, grasp_bottle on mug",
    )

    spec = parse_spec_text(text, str(SPECS / "spec.vlb")).spec

    assert [s.after for s in spec.skills] == [
        [],
        ["approach_bottle"],
        [],
        ["approach_bottle", "grasp_bottle"],
        [],
    ]


def test_after_round_trips_between_dsl_and_yaml(tmp_path: Path) -> None:
    text = POURING.replace(
        "skill approach_mug left SC on mug", "skill approach_mug left SC on mug after approach_bottle"
    )
    dsl = tmp_path / "pouring.vlb"
    dsl.write_text(text.replace('"pouring_demo.npz"', f'"{SPECS / "pouring_demo.npz"}"'))

    yaml_text = format_spec(dsl, "yaml")
    (tmp_path / "pouring.yaml").write_text(yaml_text)

    assert (
        "{name: approach_mug, arm: left, type: state_conditioned, object: mug, after: [approach_bottle]}"
        in (yaml_text)
    )
    assert load_spec(tmp_path / "pouring.yaml").spec == load_spec(dsl).spec
    assert format_spec(tmp_path / "pouring.yaml", "dsl") == format_spec(dsl, "dsl")
    assert "skill approach_mug left SC on mug after approach_bottle\n" in format_spec(dsl, "dsl")


def test_a_bad_after_name_is_located_at_its_dsl_token() -> None:
    text = POURING.replace(
        "skill approach_mug left SC on mug", "skill approach_mug left SC on mug after approach_botle"
    )

    error = dsl_error(text)

    assert located_at(error, text, "approach_botle")
    assert "unknown skill 'approach_botle'; did you mean 'approach_bottle'?" in error.problem


# --------------------------------------------------------------------------- pace:


def test_pace_round_trips_between_dsl_and_yaml_and_compiles_to_the_demo_segments_duration(
    tmp_path: Path,
) -> None:
    text = (SPECS / "pouring.vlb").read_text()
    text = text.replace("approach_mug left SC on mug\n", "approach_mug left SC on mug pace demonstrated\n")
    dsl = tmp_path / "pouring.vlb"
    dsl.write_text(text.replace("pouring_demo.npz", str(SPECS / "pouring_demo.npz")))

    yaml_text = format_spec(dsl, "yaml")
    (tmp_path / "pouring.yaml").write_text(yaml_text)
    tree = compile_spec(load_spec(dsl))

    assert "object: mug, pace: demonstrated}" in yaml_text
    assert load_spec(tmp_path / "pouring.yaml").spec == load_spec(dsl).spec
    assert "skill approach_mug left SC on mug pace demonstrated\n" in format_spec(dsl, "dsl")
    paced = tree.skill("approach_mug")
    assert paced.min_duration_s == pytest.approx(paced.end_s - paced.start_s)
    assert all(s.min_duration_s == 0.0 for s in tree.skills if s.name != "approach_mug")


def test_a_bad_pace_is_located_at_its_dsl_token_with_the_valid_choices() -> None:
    text = POURING.replace("skill approach_mug left SC on mug", "skill approach_mug left SC on mug pace slow")

    error = dsl_error(text)

    assert located_at(error, text, "slow")
    assert "demonstrated" in str(error) and "optimal" in str(error)
