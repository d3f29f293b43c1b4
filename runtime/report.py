"""Eval reports: the paper's Table B layout (successes / trials per task), failure classes, CSV."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

from vlbc.runtime.context import FAILURE_CLASSES
from vlbc.runtime.evaluate import EvalReport


def _columns(reports: Sequence[EvalReport]) -> list[tuple[str, str]]:
    seen: list[tuple[str, str]] = []
    for r in reports:
        key = (r.config.method, r.config.setting)
        if key not in seen:
            seen.append(key)
    return seen


def _tasks(reports: Sequence[EvalReport]) -> list[str]:
    return list(dict.fromkeys(r.task for r in reports))


def _cell(reports: Sequence[EvalReport], task: str, method: str, setting: str) -> EvalReport | None:
    for r in reports:
        if (r.task, r.config.method, r.config.setting) == (task, method, setting):
            return r
    return None


def success_table(reports: Sequence[EvalReport]) -> str:
    """Markdown table: one row per task, one column per method × setting, and the average."""
    cols = _columns(reports)
    head = "| task | " + " | ".join(f"{m} {s.upper()}" for m, s in cols) + " |"
    rule = "|---|" + "---|" * len(cols)
    rows = [head, rule]
    for task in _tasks(reports):
        cells = [_cell(reports, task, m, s) for m, s in cols]
        rows.append(f"| {task} | " + " | ".join(_fmt(c) for c in cells) + " |")
    averages = []
    for m, s in cols:
        group = [r for r in reports if (r.config.method, r.config.setting) == (m, s)]
        rate = sum(r.successes for r in group) / max(1, sum(len(r.episodes) for r in group))
        averages.append(f"**{100 * rate:.1f} %**")
    rows.append("| **average** | " + " | ".join(averages) + " |")
    return "\n".join(rows)


def _fmt(report: EvalReport | None) -> str:
    return "–" if report is None else f"{report.successes}/{len(report.episodes)}"


def failure_table(reports: Sequence[EvalReport]) -> str:
    """Markdown table of failed episodes by class, per task."""
    head = "| task | " + " | ".join(FAILURE_CLASSES) + " | failed |"
    rows = [head, "|---|" + "---|" * (len(FAILURE_CLASSES) + 1)]
    for task in _tasks(reports):
        failed = [e for r in reports if r.task == task for e in r.episodes if not e.success]
        counts = [sum(e.failure_class == c for e in failed) for c in FAILURE_CLASSES]
        rows.append(f"| {task} | " + " | ".join(str(c) for c in counts) + f" | {len(failed)} |")
    return "\n".join(rows)


CSV_COLUMNS = (
    "task",
    "setting",
    "method",
    "interference",
    "seed",
    "success",
    "failure_class",
    "repairs",
    "sim_time_s",
    "wall_s",
    "reason",
)


def episodes_csv(reports: Sequence[EvalReport]) -> str:
    """One CSV row per episode."""
    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow(
        [
            "task",
            "setting",
            "method",
            "interference",
            "seed",
            "success",
            "failure_class",
            "repairs",
            "sim_time_s",
            "wall_s",
            "reason",
        ]
    )
    for r in reports:
        for e in r.episodes:
            writer.writerow(
                [
                    r.task,
                    r.config.setting,
                    r.config.method,
                    r.config.interference,
                    e.seed,
                    int(e.success),
                    e.failure_class or "",
                    e.repairs,
                    f"{e.sim_time_s:.2f}",
                    f"{e.wall_s:.2f}",
                    e.reason,
                ]
            )
    return out.getvalue()
