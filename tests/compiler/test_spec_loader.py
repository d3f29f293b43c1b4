"""Tests of vlbc.compiler.spec_loader: valid specs load, every user mistake is a located SpecError."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from vlbc.compiler.errors import SourceLocation, SpecError
from vlbc.compiler.spec import AnchorType, Arm, ObjectKind, SegmentOverride, SkillType
from vlbc.compiler.spec_limits import MAX_NESTING_DEPTH, MAX_SPEC_BYTES, MAX_STRING_CHARS
from vlbc.compiler.spec_loader import (
    LoadedSpec,
    load_spec,
    parse_spec_text,
    read_document,
    spec_json_schema,
    spec_syntax,
    validate_document,
)

POURING = """\
version: 1
task: pouring
description: Pour the water from the bottle into the mug.
robot: p1
demo: pouring_demo.npz
objects:
  - name: bottle
    prompt: the water bottle
    kind: rigid
    anchor: centroid
  - name: mug
    prompt: the mug
    kind: rigid
    anchor: centroid
    orientation: true
skills:
  - {name: approach_bottle, arm: right, type: state_conditioned, object: bottle}
  - {name: approach_mug, arm: left, type: state_conditioned, object: mug}
  - name: pour
    arm: both
    type: state_invariant
    object: mug
    segment: {start_s: 9.0, end_s: 12.5}
tolerances: {reobserve_m: 0.01, geometry_m: 0.01}
interpolation_n: 6
compensation: {base_m: 0.02, z_m: 0.01}
"""

MINIMAL = """\
task: wiping
demo: wiping_demo.npz
objects:
  - name: sponge
    prompt: the yellow sponge
skills:
  - name: wipe
    arm: right
    type: state_conditioned
    object: sponge
"""


def write_spec(tmp_path: Path, text: str, name: str = "spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def spec_error(tmp_path: Path, text: str) -> SpecError:
    return load_error(write_spec(tmp_path, text))


def load_error(path: Path) -> SpecError:
    with pytest.raises(SpecError) as info:
        load_spec(path)
    return info.value


def position_of(text: str, needle: str, occurrence: int = 1) -> tuple[int, int]:
    """1-based line and column of the ``occurrence``-th ``needle`` in ``text``."""
    index = -1
    for _ in range(occurrence):
        index = text.index(needle, index + 1)
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def value_position(text: str, before: str, value: str, occurrence: int = 1) -> tuple[int, int]:
    """1-based line and column of ``value`` where it follows ``before`` in ``text``."""
    line, column = position_of(text, before + value, occurrence)
    return line, column + len(before)


def assert_located(err: SpecError, path: Path, line: int, column: int) -> None:
    assert (err.location.line, err.location.column) == (line, column)
    assert err.location.path == str(path)
    assert str(err).startswith(f"{path}:{line}:{column}: ")


# --------------------------------------------------------------------------- valid specs


def test_valid_spec_loads_objects_skills_and_values(tmp_path: Path) -> None:
    loaded = load_spec(write_spec(tmp_path, POURING))

    spec = loaded.spec
    assert spec.task == "pouring"
    assert spec.object_names == ("bottle", "mug")
    assert spec.object("mug").orientation is True
    assert spec.object("bottle").kind is ObjectKind.RIGID
    assert [s.name for s in spec.skills] == ["approach_bottle", "approach_mug", "pour"]
    assert [s.arm for s in spec.skills] == [Arm.RIGHT, Arm.LEFT, Arm.BOTH]
    assert spec.skills[2].type is SkillType.STATE_INVARIANT
    assert spec.skills[0].segment == "auto"
    assert spec.skills[2].segment == SegmentOverride(start_s=9.0, end_s=12.5)
    assert spec.compensation.base_m == 0.02


def test_omitted_fields_take_their_defaults(tmp_path: Path) -> None:
    spec = load_spec(write_spec(tmp_path, MINIMAL)).spec

    assert spec.version == 1
    assert spec.robot == "p1"
    assert spec.tolerances.reobserve_m == 0.01
    assert spec.tolerances.geometry_m == 0.01
    assert spec.interpolation_n == 6
    assert spec.objects[0].kind is ObjectKind.RIGID
    assert spec.objects[0].anchor is AnchorType.CENTROID
    assert spec.objects[0].orientation is False
    assert spec.skills[0].segment == "auto"


def test_demo_path_is_resolved_relative_to_the_spec_directory(tmp_path: Path) -> None:
    (tmp_path / "specs").mkdir()
    loaded = load_spec(write_spec(tmp_path, POURING, "specs/pouring.yaml"))

    assert loaded.path == tmp_path / "specs" / "pouring.yaml"
    assert loaded.demo_path == tmp_path / "specs" / "pouring_demo.npz"


def test_locations_point_at_values_and_locate_falls_back_to_the_parent(tmp_path: Path) -> None:
    loaded = load_spec(write_spec(tmp_path, POURING))

    end_s = loaded.locate(("skills", 2, "segment", "end_s"))
    assert end_s == loaded.locations[("skills", 2, "segment", "end_s")]
    assert (end_s.line, end_s.column) == position_of(POURING, "12.5")
    # orientation is not written for the bottle: located at the bottle's mapping.
    assert loaded.locate(("objects", 0, "orientation")) == loaded.locations[("objects", 0)]
    assert loaded.key_locations[("task",)].line == 2


def test_parse_spec_text_uses_the_given_name_in_locations() -> None:
    loaded = parse_spec_text(POURING, "inline.yaml")

    assert isinstance(loaded, LoadedSpec)
    assert loaded.locate(("task",)).path == "inline.yaml"
    with pytest.raises(SpecError, match=r"^inline\.yaml:2:7: "):
        parse_spec_text(POURING.replace("task: pouring", "task: 12"), "inline.yaml")


def test_json_schema_describes_the_spec_for_editors() -> None:
    schema = spec_json_schema()

    assert schema["$schema"].startswith("https://json-schema.org/")
    assert schema["title"]
    assert {"task", "demo", "objects", "skills"} <= set(schema["required"])
    assert "interpolation_n" in schema["properties"]
    json.dumps(schema)


# --------------------------------------------------------------------------- semantic errors


def test_misspelled_object_in_a_skill_is_located_and_lists_declared_objects(tmp_path: Path) -> None:
    text = POURING.replace("object: bottle}", "object: bottel}")
    err = spec_error(tmp_path, text)

    line, column = position_of(text, "bottel")
    assert_located(err, tmp_path / "spec.yaml", line, column)
    assert (line, column) == (17, 74)
    assert "unknown object 'bottel'" in err.problem
    assert "did you mean 'bottle'?" in err.problem
    assert err.choices == ("bottle", "mug")
    assert "valid choices: bottle, mug" in str(err)


def test_unknown_object_far_from_any_name_gets_no_suggestion(tmp_path: Path) -> None:
    text = POURING.replace("    object: mug\n", "    object: table\n")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "table"))
    assert "did you mean" not in err.problem
    assert err.choices == ("bottle", "mug")


def test_duplicate_object_name_is_located_at_the_second_declaration(tmp_path: Path) -> None:
    text = POURING.replace("name: mug", "name: bottle")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *value_position(text, "name: ", "bottle", 2))
    assert "duplicate object name 'bottle'" in err.problem


def test_duplicate_skill_name_is_located_at_the_second_declaration(tmp_path: Path) -> None:
    text = POURING.replace("name: approach_mug", "name: approach_bottle")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "approach_bottle", 2))
    assert "duplicate skill name 'approach_bottle'" in err.problem


# --------------------------------------------------------------------------- validation errors


@pytest.mark.parametrize(
    ("old", "new", "bad", "choices"),
    [
        ("arm: both", "arm: bth", "bth", ("left", "right", "both", "either")),
        ("type: state_invariant", "type: invariant", "invariant", ("state_invariant", "state_conditioned")),
        (
            "anchor: centroid\n    orientation",
            "anchor: middle\n    orientation",
            "middle",
            ("centroid", "contact_point", "corner", "quantile"),
        ),
        (
            "kind: rigid\n    anchor: centroid\n    orientation",
            "kind: soft\n    anchor: centroid\n    orientation",
            "soft",
            ("rigid", "articulated", "deformable"),
        ),
    ],
)
def test_bad_enum_value_is_located_and_lists_the_choices(
    tmp_path: Path, old: str, new: str, bad: str, choices: tuple[str, ...]
) -> None:
    text = POURING.replace(old, new)
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, bad))
    assert err.choices == choices
    assert f"valid choices: {', '.join(choices)}" in str(err)


def test_misspelled_enum_value_gets_a_suggestion(tmp_path: Path) -> None:
    err = spec_error(tmp_path, POURING.replace("arm: both", "arm: bth"))

    assert "did you mean 'both'?" in err.problem


def test_unsupported_version_lists_the_supported_one(tmp_path: Path) -> None:
    err = spec_error(tmp_path, POURING.replace("version: 1", "version: 2"))

    assert_located(err, tmp_path / "spec.yaml", 1, 10)
    assert err.choices == ("1",)


def test_part_of_an_undeclared_object_is_named_with_the_declared_ones(tmp_path: Path) -> None:
    text = POURING.replace("    orientation: true\n", "    orientation: true\n    part_of: bottel\n", 1)
    err = spec_error(tmp_path, text)

    assert "part_of: unknown object 'bottel'" in err.problem
    assert "bottle" in err.choices


def test_unknown_field_is_located_at_the_key_and_lists_valid_fields(tmp_path: Path) -> None:
    text = POURING.replace("    orientation: true\n", "    orientation: true\n    colour: red\n")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "colour"))
    assert "unknown field 'colour'" in err.problem
    assert err.choices == ("name", "prompt", "kind", "anchor", "orientation", "part_of")


def test_misspelled_field_is_reported_as_unknown_before_the_missing_one(tmp_path: Path) -> None:
    text = POURING.replace("prompt: the mug", "promt: the mug")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "promt"))
    assert "did you mean 'prompt'?" in err.problem


def test_unknown_top_level_field_lists_the_spec_fields(tmp_path: Path) -> None:
    err = spec_error(tmp_path, POURING + "speed: 2\n")

    assert_located(err, tmp_path / "spec.yaml", 27, 1)
    assert "task" in err.choices
    assert "interpolation_n" in err.choices


def test_missing_field_is_located_at_its_mapping_and_named(tmp_path: Path) -> None:
    text = POURING.replace("    arm: both\n", "")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "name: pour"))
    assert "missing required field 'arm'" in err.problem
    assert "skills[2]" in err.problem


def test_missing_top_level_field_is_named(tmp_path: Path) -> None:
    err = spec_error(tmp_path, POURING.replace("demo: pouring_demo.npz\n", ""))

    assert_located(err, tmp_path / "spec.yaml", 1, 1)
    assert "missing required field 'demo'" in err.problem


def test_first_error_in_file_order_is_reported(tmp_path: Path) -> None:
    text = POURING.replace("interpolation_n: 6", "interpolation_n: many").replace(
        "kind: rigid", "kind: hard", 1
    )
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "hard"))


@pytest.mark.parametrize(
    ("old", "new", "bad", "expected"),
    [
        ("task: pouring", "task: 12", "12", "a string"),
        ("interpolation_n: 6", "interpolation_n: many", "many", "an integer"),
        ("interpolation_n: 6", "interpolation_n: 6.5", "6.5", "a whole number"),
        ("z_m: 0.01", "z_m: lots", "lots", "a number"),
        ("orientation: true", "orientation: maybe", "maybe", "true or false"),
        ("tolerances: {reobserve_m: 0.01, geometry_m: 0.01}", "tolerances: tight", "tight", "a mapping"),
    ],
)
def test_wrong_type_is_located_and_says_what_was_expected(
    tmp_path: Path, old: str, new: str, bad: str, expected: str
) -> None:
    text = POURING.replace(old, new)
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, bad))
    assert err.expected == expected
    assert f"expected {expected}" in str(err)


def test_yaml_boolean_where_a_string_is_expected_suggests_quoting(tmp_path: Path) -> None:
    err = spec_error(tmp_path, POURING.replace("robot: p1", "robot: no"))

    assert_located(err, tmp_path / "spec.yaml", 4, 8)
    assert "quote" in err.problem


def test_out_of_range_number_states_the_bound(tmp_path: Path) -> None:
    text = POURING.replace("reobserve_m: 0.01", "reobserve_m: 0")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *value_position(text, "reobserve_m: ", "0"))
    assert err.expected == "a number > 0.0"


def test_invalid_name_describes_the_allowed_form(tmp_path: Path) -> None:
    text = POURING.replace("name: pour", "name: Pour")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *value_position(text, "name: ", "Pour"))
    assert "lowercase" in err.expected


def test_empty_object_list_is_rejected(tmp_path: Path) -> None:
    text = MINIMAL.replace("objects:\n  - name: sponge\n    prompt: the yellow sponge\n", "objects: []\n")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "[]"))
    assert "at least 1" in err.expected


def test_spec_that_is_not_a_mapping_is_rejected(tmp_path: Path) -> None:
    err = spec_error(tmp_path, "- task: pouring\n")

    assert_located(err, tmp_path / "spec.yaml", 1, 1)
    assert "mapping" in err.problem


# --------------------------------------------------------------------------- segments


def test_segment_with_end_not_after_start_is_located_at_end_s(tmp_path: Path) -> None:
    text = POURING.replace("end_s: 12.5", "end_s: 9.0")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "9.0", 2))
    assert "end_s" in err.problem
    assert "greater than start_s" in err.problem


def test_segment_with_unknown_string_says_auto_or_mapping(tmp_path: Path) -> None:
    text = POURING.replace("segment: {start_s: 9.0, end_s: 12.5}", "segment: automatic")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "automatic"))
    assert "'auto'" in err.expected
    assert "start_s" in err.expected


def test_segment_mapping_missing_end_s_names_the_field(tmp_path: Path) -> None:
    text = POURING.replace("segment: {start_s: 9.0, end_s: 12.5}", "segment: {start_s: 9.0}")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "{start_s"))
    assert "missing required field 'end_s'" in err.problem
    assert "auto" not in err.problem


def test_segment_auto_is_accepted(tmp_path: Path) -> None:
    text = POURING.replace("segment: {start_s: 9.0, end_s: 12.5}", "segment: auto")

    assert load_spec(write_spec(tmp_path, text)).spec.skills[2].segment == "auto"


# --------------------------------------------------------------------------- YAML-level errors


def test_duplicate_key_is_located_at_the_second_key(tmp_path: Path) -> None:
    text = POURING.replace("    arm: both\n", "    arm: both\n    arm: left\n")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *value_position(text, "    ", "arm: left\n"))
    assert "duplicate key 'arm'" in err.problem


def test_python_object_tag_is_rejected_without_executing(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    text = POURING.replace("task: pouring", f"task: !!python/object/apply:os.system ['touch {marker}']")
    err = spec_error(tmp_path, text)

    assert not marker.exists()
    assert_located(err, tmp_path / "spec.yaml", 2, 7)
    assert "!!python/object/apply:os.system" in err.problem


def test_tag_on_the_whole_document_is_rejected_without_executing(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    err = spec_error(tmp_path, f"!!python/object/apply:os.system ['touch {marker}']\n")

    assert not marker.exists()
    assert_located(err, tmp_path / "spec.yaml", 1, 1)


def test_alias_is_rejected_with_location(tmp_path: Path) -> None:
    text = POURING.replace("tolerances: {", "tolerances: &tol {").replace(
        "compensation: {base_m: 0.02, z_m: 0.01}", "compensation: *tol"
    )
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "*tol"))


@pytest.mark.parametrize("key", ["1", "on", "[a, b]"])
def test_non_string_key_is_rejected_with_location(tmp_path: Path, key: str) -> None:
    text = POURING.replace("robot: p1", f"? {key}\n: p1")
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", 4, 3)
    assert "key" in err.problem


def test_yaml_syntax_error_is_located_at_yamls_mark(tmp_path: Path) -> None:
    text = POURING.replace("  - name: mug", "  - name: mug: cup")
    err = spec_error(tmp_path, text)

    line, column = position_of(text, "name: mug: cup")
    assert_located(err, tmp_path / "spec.yaml", line, column + len("name: mug"))
    assert "YAML syntax error" in err.problem


def test_unclosed_flow_mapping_is_a_located_syntax_error(tmp_path: Path) -> None:
    err = spec_error(tmp_path, POURING.replace("z_m: 0.01}", "z_m: 0.01"))

    assert err.location.line >= 26
    assert "YAML syntax error" in err.problem


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n"])
def test_empty_file_is_rejected(tmp_path: Path, text: str) -> None:
    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", 1, 1)
    assert "empty" in err.problem


def test_missing_file_is_a_spec_error(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    with pytest.raises(SpecError) as info:
        load_spec(path)

    assert_located(info.value, path, 1, 1)
    assert "not found" in info.value.problem


def test_directory_instead_of_file_is_a_spec_error(tmp_path: Path) -> None:
    with pytest.raises(SpecError, match="directory"):
        load_spec(tmp_path)


def test_non_utf8_file_is_a_located_spec_error(tmp_path: Path) -> None:
    path = tmp_path / "spec.yaml"
    path.write_bytes(b"version: 1\ntask: \xff\n")
    with pytest.raises(SpecError) as info:
        load_spec(path)

    assert_located(info.value, path, 2, 7)


def test_deeply_nested_yaml_is_a_spec_error() -> None:
    with pytest.raises(SpecError, match="nested too deeply"):
        parse_spec_text("task: " + "[" * 5000 + "]" * 5000)


def test_a_deeply_nested_flow_list_is_located_where_it_passes_the_nesting_limit() -> None:
    text = "task: " + "[" * 500 + "]" * 500

    with pytest.raises(SpecError) as info:
        parse_spec_text(text, "deep.yaml")

    # the root mapping is level 1, the first '[' (column 7) level 2: level 33 opens at column 38
    column = 7 + MAX_NESTING_DEPTH - 1
    assert (info.value.location.line, info.value.location.column) == (1, column)
    assert f"the limit is {MAX_NESTING_DEPTH} levels" in info.value.problem
    assert str(info.value).startswith(f"deep.yaml:1:{column}: the spec is nested too deeply")


def test_a_deeply_nested_block_mapping_is_located_at_the_first_key_past_the_limit(tmp_path: Path) -> None:
    text = "".join("  " * level + "a:\n" for level in range(300)) + "  " * 300 + "b\n"

    err = spec_error(tmp_path, text)

    # mapping level k (root = 1) starts at the key on line k, indented 2 * (k - 1)
    level = MAX_NESTING_DEPTH + 1
    assert_located(err, tmp_path / "spec.yaml", level, 2 * (level - 1) + 1)
    assert f"level {level}, the limit is {MAX_NESTING_DEPTH} levels" in err.problem


def test_nesting_up_to_the_limit_reaches_validation() -> None:
    inner = "[" * (MAX_NESTING_DEPTH - 1) + "]" * (MAX_NESTING_DEPTH - 1)

    with pytest.raises(SpecError) as info:
        parse_spec_text("task: " + inner)

    assert "nested" not in info.value.problem and "task" in info.value.problem


def test_a_huge_spec_text_is_refused_before_parsing_naming_the_limit() -> None:
    text = "task: " + "x" * 100_000_000  # 100 MB

    with pytest.raises(SpecError) as info:
        parse_spec_text(text, "huge.yaml")

    assert (info.value.location.line, info.value.location.column) == (1, MAX_SPEC_BYTES + 1)
    assert f"larger than {MAX_SPEC_BYTES:,} bytes (1 MB)" in str(info.value)


def test_a_huge_spec_file_is_refused_at_the_line_where_it_passes_the_size_limit(tmp_path: Path) -> None:
    path = tmp_path / "huge.yaml"
    line = "# " + "y" * 97 + "\n"  # 100 bytes
    with path.open("wb") as file:
        file.write(MINIMAL.encode() + line.encode() * 20_000)  # past the limit after ~10 000 lines
        file.truncate(100_000_000)  # a sparse 100 MB file: the reader must stop at the limit

    err = load_error(path)

    past = MAX_SPEC_BYTES - len(MINIMAL.encode())
    assert_located(err, path, MINIMAL.count("\n") + past // len(line) + 1, past % len(line) + 1)
    assert f"at most {MAX_SPEC_BYTES:,} bytes" in str(err)


def test_a_multibyte_character_split_by_the_size_limit_is_located_at_its_start() -> None:
    text = "task: " + "x" * (MAX_SPEC_BYTES - 7) + "é"  # é's two bytes straddle the limit

    with pytest.raises(SpecError) as info:
        parse_spec_text(text)

    assert (info.value.location.line, info.value.location.column) == (1, MAX_SPEC_BYTES)


def test_a_string_longer_than_the_limit_is_refused_at_the_string(tmp_path: Path) -> None:
    text = MINIMAL.replace("the yellow sponge", "s" * (MAX_STRING_CHARS + 1))

    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "sss"))
    assert f"a string of {MAX_STRING_CHARS + 1:,} characters" in err.problem
    assert f"at most {MAX_STRING_CHARS:,} characters" in str(err)


def test_a_string_at_the_limit_is_accepted() -> None:
    text = MINIMAL.replace("the yellow sponge", "s" * MAX_STRING_CHARS)

    assert parse_spec_text(text).spec.objects[0].prompt == "s" * MAX_STRING_CHARS


def test_an_integer_beyond_pythons_digit_limit_is_a_located_spec_error(tmp_path: Path) -> None:
    text = MINIMAL + "interpolation_n: " + "9" * 5000 + "\n"

    err = spec_error(tmp_path, text)

    assert_located(err, tmp_path / "spec.yaml", *position_of(text, "9999"))
    assert "too long" in err.problem


def test_the_suffix_selects_the_syntax(tmp_path: Path) -> None:
    dsl = 'task wiping\ndemo "wiping_demo.npz"\nobject sponge "the yellow sponge"\n'
    dsl += "skill wipe right SC on sponge\n"
    path = write_spec(tmp_path, dsl, "spec.vlb")

    assert spec_syntax(path) == "dsl" and spec_syntax(tmp_path / "spec.yaml") == "yaml"
    assert load_spec(path).spec == parse_spec_text(MINIMAL).spec


def test_read_document_keeps_positions_without_validating(tmp_path: Path) -> None:
    path = write_spec(tmp_path, MINIMAL.replace("arm: right", "arm: middle"))

    document = read_document(path)

    assert isinstance(document.root, dict) and document.root["skills"][0]["arm"] == "middle"
    assert document.locate(("skills", 0, "arm")) == SourceLocation(str(path), 8, 10)
    with pytest.raises(SpecError, match="invalid value 'middle'"):
        validate_document(document)
