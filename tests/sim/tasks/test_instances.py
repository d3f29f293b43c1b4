"""`vlbc instances`: the OOD catalogue of every task, with what differs."""

from __future__ import annotations

import pytest

from vlbc.runtime import cli
from vlbc.runtime.sim.tasks.instances import instance_rows
from vlbc.runtime.sim.tasks.registry import make_task, task_names


def test_every_novel_instance_of_every_task_says_what_differs() -> None:
    rows = instance_rows(sorted(task_names()))
    assert rows and all(r.dimension != "?" and r.differs for r in rows)
    expected = sum(len(v) - 1 for name in task_names() for v in make_task(name).instances.values())
    assert len(rows) == expected


def test_the_command_prints_a_markdown_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["instances", "pouring", "--markdown"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("| task | object | instance | dimension | what differs |")
    assert "| pouring | mug | no_handle | `handle` | no handle |" in out


def test_an_unknown_task_is_bad_input() -> None:
    assert cli.main(["instances", "no_such_task"]) == 2
