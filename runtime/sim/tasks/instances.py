"""``vlbc instances``: every task's objects with their demo and novel (OOD) instances.

What an OOD trial may draw, with the dimension each novel instance changes and one line
of what differs, straight from the tasks' declared catalogues (so the list published in
docs/results.md cannot drift from what the benchmark draws).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass

from vlbc.runtime.sim.props.variants import DEMO, Variants
from vlbc.runtime.sim.tasks.registry import make_task, task_names


@dataclass(frozen=True)
class InstanceRow:
    """One novel instance of one object of one task."""

    task: str
    object: str
    instance: str
    dimension: str
    differs: str


def instance_rows(tasks: Sequence[str]) -> list[InstanceRow]:
    """The novel instances of every object of ``tasks``, in declaration order."""
    rows = []
    for name in tasks:
        for obj, variants in make_task(name).instances.items():
            rows += [_row(name, obj, key, variants) for key in variants if key != DEMO]
    return rows


def _row(task: str, obj: str, key: str, variants: object) -> InstanceRow:
    novel = variants.novel.get(key) if isinstance(variants, Variants) else None
    if novel is None:
        return InstanceRow(task, obj, key, "?", "not declared (the task's catalogue is not a Variants)")
    return InstanceRow(task, obj, key, novel.dimension, novel.differs)


def markdown(rows: Sequence[InstanceRow]) -> str:
    """The rows as a markdown table."""
    lines = ["| task | object | instance | dimension | what differs |", "|---|---|---|---|---|"]
    lines += [f"| {r.task} | {r.object} | {r.instance} | `{r.dimension}` | {r.differs} |" for r in rows]
    return "\n".join(lines) + "\n"


def text(rows: Sequence[InstanceRow]) -> str:
    """The rows as aligned text, one instance a line."""
    return "".join(
        f"{r.task:18s} {r.object:12s} {r.instance:14s} {r.dimension:14s} {r.differs}\n" for r in rows
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``vlbc instances``."""
    parser.add_argument("task", nargs="*", help="task names (default: every registered task)")
    parser.add_argument("--markdown", action="store_true", help="print a markdown table")


def run_command(args: argparse.Namespace) -> int:
    """Print the novel instances; exit 2 (through the CLI) for an unknown task name."""
    rows = instance_rows(args.task or sorted(task_names()))
    print(markdown(rows) if args.markdown else text(rows), end="")
    return 0
