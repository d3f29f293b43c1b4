"""The value-count limit: a megabyte of tiny values is refused at the value past the limit.

How long a refusal takes is measured by ``benchmarks/bench_spec_limits.py``, not here.
"""

from __future__ import annotations

import pytest

from vlbc.compiler.errors import SourceLocation, SpecError
from vlbc.compiler.spec_limits import MAX_SPEC_BYTES, MAX_SPEC_VALUES, ValueCounter
from vlbc.compiler.spec_loader import parse_spec_text


def _refused(text: str, path: str) -> SpecError:
    with pytest.raises(SpecError) as info:
        parse_spec_text(text, path)
    return info.value


def test_the_counter_refuses_the_value_one_past_the_limit_at_its_location() -> None:
    counter = ValueCounter()
    for _ in range(MAX_SPEC_VALUES):
        counter.add(lambda: SourceLocation("never.yaml", 1, 1))

    with pytest.raises(SpecError) as info:
        counter.add(lambda: SourceLocation("spec.yaml", 7, 3))

    assert info.value.location == SourceLocation("spec.yaml", 7, 3)
    assert f"more than {MAX_SPEC_VALUES:,} values" in info.value.problem


def test_a_yaml_spec_of_200_000_zeros_is_refused_at_the_value_past_the_limit() -> None:
    head = "task: x\ndemo: d.npz\nobjects:\n"  # 5 values: task, x, demo, d.npz, objects
    text = head + "- 0\n" * 200_000
    assert len(text) <= MAX_SPEC_BYTES  # within the size limit: only the count refuses it

    error = _refused(text, "zeros.yaml")

    zero = MAX_SPEC_VALUES + 1 - 5  # the zero that passes the limit, counted from 1
    assert (error.location.line, error.location.column) == (3 + zero, 3)
    assert f"a spec of at most {MAX_SPEC_VALUES:,} values" in str(error)


def test_a_yaml_flow_list_of_zeros_is_refused_at_the_zero_past_the_limit() -> None:
    head = "task: x\ndemo: d.npz\nobjects: ["
    text = head + ", ".join(["0"] * 200_000) + "]\n"

    error = _refused(text, "zeros.yaml")

    zero = MAX_SPEC_VALUES + 1 - 5
    assert (error.location.line, error.location.column) == (3, len("objects: [") + 3 * (zero - 1) + 1)


def test_a_dsl_spec_of_tiny_statements_is_refused_at_the_token_past_the_limit() -> None:
    head = 'task x\ndemo "d.npz"\nobject a "a"\n'  # 7 values
    text = head + "skill s left SC on a\n" * 45_000  # 6 values a line, about 1 MB
    assert len(text.encode()) <= MAX_SPEC_BYTES

    error = _refused(text, "tiny.vlb")

    token = MAX_SPEC_VALUES + 1 - 7  # counted from 1 over the skill lines
    line, within = divmod(token - 1, 6)
    column = [1, 7, 9, 14, 17, 20][within]
    assert (error.location.line, error.location.column) == (3 + line + 1, column)
    assert "values (keys, names, strings and numbers)" in error.problem
