"""Tests of keypose detection and task-aware decomposition (vlbc.compiler.decompose)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from vlbc.compiler.decompose import (
    KEYPOSE_REASONS,
    Decomposition,
    Keypose,
    MotionInterval,
    decompose,
    detect_keyposes,
    motion_intervals,
)
from vlbc.compiler.demo import Demo, DemoObservation
from vlbc.compiler.errors import DecompositionError
from vlbc.compiler.spec import ARMS, SkillType, TaskSpec

FPS = 10.0
H, W = 24, 32


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Min-jerk profile (N,) from 0 to 1 for phases s in [0, 1]."""
    return 10 * s**3 - 15 * s**4 + 6 * s**5


@dataclass(frozen=True)
class Move:
    """A min-jerk move of one arm from its pose at ``t0_s`` to a target reached at ``t1_s``."""

    t0_s: float
    t1_s: float
    target_m: tuple[float, float, float]
    tilt_rad: float = 0.0  # target rotation about the world x axis


@dataclass
class ArmScript:
    """One arm: start position, moves (pauses between them) and gripper switch times."""

    start_m: tuple[float, float, float]
    moves: list[Move]
    gripper_s: list[float] = field(default_factory=list)  # toggles, starting open


def tilt_quat(angle_rad: np.ndarray) -> np.ndarray:
    """Quaternions (T, 4) wxyz of rotations about x."""
    return np.stack([np.cos(angle_rad / 2), np.sin(angle_rad / 2), 0 * angle_rad, 0 * angle_rad], axis=1)


def arm_track(script: ArmScript, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (T, 3), quaternions (T, 4) and gripper states (T,) of one arm script."""
    pos = np.tile(np.asarray(script.start_m, float), (len(t_s), 1))
    tilt = np.zeros(len(t_s))
    for move in script.moves:
        i0 = round(move.t0_s * FPS)
        s = min_jerk(np.clip((t_s[i0:] - move.t0_s) / (move.t1_s - move.t0_s), 0.0, 1.0))
        pos[i0:] = pos[i0] + s[:, None] * (np.asarray(move.target_m) - pos[i0])
        tilt[i0:] = tilt[i0] + s * (move.tilt_rad - tilt[i0])
    closed = np.zeros(len(t_s), bool)
    for t in script.gripper_s:
        closed[round(t * FPS) :] = ~closed[round(t * FPS) :]
    return pos, tilt_quat(tilt), closed


def make_frame0() -> DemoObservation:
    """A 32x24 first frame with bottle and mug masks."""
    masks = {name: np.zeros((H, W), bool) for name in ("bottle", "mug")}
    masks["bottle"][2:12, 4:9] = True
    masks["mug"][14:20, 20:27] = True
    K = np.array([[30.0, 0.0, 15.5], [0.0, 30.0, 11.5], [0.0, 0.0, 1.0]])
    return DemoObservation(np.zeros((H, W, 3), np.uint8), np.ones((H, W), np.float32), masks, K, np.eye(4))


def make_demo(scripts: dict[str, ArmScript], duration_s: float) -> Demo:
    """A 10 FPS demo of two arm scripts."""
    t_s = np.arange(round(duration_s * FPS) + 1) / FPS
    tracks = {arm: arm_track(scripts[arm], t_s) for arm in ARMS}
    return Demo(
        task="pouring",
        robot="p1",
        fps=FPS,
        t_s=t_s,
        ee_pos_m={arm: tr[0] for arm, tr in tracks.items()},
        ee_quat_wxyz={arm: tr[1] for arm, tr in tracks.items()},
        gripper_closed={arm: tr[2] for arm, tr in tracks.items()},
        frame0=make_frame0(),
    )


def pouring_scripts() -> dict[str, ArmScript]:
    """Right arm: reach bottle, close, lift, pour (tilt), place, open; left: the same with the mug.

    The left arm holds the mug still while the right arm pours.
    """
    right = ArmScript(
        start_m=(0.3, -0.4, 0.3),
        moves=[
            Move(1.0, 3.0, (0.3, -0.1, 0.1)),  # reach bottle
            Move(4.0, 5.5, (0.3, -0.1, 0.3)),  # lift
            Move(6.5, 8.5, (0.3, -0.05, 0.3), tilt_rad=1.5),  # pour
            Move(9.5, 11.0, (0.3, -0.1, 0.1)),  # place
        ],
        gripper_s=[3.5, 11.5],
    )
    left = ArmScript(
        start_m=(0.3, 0.4, 0.3),
        moves=[
            Move(1.5, 3.5, (0.3, 0.1, 0.1)),  # reach mug
            Move(4.5, 6.0, (0.3, 0.05, 0.25)),  # lift
            Move(9.0, 10.5, (0.3, 0.1, 0.1)),  # place
        ],
        gripper_s=[4.0, 11.0],
    )
    return {"right": right, "left": left}


def pouring_demo() -> Demo:
    return make_demo(pouring_scripts(), duration_s=12.5)


def skill(name: str, arm: str, type_: str, obj: str, segment: Any = "auto") -> dict[str, Any]:
    return {"name": name, "arm": arm, "type": type_, "object": obj, "segment": segment}


SI, SC = "state_invariant", "state_conditioned"


def pouring_skills() -> list[dict[str, Any]]:
    return [
        skill("right_reach", "right", SC, "bottle"),
        skill("left_reach", "left", SC, "mug"),
        skill("right_lift", "right", SI, "bottle"),
        skill("left_lift", "left", SI, "mug"),
        skill("pour", "both", SI, "mug"),
        skill("left_place", "left", SC, "mug"),
        skill("right_place", "right", SC, "bottle"),
    ]


def make_spec(skills: list[dict[str, Any]]) -> TaskSpec:
    objects = [{"name": "bottle", "prompt": "a bottle"}, {"name": "mug", "prompt": "a mug"}]
    return TaskSpec.model_validate(
        {"task": "pouring", "demo": "demo.npz", "objects": objects, "skills": skills}
    )


def span(dec: Decomposition, name: str) -> tuple[int, int]:
    seg = next(s for s in dec.segments if s.skill == name)
    return seg.start_index, seg.end_index


def near(keyposes: tuple[Keypose, ...], reason: str, index: int, tol: int = 1) -> bool:
    return any(k.reason == reason and abs(k.index - index) <= tol for k in keyposes)


# --------------------------------------------------------------------------- keyposes


@pytest.mark.parametrize(
    ("arm", "starts", "ends", "closes", "opens"),
    [
        ("right", [10, 40, 65, 95], [30, 55, 85, 110], [35], [115]),
        ("left", [15, 45, 90], [35, 60, 105], [40], [110]),
    ],
)
def test_keyposes_at_pauses_and_gripper_transitions(
    arm: str, starts: list[int], ends: list[int], closes: list[int], opens: list[int]
) -> None:
    keyposes = detect_keyposes(pouring_demo(), arm)
    for i in starts:
        assert near(keyposes, "motion_start", i), (i, keyposes)
    for i in ends:
        assert near(keyposes, "motion_end", i), (i, keyposes)
    assert [k.index for k in keyposes if k.reason == "gripper_close"] == closes
    assert [k.index for k in keyposes if k.reason == "gripper_open"] == opens
    assert len(keyposes) == len(starts) + len(ends) + len(closes) + len(opens)
    assert all(k.arm == arm and k.reason in KEYPOSE_REASONS for k in keyposes)
    assert all(k.time_s == pytest.approx(k.index / FPS) for k in keyposes)
    assert [k.index for k in keyposes] == sorted(k.index for k in keyposes)


def test_motion_intervals_span_the_moves() -> None:
    intervals = motion_intervals(pouring_demo(), "right")
    expected = [(10, 30), (40, 55), (65, 85), (95, 110)]
    assert len(intervals) == len(expected)
    for iv, (start, end) in zip(intervals, expected, strict=True):
        assert iv.arm == "right"
        assert abs(iv.start_index - start) <= 1 and abs(iv.end_index - end) <= 1


def test_rotation_only_motion_is_detected() -> None:
    scripts = {
        "right": ArmScript((0.3, -0.3, 0.3), [Move(1.0, 3.0, (0.3, -0.3, 0.3), tilt_rad=1.0)]),
        "left": ArmScript((0.3, 0.3, 0.3), []),
    }
    demo = make_demo(scripts, 4.0)
    (iv,) = motion_intervals(demo, "right")
    assert abs(iv.start_index - 10) <= 1 and abs(iv.end_index - 30) <= 1
    assert motion_intervals(demo, "left") == ()


def test_velocity_minimum_splits_back_to_back_moves() -> None:
    moves = [Move(1.0, 2.5, (0.3, -0.1, 0.1)), Move(2.5, 4.0, (0.3, -0.1, 0.3))]
    demo = make_demo(
        {"right": ArmScript((0.3, -0.4, 0.3), moves), "left": ArmScript((0.3, 0.3, 0.3), [])}, 5.0
    )
    intervals = motion_intervals(demo, "right")
    assert [(iv.start_index, iv.end_index) for iv in intervals] == [(10, 25), (25, 40)]
    assert near(detect_keyposes(demo, "right"), "velocity_minimum", 25, tol=0)


def with_right_positions(right_m: np.ndarray) -> Demo:
    """A 6 s demo whose right arm follows ``right_m`` (61, 3) and whose left arm stands still."""
    scripts = {"right": ArmScript(tuple(right_m[0]), []), "left": ArmScript((0.3, 0.3, 0.3), [])}
    demo = make_demo(scripts, 6.0)
    pos = {**demo.ee_pos_m, "right": right_m}
    return Demo(
        demo.task, demo.robot, FPS, demo.t_s, pos, demo.ee_quat_wxyz, demo.gripper_closed, demo.frame0
    )


@pytest.mark.parametrize(("second_start_s", "n_intervals"), [(2.3, 1), (2.6, 2)])
def test_only_a_pronounced_dip_splits(second_start_s: float, n_intervals: int) -> None:
    t_s = np.arange(61) / FPS
    first = min_jerk(np.clip((t_s - 1.0) / 2.0, 0.0, 1.0))[:, None] * np.array([0.0, 0.2, 0.0])
    second = min_jerk(np.clip((t_s - second_start_s) / 2.0, 0.0, 1.0))[:, None] * np.array([0.0, 0.2, 0.05])
    demo = with_right_positions(np.array([0.3, -0.4, 0.1]) + first + second)  # dips to ~2/3 or ~1/3
    intervals = motion_intervals(demo, "right")
    assert len(intervals) == n_intervals
    assert abs(intervals[0].start_index - 10) <= 1
    assert abs(intervals[-1].end_index - round((second_start_s + 2.0) * FPS)) <= 1
    dips = [k for k in detect_keyposes(demo, "right") if k.reason == "velocity_minimum"]
    assert len(dips) == n_intervals - 1


def test_small_sensor_noise_keeps_the_segmentation() -> None:
    demo = pouring_demo()
    rng = np.random.default_rng(7)
    pos = {arm: demo.ee_pos_m[arm] + rng.normal(0.0, 2e-4, (demo.n_frames, 3)) for arm in ARMS}  # 0.2 mm
    noisy = Demo(
        demo.task, demo.robot, FPS, demo.t_s, pos, demo.ee_quat_wxyz, demo.gripper_closed, demo.frame0
    )
    assert len(motion_intervals(noisy, "right")) == 4 and len(motion_intervals(noisy, "left")) == 3
    assert [s.skill for s in decompose(make_spec(pouring_skills()), noisy).segments][-1] == "right_place"


def corner_demo() -> Demo:
    """The right arm runs along an L-shaped path with a sharp corner at frame 30."""
    t_s = np.arange(61) / FPS
    arc = 0.4 * min_jerk(np.clip((t_s - 1.0) / 4.0, 0.0, 1.0))  # (T,) arc length, 0.2 m at t=3 s
    right = np.stack([0.3 + np.minimum(arc, 0.2), -0.3 + np.maximum(arc - 0.2, 0.0), 0.2 + 0 * arc], axis=1)
    return with_right_positions(right)


def test_acceleration_discontinuity_splits_a_corner() -> None:
    demo = corner_demo()
    intervals = motion_intervals(demo, "right")
    assert len(intervals) == 2
    assert intervals[0].end_index == intervals[1].start_index == 30
    assert near(detect_keyposes(demo, "right"), "acceleration_discontinuity", 30, tol=0)


def test_gripper_transition_during_motion_splits_it() -> None:
    scripts = pouring_scripts()
    scripts["right"].gripper_s = [2.0]
    intervals = motion_intervals(make_demo(scripts, 12.5), "right")
    assert (intervals[0].start_index, intervals[0].end_index) in [(10, 20), (11, 20), (9, 20)]
    assert intervals[1].start_index == 20


def test_short_jitter_is_ignored() -> None:
    demo = pouring_demo()
    pos = dict(demo.ee_pos_m)
    pos["left"] = pos["left"].copy()
    pos["left"][70, 2] += 0.002  # a 2 mm glitch of one frame while the mug is held still
    jittery = Demo(
        demo.task, demo.robot, FPS, demo.t_s, pos, demo.ee_quat_wxyz, demo.gripper_closed, demo.frame0
    )
    assert len(motion_intervals(jittery, "left")) == 3


def test_unknown_arm() -> None:
    with pytest.raises(KeyError, match="left, right"):
        detect_keyposes(pouring_demo(), "both")


# --------------------------------------------------------------------------- decompose


def test_decompose_maps_skills_to_index_spans() -> None:
    dec = decompose(make_spec(pouring_skills()), pouring_demo())
    assert [s.skill for s in dec.segments] == [s["name"] for s in pouring_skills()]
    expected = {
        "right_reach": (10, 30),
        "left_reach": (15, 35),
        "right_lift": (40, 55),
        "left_lift": (45, 60),
        "pour": (65, 85),
        "left_place": (90, 105),
        "right_place": (95, 110),
    }
    for name, (start, end) in expected.items():
        got = span(dec, name)
        assert abs(got[0] - start) <= 1 and abs(got[1] - end) <= 1, (name, got)
    seg = dec.segments[0]
    assert seg.arms == ("right",) and seg.skill_type is SkillType.STATE_CONDITIONED and seg.object == "bottle"
    assert seg.start_s == pytest.approx(seg.start_index / FPS) and seg.end_s == pytest.approx(
        seg.end_index / FPS
    )
    assert set(dec.keyposes) == {"left", "right"}
    assert dec.warnings == ()


def test_both_arm_skill_with_one_arm_still() -> None:
    dec = decompose(make_spec(pouring_skills()), pouring_demo())
    pour = next(s for s in dec.segments if s.skill == "pour")
    assert pour.arms == ("left", "right")
    assert pour.bound_objects == {"left": "mug", "right": "bottle"}
    assert pour.gripper_events == {}


def test_both_arm_skill_merges_overlapping_motions() -> None:
    skills = pouring_skills()
    skills[2:4] = [skill("lift_both", "both", SI, "bottle")]
    dec = decompose(make_spec(skills), pouring_demo())
    start, end = span(dec, "lift_both")
    assert abs(start - 40) <= 1 and abs(end - 60) <= 1


def test_gripper_events_and_binding() -> None:
    dec = decompose(make_spec(pouring_skills()), pouring_demo())
    by_name = {s.skill: s for s in dec.segments}
    assert by_name["right_reach"].gripper_events == {"right": "close"}  # the close in the pause after it
    assert by_name["right_reach"].bound_objects == {"right": None}
    assert by_name["right_lift"].bound_objects == {"right": "bottle"}
    assert by_name["left_lift"].bound_objects == {"left": "mug"}
    assert by_name["right_place"].gripper_events == {"right": "open"}
    assert by_name["right_place"].bound_objects == {"right": "bottle"}
    assert by_name["left_place"].gripper_events == {"left": "open"}


def test_override_is_respected() -> None:
    skills = pouring_skills()
    skills[0:1] = [
        skill("right_reach_far", "right", SC, "bottle", {"start_s": 1.0, "end_s": 2.2}),
        skill("right_reach_near", "right", SC, "bottle", {"start_s": 2.2, "end_s": 3.04}),
    ]
    dec = decompose(make_spec(skills), pouring_demo())
    assert span(dec, "right_reach_far") == (10, 22)
    assert span(dec, "right_reach_near") == (22, 30)
    assert abs(span(dec, "right_lift")[0] - 40) <= 1
    assert next(s for s in dec.segments if s.skill == "right_reach_near").gripper_events == {"right": "close"}


def test_override_outside_the_demo() -> None:
    skills = pouring_skills()
    skills[-1] = skill("right_place", "right", SC, "bottle", {"start_s": 9.5, "end_s": 20.0})
    with pytest.raises(DecompositionError, match="outside the demo"):
        decompose(make_spec(skills), pouring_demo())


def test_override_before_previous_skill_ends() -> None:
    skills = pouring_skills()
    skills[2] = skill("right_lift", "right", SI, "bottle", {"start_s": 2.0, "end_s": 5.5})
    with pytest.raises(DecompositionError, match="before the previous skill"):
        decompose(make_spec(skills), pouring_demo())


def test_missing_skill_raises_listing_declared_skills() -> None:
    skills = [s for s in pouring_skills() if s["name"] != "left_place"]
    with pytest.raises(DecompositionError) as info:
        decompose(make_spec(skills), pouring_demo())
    err = info.value
    assert err.arm == "left" and err.detected == 3
    assert err.declared == ("left_reach", "left_lift", "pour")
    assert "match no skill" in str(err) and "left 9.0-10.5 s" in str(err)
    assert "left_reach, left_lift, pour" in str(err)


def test_extra_skill_raises() -> None:
    skills = [*pouring_skills(), skill("right_retreat", "right", SC, "bottle")]
    with pytest.raises(DecompositionError) as info:
        decompose(make_spec(skills), pouring_demo())
    assert info.value.arm == "right" and info.value.detected == 4
    assert "right_retreat" in str(info.value) and "no motion interval" in str(info.value)


def test_state_invariant_before_grasp_warns() -> None:
    skills = pouring_skills()
    skills[0] = skill("right_reach", "right", SI, "bottle")
    warnings = decompose(make_spec(skills), pouring_demo()).warnings
    assert len(warnings) == 1
    assert (
        "right_reach" in warnings[0] and "state_invariant" in warnings[0] and "holds nothing" in warnings[0]
    )


def withdrawal_demo(regrasp: bool = False) -> Demo:
    """The pouring demo with one more right-arm move: away after it opens on the bottle.

    ``regrasp``: the right gripper closes again after that move (the move is then an approach).
    """
    scripts = pouring_scripts()
    scripts["right"].moves.append(Move(12.0, 13.5, (0.3, -0.3, 0.3)))
    scripts["right"].gripper_s += [14.0] if regrasp else []
    return make_demo(scripts, duration_s=14.5)


@pytest.mark.parametrize("reference", ["bottle", "mug"])
def test_state_invariant_withdrawal_after_a_release_does_not_warn(reference: str) -> None:
    skills = [*pouring_skills(), skill("right_withdraw", "right", SI, reference)]
    assert decompose(make_spec(skills), withdrawal_demo()).warnings == ()


def test_state_invariant_move_after_a_release_that_ends_in_a_grasp_warns() -> None:
    skills = [*pouring_skills(), skill("right_withdraw", "right", SI, "mug")]
    warnings = decompose(make_spec(skills), withdrawal_demo(regrasp=True)).warnings
    assert len(warnings) == 1
    assert "right_withdraw" in warnings[0] and "holds nothing" in warnings[0]


def test_state_conditioned_on_another_object_warns() -> None:
    skills = pouring_skills()
    skills[2] = skill("right_lift", "right", SC, "mug")
    warnings = decompose(make_spec(skills), pouring_demo()).warnings
    assert len(warnings) == 1
    assert "right_lift" in warnings[0] and "'bottle'" in warnings[0] and "'mug'" in warnings[0]


def test_task_mismatch_warns() -> None:
    spec = make_spec(pouring_skills()).model_copy(update={"task": "stacking"})
    assert any("stacking" in w for w in decompose(spec, pouring_demo()).warnings)


def test_intervals_are_frozen_values() -> None:
    assert MotionInterval("left", 1, 5) == MotionInterval("left", 1, 5)
