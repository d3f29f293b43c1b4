"""The run trace format (``vlbc-trace`` v1): record types and the reader.

``vlbc run --trace run.jsonl`` writes one JSON object per line; ``vlbc view`` and
``vlbc show --trace`` read it back with :func:`read_trace`. Every record has a
``"type"``; times ``t_s`` are simulated seconds since the episode start and node ids
are the stable ids of :func:`vlbc.compiler.tree_ir.node_ids`. The format is
documented in ``docs/trace_format.md``. The records are frozen dataclasses that the
writer builds directly; the reader validates each line against them with pydantic
(strict: JSON numbers for floats, integers for ints, no booleans for numbers). This
module is pure Python (no MuJoCo).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Final, Literal

from pydantic import TypeAdapter, ValidationError
from pydantic_core import ErrorDetails

from vlbc.compiler.errors import TraceFileError

TRACE_FORMAT: Final = "vlbc-trace"
TRACE_VERSION: Final = 1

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
    format: Literal["vlbc-trace"] = TRACE_FORMAT
    version: Literal[1] = TRACE_VERSION
    type: Literal["header"] = "header"


@dataclass(frozen=True)
class StatusRecord:
    """A node whose status or feedback message changed in a tick."""

    t_s: float
    tick: int
    node: str
    name: str
    status: Status
    feedback: str
    type: Literal["status"] = "status"


@dataclass(frozen=True)
class BlackboardRecord:
    """A value a leaf wrote to the blackboard (anchors, adapted goals, plan summaries)."""

    t_s: float
    node: str
    key: str
    value: Any
    type: Literal["blackboard"] = "blackboard"


@dataclass(frozen=True)
class RepairRecord:
    """A re-observation repair: the skill's subtree was rebuilt."""

    t_s: float
    skill: str
    node: str
    deviation_m: float
    cause: str
    type: Literal["repair"] = "repair"


@dataclass(frozen=True)
class InterferenceRecord:
    """The evaluator's injector moved the watched object (an extension of v1)."""

    t_s: float
    offset_m: list[float]
    type: Literal["interference"] = "interference"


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
    type: Literal["frame"] = "frame"


@dataclass(frozen=True)
class RobotRecord:
    """The robot's state: joint angles, TCP positions and gripper openings per arm."""

    t_s: float
    q_rad: dict[str, list[float]]
    tcp_m: dict[str, list[float]]
    gripper: dict[str, float]
    type: Literal["robot"] = "robot"


@dataclass(frozen=True)
class NodeTimeRecord:
    """Wall time spent in one node's update over the whole episode."""

    node: str
    name: str
    ticks: int
    total_s: float
    type: Literal["node_time"] = "node_time"


@dataclass(frozen=True)
class ResultRecord:
    """Last line: the episode verdict."""

    success: bool
    reason: str
    failure_class: str | None
    failure: str | None
    sim_time_s: float
    wall_s: float
    type: Literal["result"] = "result"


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
    try:
        record: Record = _ADAPTERS[kind].validate_json(line, strict=True)
    except ValidationError as exc:
        raise _field_error(path, line_no, kind, exc.errors(include_url=False)[0]) from None
    return record


def _check_header(path: str, line_no: int, obj: dict[str, Any]) -> None:
    if obj.get("format") != TRACE_FORMAT:
        raise TraceFileError(path, line_no, f"format {obj.get('format')!r}, expected {TRACE_FORMAT!r}")
    if obj.get("version") != TRACE_VERSION:
        raise TraceFileError(
            path, line_no, f"version {obj.get('version')!r}, this vlbc reads version {TRACE_VERSION}"
        )


_ADAPTERS: dict[str, TypeAdapter[Any]] = {kind: TypeAdapter(cls) for kind, cls in RECORD_TYPES.items()}
"""Strict validators of the records (JSON numbers for floats, no booleans for numbers)."""


def _field_error(path: str, line_no: int, kind: str, error: ErrorDetails) -> TraceFileError:
    """The first validation error of a ``kind`` record as a TraceFileError naming the field."""
    name = ".".join(str(part) for part in error["loc"])
    if error["type"] == "missing":
        return TraceFileError(path, line_no, f"{kind} record lacks the field {name!r}")
    if kind == "status" and error["loc"] == ("status",):
        return TraceFileError(path, line_no, f"unknown status {error['input']!r}", choices=STATUSES)
    expected = error["msg"].removeprefix("Input should be ")
    return TraceFileError(path, line_no, f"{kind} field {name!r} is {error['input']!r}, expected {expected}")
