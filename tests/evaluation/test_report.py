"""Eval tables in the paper's Table B layout, built from eval JSON records."""

from __future__ import annotations

from vlbc.runtime.evaluation import report


def _record(task: str, setting: str, method: str, outcomes: list[str | None], **options: object) -> dict:
    episodes = [
        {
            "seed": i,
            "success": c is None,
            "failure_class": c,
            "repairs": 0,
            "sim_time_s": 9.0,
            "wall_s": 4.0,
            "reason": "r",
        }
        for i, c in enumerate(outcomes)
    ]
    return {
        "task": task,
        "setting": setting,
        "method": method,
        "interference": 0,
        "options": options,
        "trials": len(episodes),
        "successes": sum(c is None for c in outcomes),
        "episodes": episodes,
    }


RECORDS = [
    _record("pouring", "id", "vlbiman", [None, None, "perception"]),
    _record("pouring", "ood", "vlbiman", [None, None, None]),
    _record("handover", "id", "vlbiman", [None, "planning/IK", None]),
    _record("handover", "id", "replay", ["execution/grasp"] * 3),
    _record("handover", "id", "vlbiman", [None, "planning/IK", "planning/IK"], interpolation_n=1),
]


def test_success_table_has_a_row_per_task_a_column_per_setting_and_the_average() -> None:
    lines = report.success_table(RECORDS).splitlines()
    assert lines[0] == "| task | vlbiman · ID | vlbiman · OOD | replay · ID | vlbiman, n=1 · ID |"
    assert lines[2] == "| pouring | 2/3 | 3/3 | – | – |"
    assert lines[3] == "| handover | 2/3 | – | 0/3 | 1/3 |"
    assert lines[4] == "| **average** | **66.7 %** | **100.0 %** | **0.0 %** | **33.3 %** |"


def test_failure_table_counts_failed_episodes_by_class() -> None:
    lines = report.failure_table(RECORDS).splitlines()
    assert lines[2] == "| pouring | 1 | 0 | 0 | 0 | 0 | 1 |"
    assert lines[3] == "| handover | 0 | 3 | 3 | 0 | 0 | 6 |"


def test_csv_has_one_row_per_episode() -> None:
    rows = report.episodes_csv(RECORDS).strip().splitlines()
    assert rows[0].split(",")[:3] == ["task", "column", "seed"]
    assert len(rows) == 1 + 15


def test_a_later_record_of_the_same_task_and_column_supersedes_the_earlier_one() -> None:
    remeasured = _record("pouring", "id", "vlbiman", [None, None, None, None])

    latest = report.latest_records([*RECORDS, remeasured])

    assert len(latest) == len(RECORDS)
    assert latest[0] is remeasured
    assert "| pouring | 4/4 |" in report.success_table(latest)


def test_a_column_without_grasp_retries_is_its_own_column() -> None:
    full = _record("pouring", "id", "vlbiman", [None])
    no_retry = _record("pouring", "id", "vlbiman", ["recovery"], grasp_retries=0)
    assert report.column(full) == "vlbiman · ID"
    assert report.column(no_retry) == "vlbiman, no grasp retry · ID"
    assert len(report.latest_records([full, no_retry])) == 2
