"""`vlbc check`: spec + demo validation with keyposes and the segment table, no compile."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from vlbc.compiler.check import KEYPOSE_CAUSES, all_keyposes, check_spec, report_json
from vlbc.compiler.spec_loader import LoadedSpec
from vlbc.runtime.cli import main


def _spec_copy(tmp_path: Path, pouring_spec: LoadedSpec, old: str = "", new: str = "") -> Path:
    """The pouring spec written to tmp_path, with its demo path made absolute and one edit."""
    text = pouring_spec.path.read_text().replace(
        "demo: pouring_demo.npz", f"demo: {pouring_spec.demo_path.resolve()}"
    )
    if old:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    return path


def test_check_prints_summary_keyposes_segments_and_exits_0(
    pouring_spec_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["check", str(pouring_spec_path)]) == 0
    out = capsys.readouterr().out
    assert "task pouring on robot p1" in out and "149 frames at 10 FPS" in out
    assert "keyposes (20)" in out and "gripper closes" in out and "rest (motion starts)" in out
    header = next(line for line in out.splitlines() if line.strip().startswith("#  skill"))
    for column in ("start_s", "end_s", "arm", "gripper", "type", "bound", "object"):
        assert column in header
    pour = next(line for line in out.splitlines() if line.split()[:2] == ["7", "pour"])
    assert "left+right" in pour and " SI " in pour and "left: mug, right: bottle" in pour
    assert out.rstrip().endswith("ok: pouring: 8 skills on 149 demo frames")


def test_check_does_not_write_a_tree(
    tmp_path: Path, pouring_spec_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["check", str(pouring_spec_path)]) == 0
    assert not (tmp_path / ".vlbc").exists()


def test_every_segment_starts_and_ends_at_a_rest_keypose_of_one_of_its_arms(pouring_spec_path: Path) -> None:
    report = check_spec(str(pouring_spec_path))
    keyposes = all_keyposes(report.decomposition)
    assert [k.index for k in keyposes] == sorted(k.index for k in keyposes)
    assert {k.reason for k in keyposes} <= set(KEYPOSE_CAUSES)
    rests = {(k.index, k.arm, k.reason) for k in keyposes}
    for seg in report.decomposition.segments:
        assert any((seg.start_index, arm, "motion_start") in rests for arm in seg.arms)
        assert any((seg.end_index, arm, "motion_end") in rests for arm in seg.arms)


def test_keypose_rows_name_the_skill_boundaries_they_carry(
    pouring_spec_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["check", str(pouring_spec_path)]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    assert ["5", "0.48", "right", "rest", "(motion", "starts)", "start", "approach_bottle"] in rows
    assert ["128", "12.78", "right", "rest", "(motion", "ends)", "end", "pour"] in rows


def test_check_json_is_machine_readable(pouring_spec_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(pouring_spec_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["valid"] is True and data["demo"]["frames"] == 149
    assert [s["skill"] for s in data["segments"]][:2] == ["approach_bottle", "approach_mug"]
    grasp = data["segments"][2]
    assert grasp["gripper_events"] == {"right": "close"} and grasp["type"] == "SC"
    assert data["segments"][6]["bound_objects"] == {"left": "mug", "right": "bottle"}
    assert data == json.loads(json.dumps(report_json(check_spec(str(pouring_spec_path)))))


def test_check_reports_decomposition_warnings(
    tmp_path: Path, pouring_spec: LoadedSpec, capsys: pytest.CaptureFixture[str]
) -> None:
    old = "{name: approach_bottle, arm: right, type: state_conditioned"
    path = _spec_copy(tmp_path, pouring_spec, old, old.replace("state_conditioned", "state_invariant"))
    assert main(["check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "warnings (1)" in out and "approach_bottle" in out.split("warnings (1)")[1]


def test_check_handover_withdrawals_after_the_releases_do_not_warn(
    capsys: pytest.CaptureFixture[str],
) -> None:
    handover = Path(__file__).resolve().parents[2] / "specs" / "handover.yaml"
    assert main(["check", str(handover)]) == 0
    assert "warnings: none" in capsys.readouterr().out


def test_check_an_invalid_spec_exits_2_with_a_located_error(
    tmp_path: Path, pouring_spec: LoadedSpec, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _spec_copy(tmp_path, pouring_spec, "type: state_invariant, object: mug}", "type: si, object: mug}")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}:") and "state_invariant" in err


def test_check_a_missing_demo_exits_2(
    tmp_path: Path, pouring_spec: LoadedSpec, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _spec_copy(tmp_path, pouring_spec, str(pouring_spec.demo_path.resolve()), "missing.npz")
    assert main(["check", str(path)]) == 2
    assert "bad demo file" in capsys.readouterr().err


def test_check_a_spec_that_does_not_fit_the_demo_lists_the_intervals(
    tmp_path: Path, pouring_spec: LoadedSpec, capsys: pytest.CaptureFixture[str]
) -> None:
    extra = "  - {name: wave, arm: left, type: state_invariant, object: mug}\ntolerances:"
    path = _spec_copy(tmp_path, pouring_spec, "tolerances:", extra)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "wave" in err and "detected:" in err and "segment" in err


def test_check_json_on_an_invalid_spec_prints_valid_false_and_exits_2(
    tmp_path: Path, pouring_spec: LoadedSpec, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _spec_copy(tmp_path, pouring_spec, "object: bottle}", "object: bottel}")
    assert main(["check", str(path), "--json"]) == 2
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["valid"] is False and data["error_type"] == "SpecError" and "bottel" in data["error"]
    assert captured.err.startswith("error: ")
