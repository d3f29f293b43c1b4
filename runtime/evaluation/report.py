"""Eval reports: the paper's Table B layout, failure classes and CSV, from eval JSON records.

Every function takes the cells of the eval JSON that ``vlbc eval --json`` writes (one per
task × setting × method group), so tables can be rebuilt from saved results with ``vlbc table``.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from vlbc.compiler.errors import VlbcError
from vlbc.runtime.tree.context import FAILURE_CLASSES, RunOptions

Record = Mapping[str, Any]

_DEFAULTS = RunOptions().__dict__
_FLAGS = {
    "closed_loop": "no closed loop",
    "repair": "no repair",
    "collision_compensation": "no collision comp.",
    "state_aware": "no state-aware",
}


EVAL_SCHEMA_VERSION = 2
"""The version of the eval JSON ``vlbc eval --json`` writes: ``{"schema_version": 2, "cells": [...]}``.

Version 1 (before it) was one cell object for a single cell, else a list of cells;
:func:`read_results` reads both."""
RECORD_KEYS = ("task", "setting", "method", "trials", "successes", "episodes")
"""The keys every cell of an eval JSON has (``vlbc table`` needs them)."""
EPISODE_KEYS = ("seed", "success", "repairs", "sim_time_s", "wall_s", "reason")


class ResultsFileError(VlbcError):
    """A file given to ``vlbc table`` is not an eval JSON written by ``vlbc eval --json``.

    Args:
        path: the file.
        problem: what it is instead.
    """

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"{path}: not an eval result: {problem}; give files written by `vlbc eval --json`")


def read_results(path: Path) -> list[Record]:
    """The cells of an eval JSON written by ``vlbc eval --json``.

    Reads the current shape (``{"schema_version": 2, "cells": [...]}``) and the version-1
    shapes the older results files have (one cell object, or a list of cells).

    Raises:
        ResultsFileError: missing, unreadable, not JSON (a spec, a trace), another schema
            version, or cells without the :data:`RECORD_KEYS`.
    """
    if path.suffix in (".yaml", ".yml", ".vlb"):
        raise ResultsFileError(str(path), "this is a task spec (run `vlbc eval` on it first)")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ResultsFileError(str(path), "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultsFileError(str(path), f"cannot read it ({exc})") from None
    except RecursionError:
        raise ResultsFileError(str(path), "nested too deeply") from None
    except json.JSONDecodeError as exc:
        raise ResultsFileError(str(path), f"invalid JSON at {exc.lineno}:{exc.colno} ({exc.msg})") from None
    cells = _cells(str(path), data)
    for where, cell in cells:
        _check_cell(str(path), where, cell)
    return [cell for _, cell in cells]


def _cells(path: str, data: object) -> list[tuple[str, Any]]:
    """The cells of a parsed eval JSON of any known shape, each with how a message names it."""
    if isinstance(data, list):
        return [(f"cell {i}", cell) for i, cell in enumerate(data)]
    if not isinstance(data, dict):
        raise ResultsFileError(
            path,
            f'it is a JSON {type(data).__name__}, expected an object {{"schema_version":'
            f' {EVAL_SCHEMA_VERSION}, "cells": [...]}}',
        )
    if "schema_version" not in data and "cells" not in data:
        return [("the record", data)]  # version 1: a single cell
    version = data.get("schema_version")
    if version != EVAL_SCHEMA_VERSION:
        raise ResultsFileError(
            path,
            f"schema_version {version!r} is not one this vlbc reads (valid: {EVAL_SCHEMA_VERSION},"
            " or the older single cell or list of cells)",
        )
    cells = data.get("cells")
    if not isinstance(cells, list):
        raise ResultsFileError(path, f"'cells' is a JSON {type(cells).__name__}, expected a list of cells")
    return [(f"cell {i}", cell) for i, cell in enumerate(cells)]


def _check_cell(path: str, where: str, cell: object) -> None:
    """Refuse a cell without the :data:`RECORD_KEYS` or with episodes without the :data:`EPISODE_KEYS`."""
    if not isinstance(cell, dict):
        raise ResultsFileError(path, f"{where} is a JSON {type(cell).__name__}, expected an object")
    missing = [k for k in RECORD_KEYS if k not in cell]
    if missing:
        raise ResultsFileError(path, f"{where} lacks {', '.join(missing)}")
    episodes = cell["episodes"]
    if not isinstance(episodes, list) or any(
        not isinstance(e, dict) or any(k not in e for k in EPISODE_KEYS) for e in episodes
    ):
        raise ResultsFileError(path, f"{where}: episodes need {', '.join(EPISODE_KEYS)}")


def column(record: Record) -> str:
    """Column label: method, setting, and the switches that differ from the full method."""
    parts = [record["method"]]
    options = record.get("options", {})
    parts += [label for key, label in _FLAGS.items() if options.get(key, _DEFAULTS[key]) != _DEFAULTS[key]]
    retries = options.get("grasp_retries", _DEFAULTS["grasp_retries"])
    if retries != _DEFAULTS["grasp_retries"]:
        parts.append("no grasp retry" if retries == 0 else f"{retries} grasp retries")
    if options.get("interpolation_n"):
        parts.append(f"n={options['interpolation_n']}")
    if options.get("mask_noise_px"):
        parts.append(f"noise {options['mask_noise_px']} px")
    if record.get("interference"):
        parts.append(f"interference {record['interference']}")
    if record.get("perception", "oracle") != "oracle":
        parts.append(f"{record['perception']} perception")
    if record.get("robot"):
        parts.append(f"on {record['robot']}")
    if record.get("lighting", "normal") != "normal":
        parts.append(f"{record['lighting']} lighting")
    if record.get("consecutive"):
        parts.append(f"{record['consecutive']} consecutive")
    return f"{', '.join(parts)} · {record['setting'].upper()}"


def _ordered(values: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(values))


def latest_records(records: Sequence[Record]) -> list[Record]:
    """The records with one per task and column: a later record supersedes an earlier one.

    ``vlbc table OLD.json NEW.json`` thus shows a task re-measured in ``NEW.json`` once,
    with its new numbers, in the place its first record had.
    """
    latest = {(r["task"], column(r)): r for r in records}
    return [latest[key] for key in dict.fromkeys((r["task"], column(r)) for r in records)]


def success_table(records: Sequence[Record]) -> str:
    """Markdown: one row per task, one column per method/setting/ablation, and the average row."""
    cols = _ordered([column(r) for r in records])
    cells = {(r["task"], column(r)): r for r in records}
    rows = ["| task | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    for task in _ordered([r["task"] for r in records]):
        rows.append(f"| {task} | " + " | ".join(_fmt(cells.get((task, c))) for c in cols) + " |")
    rows.append(
        "| **average** | " + " | ".join(_average([r for r in records if column(r) == c]) for c in cols) + " |"
    )
    return "\n".join(rows)


def _fmt(record: Record | None) -> str:
    return "–" if record is None else f"{record['successes']}/{record['trials']}"


def _average(group: Sequence[Record]) -> str:
    rate = sum(r["successes"] for r in group) / max(1, sum(r["trials"] for r in group))
    return f"**{100 * rate:.1f} %**"


def failure_table(records: Sequence[Record]) -> str:
    """Markdown: failed episodes per task by failure class."""
    rows = [
        "| task | " + " | ".join(FAILURE_CLASSES) + " | failed |",
        "|---|" + "---|" * (len(FAILURE_CLASSES) + 1),
    ]
    for task in _ordered([r["task"] for r in records]):
        failed = [e for r in records if r["task"] == task for e in r["episodes"] if not e["success"]]
        counts = [sum(e.get("failure_class") == c for e in failed) for c in FAILURE_CLASSES]
        rows.append(f"| {task} | " + " | ".join(map(str, counts)) + f" | {len(failed)} |")
    return "\n".join(rows)


CSV_COLUMNS = (
    "task",
    "column",
    "seed",
    "success",
    "failure_class",
    "repairs",
    "sim_time_s",
    "wall_s",
    "reason",
)


def episodes_csv(records: Sequence[Record]) -> str:
    """One CSV row per episode."""
    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow(CSV_COLUMNS)
    for r in records:
        for e in r["episodes"]:
            writer.writerow(
                [
                    r["task"],
                    column(r),
                    e["seed"],
                    int(e["success"]),
                    e.get("failure_class") or "",
                    e["repairs"],
                    e["sim_time_s"],
                    e["wall_s"],
                    e["reason"],
                ]
            )
    return out.getvalue()


def wall_time_s(records: Sequence[Record]) -> float:
    """Sum of the episodes' wall times (the CPU time the run cost, before parallelism)."""
    return float(sum(e["wall_s"] for r in records for e in r["episodes"]))
