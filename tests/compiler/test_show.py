"""`vlbc show`: formats, output files and the statuses of a run trace."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest

from vlbc.compiler.display import MARKS, STATUS_MARKS, legend, render_unicode
from vlbc.compiler.tree_ir import TreeIR, node_ids, save_tree
from vlbc.runtime.cli import main

EYE = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]


def _header(tree: TreeIR) -> dict[str, Any]:
    return {
        "type": "header",
        "format": "vlbc-trace",
        "version": 1,
        "task": tree.task,
        "seed": 0,
        "setting": "id",
        "method": "vlbiman",
        "tree": tree.model_dump(mode="json"),
        "camera": {
            "name": "scene",
            "width": 640,
            "height": 480,
            "K": [r[:3] for r in EYE[:3]],
            "T_world_cam": EYE,
        },
        "control_dt_s": 0.02,
    }


def _status(tick: int, node: str, name: str, status: str) -> dict[str, Any]:
    return {
        "type": "status",
        "t_s": tick * 0.02,
        "tick": tick,
        "node": node,
        "name": name,
        "status": status,
        "feedback": "",
    }


@pytest.fixture()
def trace_file(tmp_path: Path, pouring_tree: TreeIR) -> Path:
    """A short hand-written trace: the root ran, the first stage succeeded, one leaf failed."""
    ids = node_ids(pouring_tree.root)
    leaf = next(i for i, n in ids.items() if n.kind == "follow")
    records = [
        _header(pouring_tree),
        _status(1, "0", ids["0"].name, "RUNNING"),
        _status(1, "0.0", ids["0.0"].name, "RUNNING"),
        _status(9, "0.0", ids["0.0"].name, "SUCCESS"),
        _status(10, leaf, ids[leaf].name, "FAILURE"),
        _status(10, "0", ids["0"].name, "FAILURE"),
        {
            "type": "result",
            "success": False,
            "reason": "follow failed",
            "failure_class": "planning",
            "failure": "x",
            "sim_time_s": 0.2,
            "wall_s": 1.0,
        },
    ]
    path = tmp_path / "run.jsonl"
    path.write_text("\n".join(json.dumps(r) for r in records) + "\n")
    return path


@pytest.fixture()
def tree_file(tmp_path: Path, pouring_tree: TreeIR) -> Path:
    path = tmp_path / "pouring.tree.json"
    save_tree(pouring_tree, path)
    return path


def test_unicode_marks_statuses_by_node_id(pouring_tree: TreeIR) -> None:
    text = render_unicode(pouring_tree, {"0": "SUCCESS", "0.1": "FAILURE"})
    lines = text.splitlines()
    assert lines[1].endswith(f"⟨{STATUS_MARKS['SUCCESS']} SUCCESS⟩")
    second_stage = next(line for line in lines if line.startswith("├── → bring_together"))
    assert second_stage.endswith("⟨✘ FAILURE⟩")
    assert sum("⟨" in line for line in lines) == 2


def test_unicode_colours_statuses_only_when_asked(pouring_tree: TreeIR) -> None:
    assert "\033[" not in render_unicode(pouring_tree, {"0": "SUCCESS"})
    assert "\033[32m✔ SUCCESS\033[0m" in render_unicode(pouring_tree, {"0": "SUCCESS"}, color=True)


def test_show_draws_a_tree_file_in_unicode(tree_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", str(tree_file)]) == 0
    out = capsys.readouterr().out
    assert "◎ re-observe bottle" in out and "pour (SI)" in out


def test_legend_names_every_kind_and_skill_type_mark_and_statuses_only_when_asked() -> None:
    plain, with_statuses = legend(), legend(statuses=True)
    assert "\n" not in plain and plain.startswith("legend: ")
    for mark in (*MARKS.values(), "•", "(SC)", "(SI)"):
        assert mark in plain
    assert "state-conditioned" in plain and "state-invariant" in plain
    assert not any(mark in plain for mark in STATUS_MARKS.values())
    assert all(f"{mark} {status}" in with_statuses for status, mark in STATUS_MARKS.items())


def test_show_ends_the_unicode_tree_with_a_one_line_legend(
    tree_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["show", str(tree_file)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-1] == legend()
    assert sum(line.startswith("legend: ") for line in lines) == 1


def test_show_with_a_trace_explains_the_status_marks_in_its_legend(
    trace_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["show", "--trace", str(trace_file)]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == legend(statuses=True)


def test_show_no_legend_draws_only_the_tree(
    tree_file: Path, pouring_tree: TreeIR, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["show", str(tree_file), "--no-legend"]) == 0
    assert capsys.readouterr().out == render_unicode(pouring_tree) + "\n"


def test_show_dot_has_no_legend_line(tree_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", str(tree_file), "--format", "dot"]) == 0
    assert "legend: " not in capsys.readouterr().out


def test_show_with_a_trace_takes_the_tree_from_it_and_marks_final_statuses(
    trace_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["show", "--trace", str(trace_file)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("→ perform pouring") and lines[1].endswith("⟨✘ FAILURE⟩")
    assert lines[2].endswith("⟨✔ SUCCESS⟩")
    assert lines[-1].startswith("legend: ")
    assert sum("FAILURE" in line for line in lines[:-1]) == 2


def test_show_dot_with_a_trace_fills_status_colours(
    trace_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "tree.dot"
    assert main(["show", "--trace", str(trace_file), "--format", "dot", "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    dot = out.read_text()
    assert '0 [label="→ perform pouring\\n[FAILURE]"' in dot and "#ef9a9a" in dot


def test_show_xml_writes_a_behaviortree_cpp_v4_file(
    tree_file: Path, tmp_path: Path, pouring_tree: TreeIR
) -> None:
    out = tmp_path / "tree.xml"
    assert main(["show", str(tree_file), "--format", "xml", "-o", str(out)]) == 0
    root = ET.parse(out).getroot()
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    assert root.find("BehaviorTree") is not None and root.find("TreeNodesModel") is not None


def test_show_svg_without_graphviz_exits_2_and_suggests_dot(
    tree_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # no `dot` there
    assert main(["show", str(tree_file), "--format", "svg"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "graphviz" in err and "--format dot" in err


def test_show_a_malformed_trace_exits_2_with_the_line(
    tmp_path: Path, trace_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.jsonl"
    bad.write_text(trace_file.read_text().splitlines()[0] + "\n{not json\n")
    assert main(["show", "--trace", str(bad)]) == 2
    assert f"{bad}:2" in capsys.readouterr().err


def test_show_a_trace_whose_header_tree_is_invalid_exits_2(
    tmp_path: Path, pouring_tree: TreeIR, capsys: pytest.CaptureFixture[str]
) -> None:
    header = _header(pouring_tree)
    del header["tree"]["root"]
    bad = tmp_path / "bad.jsonl"
    bad.write_text(json.dumps(header) + "\n")
    assert main(["show", "--trace", str(bad)]) == 2
    assert "header tree: root" in capsys.readouterr().err


def test_show_refuses_a_tree_file_that_is_not_the_traced_tree(
    tmp_path: Path, trace_file: Path, pouring_tree: TreeIR, capsys: pytest.CaptureFixture[str]
) -> None:
    other = tmp_path / "other.tree.json"
    save_tree(pouring_tree.model_copy(update={"source_hash": "f" * 64}), other)
    assert main(["show", str(other), "--trace", str(trace_file)]) == 2
    assert "leave out the tree file" in capsys.readouterr().err


def test_show_to_an_unwritable_path_exits_2(tree_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", str(tree_file), "-o", "/nonexistent-dir/t.txt"]) == 2
    assert "cannot write" in capsys.readouterr().err
