"""Fuzzing the spec loader: mutated YAML and DSL specs load or fail with a located SpecError.

Every shipped spec, in both syntaxes, is mutated (characters, tokens and lines deleted,
duplicated, swapped; plausible tokens, numbers out of range and stray characters
inserted) and loaded. Loading must return a spec or raise a SpecError whose message
starts with ``file:line:col: ``; any other exception fails the test. Mutants that still
load must convert to the other syntax and back to an equal spec.

The number of examples per syntax comes from ``VLBC_FUZZ_EXAMPLES`` (default 500, 10-20 s
for both); the full run is ``VLBC_FUZZ_EXAMPLES=5000 python -m pytest
tests/test_fuzz_specs.py`` (10,000 specs). Hypothesis is derandomized: every run
draws the same examples.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.strategies import DrawFn

from vlbc.compiler.errors import SpecError
from vlbc.compiler.fmt import format_spec
from vlbc.compiler.spec import TaskSpec
from vlbc.compiler.spec_loader import load_spec, parse_spec_text

SPECS = Path(__file__).resolve().parents[2] / "specs"
EXAMPLES = int(os.environ.get("VLBC_FUZZ_EXAMPLES", "500"))
LOCATED = re.compile(r"^.+:\d+:\d+: \S")

FUZZ_SETTINGS = settings(
    max_examples=EXAMPLES,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# Tokens of both syntaxes, values out of range and characters that break parsers.
PLAUSIBLE = [
    *(":", "- ", "{", "}", "[", "]", ",", '"', "'", "#", "\\", "\n", "  ", "\t", "|", ">", "?", "..", "."),
    *("&a ", "*a", "!!python/object:os.system ", "!tag ", "<<: ", "---\n", "...\n", "%YAML 1.1\n"),
    *("name: ", "prompt: ", "kind: ", "anchor: ", "orientation: ", "arm: ", "type: ", "object: "),
    *("segment: ", "{start_s: 3.0, end_s: 1.0}", "use: ", "pouring.mug", "unscrew.nothing", "include: "),
    *("version ", "task ", "robot ", "demo ", "object ", "skill ", "include ", "tolerances ", "to "),
    *("rigid ", "articulated ", "contact_point ", "oriented ", "unoriented ", "left ", "both ", "SI ", "SC "),
    *(
        "on ",
        "as ",
        "segment ",
        "auto ",
        "reobserve_m ",
        "geometry_m ",
        "base_m ",
        "z_m ",
        "interpolation_n ",
    ),
    *('"pouring.yaml"', '"unscrew.vlb"', '""', '"\\u00e9"', '"\\q"', '"', "yes", "no", "null", "~", "true"),
    *("0", "-1", "1e999", "-0.0", "51", "99999999999999999999", "1_000", ".5", "0x1F", "2001-01-01", "nan"),
    *("\x00", "\ufeff", "\u2028", "é", "😀", "\x85", "\udcff"),  # \udcff: the byte 0xff (invalid UTF-8)
]
OUT_OF_RANGE = ["0", "-0.01", "-1", "51", "1e999", "1e-400", "100000", "0.0", "-5", "3.5"]
WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_+.\-]*")
NUMBER = re.compile(r"-?\d+(\.\d+)?")


def _index(draw: DrawFn, text: str) -> int:
    return draw(st.integers(0, len(text)))


def delete_chars(draw: DrawFn, text: str) -> str:
    i = _index(draw, text)
    return text[:i] + text[i + draw(st.integers(1, 12)) :]


def duplicate_chars(draw: DrawFn, text: str) -> str:
    i, j = sorted((_index(draw, text), _index(draw, text)))
    return text[:j] + text[i:j][:40] + text[j:]


def insert_token(draw: DrawFn, text: str) -> str:
    i = _index(draw, text)
    return text[:i] + draw(st.sampled_from(PLAUSIBLE)) + text[i:]


def insert_characters(draw: DrawFn, text: str) -> str:
    i = _index(draw, text)
    return text[:i] + draw(st.text(max_size=4)) + text[i:]


def _lines(text: str) -> list[str]:
    return text.splitlines(keepends=True) or [""]


def delete_line(draw: DrawFn, text: str) -> str:
    lines = _lines(text)
    del lines[draw(st.integers(0, len(lines) - 1))]
    return "".join(lines)


def duplicate_line(draw: DrawFn, text: str) -> str:
    lines = _lines(text)
    i = draw(st.integers(0, len(lines) - 1))
    lines.insert(draw(st.integers(0, len(lines))), lines[i])
    return "".join(lines)


def swap_lines(draw: DrawFn, text: str) -> str:
    lines = _lines(text)
    i = draw(st.integers(0, len(lines) - 1))
    j = draw(st.integers(0, len(lines) - 1))
    lines[i], lines[j] = lines[j], lines[i]
    return "".join(lines)


def _replace_match(draw: DrawFn, text: str, pattern: re.Pattern[str], choices: list[str]) -> str:
    matches = list(pattern.finditer(text))
    if not matches:
        return text
    match = matches[draw(st.integers(0, len(matches) - 1))]
    return text[: match.start()] + draw(st.sampled_from(choices)) + text[match.end() :]


def replace_word(draw: DrawFn, text: str) -> str:
    words = sorted(set(WORD.findall(text)))
    return _replace_match(draw, text, WORD, [*words, *PLAUSIBLE])


def replace_number(draw: DrawFn, text: str) -> str:
    return _replace_match(draw, text, NUMBER, OUT_OF_RANGE)


MUTATIONS = [
    delete_chars,
    duplicate_chars,
    insert_token,
    insert_characters,
    delete_line,
    duplicate_line,
    swap_lines,
    replace_word,
    replace_word,
    replace_number,
]


@st.composite
def mutants(draw: DrawFn, sources: list[str]) -> str:
    text = draw(st.sampled_from(sources))
    for _ in range(draw(st.integers(1, 4))):
        mutate = draw(st.sampled_from(MUTATIONS))
        text = mutate(draw, text)
    return text


YAML_SOURCES = [p.read_text(encoding="utf-8") for p in sorted(SPECS.glob("*.yaml"))]
DSL_SOURCES = [format_spec(p, "dsl") for p in sorted(SPECS.glob("*.yaml"))]


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A scratch folder with the shipped specs, so that includes resolve."""
    path = tmp_path_factory.mktemp("fuzz")
    for spec in SPECS.glob("*.yaml"):
        shutil.copy(spec, path / spec.name)
    return path


def load_or_located_error(path: Path, text: str) -> None:
    """Load a mutant: a spec that converts back and forth, or a located SpecError."""
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    try:
        loaded = load_spec(path)
    except SpecError as exc:
        message = str(exc)
        assert LOCATED.match(message), message
        assert message.startswith(f"{exc.location}: "), message
        return
    assert isinstance(loaded.spec, TaskSpec)
    other = "yaml" if path.suffix == ".vlb" else "dsl"
    converted = format_spec(path, other)
    back = parse_spec_text(
        converted, str(path.with_name("converted." + ("vlb" if other == "dsl" else "yaml")))
    )
    assert back.spec == loaded.spec, converted


@FUZZ_SETTINGS
@given(text=mutants(YAML_SOURCES))
def test_mutated_yaml_specs_load_or_fail_with_a_located_error(folder: Path, text: str) -> None:
    load_or_located_error(folder / "fuzz.yaml", text)


@FUZZ_SETTINGS
@given(text=mutants(DSL_SOURCES))
def test_mutated_dsl_specs_load_or_fail_with_a_located_error(folder: Path, text: str) -> None:
    load_or_located_error(folder / "fuzz.vlb", text)
