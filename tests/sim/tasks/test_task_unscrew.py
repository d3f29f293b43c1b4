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
from vlbc.runtime.sim.props.threaded import SCREW_BOTTLES, THREAD_END_RAD, THREAD_PITCH_M_PER_RAD, cap_state
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.sim.tasks.unscrew import SUCCESS_LIFT_M, UnscrewTask

SPEC = Path(__file__).resolve().parents[3] / "specs" / "unscrew.yaml"


@pytest.fixture()
def sim() -> Simulation:
    task = UnscrewTask()
    s = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    s.step(0.3)
    return s


def _push_cap(sim: Simulation, seconds: float, lift_n: float = 0.0, torque_nm: float = 0.0) -> None:
    """Apply a lift force and a twisting torque (about world z) to the cap, with the task's physics hook."""
    task, cap = UnscrewTask(), sim.model.body("bottle/cap").id
    for _ in range(round(seconds / 0.02)):
        task.physics_hook(sim)
        sim.data.xfrc_applied[cap] = 0.0
        sim.data.xfrc_applied[cap, 2] = lift_n
        sim.data.xfrc_applied[cap, 5] = torque_nm
        sim.step(0.02)
    sim.data.xfrc_applied[cap] = 0.0


def test_engaged_thread_couples_turn_and_lift(sim: Simulation) -> None:
    _push_cap(sim, 0.6, torque_nm=0.1)
    hinge, slide = cap_state(sim)
    assert 0.2 < hinge < THREAD_END_RAD
    assert slide == pytest.approx(THREAD_PITCH_M_PER_RAD * hinge, abs=5e-4)


def test_cap_cannot_be_pulled_off_before_it_is_turned(sim: Simulation) -> None:
    _push_cap(sim, 1.0, lift_n=2.5)  # less than the bottle's weight, so the bottle stays down
    hinge, slide = cap_state(sim)
    assert hinge < 0.05
    assert slide < 0.002


def test_cap_lifts_off_once_turned_past_the_thread_end(sim: Simulation) -> None:
    _push_cap(sim, 2.0, torque_nm=0.12)
    assert cap_state(sim)[0] > THREAD_END_RAD
    _push_cap(sim, 1.0, lift_n=1.0)
    assert cap_state(sim)[1] > SUCCESS_LIFT_M
    outcome = UnscrewTask().evaluate(sim, UnscrewTask().demo_placement())
    assert outcome.success, outcome.reason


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
        ("approach_cap", "SC", ("right",)),
        ("grasp_cap", "SC", ("right",)),
        ("twist_cap", "SC", ("right",)),
        ("lift_cap", "SC", ("right",)),
    ]
    by_name = {s.name: s for s in tree.skills}
    assert by_name["grasp_bottle"].gripper_events == {"left": "close"}
    assert by_name["grasp_cap"].gripper_events == {"right": "close"}
    assert by_name["twist_cap"].holds_object and by_name["lift_cap"].holds_object
    assert by_name["approach_cap"].pregrasp


def test_one_id_episode_unscrews_the_cap() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(tree, EpisodeConfig(seed=100, setting="id"))
    assert result.success, result.reason
