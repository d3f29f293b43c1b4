"""The run trace format (``vlbc-trace`` v1): record types and the reader.

``vlbc run --trace run.jsonl`` writes one JSON object per line; ``vlbc view`` and
``vlbc show --trace`` read it back with :func:`read_trace`. Every record has a
``"type"``; times ``t_s`` are simulated seconds since the episode start and node ids
are the stable ids of :func:`vlbc.compiler.tree_ir.node_ids`. The format is
documented in ``docs/trace_format.md``. This module is pure Python (no MuJoCo).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Literal

from vlbc.compiler.errors import TraceFileError

TRACE_FORMAT = "vlbc-trace"
TRACE_VERSION = 1

Status = Literal["INVALID", "RUNNING", "SUCCESS", "FAILURE"]
STATUSES: tuple[str, ...] = ("INVALID", "RUNNING", "SUCCESS", "FAILURE")


@dataclass(frozen=True)
class CameraInfo:
    """The scene camera the frames come from.

    Attributes:
        name: camera name in the scene.
        width: image width in pixels.
        height: image height in pixels.
        K: 3x3 intrinsic matrix (pixels).
        T_world_cam: 4x4 camera pose in the world frame (OpenCV camera axes).
    """

    name: str
    width: int
    height: int
    K: list[list[float]]
    T_world_cam: list[list[float]]


@dataclass(frozen=True)
class HeaderRecord:
    """First line: what was run, the tree and the camera."""

    task: str
    seed: int
    setting: str
    method: str
    tree: dict[str, Any]
    camera: CameraInfo
    control_dt_s: float
    format: str = TRACE_FORMAT
    version: int = TRACE_VERSION
    type: str = "header"


@dataclass(frozen=True)
class StatusRecord:
    """A node whose status or feedback message changed in a tick."""

    t_s: float
    tick: int
    node: str
    name: str
    status: str
    feedback: str
    type: str = "status"


@dataclass(frozen=True)
class BlackboardRecord:
    """A value a leaf wrote to the blackboard (anchors, adapted goals, plan summaries)."""

    t_s: float
    node: str
    key: str
    value: Any
    type: str = "blackboard"


@dataclass(frozen=True)
class RepairRecord:
    """A re-observation repair: the skill's subtree was rebuilt."""

    t_s: float
    skill: str
    node: str
    deviation_m: float
    cause: str
    type: str = "repair"


@dataclass(frozen=True)
class InterferenceRecord:
    """The evaluator's injector moved the watched object (an extension of v1)."""

    t_s: float
    offset_m: list[float]
    type: str = "interference"


@dataclass(frozen=True)
class FrameRecord:
    """A scene camera frame with what the grounder perceived in it.

    Attributes:
        t_s: simulated time.
        jpeg_b64: the RGB image, JPEG, base64.
        masks: per object, the outline polygon of its grounder mask, in pixels.
        anchors: per object, ``{"uv": [u, v], "pos_m": [x, y, z], "t_s": t}`` of its
            last perceived anchor (image pixel, world position, when it was perceived).
        perceived_t_s: per object, when its mask was segmented (masks are the grounder's
            last output, so they may be older than the image; an extension of v1).
    """

    t_s: float
    jpeg_b64: str
    masks: dict[str, list[list[float]]] = field(default_factory=dict)
    anchors: dict[str, dict[str, Any]] = field(default_factory=dict)
    perceived_t_s: dict[str, float] = field(default_factory=dict)
    type: str = "frame"


@dataclass(frozen=True)
class RobotRecord:
    """The robot's state: joint angles, TCP positions and gripper openings per arm."""

    t_s: float
    q_rad: dict[str, list[float]]
    tcp_m: dict[str, list[float]]
    gripper: dict[str, float]
    type: str = "robot"


@dataclass(frozen=True)
class NodeTimeRecord:
    """Wall time spent in one node's update over the whole episode."""

    node: str
    name: str
    ticks: int
    total_s: float
    type: str = "node_time"


@dataclass(frozen=True)
class ResultRecord:
    """Last line: the episode verdict."""

    success: bool
    reason: str
    failure_class: str | None
    failure: str | None
    sim_time_s: float
    wall_s: float
    type: str = "result"


Record = (
    HeaderRecord
    | StatusRecord
    | BlackboardRecord
    | RepairRecord
    | InterferenceRecord
    | FrameRecord
    | RobotRecord
    | NodeTimeRecord
    | ResultRecord
)

RECORD_TYPES: dict[str, type[Any]] = {
    "header": HeaderRecord,
    "status": StatusRecord,
    "blackboard": BlackboardRecord,
    "repair": RepairRecord,
    "interference": InterferenceRecord,
    "frame": FrameRecord,
    "robot": RobotRecord,
    "node_time": NodeTimeRecord,
    "result": ResultRecord,
}


def record_to_json(record: Record) -> str:
    """One record as a single JSON line (no trailing newline)."""
    return json.dumps(asdict(record), separators=(",", ":"))


@dataclass(frozen=True)
class Trace:
    """A trace read back from a file.

    Attributes:
        path: the file it was read from.
        header: the first line.
        records: every record after the header, by type (``"status"``, ``"frame"``,
            ...), in file order; every type of :data:`RECORD_TYPES` but the header
            is a key, possibly with an empty tuple.
        final_statuses: each node's last status.
        result: the last line, or None when the run was cut off before it.
    """

    path: str
    header: HeaderRecord
    records: Mapping[str, tuple[Record, ...]]
    final_statuses: dict[str, str]
    result: ResultRecord | None

    @property
    def statuses(self) -> tuple[StatusRecord, ...]:
        """The status records, in tick order."""
        return self.records["status"]  # type: ignore[return-value]

    @property
    def blackboard(self) -> tuple[BlackboardRecord, ...]:
        """The blackboard records."""
        return self.records["blackboard"]  # type: ignore[return-value]

    @property
    def repairs(self) -> tuple[RepairRecord, ...]:
        """The repair records."""
        return self.records["repair"]  # type: ignore[return-value]

    @property
    def interference(self) -> tuple[InterferenceRecord, ...]:
        """The interference records."""
        return self.records["interference"]  # type: ignore[return-value]

    @property
    def frames(self) -> tuple[FrameRecord, ...]:
        """The camera frames."""
        return self.records["frame"]  # type: ignore[return-value]

    @property
    def robot(self) -> tuple[RobotRecord, ...]:
        """The robot state samples."""
        return self.records["robot"]  # type: ignore[return-value]

    @property
    def node_times(self) -> tuple[NodeTimeRecord, ...]:
        """The per-node time records."""
        return self.records["node_time"]  # type: ignore[return-value]


def read_trace(path: str | Path) -> Trace:
    """Read and validate a ``vlbc-trace`` v1 file.

    Args:
        path: the JSON Lines file written by ``vlbc run --trace``.

    Returns:
        The trace. A file cut off before its result line reads with ``result`` None.

    Raises:
        TraceFileError: missing file, a line that is not a JSON object, an unknown
            record type, a missing or mistyped field, a first line that is not a
            ``vlbc-trace`` v1 header, or records after the result; the error names
            the line.
    """
    path_str = str(path)
    file = Path(path)
    if not file.is_file():
        raise TraceFileError(path_str, 0, "no such file (write one with `vlbc run --trace FILE`)")
    try:
        text = file.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise TraceFileError(path_str, 0, "not a text file") from None
    header: HeaderRecord | None = None
    result: ResultRecord | None = None
    by_type: dict[str, list[Record]] = {name: [] for name in RECORD_TYPES if name != "header"}
    final: dict[str, str] = {}
    for line_no, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        record = _parse_line(path_str, line_no, line)
        if header is None:
            if not isinstance(record, HeaderRecord):
                raise TraceFileError(path_str, line_no, f"first record is {record.type!r}, expected 'header'")
            header = record
            continue
        if isinstance(record, HeaderRecord):
            raise TraceFileError(path_str, line_no, "a second header")
        if result is not None:
            raise TraceFileError(path_str, line_no, f"a {record.type!r} record after the result")
        if isinstance(record, ResultRecord):
            result = record
        if isinstance(record, StatusRecord):
            final[record.node] = record.status
        by_type[record.type].append(record)
    if header is None:
        raise TraceFileError(path_str, 0, "empty file")
    records = {name: tuple(recs) for name, recs in by_type.items()}
    return Trace(path_str, header, records, final, result)


def _parse_line(path: str, line_no: int, line: str) -> Record:
    try:
        obj = json.loads(line)
    except json.JSONDecodeError as exc:
        raise TraceFileError(path, line_no, f"not JSON ({exc.msg} at column {exc.colno})") from None
    if not isinstance(obj, dict):
        raise TraceFileError(path, line_no, f"a JSON {type(obj).__name__}, expected an object")
    kind = obj.get("type")
    if kind not in RECORD_TYPES:
        raise TraceFileError(path, line_no, f"unknown record type {kind!r}", choices=tuple(RECORD_TYPES))
    if kind == "header":
        _check_header(path, line_no, obj)
    return _build(path, line_no, RECORD_TYPES[kind], obj)


def _check_header(path: str, line_no: int, obj: dict[str, Any]) -> None:
    if obj.get("format") != TRACE_FORMAT:
        raise TraceFileError(path, line_no, f"format {obj.get('format')!r}, expected {TRACE_FORMAT!r}")
    if obj.get("version") != TRACE_VERSION:
        raise TraceFileError(
            path, line_no, f"version {obj.get('version')!r}, this vlbc reads version {TRACE_VERSION}"
        )


_FIELD_CHECKS: dict[str, tuple[type, ...]] = {
    "float": (int, float),
    "int": (int,),
    "str": (str,),
    "bool": (bool,),
    "dict[str, Any]": (dict,),
    "str | None": (str, type(None)),
}


def _build(path: str, line_no: int, cls: type[Any], obj: dict[str, Any]) -> Record:
    kwargs: dict[str, Any] = {}
    for f in fields(cls):
        if f.name not in obj:
            if f.default is not MISSING or f.default_factory is not MISSING:
                continue
            raise TraceFileError(path, line_no, f"{obj['type']} record lacks the field {f.name!r}")
        value = obj[f.name]
        allowed = _FIELD_CHECKS.get(str(f.type))
        bad_bool = isinstance(value, bool) and str(f.type) in ("float", "int")
        if allowed is not None and (not isinstance(value, allowed) or bad_bool):
            raise TraceFileError(
                path, line_no, f"{obj['type']} field {f.name!r} is {value!r}, expected {f.type}"
            )
        kwargs[f.name] = value
    if cls is HeaderRecord:
        kwargs["camera"] = _camera(path, line_no, obj.get("camera"))
    if cls is StatusRecord and kwargs["status"] not in STATUSES:
        raise TraceFileError(path, line_no, f"unknown status {kwargs['status']!r}", choices=STATUSES)
    return cls(**kwargs)


def _camera(path: str, line_no: int, obj: Any) -> CameraInfo:
    if not isinstance(obj, dict):
        raise TraceFileError(path, line_no, "header field 'camera' is not an object")
    try:
        return CameraInfo(
            name=str(obj["name"]),
            width=int(obj["width"]),
            height=int(obj["height"]),
            K=[[float(v) for v in row] for row in obj["K"]],
            T_world_cam=[[float(v) for v in row] for row in obj["T_world_cam"]],
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise TraceFileError(path, line_no, f"header field 'camera' is malformed ({exc!r})") from None
