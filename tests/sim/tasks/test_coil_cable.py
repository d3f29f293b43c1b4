"""Coil the cable (P2, a MuJoCo 1-D flex): scene, start states, predicate, teacher, an episode."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.demo_recorder import record_judged_demo
from vlbc.runtime.sim.mjcf import build_mjcf
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.cables import CABLES
from vlbc.runtime.sim.tasks.coil_cable import (
    MIN_WINDING_DEG,
    CoilCableTask,
    CoilState,
    judge_coil,
    start_state,
)

SPECS = Path(__file__).resolve().parents[3] / "specs"
P2 = load_robot("p2")
RADIUS_M = CABLES.demo.radius_m


def _arc(sweep_deg: float, radius_m: float, n: int = 22) -> np.ndarray:
    """Vertices (n, 3) along an arc of ``sweep_deg`` about the origin (lying on the table)."""
    a = np.deg2rad(np.linspace(0.0, sweep_deg, n))
    return np.column_stack([radius_m * np.cos(a), radius_m * np.sin(a), np.full(n, RADIUS_M)])


def test_the_cable_is_a_flex_whose_only_equality_keeps_its_own_edges() -> None:
    task = CoilCableTask()
    scene = task.build_scene(task.demo_placement())
    xml = build_mjcf(P2, scene)
    sim = Simulation(P2, scene)
    try:
        assert sim.model.nflex == 1 and int(sim.model.flex_dim[0]) == 1
        assert sim.model.nflexvert == CABLES.demo.count
        # the flex's edge constraint (between its own vertices); nothing ties it to a finger
        assert [int(t) for t in sim.model.eq_type] == [int(mujoco.mjtEq.mjEQ_FLEX)]
    finally:
        sim.close()
    assert "<weld" not in xml and "<connect" not in xml


def test_a_coil_is_coiled_and_a_straight_or_half_bent_cable_or_a_held_coil_is_not() -> None:
    shape = CABLES.demo
    coil = _arc(340.0, 0.05)
    outcome = judge_coil(CoilState(coil, ()), shape)
    assert outcome.success, outcome.reason
    assert abs(outcome.metrics["winding_deg"] - 340.0) < 1.0
    assert outcome.metrics["coil_radius_m"] < 0.051
    straight = np.column_stack([np.zeros(22), np.linspace(-0.21, 0.21, 22), np.full(22, RADIUS_M)])
    half_bent = _arc(180.0, 0.42 / np.pi)
    for vertices in (straight, half_bent, _arc(280.0, 0.05)):
        result = judge_coil(CoilState(vertices, ()), shape)
        assert not result.success and result.metrics["winding_deg"] < MIN_WINDING_DEG, result.reason
    assert not judge_coil(CoilState(_arc(340.0, 0.14), ()), shape).success  # too wide a loop
    assert not judge_coil(CoilState(coil, ("right",)), shape).success  # still held
    lifted = coil.copy()
    lifted[-1, 2] = 0.08
    assert not judge_coil(CoilState(lifted, ()), shape).success  # an end held up


def test_a_straight_cable_on_the_table_is_not_coiled() -> None:
    task = CoilCableTask()
    placement = task.demo_placement()
    sim = Simulation(P2, task.build_scene(placement))
    try:
        sim.step(0.3)
        outcome = task.evaluate(sim, placement)
    finally:
        sim.close()
    assert not outcome.success
    assert outcome.metrics["coil_radius_m"] > 0.15


def test_trials_start_from_their_own_bend_and_the_demo_from_a_straight_cable() -> None:
    task = CoilCableTask()
    demo = task.demo_placement()["cable"]
    assert start_state(demo.xy_m, demo.yaw_rad) is None
    bends = []
    for seed in (100, 101, 102):
        at = task.sample_placement(np.random.default_rng(seed), "id")["cable"]
        bends.append(start_state(at.xy_m, at.yaw_rad))
        assert start_state(at.xy_m, at.yaw_rad) == bends[-1]  # reproducible
    assert len({b.curvature_rad_m for b in bends if b is not None}) == 3


def test_ood_cables_are_longer_shorter_thicker_and_thinner() -> None:
    demo = CABLES.demo
    assert CABLES["long"].length_m > demo.length_m > CABLES["short"].length_m
    assert CABLES["thick"].radius_m > demo.radius_m > CABLES["thin"].radius_m
    assert {n.dimension for n in CABLES.novel.values()} == {"length_m", "radius_m"}


def test_the_teacher_coils_the_cable_by_friction() -> None:
    task = CoilCableTask()
    judged = record_judged_demo(task, P2, task.demo_script)
    assert judged.outcome.success, judged.outcome.reason


def test_one_realistic_episode_coils_the_cable() -> None:
    """Seed 100 (about 25 s wall on one core)."""
    tree = compile_spec(load_spec(SPECS / "coil_cable.yaml"))
    result = run_episode(tree, EpisodeConfig(seed=100))
    assert result.success, result.reason


def test_the_cable_may_be_disturbed_as_the_right_arm_approaches() -> None:
    (spec,) = CoilCableTask().interference
    assert (spec.body, spec.arm) == ("cable", "right")
