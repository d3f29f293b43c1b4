"""The unscrew task: thread physics, the compiled skills and one real episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.threaded import (
    CAP_CLEAR_ABOVE_M,
    CAP_MASS_KG,
    SCREW_BOTTLES,
    THREAD_END_RAD,
    THREAD_PITCH_M_PER_RAD,
    cap_name,
    cap_turn_rad,
    read_cap,
    thread_engaged,
)
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.sim.tasks.unscrew import UnscrewTask

SPEC = Path(__file__).resolve().parents[3] / "specs" / "unscrew.yaml"
CAP_SKILLS = [
    ("approach_cap", "SC", ("right",)),
    ("grasp_cap", "SC", ("right",)),
    *[
        (f"{name}{k}", "SC", ("right",))
        for k in ("", "_2", "_3")
        for name in ("twist_cap", "release_cap", "regrasp_cap")
    ],
    ("twist_cap_4", "SC", ("right",)),
    ("lift_cap", "SC", ("right",)),
]
"""unscrew's cap skills: four twists, a release and a regrasp between each two, the lift."""


@pytest.fixture()
def sim() -> Simulation:
    task = UnscrewTask()
    s = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    s.step(0.3)
    return s


def _push_cap(sim: Simulation, seconds: float, lift_n: float = 0.0, torque_nm: float = 0.0) -> None:
    """Apply a lift force and a twisting torque (about world z) to the cap, with the task's physics hook."""
    task, cap = UnscrewTask(), sim.model.body(cap_name("bottle")).id
    for _ in range(round(seconds / 0.02)):
        task.physics_hook(sim)
        sim.data.xfrc_applied[cap] = 0.0
        sim.data.xfrc_applied[cap, 2] = lift_n
        sim.data.xfrc_applied[cap, 5] = torque_nm
        sim.step(0.02)
    sim.data.xfrc_applied[cap] = 0.0


def _turn_until_released(sim: Simulation, torque_nm: float = 0.12, max_s: float = 6.0) -> None:
    """Twist the cap (0.1 s at a time) until the thread lets it go, or max_s."""
    for _ in range(round(max_s / 0.1)):
        if not thread_engaged(sim):
            return
        _push_cap(sim, 0.1, torque_nm=torque_nm)


def _slide_m(sim: Simulation) -> float:
    return float(sim.data.qpos[sim.model.joint("bottle/cap_slide").qposadr[0]])


def test_engaged_thread_couples_turn_and_lift_and_carries_the_cap(sim: Simulation) -> None:
    shape = SCREW_BOTTLES.demo
    before = read_cap(sim, shape)
    _push_cap(sim, 0.6, torque_nm=0.1)
    turn, cap = cap_turn_rad(sim), read_cap(sim, shape)
    assert 0.2 < turn < THREAD_END_RAD and cap.engaged
    assert _slide_m(sim) == pytest.approx(THREAD_PITCH_M_PER_RAD * turn, abs=5e-4)
    assert cap.above_neck_m - before.above_neck_m == pytest.approx(
        _slide_m(sim), abs=1e-3
    )  # the cap rides the nut


def test_cap_cannot_be_pulled_off_before_it_is_turned(sim: Simulation) -> None:
    _push_cap(sim, 1.0, lift_n=2.5)  # less than the bottle's weight, so the bottle stays down
    assert cap_turn_rad(sim) < 0.05
    assert _slide_m(sim) < 0.002 and thread_engaged(sim)


def test_thread_lets_the_cap_go_after_a_full_turn_and_it_rests_on_the_neck(sim: Simulation) -> None:
    _turn_until_released(sim)
    assert cap_turn_rad(sim) >= THREAD_END_RAD and not thread_engaged(sim)
    _push_cap(sim, 0.5)
    outcome = UnscrewTask().evaluate(sim, UnscrewTask().demo_placement())
    assert not outcome.success  # let go, but nothing carried it off
    assert read_cap(sim, SCREW_BOTTLES.demo).touches_bottle


def test_freed_cap_lifted_clear_of_the_neck_is_judged_off(sim: Simulation) -> None:
    _turn_until_released(sim)
    _push_cap(sim, 0.6, lift_n=1.1 * 9.81 * CAP_MASS_KG + 0.2)  # a little more than its weight
    outcome = UnscrewTask().evaluate(sim, UnscrewTask().demo_placement())
    assert outcome.success, outcome.reason
    assert outcome.metrics["cap_above_neck_m"] >= CAP_CLEAR_ABOVE_M


def test_untouched_bottle_is_judged_a_failure(sim: Simulation) -> None:
    outcome = UnscrewTask().evaluate(sim, UnscrewTask().demo_placement())
    assert not outcome.success


def test_ood_bottles_differ_from_the_demo_by_a_quarter_or_in_shape() -> None:
    demo = SCREW_BOTTLES["demo"]
    novel = [s for k, s in SCREW_BOTTLES.items() if k != "demo"]
    assert len(novel) >= 3
    for s in novel:
        ratios = [s.height_m / demo.height_m, s.cap_radius_m / demo.cap_radius_m, s.radius_m / demo.radius_m]
        assert s.sides != demo.sides or max(abs(r - 1.0) for r in ratios) >= 0.25


def test_registry_builds_the_task_and_ood_placements_use_novel_bottles() -> None:
    task = make_task("unscrew")
    rng = np.random.default_rng(0)
    variants = {task.sample_placement(rng, "ood")["bottle"].variant for _ in range(20)}
    assert "demo" not in variants and len(variants) >= 3


def test_demo_compiles_to_the_expected_skills() -> None:
    tree = compile_spec(load_spec(SPEC))
    got = [(s.name, s.type, s.arms) for s in tree.skills]
    assert got == [
        ("approach_bottle", "SC", ("left",)),
        ("grasp_bottle", "SC", ("left",)),
        ("lift_bottle", "SC", ("left",)),
        ("present_bottle", "SI", ("left", "right")),
        *CAP_SKILLS,
    ]
    by_name = {s.name: s for s in tree.skills}
    assert by_name["grasp_bottle"].gripper_events == {"left": "close"}
    assert by_name["grasp_cap"].gripper_events == {"right": "close"}
    assert by_name["twist_cap"].holds_object and by_name["lift_cap"].holds_object
    assert by_name["approach_cap"].pregrasp
    for k in ("", "_2", "_3"):  # a regrasp: open after the twist, rise off the cap, come down, close
        assert by_name[f"twist_cap{k}"].gripper_events == {"right": "open"}
        assert not by_name[f"release_cap{k}"].gripper_events
        assert by_name[f"regrasp_cap{k}"].gripper_events == {"right": "close"}
    assert tree.objects[1].part_of == "bottle"


def test_ood_episodes_on_a_short_and_a_tall_bottle_unscrew_the_cap() -> None:
    tree = compile_spec(load_spec(SPEC))
    for seed in (101, 106):  # seed 101: the short bottle; 106: the tall one
        result = run_episode(tree, EpisodeConfig(perception="oracle", seed=seed, setting="ood"))
        assert result.success, (seed, result.reason)


def test_replay_on_a_new_placement_fails() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(tree, EpisodeConfig(perception="oracle", seed=100, setting="id", method="replay"))
    assert not result.success


def test_one_id_episode_unscrews_the_cap() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(tree, EpisodeConfig(perception="oracle", seed=100, setting="id"))
    assert result.success, result.reason
