"""Run traces: what `vlbc run --trace` records and how `read_trace` validates a file."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import cv2
import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.errors import TraceFileError, VlbcError
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.trace_format import (
    RECORD_TYPES,
    CameraInfo,
    HeaderRecord,
    ResultRecord,
    StatusRecord,
    Trace,
    read_trace,
    record_to_json,
)
from vlbc.compiler.tree_ir import TreeIR, node_ids
from vlbc.runtime.debug.trace import TraceRecorder, mask_polygon, summarise
from vlbc.runtime.evaluation.episode import EpisodeConfig, EpisodeResult, run_episode

DEBUG = Path(__file__).resolve().parents[2] / "runtime" / "debug"
Traced = tuple[Trace, EpisodeResult, Path]


@pytest.fixture(scope="module")
def traced(pouring_tree: TreeIR, tmp_path_factory: pytest.TempPathFactory) -> Traced:
    """One pouring episode with one interference (seed 103: bottle and mug moved once, repaired), traced."""
    path = tmp_path_factory.mktemp("trace") / "run.jsonl"
    result = run_episode(
        pouring_tree,
        EpisodeConfig(perception="oracle", seed=103, interference=1),
        observers=[TraceRecorder(path)],
    )
    return read_trace(path), result, path


def _leaf_ids(tree: TreeIR) -> list[str]:
    return [nid for nid, node in node_ids(tree.root).items() if not node.children]


def test_header_carries_the_tree_camera_and_run_settings(traced: Traced) -> None:
    trace, _, _ = traced
    h = trace.header
    assert (h.format, h.version, h.task, h.seed, h.method) == ("vlbc-trace", 1, "pouring", 103, "vlbiman")
    assert TreeIR.model_validate(h.tree).task == "pouring"
    assert (h.camera.width, h.camera.height) == (640, 480)
    assert np.array(h.camera.K).shape == (3, 3) and np.array(h.camera.T_world_cam).shape == (4, 4)
    assert h.control_dt_s == pytest.approx(0.02)


def test_every_leaf_finishes_with_a_success_record_and_the_root_matches_the_result(
    traced: Traced, pouring_tree: TreeIR
) -> None:
    trace, result, _ = traced
    assert result.success and result.tree_status == "SUCCESS"
    assert trace.final_statuses["0"] == result.tree_status
    successes: dict[str, int] = {}
    for rec in trace.statuses:
        if rec.status == "SUCCESS":
            successes[rec.node] = successes.get(rec.node, 0) + 1
    repaired = {r.node for r in trace.repairs}
    for leaf in _leaf_ids(pouring_tree):
        assert trace.final_statuses[leaf] == "SUCCESS", leaf
        rebuilt = any(leaf.startswith(node + ".") for node in repaired)
        # a leaf that finished once has one SUCCESS change; a repaired skill's leaves may finish again
        assert successes[leaf] == 1 or (rebuilt and successes[leaf] >= 1), (leaf, successes[leaf])
    ticks = [rec.tick for rec in trace.statuses]
    assert ticks == sorted(ticks)


def test_status_records_use_the_stable_ids_and_the_plan_holder_ids(
    traced: Traced, pouring_tree: TreeIR
) -> None:
    trace, _, _ = traced
    ids = node_ids(pouring_tree.root)
    holders = {f"{nid}.plan" for nid, node in ids.items() if node.kind == "reobserve"}
    lifts = [
        nid
        for nid, node in ids.items()
        if node.kind == "sequence" and node.skill in ("lift_bottle", "lift_mug")
    ]
    checks = {f"{nid}.held{suffix}" for nid in lifts for suffix in ("", ".plan")}  # the grasps' hold checks
    carries = [
        n for n, node in ids.items() if node.kind == "sequence" and node.skill in ("bring_together", "pour")
    ]
    checks |= {
        f"{nid}.kept{suffix}" for nid in carries for suffix in ("", ".plan")
    }  # the carries' drop checks
    seen = {rec.node for rec in trace.statuses}
    assert seen <= set(ids) | holders | checks
    assert holders <= seen and checks <= seen
    for rec in trace.statuses:
        if rec.node in ids:
            assert rec.name == ids[rec.node].name


def test_an_interference_is_recorded_and_followed_by_a_repair_with_its_cause(
    traced: Traced, pouring_tree: TreeIR
) -> None:
    trace, result, _ = traced
    assert len(trace.interference) == result.strikes == 2
    assert len(trace.repairs) == result.repairs >= 1
    repair = trace.repairs[0]
    assert repair.skill == "approach_bottle"
    node = node_ids(pouring_tree.root)[repair.node]
    assert (node.kind, node.skill) == ("reobserve", "approach_bottle")
    assert repair.deviation_m > 0.03
    assert repair.t_s >= trace.interference[0].t_s
    assert re.search(r"bottle observed \d+ mm from the anchor the plan was made for", repair.cause)
    assert "tolerance 10 mm" in repair.cause


def test_blackboard_records_anchors_goals_and_plan_summaries(
    traced: Traced,
) -> None:
    trace, _, _ = traced
    keys = {rec.key for rec in trace.blackboard}
    assert {"/objects/bottle/anchor", "/approach_bottle/goal", "/approach_bottle/trajectory"} <= keys
    anchor = next(r for r in trace.blackboard if r.key == "/objects/bottle/anchor").value
    assert len(anchor["pos_m"]) == 3 and anchor["n_points"] > 0
    waypoints = next(r for r in trace.blackboard if r.key == "/approach_bottle/waypoints").value
    assert waypoints["right"]["waypoints"] > 2
    duration = next(r for r in trace.blackboard if r.key == "/approach_bottle/trajectory").value
    assert duration["duration_s"] > 0
    assert all(r.node for r in trace.blackboard)


def test_every_node_has_a_time_and_parents_include_their_children(
    traced: Traced, pouring_tree: TreeIR
) -> None:
    trace, _, _ = traced
    times = {rec.node: rec for rec in trace.node_times}
    assert set(node_ids(pouring_tree.root)) <= set(times)
    assert all(rec.ticks >= 1 and rec.total_s > 0 for rec in times.values())
    root_s = times["0"].total_s
    assert all(times[f"0.{i}"].total_s <= root_s for i in range(len(pouring_tree.root.children)))
    assert times["0"].ticks == max(rec.tick for rec in trace.statuses) + 1


def test_frames_hold_a_jpeg_mask_outlines_and_anchors_inside_the_image(
    traced: Traced,
) -> None:
    trace, result, path = traced
    frames = trace.frames
    assert len(frames) == pytest.approx(result.sim_time_s / 0.2, abs=3)
    image = cv2.imdecode(np.frombuffer(base64.b64decode(frames[5].jpeg_b64), np.uint8), cv2.IMREAD_COLOR)
    assert image.shape == (480, 640, 3)
    seen = frames[5]
    assert set(seen.masks) == {"bottle", "mug"} and set(seen.anchors) == {"bottle", "mug"}
    for polygon in seen.masks.values():
        assert len(polygon) >= 3
        assert all(0 <= u < 640 and 0 <= v < 480 for u, v in polygon)
    for anchor in seen.anchors.values():
        u, v = anchor["uv"]
        assert 0 <= u < 640 and 0 <= v < 480
    assert path.stat().st_size < 10e6


def test_robot_records_sample_joints_tcps_and_grippers_at_50_hz(
    traced: Traced,
) -> None:
    trace, result, _ = traced
    robot = trace.robot
    assert len(robot) == pytest.approx((result.sim_time_s - 0.3) / 0.02, abs=3)
    first = robot[0]
    assert set(first.q_rad) == {"left", "right"} and all(len(q) == 6 for q in first.q_rad.values())
    assert all(len(p) == 3 for p in first.tcp_m.values())
    assert all(g > 0 for g in first.gripper.values())


def test_the_result_is_the_last_line_and_matches_the_episode(
    traced: Traced,
) -> None:
    trace, result, path = traced
    last = json.loads(path.read_text().splitlines()[-1])
    assert last["type"] == "result"
    assert trace.result is not None
    assert (trace.result.success, trace.result.reason) == (result.success, result.reason)
    assert trace.result.sim_time_s == pytest.approx(result.sim_time_s, abs=1e-3)


def test_trace_and_video_modules_read_no_simulator_object_state() -> None:
    for name in ("trace.py", "video.py", "viewer.py"):
        text = (DEBUG / name).read_text()
        assert not re.search(
            r"\.(qpos|qvel|xpos|xquat|xmat)\b|object_pose|body_positions|privileged", text
        ), name


def test_mask_polygon_outlines_the_largest_blob() -> None:
    mask = np.zeros((40, 60), bool)
    mask[10:20, 5:25] = True
    mask[30:32, 50:52] = True
    polygon = np.array(mask_polygon(mask))
    assert polygon[:, 0].min() == 5 and polygon[:, 0].max() == 24
    assert polygon[:, 1].min() == 10 and polygon[:, 1].max() == 19
    assert mask_polygon(np.zeros((4, 4), bool)) == []


def test_summarise_turns_poses_and_waypoints_into_small_json() -> None:
    pose = np.eye(4)
    pose[:3, 3] = [0.1, 0.2, 0.3]
    out = summarise({"left": pose, "right": np.zeros((7, 6))})
    assert out["left"]["pos_m"] == [0.1, 0.2, 0.3]
    assert out["right"]["waypoints"] == 7
    json.dumps(out)


# --- read_trace on hand-made files -------------------------------------------------------------


def _header() -> str:
    eye = np.eye(4).tolist()
    camera = CameraInfo("scene", 64, 48, np.eye(3).tolist(), eye)
    return record_to_json(HeaderRecord("pouring", 0, "id", "vlbiman", {}, camera, 0.02))


def _write(tmp_path: Path, *lines: str) -> Path:
    path = tmp_path / "t.jsonl"
    path.write_text("\n".join(lines) + "\n")
    return path


def _status(node: str, status: str, tick: int) -> str:
    return record_to_json(StatusRecord(0.02 * tick, tick, node, "n", status, ""))


def _result() -> str:
    return record_to_json(ResultRecord(True, "ok", None, None, 1.0, 1.0))


def test_read_trace_gives_records_by_type_and_each_nodes_last_status(tmp_path: Path) -> None:
    path = _write(tmp_path, _header(), _status("0", "RUNNING", 0), _status("0", "SUCCESS", 1), _result())
    trace = read_trace(path)
    assert set(trace.records) == set(RECORD_TYPES) - {"header"}
    assert len(trace.statuses) == 2 and trace.final_statuses == {"0": "SUCCESS"}
    assert trace.result is not None and trace.result.success


def test_a_trace_cut_off_before_its_result_reads_with_no_result(tmp_path: Path) -> None:
    trace = read_trace(_write(tmp_path, _header(), _status("0", "RUNNING", 0)))
    assert trace.result is None and trace.final_statuses == {"0": "RUNNING"}


@pytest.mark.parametrize(
    ("lines", "line", "words"),
    [
        ([_header(), _status("0", "RUNNING", 0), "{not json"], 3, "not JSON"),
        ([_header(), "[1, 2]"], 2, "expected an object"),
        ([_status("0", "RUNNING", 0)], 1, "expected 'header'"),
        (
            [_header(), '{"type": "teleport", "t_s": 0}'],
            2,
            "'teleport'; valid choices: header",
        ),
        ([_header(), '{"type": "status", "t_s": 0.0, "tick": 0}'], 2, "lacks the field 'node'"),
        ([_header(), _status("0", "DONE", 0)], 2, "unknown status 'DONE'"),
        ([_header(), _status("0", "RUNNING", 0).replace('"tick":0', '"tick":"zero"')], 2, "'tick' is 'zero'"),
        ([_header().replace('"version":1', '"version":7')], 1, "version 7"),
        ([_header(), _result(), _status("0", "RUNNING", 0)], 3, "after the result"),
        ([_header(), _header()], 2, "a second header"),
    ],
)
def test_read_trace_names_the_line_of_a_malformed_record(
    tmp_path: Path, lines: list[str], line: int, words: str
) -> None:
    path = _write(tmp_path, *lines)
    with pytest.raises(TraceFileError) as info:
        read_trace(path)
    assert isinstance(info.value, VlbcError)
    assert info.value.line == line
    assert str(info.value).startswith(f"{path}:{line}: bad trace file: ")
    assert words in str(info.value)


def test_read_trace_of_a_missing_or_empty_file_says_so(tmp_path: Path) -> None:
    with pytest.raises(TraceFileError, match="no such file"):
        read_trace(tmp_path / "none.jsonl")
    (tmp_path / "empty.jsonl").write_text("")
    with pytest.raises(TraceFileError, match="empty file"):
        read_trace(tmp_path / "empty.jsonl")


def test_a_misplaced_object_is_recorded_as_a_repair_naming_the_place_and_how_far_off(
    tmp_path: Path,
) -> None:
    tree = compile_spec(load_spec(Path(__file__).resolve().parents[2] / "specs" / "place_bottle_mug.yaml"))
    path = tmp_path / "run.jsonl"
    config = EpisodeConfig(perception="oracle", seed=103, fault="misplace")

    result = run_episode(tree, config, observers=[TraceRecorder(path)])

    causes = [r.cause for r in read_trace(path).repairs if r.skill == "place_bottle"]
    assert result.success and len(causes) == 1
    assert re.search(r"the object place_bottle placed was seen \d+ mm from where it should rest", causes[0])
