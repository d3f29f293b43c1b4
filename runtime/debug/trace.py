"""``vlbc run --trace``: record an episode as a ``vlbc-trace`` v1 JSON Lines file.

The :class:`TraceRecorder` is an :class:`~vlbc.runtime.evaluation.episode.EpisodeObserver`
handed to :func:`~vlbc.runtime.evaluation.episode.run_episode`, which calls it after
every tree tick (node status changes, blackboard writes, repairs) and every control
sample (robot state and camera frames, read through the
:class:`~vlbc.runtime.robot.protocol.Robot` protocol). Besides the file,
it hands every record and every grounded mask to its sinks (:class:`TraceSink`; the
Rerun logger of ``vlbc run --rerun`` is one). What it records
of the scene is what the robot perceived: the camera image, the grounder's masks
(it wraps the grounder) and the anchors the leaves wrote to the blackboard, never
simulator object state. The format is :mod:`vlbc.compiler.trace_format`.
"""

from __future__ import annotations

import base64
import dataclasses
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any, Protocol

import cv2
import numpy as np
import py_trees
from numpy.typing import NDArray
from py_trees.behaviour import Behaviour

from vlbc.compiler.trace_format import (
    BlackboardRecord,
    CameraInfo,
    FrameRecord,
    HeaderRecord,
    InterferenceRecord,
    NodeTimeRecord,
    Record,
    RepairRecord,
    ResultRecord,
    RobotRecord,
    StatusRecord,
    record_to_json,
)
from vlbc.compiler.tree_ir import TreeIR, node_ids
from vlbc.runtime.evaluation.episode import EpisodeObserver, EpisodeResult, EpisodeStart, TickReport
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.perception.grounder import Grounder
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.robot.protocol import CameraCalibration, Robot
from vlbc.runtime.sim.interference import InterferenceEvent
from vlbc.runtime.tree.builder import node_id_of
from vlbc.runtime.tree.context import Repair
from vlbc.runtime.tree.placecheck import MISPLACED

Mask = NDArray[np.bool_]
ROUND = 4  # decimals kept for metres and radians
_GRASP_MISSES = {  # a grasp retry's cause -> what happened, for the trace
    "empty grasp": "the gripper closed on nothing",
    "edge grasp": "the gripper closed on the object's edge (far narrower than the demo's grasp)",
    "no grasp path": "no path to the grasp",
    "slipped": "the object did not come up with the gripper (seen after the lift)",
    "dropped": "the object left the carrying gripper (its fingers closed on nothing)",
}
_TIMED_ATTR = "_vlbc_trace_timed"
_WRITES = (  # the stream calls a key's first write INITIALISED
    py_trees.blackboard.ActivityType.WRITE.value,
    py_trees.blackboard.ActivityType.INITIALISED.value,
)


class RecordingGrounder:
    """A :class:`~vlbc.runtime.perception.grounder.Grounder` that reports every mask it returns.

    Args:
        inner: the real grounder.
        on_mask: called with the prompt, the mask and the observation it was segmented from.
    """

    def __init__(self, inner: Grounder, on_mask: Callable[[str, Mask, CameraObservation], None]) -> None:
        self._inner = inner
        self._on_mask = on_mask

    def ground(self, prompt: str, observation: CameraObservation) -> Mask:
        """The inner grounder's mask, reported before it is returned."""
        mask = self._inner.ground(prompt, observation)
        self._on_mask(prompt, mask, observation)
        return mask


class TraceSink(Protocol):
    """Something that receives what a :class:`TraceRecorder` records, as it records it."""

    def on_record(self, record: Record, tick: int) -> None:
        """One trace record; ``tick`` is the number of tree ticks done so far."""

    def on_perception(self, obj: str, mask: Mask, observation: CameraObservation, tick: int) -> None:
        """A mask the grounder returned for ``obj`` and the depth frame it was segmented from."""

    def close(self) -> None:
        """The episode is over (or was cut off): release what the sink holds."""


def mask_polygon(mask: Mask, tolerance_px: float = 1.0) -> list[list[int]]:
    """Outline of a mask's largest blob as a pixel polygon ``[[u, v], ...]`` (empty for an empty mask)."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return []
    largest = max(contours, key=cv2.contourArea)
    poly = cv2.approxPolyDP(largest, tolerance_px, True)  # (n, 1, 2)
    return [[int(u), int(v)] for u, v in poly[:, 0, :]]


def project_point_px(
    p_world_m: NDArray[np.float64], K: NDArray[np.float64], T_world_cam: NDArray[np.float64]
) -> list[float]:
    """Pixel ``[u, v]`` of a world point (3,) in a pinhole camera (OpenCV convention)."""
    p_cam = T_world_cam[:3, :3].T @ (np.asarray(p_world_m, float) - T_world_cam[:3, 3])
    uvw = K @ p_cam
    return [round(float(uvw[0] / uvw[2]), 1), round(float(uvw[1] / uvw[2]), 1)]


def summarise(value: Any) -> Any:
    """A small JSON summary of a blackboard value.

    Anchors and state changes keep their numbers, poses (4, 4) become position and
    rotation, joint waypoints and timed trajectories become counts and durations.
    """
    if isinstance(value, ObjectAnchor):
        return {
            "pos_m": _rounded(value.position_m),
            "yaw_rad": None if value.yaw_rad is None else round(float(value.yaw_rad), ROUND),
            "extent_m": _rounded(value.extent_m),
            "n_points": int(value.n_points),
        }
    if isinstance(value, Mapping):
        return {str(k): summarise(v) for k, v in value.items()}
    if hasattr(value, "duration_s") and callable(getattr(value, "sample", None)):
        return {"duration_s": round(float(value.duration_s), 3)}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: summarise(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        return _summarise_array(value)
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    if isinstance(value, (float, np.floating)):
        return round(float(value), ROUND)
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [summarise(v) for v in value[:16]]
    return repr(value)[:200]


def _summarise_array(a: NDArray[Any]) -> Any:
    if a.shape == (4, 4):
        return {"pos_m": _rounded(a[:3, 3]), "R": [_rounded(row, 3) for row in a[:3, :3]]}
    if a.ndim == 2 and a.shape[1] == 6:
        return {"waypoints": int(a.shape[0]), "q_end_rad": _rounded(a[-1])}
    if a.size <= 16:
        return np.round(a.astype(float), ROUND).tolist()
    return {"shape": list(a.shape)}


def _rounded(a: Any, decimals: int = ROUND) -> list[float]:
    return [round(float(v), decimals) for v in np.asarray(a, float).ravel()]


@dataclasses.dataclass
class _NodeTime:
    name: str
    ticks: int = 0
    total_s: float = 0.0


class TraceRecorder(EpisodeObserver):
    """Write a ``vlbc-trace`` v1 file of one episode while it runs.

    Records are written (and flushed) as they happen, so a run cut short still
    leaves a readable trace (without its result line).

    Args:
        path: the JSON Lines file to write (None: no file, only the sinks).
        jpeg_quality: JPEG quality of the camera frames (0-100).
        frame_period_s: camera frame period in simulated seconds.
        robot_period_s: robot state period in simulated seconds.
        sinks: also receive every record and every grounded mask.
    """

    def __init__(
        self,
        path: Path | None,
        jpeg_quality: int = 70,
        frame_period_s: float = 0.2,
        robot_period_s: float = 0.02,
        sinks: Sequence[TraceSink] = (),
    ) -> None:
        self.path = path
        self.sinks = tuple(sinks)
        self.jpeg_quality = jpeg_quality
        self.frame_period_s = frame_period_s
        self.robot_period_s = robot_period_s
        self.n_records = 0
        self._file: IO[str] | None = None
        self._recording = False
        self._tick = 0
        self._last: dict[str, tuple[str, str]] = {}
        self._times: dict[str, _NodeTime] = {}
        self._client_node: dict[Any, str] = {}
        self._object_of_prompt: dict[str, str] = {}
        self._object_of_skill: dict[str, str] = {}
        self._reobserve_of_skill: dict[str, str] = {}
        self._masks: dict[str, tuple[list[list[int]], float]] = {}
        self._anchors: dict[str, tuple[list[float], float]] = {}
        self._repairs_seen = 0
        self._events_seen = 0
        self._next_frame_s = 0.0
        self._next_robot_s = 0.0
        self._camera: CameraCalibration | None = None
        self._kinematics: Mapping[str, ArmKinematics] = {}
        self._reobserve_m = 0.0

    # --- set-up -------------------------------------------------------------------
    def wrap_grounder(self, grounder: Grounder, tree_ir: TreeIR) -> Grounder:
        """The grounder the episode should use, so that its masks are recorded."""
        self._object_of_prompt = {o.prompt: o.name for o in tree_ir.objects}
        return RecordingGrounder(grounder, self._on_mask)

    def begin(self, start: EpisodeStart) -> None:
        """Open the file, write the header and instrument the tree (call before the first tick)."""
        tree_ir, camera = start.tree_ir, start.camera
        self._camera = camera
        self._kinematics = start.kinematics
        self._reobserve_m = tree_ir.settings.reobserve_m
        self._object_of_skill = {s.name: s.object for s in tree_ir.skills}
        self._reobserve_of_skill = {
            n.skill: nid for nid, n in node_ids(tree_ir.root).items() if n.kind == "reobserve" and n.skill
        }
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = self.path.open("w", encoding="utf-8")
        self._recording = True
        info = CameraInfo(
            name=camera.name,
            width=camera.width,
            height=camera.height,
            K=np.round(camera.K, 6).tolist(),
            T_world_cam=np.round(camera.T_world_cam, 6).tolist(),
        )
        header = HeaderRecord(
            task=tree_ir.task,
            seed=start.config.seed,
            setting=start.config.setting,
            method=start.config.method,
            tree=tree_ir.model_dump(mode="json"),
            camera=info,
            control_dt_s=start.control_dt_s,
        )
        self._write(header)
        py_trees.blackboard.Blackboard.enable_activity_stream(maximum_size=1_000_000)
        for node_id, behaviour in _walk(start.tree.root, "0"):
            self._instrument(node_id, behaviour)

    # --- per tick -------------------------------------------------------------------
    def after_tick(self, tick: TickReport) -> None:
        """Record what the last tick changed: statuses, blackboard writes, repairs, interference."""
        t_s = tick.t_s
        nodes = list(_walk(tick.tree.root, "0"))
        for node_id, behaviour in nodes:
            for client in behaviour.blackboards:
                self._client_node[client.id()] = node_id
        self._record_interference(tick.interference)
        self._record_blackboard(t_s)
        self._record_repairs(tick.repairs, t_s)
        for node_id, behaviour in _one_per_id(nodes).items():
            state = (behaviour.status.name, behaviour.feedback_message or "")
            if self._last.get(node_id, ("INVALID", "")) != state:
                self._last[node_id] = state
                self._write(StatusRecord(round(t_s, 4), self._tick, node_id, behaviour.name, *state))
        for node_id, behaviour in nodes:
            self._instrument(node_id, behaviour)  # subtrees a repair swapped in
        self._tick += 1

    def _record_blackboard(self, t_s: float) -> None:
        stream = py_trees.blackboard.Blackboard.activity_stream
        if stream is None:
            return
        items, stream.data = stream.data, []
        for item in items:
            if item.activity_type not in _WRITES:
                continue
            node_id = self._client_node.get(item.client_id, "")
            value = item.current_value
            if isinstance(value, ObjectAnchor):
                self._note_anchor(item.key, value, t_s)
            self._write(BlackboardRecord(round(t_s, 4), node_id, item.key, summarise(value)))

    def _note_anchor(self, key: str, anchor: ObjectAnchor, t_s: float) -> None:
        obj = anchor_object(key, self._object_of_skill)
        if obj is not None:
            self._anchors[obj] = (_rounded(anchor.position_m), t_s)

    def _record_repairs(self, repairs: Sequence[Repair], t_s: float) -> None:
        for rep in repairs[self._repairs_seen :]:
            cause = self._repair_cause(rep)
            node_id = self._reobserve_of_skill.get(rep.skill, "")
            self._write(
                RepairRecord(round(rep.time_s, 4), rep.skill, node_id, round(rep.deviation_m, 5), cause)
            )
        self._repairs_seen = max(self._repairs_seen, len(repairs))

    def _repair_cause(self, rep: Repair) -> str:
        obj = self._object_of_skill.get(rep.skill, "the object")
        if rep.cause in _GRASP_MISSES:
            why = _GRASP_MISSES[rep.cause]
            return f"{why}: {obj} grounded again, approached and grasped again"
        where = f"planned {_rounded(rep.planned_m, 3)}, observed {_rounded(rep.observed_m, 3)}"
        if rep.cause == "other arm":
            return (
                f"other arm: the arm could not take {obj} (its retries spent, or no path): it opened and"
                f" went back to its ready posture; {obj} grounded again, the other arm takes over"
            )
        if rep.cause == MISPLACED:
            return (
                f"the object {rep.skill} placed was seen {rep.deviation_m * 1000:.0f} mm from where it "
                f"should rest: taken again where it lay, carried and placed again; {where}"
            )
        if rep.cause == "moved before the grasp":
            return (
                f"{obj} grounded {rep.deviation_m * 1000:.0f} mm from where the approach left the gripper "
                f"(more than the pre-grasp clearance): approached again; {where}"
            )
        return (
            f"{obj} observed {rep.deviation_m * 1000:.0f} mm from the anchor the plan was made for "
            f"(tolerance {self._reobserve_m * 1000:.0f} mm): {where}"
        )

    def _record_interference(self, events: Sequence[InterferenceEvent]) -> None:
        for event in events[self._events_seen :]:
            self._write(InterferenceRecord(round(event.time_s, 4), _rounded(event.offset_m)))
        self._events_seen = max(self._events_seen, len(events))

    # --- per control period -----------------------------------------------------------
    def on_sample(self, robot: Robot) -> None:
        """Record the robot state and, at the camera rate, a camera frame (every control sample)."""
        t_s = robot.time_s
        if t_s + 1e-9 >= self._next_robot_s:
            self._next_robot_s = _next_due(self._next_robot_s, t_s, self.robot_period_s)
            self._write(self._robot_record(robot, t_s))
        if t_s + 1e-9 >= self._next_frame_s:
            self._next_frame_s = _next_due(self._next_frame_s, t_s, self.frame_period_s)
            self._write(self._frame_record(robot, t_s))

    def _robot_record(self, robot: Robot, t_s: float) -> RobotRecord:
        q = {arm: robot.arm_q(arm) for arm in self._kinematics}
        return RobotRecord(
            t_s=round(t_s, 4),
            q_rad={arm: _rounded(qa) for arm, qa in q.items()},
            tcp_m={arm: _rounded(kin.fk(q[arm])[:3, 3]) for arm, kin in self._kinematics.items()},
            gripper={arm: round(float(np.sum(robot.finger_positions_m(arm))), 5) for arm in self._kinematics},
        )

    def _frame_record(self, robot: Robot, t_s: float) -> FrameRecord:
        assert self._camera is not None
        cam = self._camera
        rgb = robot.observe(cam.name, with_rgb=True).rgb
        assert rgb is not None
        bgr = np.ascontiguousarray(rgb[:, :, ::-1])
        ok, jpeg = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        assert ok
        K, T = cam.K, cam.T_world_cam
        anchors = {
            obj: {"uv": project_point_px(np.array(pos), K, T), "pos_m": pos, "t_s": round(t, 4)}
            for obj, (pos, t) in self._anchors.items()
        }
        return FrameRecord(
            t_s=round(t_s, 4),
            jpeg_b64=base64.b64encode(jpeg.tobytes()).decode("ascii"),
            masks={obj: poly for obj, (poly, _) in self._masks.items()},
            anchors=anchors,
            perceived_t_s={obj: round(t, 4) for obj, (_, t) in self._masks.items()},
        )

    def _on_mask(self, prompt: str, mask: Mask, observation: CameraObservation) -> None:
        obj = self._object_of_prompt.get(prompt, prompt)
        self._masks[obj] = (mask_polygon(mask), observation.time_s)
        if self._recording:
            for sink in self.sinks:
                sink.on_perception(obj, mask, observation, self._tick)

    # --- the end ------------------------------------------------------------------------
    def finish(self, result: EpisodeResult) -> None:
        """Write the per-node times and the result, and close the file."""
        for node_id, stats in self._times.items():
            self._write(NodeTimeRecord(node_id, stats.name, stats.ticks, round(stats.total_s, 6)))
        self._write(
            ResultRecord(
                success=bool(result.success),
                reason=result.reason,
                failure_class=result.failure_class,
                failure=result.failure,
                sim_time_s=round(result.sim_time_s, 4),
                wall_s=round(result.wall_s, 3),
            )
        )
        self.close()

    def close(self) -> None:
        """Close the file and the sinks (a trace closed before :meth:`finish` has no result line)."""
        if not self._recording:
            return
        self._recording = False
        if self._file is not None:
            self._file.close()
            self._file = None
        for sink in self.sinks:
            sink.close()

    # --- helpers --------------------------------------------------------------------------
    def _write(self, record: Record) -> None:
        if not self._recording:
            return
        for sink in self.sinks:
            sink.on_record(record, self._tick)
        if self._file is not None:
            self._file.write(record_to_json(record) + "\n")
            self._file.flush()
        self.n_records += 1

    def _instrument(self, node_id: str, behaviour: Behaviour) -> None:
        """Time every tick of ``behaviour`` (its children included) into the node's total."""
        if getattr(behaviour, _TIMED_ATTR, False):
            return
        stats = self._times.setdefault(node_id, _NodeTime(behaviour.name))
        tick = behaviour.tick

        def timed_tick() -> Iterator[Behaviour]:
            t0 = time.perf_counter()
            try:
                yield from tick()
            finally:
                stats.ticks += 1
                stats.total_s += time.perf_counter() - t0

        setattr(behaviour, "tick", timed_tick)  # noqa: B010 (an instance attribute shadows the method)
        setattr(behaviour, _TIMED_ATTR, True)


def anchor_object(key: str, object_of_skill: Mapping[str, str]) -> str | None:
    """The object an anchor written under a blackboard key belongs to (None: not an object's).

    ``/objects/<o>/anchor`` is ``o``'s; ``/<skill>/<name>`` (``anchor``,
    ``observed_anchor``) is the skill's object's.
    """
    parts = key.strip("/").split("/")
    if len(parts) == 3 and parts[0] == "objects":
        return parts[1]
    if len(parts) == 2 and parts[0] in object_of_skill:
        return object_of_skill[parts[0]]
    return None


def _next_due(due_s: float, now_s: float, period_s: float) -> float:
    """The first multiple of ``period_s`` after ``due_s`` that lies past ``now_s``."""
    while due_s <= now_s + 1e-9:
        due_s += period_s
    return due_s


def _one_per_id(nodes: Sequence[tuple[str, Behaviour]]) -> dict[str, Behaviour]:
    """One behaviour per id: a retry rebuilds a skill's subtree with its ids while the finished
    original stays in its lane; the later copy counts once it has started (its status is not
    INVALID), so the two do not alternate in the records."""
    chosen: dict[str, Behaviour] = {}
    for node_id, behaviour in nodes:
        if node_id not in chosen or behaviour.status != py_trees.common.Status.INVALID:
            chosen[node_id] = behaviour
    return chosen


def _walk(behaviour: Behaviour, path_id: str) -> Iterator[tuple[str, Behaviour]]:
    """Every behaviour under ``behaviour`` with its stable id (its child-index path when it has none)."""
    node_id = node_id_of(behaviour) or path_id
    yield node_id, behaviour
    for i, child in enumerate(behaviour.children):
        yield from _walk(child, f"{node_id}.{i}")
