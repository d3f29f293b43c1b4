"""Task-aware bimanual decomposition (paper Sec. III-B).

The demo is cut at keyposes: rest poses at the start and end of each motion, pronounced
interior velocity minima, acceleration discontinuities and gripper transitions. The
resulting motion intervals are mapped, in order, onto the skills the spec declares;
gripper events then give ``bind(o, r, t)``, the coupling of object ``o`` with arm ``r``,
which is checked against each skill's declared state dependence (SI / SC).

Speeds are normalised by the thresholds: an *activity* ``max(|v| / v_thr, |w| / w_thr)``
below 1 means the end-effector stands still.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.demo import Demo
from vlbc.compiler.errors import DecompositionError
from vlbc.compiler.spec import ARMS, Arm, SegmentOverride, SkillSpec, SkillType, TaskSpec

# Why a frame is a keypose; also the order of keyposes sharing a frame.
KEYPOSE_REASONS: tuple[str, ...] = (
    "motion_start",
    "velocity_minimum",
    "acceleration_discontinuity",
    "gripper_close",
    "gripper_open",
    "motion_end",
)
MIN_RUN_FRAMES = 3  # moving runs shorter than this are noise
MIN_PIECE_STEPS = 2  # a split must leave at least this many frame steps on each side
VALLEY_RATIO = 0.35  # an interior minimum splits when below this fraction of its lower neighbouring peak
VALLEY_MIN_PEAK = 2.0  # ... and when that peak is a clear motion (activity), not a noise bump
REST_FLOOR = 0.1  # activity under which a frame step counts as rest when refining boundaries
IMPULSE_RATIO = 3.0  # acceleration spike over its neighbours two frames away and the motion's median
IMPULSE_DV_RATIO = 0.75  # velocity change of a spike, relative to the local speed (a ~45 deg corner)
IMPULSE_DV_MIN = 3.0  # velocity change of a spike, relative to the speed threshold (rejects noise)

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Keypose:
    """A demo frame where a skill boundary may lie.

    Attributes:
        index: frame index into the demo.
        time_s: the frame's time ``t_s[index]``.
        arm: ``left`` or ``right``.
        reason: one of :data:`KEYPOSE_REASONS`.
    """

    index: int
    time_s: float
    arm: str
    reason: str


@dataclass(frozen=True)
class MotionInterval:
    """A motion of one arm between two keyposes.

    Attributes:
        arm: ``left`` or ``right``.
        start_index: the rest (or split) frame where the motion starts.
        end_index: the rest (or split) frame where it ends (inclusive).
    """

    arm: str
    start_index: int
    end_index: int


@dataclass(frozen=True)
class SkillSegment:
    """One declared skill mapped onto the demo.

    Attributes:
        skill: the skill's name.
        arms: ``("left",)``, ``("right",)`` or ``("left", "right")``.
        start_index: first frame (inclusive).
        end_index: last frame (inclusive).
        start_s: time of the first frame.
        end_s: time of the last frame.
        gripper_events: per arm, ``close`` or ``open`` when a gripper transition of that
            arm belongs to this segment (the last segment of the arm starting at or before it).
        bound_objects: per arm, the object bound to it throughout the segment, else None.
        skill_type: the declared state dependence.
        object: the skill's reference object.
    """

    skill: str
    arms: tuple[str, ...]
    start_index: int
    end_index: int
    start_s: float
    end_s: float
    gripper_events: Mapping[str, str]
    bound_objects: Mapping[str, str | None]
    skill_type: SkillType
    object: str


@dataclass(frozen=True)
class Decomposition:
    """The skills of a spec mapped onto a demo.

    Attributes:
        segments: one per declared skill, in spec order.
        keyposes: per arm, the detected keyposes in time order.
        warnings: places where the spec seems to contradict the demo.
        either_arm: for a spec whose skills are ``arm: either``, the arm that performed them
            in the demo (the segments name it); None for every other spec.
    """

    segments: tuple[SkillSegment, ...]
    keyposes: Mapping[str, tuple[Keypose, ...]]
    warnings: tuple[str, ...]
    either_arm: str | None = None


@dataclass(frozen=True)
class _ArmMotion:
    """Detection result of one arm."""

    intervals: tuple[MotionInterval, ...]
    keyposes: tuple[Keypose, ...]


# --------------------------------------------------------------------------- speeds


def _quat_angle_rad(q_a: Array, q_b: Array) -> Array:
    """Rotation angles (N,) between quaternion rows (N, 4), robust for small angles."""
    sign = np.where(np.sum(q_a * q_b, axis=1) < 0.0, -1.0, 1.0)[:, None]
    chord = np.linalg.norm(q_a - sign * q_b, axis=1)  # (N,)
    return 4.0 * np.arcsin(np.clip(chord / 2.0, 0.0, 1.0))


def _pair_activity(demo: Demo, arm: str, lo: NDArray[np.int64], hi: NDArray[np.int64], thr: Array) -> Array:
    """Normalised speed (N,) of ``arm`` between frames ``lo`` and ``hi`` (N,)."""
    pos, quat = demo.ee_pos_m[arm], demo.ee_quat_wxyz[arm]  # (T, 3), (T, 4)
    dt_s = demo.t_s[hi] - demo.t_s[lo]
    lin_m_s = np.linalg.norm(pos[hi] - pos[lo], axis=1) / dt_s
    ang_rad_s = _quat_angle_rad(quat[lo], quat[hi]) / dt_s
    return np.maximum(lin_m_s / thr[0], ang_rad_s / thr[1])


def _step_activity(demo: Demo, arm: str, thr: Array) -> Array:
    """Normalised speed (T - 1,) of each frame step ``i -> i + 1``."""
    i = np.arange(demo.n_frames - 1)
    return _pair_activity(demo, arm, i, i + 1, thr)


def _frame_activity(demo: Demo, arm: str, thr: Array) -> Array:
    """Normalised central-difference speed (T,), lightly smoothed (1-2-1 kernel)."""
    i = np.arange(demo.n_frames)
    lo, hi = np.maximum(i - 1, 0), np.minimum(i + 1, demo.n_frames - 1)
    raw = _pair_activity(demo, arm, lo, hi, thr)  # (T,)
    return np.convolve(np.pad(raw, 1, mode="edge"), [0.25, 0.5, 0.25], mode="valid")


def _velocity_jumps_m_s(demo: Demo, arm: str) -> tuple[Array, Array]:
    """Per frame (T,): the change of linear velocity across it and the mean speed around it (0 at ends)."""
    vel = np.diff(demo.ee_pos_m[arm], axis=0) / np.diff(demo.t_s)[:, None]  # (T - 1, 3)
    jump = np.linalg.norm(np.diff(vel, axis=0), axis=1)  # (T - 2,)
    speed = np.linalg.norm(vel, axis=1)  # (T - 1,)
    return np.pad(jump, 1), np.pad((speed[:-1] + speed[1:]) / 2.0, 1)


# --------------------------------------------------------------------------- runs and boundaries


def _moving_runs(frame_act: Array) -> list[tuple[int, int]]:
    """Maximal runs ``(first, last)`` of frames with activity >= 1, at least MIN_RUN_FRAMES long."""
    moving = np.concatenate([[False], frame_act >= 1.0, [False]])
    edges = np.flatnonzero(np.diff(moving.astype(np.int8)))  # alternating starts, ends + 1
    runs = [(int(s), int(e) - 1) for s, e in zip(edges[::2], edges[1::2], strict=True)]
    return [(s, e) for s, e in runs if e - s + 1 >= MIN_RUN_FRAMES]


def _refine_start(step_act: Array, first: int) -> int:
    """The rest frame where a motion first detected at ``first`` starts."""
    k = first
    while k < len(step_act) - 1 and step_act[k] <= REST_FLOOR:
        k += 1
    while k > 0 and REST_FLOOR < step_act[k - 1] < step_act[k]:
        k -= 1
    return k


def _refine_end(step_act: Array, last: int) -> int:
    """The rest frame where a motion last detected at ``last`` ends."""
    k = last
    while k > 1 and step_act[k - 1] <= REST_FLOOR:
        k -= 1
    while k < len(step_act) and REST_FLOOR < step_act[k] < step_act[k - 1]:
        k += 1
    return k


def _resolve_overlaps(bounds: list[tuple[int, int]], frame_act: Array) -> list[tuple[int, int]]:
    """Make consecutive intervals meet, not overlap, at their slowest shared frame."""
    out = [bounds[0]] if bounds else []
    for start, end in bounds[1:]:
        prev_start, prev_end = out[-1]
        if start < prev_end:
            lo, hi = min(start, prev_end), max(start, prev_end)
            cut = lo + int(np.argmin(frame_act[lo : hi + 1]))
            out[-1], start = (prev_start, cut), cut
        out.append((start, end))
    return [(s, e) for s, e in out if e > s]


# --------------------------------------------------------------------------- interior splits


def _valley_splits(frame_act: Array, start: int, end: int) -> list[int]:
    """Interior frames of ``[start, end]`` where the speed dips pronouncedly (valley prominence)."""
    splits = []
    for m in range(start + 1, end):
        if frame_act[m - 1] > frame_act[m] <= frame_act[m + 1]:
            left, right = _side_peak(frame_act, m, start, -1), _side_peak(frame_act, m, end, 1)
            if min(left, right) >= VALLEY_MIN_PEAK and frame_act[m] < VALLEY_RATIO * min(left, right):
                splits.append(m)
    return splits


def _side_peak(frame_act: Array, m: int, stop: int, step: int) -> float:
    """Highest activity from ``m`` towards ``stop`` before the activity falls below ``frame_act[m]``."""
    peak, k = float(frame_act[m]), m
    while k != stop and frame_act[k + step] >= frame_act[m]:
        k += step
        peak = max(peak, float(frame_act[k]))
    return peak


def _impulse_splits(jump: Array, speed: Array, thr_m_s: float, start: int, end: int) -> list[int]:
    """Interior frames with an acceleration spike: a sudden change of velocity such as a path corner."""
    splits = []
    floor_m_s = max(IMPULSE_DV_MIN * thr_m_s, IMPULSE_RATIO * float(np.median(jump[start : end + 1])))
    for k in range(start + 2, end - 1):
        local_max = jump[k] >= max(jump[k - 1], jump[k + 1])
        spike = jump[k] > IMPULSE_RATIO * max(jump[k - 2], jump[k + 2])
        large = jump[k] > max(IMPULSE_DV_RATIO * speed[k], floor_m_s)
        if local_max and spike and large:
            splits.append(k)
    return splits


def _gripper_transitions(demo: Demo, arm: str) -> list[tuple[int, str]]:
    """``(index, "close" | "open")`` at each first frame of a new gripper state."""
    closed = demo.gripper_closed[arm]  # (T,)
    idx = np.flatnonzero(closed[1:] != closed[:-1]) + 1
    return [(int(i), "close" if closed[i] else "open") for i in idx]


def _accept_splits(candidates: list[tuple[int, str]], start: int, end: int) -> list[tuple[int, str]]:
    """Candidates in priority order kept when they leave MIN_PIECE_STEPS to the ends and each other."""
    kept: list[tuple[int, str]] = []
    for index, reason in candidates:
        taken = [start, end, *(i for i, _ in kept)]
        if all(abs(index - t) >= MIN_PIECE_STEPS for t in taken):
            kept.append((index, reason))
    return sorted(kept)


# --------------------------------------------------------------------------- detection


def _analyse(demo: Demo, arm: str, speed_threshold_m_s: float, angular_threshold_rad_s: float) -> _ArmMotion:
    """Motion intervals and keyposes of one arm."""
    if arm not in ARMS:
        raise KeyError(f"unknown arm '{arm}'; valid choices: {', '.join(ARMS)}")
    thr = np.array([speed_threshold_m_s, angular_threshold_rad_s])
    frame_act, step_act = _frame_activity(demo, arm, thr), _step_activity(demo, arm, thr)
    runs = [(_refine_start(step_act, s), _refine_end(step_act, e)) for s, e in _moving_runs(frame_act)]
    grips = _gripper_transitions(demo, arm)
    intervals: list[MotionInterval] = []
    keyposes = [_keypose(demo, arm, i, f"gripper_{event}") for i, event in grips]
    for start, end in _resolve_overlaps(runs, frame_act):
        splits = _run_splits(demo, arm, thr, frame_act, grips, start, end)
        cuts = [start, *(i for i, _ in splits), end]
        intervals += [MotionInterval(arm, a, b) for a, b in itertools.pairwise(cuts)]
        keyposes += [_keypose(demo, arm, start, "motion_start"), _keypose(demo, arm, end, "motion_end")]
        keyposes += [_keypose(demo, arm, i, r) for i, r in splits if not r.startswith("gripper")]
    return _ArmMotion(tuple(intervals), _sorted_keyposes(keyposes))


def _run_splits(
    demo: Demo, arm: str, thr: Array, frame_act: Array, grips: list[tuple[int, str]], start: int, end: int
) -> list[tuple[int, str]]:
    """Accepted interior split frames ``(index, reason)`` of the motion ``[start, end]``."""
    jump, speed = _velocity_jumps_m_s(demo, arm)
    candidates = [(i, f"gripper_{e}") for i, e in grips if start < i < end]
    candidates += [(i, "velocity_minimum") for i in _valley_splits(frame_act, start, end)]
    candidates += [
        (i, "acceleration_discontinuity") for i in _impulse_splits(jump, speed, thr[0], start, end)
    ]
    return _accept_splits(candidates, start, end)


def _keypose(demo: Demo, arm: str, index: int, reason: str) -> Keypose:
    """A keypose at frame ``index``."""
    return Keypose(index=index, time_s=float(demo.t_s[index]), arm=arm, reason=reason)


def _sorted_keyposes(keyposes: list[Keypose]) -> tuple[Keypose, ...]:
    """Distinct keyposes by frame, then reason order."""
    unique = {(k.index, k.reason): k for k in keyposes}
    return tuple(sorted(unique.values(), key=lambda k: (k.index, KEYPOSE_REASONS.index(k.reason))))


def detect_keyposes(
    demo: Demo, arm: str, speed_threshold_m_s: float = 0.01, angular_threshold_rad_s: float = 0.08
) -> tuple[Keypose, ...]:
    """Keyposes of one arm: motion starts and ends, interior splits and gripper transitions.

    Args:
        demo: the demonstration.
        arm: ``left`` or ``right``.
        speed_threshold_m_s: linear end-effector speed under which the arm may stand still.
        angular_threshold_rad_s: angular speed under which the arm may stand still.

    Returns:
        The keyposes in time order (a frame may carry several reasons).

    Raises:
        KeyError: ``arm`` is not ``left`` or ``right``.
    """
    return _analyse(demo, arm, speed_threshold_m_s, angular_threshold_rad_s).keyposes


def motion_intervals(
    demo: Demo, arm: str, speed_threshold_m_s: float = 0.01, angular_threshold_rad_s: float = 0.08
) -> tuple[MotionInterval, ...]:
    """Motion intervals of one arm, split at interior keyposes (see :func:`detect_keyposes`).

    Consecutive intervals split at an interior keypose share that frame.

    Raises:
        KeyError: ``arm`` is not ``left`` or ``right``.
    """
    return _analyse(demo, arm, speed_threshold_m_s, angular_threshold_rad_s).intervals


# --------------------------------------------------------------------------- matching skills


@dataclass
class _Pool:
    """Motion intervals per arm, which of them are consumed and where each arm's last skill ended."""

    demo: Demo
    spec: TaskSpec
    intervals: Mapping[str, tuple[MotionInterval, ...]]
    consumed: dict[str, set[int]] = field(default_factory=lambda: {arm: set() for arm in ARMS})
    cursor: dict[str, int] = field(default_factory=lambda: dict.fromkeys(ARMS, 0))

    def free(self, arm: str) -> list[int]:
        """Unconsumed intervals of ``arm`` starting at or after its cursor, in time order."""
        return [
            i
            for i, iv in enumerate(self.intervals[arm])
            if i not in self.consumed[arm] and iv.start_index >= self.cursor[arm]
        ]

    def take(self, arm: str, indices: Sequence[int]) -> None:
        """Mark intervals of ``arm`` consumed."""
        self.consumed[arm].update(indices)

    def error(self, arm: str, detail: str) -> DecompositionError:
        """A DecompositionError for ``arm`` listing its detected intervals and declared skills."""
        arms = ARMS if arm == "both" else (arm,)
        ivs = [iv for a in arms for iv in self.intervals[a]]
        listing = ", ".join(_interval_text(self.demo, iv) for iv in ivs) or "none"
        return DecompositionError(arm, len(ivs), _declared(self.spec, arm), f"{detail}; detected: {listing}")


def _interval_text(demo: Demo, iv: MotionInterval) -> str:
    """``right 1.0-3.0 s`` for an interval."""
    return f"{iv.arm} {demo.t_s[iv.start_index]:.1f}-{demo.t_s[iv.end_index]:.1f} s"


def _declared(spec: TaskSpec, arm: str) -> list[str]:
    """Names of the declared skills that move ``arm`` (both-arm skills included)."""
    return [s.name for s in spec.skills if arm == "both" or s.arm.value in (arm, "both")]


def _error_arm(skill: SkillSpec) -> str:
    """The arm a DecompositionError about ``skill`` names (``both`` for both-arm skills)."""
    return skill.arm.value


def _skill_arms(skill: SkillSpec) -> tuple[str, ...]:
    """The arms a skill moves."""
    return ARMS if skill.arm is Arm.BOTH else (skill.arm.value,)


def _overlaps(iv: MotionInterval, start: int, end: int) -> bool:
    """Whether an interval shares more than a boundary frame with ``[start, end]``."""
    return iv.start_index < end and iv.end_index > start


def _match_auto_single(pool: _Pool, skill: SkillSpec, arm: str) -> tuple[int, int]:
    """Consume the next free interval of ``arm``; return its span."""
    free = pool.free(arm)
    if not free:
        after = pool.demo.t_s[pool.cursor[arm]]
        raise pool.error(
            arm, f"skill '{skill.name}' finds no motion interval of arm {arm} after {after:.1f} s"
        )
    pool.take(arm, free[:1])
    iv = pool.intervals[arm][free[0]]
    return iv.start_index, iv.end_index


def _match_auto_both(pool: _Pool, skill: SkillSpec) -> tuple[int, int]:
    """Consume the earliest free interval of either arm plus the other arm's overlapping ones."""
    seeds = [(pool.intervals[a][f[0]].start_index, a, f[0]) for a in ARMS if (f := pool.free(a))]
    if not seeds:
        raise pool.error("both", f"skill '{skill.name}' finds no motion interval of either arm")
    _, seed_arm, seed_i = min(seeds)
    pool.take(seed_arm, [seed_i])
    seed = pool.intervals[seed_arm][seed_i]
    other = ARMS[1 - ARMS.index(seed_arm)]
    partners = [
        i for i in pool.free(other) if _overlaps(pool.intervals[other][i], seed.start_index, seed.end_index)
    ]
    pool.take(other, partners)
    spans = [seed, *(pool.intervals[other][i] for i in partners)]
    return min(iv.start_index for iv in spans), max(iv.end_index for iv in spans)


def _match_override(pool: _Pool, skill: SkillSpec, override: SegmentOverride) -> tuple[int, int]:
    """Take the override's span; consume the intervals of the skill's arms it overlaps."""
    start, end = _time_index(pool, skill, override.start_s), _time_index(pool, skill, override.end_s)
    if end <= start:
        raise pool.error(_error_arm(skill), f"skill '{skill.name}' override spans less than one frame")
    for arm in _skill_arms(skill):
        if start < pool.cursor[arm]:
            prev_s = pool.demo.t_s[pool.cursor[arm]]
            raise pool.error(
                arm,
                f"skill '{skill.name}' override starts at {override.start_s} s, before the previous "
                f"skill of arm {arm} ends ({prev_s:.1f} s)",
            )
        pool.take(arm, [i for i, iv in enumerate(pool.intervals[arm]) if _overlaps(iv, start, end)])
    return start, end


def _time_index(pool: _Pool, skill: SkillSpec, time_s: float) -> int:
    """Nearest frame to ``time_s``; raise when it lies outside the demo."""
    t_s = pool.demo.t_s
    half_step = 0.5 * float(np.min(np.diff(t_s)))
    if not t_s[0] - half_step <= time_s <= t_s[-1] + half_step:
        raise pool.error(
            _error_arm(skill),
            f"skill '{skill.name}' override time {time_s} s lies outside the demo "
            f"({t_s[0]:.1f}-{t_s[-1]:.1f} s)",
        )
    return int(np.argmin(np.abs(t_s - time_s)))


def _match_skill(pool: _Pool, skill: SkillSpec) -> tuple[int, int]:
    """The span ``(start, end)`` of one skill; advances the cursors of its arms."""
    if isinstance(skill.segment, SegmentOverride):
        span = _match_override(pool, skill, skill.segment)
    elif skill.arm is Arm.BOTH:
        span = _match_auto_both(pool, skill)
    else:
        span = _match_auto_single(pool, skill, skill.arm.value)
    for arm in _skill_arms(skill):
        pool.cursor[arm] = max(pool.cursor[arm], span[1])
    return span


def _check_all_consumed(pool: _Pool) -> None:
    """Raise when a detected interval of some arm matches no declared skill."""
    for arm in ARMS:
        left_over = [iv for i, iv in enumerate(pool.intervals[arm]) if i not in pool.consumed[arm]]
        if left_over:
            listing = ", ".join(_interval_text(pool.demo, iv) for iv in left_over)
            raise pool.error(arm, f"{len(left_over)} motion interval(s) match no skill: {listing}")


# --------------------------------------------------------------------------- gripper events and binding


@dataclass(frozen=True)
class _Span:
    """A matched skill before its gripper events and bindings are known."""

    skill: SkillSpec
    arms: tuple[str, ...]
    start: int
    end: int


def _owner(spans: Sequence[_Span], arm: str, index: int) -> int | None:
    """The span owning a transition: the last span of ``arm`` starting at or before ``index``."""
    owned = [(s.start, i) for i, s in enumerate(spans) if arm in s.arms and s.start <= index]
    return max(owned)[1] if owned else None


def _assign_events(
    demo: Demo, spans: Sequence[_Span], transitions: Mapping[str, list[tuple[int, str]]]
) -> tuple[list[dict[str, list[tuple[int, str]]]], list[str]]:
    """Per span, per arm, its gripper transitions; warnings for transitions no span owns."""
    events: list[dict[str, list[tuple[int, str]]]] = [{a: [] for a in s.arms} for s in spans]
    warnings = []
    for arm, arm_transitions in transitions.items():
        for index, event in arm_transitions:
            owner = _owner(spans, arm, index)
            if owner is None:
                warnings.append(
                    f"gripper {event} of arm {arm} at {demo.t_s[index]:.1f} s comes before any skill "
                    "of that arm; it binds nothing"
                )
            else:
                events[owner][arm].append((index, event))
    return events, warnings


def _bind_timeline(
    n_frames: int, spans: Sequence[_Span], events: Sequence[Mapping[str, list[tuple[int, str]]]], arm: str
) -> list[str | None]:
    """``bind``: per frame, the object bound to ``arm`` (None when it holds nothing)."""
    changes = sorted(
        (index, event, spans[i].skill.object)
        for i, span_events in enumerate(events)
        for index, event in span_events.get(arm, [])
    )
    bound: list[str | None] = [None] * n_frames
    for index, event, obj in changes:
        bound[index:] = [obj if event == "close" else None] * (n_frames - index)
    return bound


def _bound_throughout(bound: Sequence[str | None], start: int, end: int) -> str | None:
    """The object bound at every frame of ``[start, end]``, else None."""
    held = set(bound[start : end + 1])
    return held.pop() if len(held) == 1 else None


def _segment(
    demo: Demo, span: _Span, events: Mapping[str, list[tuple[int, str]]], bind: Mapping[str, list[str | None]]
) -> SkillSegment:
    """The public segment of a matched span."""
    return SkillSegment(
        skill=span.skill.name,
        arms=span.arms,
        start_index=span.start,
        end_index=span.end,
        start_s=float(demo.t_s[span.start]),
        end_s=float(demo.t_s[span.end]),
        gripper_events=MappingProxyType({a: ev[-1][1] for a, ev in events.items() if ev}),
        bound_objects=MappingProxyType(
            {a: _bound_throughout(bind[a], span.start, span.end) for a in span.arms}
        ),
        skill_type=span.skill.type,
        object=span.skill.object,
    )


# --------------------------------------------------------------------------- warnings


def _withdraws_after_release(
    index: int,
    spans: Sequence[_Span],
    events: Sequence[Mapping[str, list[tuple[int, str]]]],
    bind: Mapping[str, list[str | None]],
    arm: str,
) -> bool:
    """Whether span ``index`` is a withdrawal of ``arm``: it moves away from what it just let go.

    True when the last gripper transition of ``arm`` owned by its previous skill or by this
    skill is an ``open`` that released an object (the arm held one the frame before), and this
    skill does not close the gripper again (a motion ending in a grasp is an approach).
    """
    previous = [i for i in range(index) if arm in spans[i].arms][-1:]
    own = events[index].get(arm, [])
    transitions = sorted(t for i in previous for t in events[i].get(arm, [])) + sorted(own)
    if not transitions or any(event == "close" for _, event in own):
        return False
    frame, event = transitions[-1]
    return event == "open" and frame > 0 and bind[arm][frame - 1] is not None


def _segment_warnings(
    seg: SkillSegment, events: Mapping[str, list[tuple[int, str]]], withdrawal: bool = False
) -> list[str]:
    """Where a segment's declared state dependence contradicts what its arms hold.

    ``withdrawal``: every arm of the segment moves away from what it has just released (see
    :func:`_withdraws_after_release`); an SI skill that holds nothing is then expected.
    """
    where = f"skill '{seg.skill}' ({seg.start_s:.1f}-{seg.end_s:.1f} s)"
    out = []
    holds_nothing = all(o is None for o in seg.bound_objects.values())
    if seg.skill_type is SkillType.STATE_INVARIANT and holds_nothing and not withdrawal:
        out.append(
            f"{where} is declared state_invariant but arm {'/'.join(seg.arms)} holds nothing during it; "
            f"an approach before a grasp usually depends on the state of '{seg.object}' (state_conditioned)"
        )
    if seg.skill_type is SkillType.STATE_CONDITIONED:
        out += [
            f"{where} is declared state_conditioned on '{seg.object}' but arm {arm} holds '{held}' "
            f"throughout it; a motion of a grasped object is usually state_invariant (fine if it must "
            f"follow '{seg.object}')"
            for arm, held in seg.bound_objects.items()
            if held is not None and held != seg.object
        ]
    out += [
        f"{where}: arm {arm} has {len(ev)} gripper transitions ({', '.join(e for _, e in ev)}); "
        f"gripper_events keeps the last"
        for arm, ev in events.items()
        if len(ev) > 1
    ]
    return out


def _header_warnings(spec: TaskSpec, demo: Demo) -> list[str]:
    """Task or robot names of the demo that differ from the spec's."""
    out = []
    if demo.task != spec.task:
        out.append(f"the demo records task '{demo.task}' but the spec is for task '{spec.task}'")
    if demo.robot != spec.robot:
        out.append(f"the demo was recorded on robot '{demo.robot}' but the spec names robot '{spec.robot}'")
    return out


# --------------------------------------------------------------------------- decompose


def decompose(
    spec: TaskSpec,
    demo: Demo,
    *,
    speed_threshold_m_s: float = 0.01,
    angular_threshold_rad_s: float = 0.08,
) -> Decomposition:
    """Map the spec's skills, in order, onto the demo's motion intervals.

    A skill with a ``segment`` override takes exactly that span and consumes the intervals
    of its arm(s) it overlaps; an ``auto`` single-arm skill consumes the next interval of
    its arm; an ``auto`` both-arm skill consumes the earliest next interval of either arm
    merged with the other arm's intervals overlapping it (one arm may stand still).

    Args:
        spec: the task spec.
        demo: its demonstration.
        speed_threshold_m_s: see :func:`detect_keyposes`.
        angular_threshold_rad_s: see :func:`detect_keyposes`.

    Returns:
        One segment per skill, the keyposes of both arms and warnings where the spec's
        skill types seem to contradict the demo's gripper bindings.

    Raises:
        DecompositionError: an arm runs out of motion intervals, an interval matches no
            skill, or an override lies outside the demo or before the arm's previous skill.
    """
    motion = {a: _analyse(demo, a, speed_threshold_m_s, angular_threshold_rad_s) for a in ARMS}
    either_arm = _either_demo_arm(spec, motion)
    if either_arm is not None:
        spec = _with_arm(spec, either_arm)
    pool = _Pool(demo, spec, {a: m.intervals for a, m in motion.items()})
    spans = [_Span(s, _skill_arms(s), *_match_skill(pool, s)) for s in spec.skills]
    _check_all_consumed(pool)
    events, warnings = _assign_events(demo, spans, {a: _gripper_transitions(demo, a) for a in ARMS})
    bind = {a: _bind_timeline(demo.n_frames, spans, events, a) for a in ARMS}
    segments = tuple(_segment(demo, sp, ev, bind) for sp, ev in zip(spans, events, strict=True))
    for i, (seg, ev) in enumerate(zip(segments, events, strict=True)):
        withdrawal = all(_withdraws_after_release(i, spans, events, bind, a) for a in seg.arms)
        warnings += _segment_warnings(seg, ev, withdrawal)
    return Decomposition(
        segments=segments,
        keyposes=MappingProxyType({a: m.keyposes for a, m in motion.items()}),
        warnings=tuple(_header_warnings(spec, demo) + warnings),
        either_arm=either_arm,
    )


def _either_demo_arm(spec: TaskSpec, motion: Mapping[str, _ArmMotion]) -> str | None:
    """The arm that performed a spec's ``either`` skills in the demo: the one arm that moves.

    Raises:
        DecompositionError: the spec's skills are ``either`` but the demo moves both arms, or
            neither (an ``either`` demo is one arm's).
    """
    if not any(s.arm is Arm.EITHER for s in spec.skills):
        return None
    moving = [a for a in ARMS if motion[a].intervals]
    if len(moving) == 1:
        return moving[0]
    counts = ", ".join(f"{a}: {len(motion[a].intervals)}" for a in ARMS)
    raise DecompositionError(
        "either",
        sum(len(motion[a].intervals) for a in ARMS),
        [s.name for s in spec.skills],
        f"`arm: either` skills are one arm's, mirrored for the other at run time, so their demo must"
        f" move exactly one arm; this one moves {'both' if moving else 'neither'} ({counts} motion"
        " segments): record the demo with one arm, or name the arm of each skill",
    )


def _with_arm(spec: TaskSpec, arm: str) -> TaskSpec:
    """``spec`` with every ``either`` skill given ``arm``."""
    skills = [s.model_copy(update={"arm": Arm(arm)}) if s.arm is Arm.EITHER else s for s in spec.skills]
    return spec.model_copy(update={"skills": skills})
