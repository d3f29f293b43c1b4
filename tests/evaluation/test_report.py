"""Eval tables in the paper's Table B layout, built from eval JSON records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from vlbc.runtime.evaluation import report
from vlbc.runtime.evaluation.evaluate import eval_json

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"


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
    assert lines[2] == "| pouring | 1 | 0 | 0 | 0 | 0 | 0 | 1 |"
    assert lines[3] == "| handover | 0 | 3 | 3 | 0 | 0 | 0 | 6 |"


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


def test_episodes_on_another_platform_are_their_own_column() -> None:
    p1 = _record("pouring", "id", "vlbiman", [None])
    p2 = {**_record("pouring", "id", "vlbiman", [None]), "robot": "p2"}
    assert report.column(p2) == "vlbiman, on p2 · ID"
    assert len(report.latest_records([p1, p2])) == 2


def test_the_current_eval_json_reads_back_as_its_cells(tmp_path: Path) -> None:
    path = tmp_path / "out.json"
    path.write_text(json.dumps(eval_json(RECORDS[:2])))

    assert report.read_results(path) == RECORDS[:2]


def test_the_shipped_results_files_of_the_older_shapes_still_load() -> None:
    cells = report.read_results(RESULTS / "table_b" / "pouring.json")  # a list of cells
    single = report.read_results(RESULTS / "unpinned" / "pouring_id_vlbiman.json")  # one cell

    assert [(c["setting"], c["method"], c["successes"], c["trials"]) for c in cells] == [
        ("id", "vlbiman", 25, 25),
        ("ood", "vlbiman", 25, 25),
        ("id", "replay", 3, 25),
        ("ood", "replay", 0, 25),
    ]
    assert [(c["task"], c["setting"], c["successes"], len(c["episodes"])) for c in single] == [
        ("pouring", "id", 25, 25)
    ]


@pytest.mark.parametrize(
    ("document", "problem"),
    [
        ({"schema_version": 1, "cells": []}, "schema_version 1 is not one this vlbc reads (valid: 2"),
        ({"cells": []}, "schema_version None is not one this vlbc reads"),
        ({"schema_version": 2, "cells": {"task": "pouring"}}, "'cells' is a JSON dict, expected a list"),
        ({"schema_version": 2, "cells": [RECORDS[0], 3]}, "cell 1 is a JSON int, expected an object"),
        ({"schema_version": 2, "cells": [{"task": "pouring"}]}, "cell 0 lacks setting, method"),
        ("results", "it is a JSON str, expected an object"),
    ],
)
def test_any_other_json_is_a_named_error_naming_the_file(
    tmp_path: Path, document: object, problem: str
) -> None:
    path = tmp_path / "odd.json"
    path.write_text(json.dumps(document))

    with pytest.raises(report.ResultsFileError) as error:
        report.read_results(path)

    assert str(error.value).startswith(f"{path}: not an eval result: {problem}")
