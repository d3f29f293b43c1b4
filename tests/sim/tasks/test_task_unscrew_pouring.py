"""The unscrew+pouring task: scene, reused skills, the compiled demo and one real episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import matrix_to_quat, rot_y, rot_z
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.threaded import (
    THREAD_END_RAD,
    WATER_BOTTLES,
    cap_turn_rad,
    neck_bore_m,
    thread_engaged,
)
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.sim.tasks.unscrew_pouring import (
    MIN_MUG_GAP_X_M,
    MUG_XY,
    MUG_YAW_RAD,
    PARTICLE_RADIUS_M,
    POUR_ANGLE_RAD,
    UnscrewPouringTask,
)

SPECS = Path(__file__).resolve().parents[3] / "specs"
SPEC = SPECS / "unscrew_pouring.yaml"


@pytest.fixture(scope="module")
def settled() -> tuple[UnscrewPouringTask, Simulation]:
    task = UnscrewPouringTask()
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    for _ in range(25):
        task.physics_hook(sim)
        sim.step(0.02)
    return task, sim


def test_particles_start_inside_the_capped_bottle(settled: tuple[UnscrewPouringTask, Simulation]) -> None:
    task, sim = settled
    shape = WATER_BOTTLES["demo"]
    with sim.privileged("evaluator"):
        T = sim.object_pose("bottle")
        points = sim.body_positions(task.particle_names)
    local = (T[:3, :3].T @ (points - T[:3, 3]).T).T
    assert np.all(np.linalg.norm(local[:, :2], axis=1) < shape.radius_m)
    assert np.all((local[:, 2] > 0.0) & (local[:, 2] < shape.cap_bottom_m))
    assert abs(cap_turn_rad(sim)) < 0.05 and thread_engaged(sim)  # screwed home
    assert 2 * neck_bore_m(shape) > 2 * PARTICLE_RADIUS_M  # the open neck lets the water out


def test_untouched_scene_is_judged_a_failure(settled: tuple[UnscrewPouringTask, Simulation]) -> None:
    task, sim = settled
    outcome = task.evaluate(sim, task.demo_placement())
    assert outcome.success is False
    assert isinstance(outcome.metrics["fraction_in_mug"], float)


def test_spec_reuses_the_unscrew_skills_and_the_pouring_mug() -> None:
    raw = yaml.safe_load(SPEC.read_text())
    assert raw["include"] == {"unscrew": "unscrew.yaml", "pouring": "pouring.yaml"}
    used = [s["use"] for s in raw["skills"] if "use" in s]
    unscrew = load_spec(SPECS / "unscrew.yaml").spec
    assert used == [f"unscrew.{s.name}" for s in unscrew.skills]
    assert [o["use"] for o in raw["objects"]] == ["unscrew.bottle", "unscrew.bottle_cap", "pouring.mug"]
    spec = load_spec(SPEC).spec
    for mine, theirs in zip(spec.skills, unscrew.skills, strict=False):
        assert (mine.name, mine.arm, mine.type, mine.object) == (
            theirs.name,
            theirs.arm,
            theirs.type,
            theirs.object,
        )


def test_demo_compiles_to_the_expected_skills() -> None:
    tree = compile_spec(load_spec(SPEC))
    got = [(s.name, s.type, s.arms) for s in tree.skills]
    assert got == [
        ("approach_bottle", "SC", ("left",)),
        ("grasp_bottle", "SC", ("left",)),
        ("lift_bottle", "SC", ("left",)),
        ("present_bottle", "SI", ("left", "right")),
        *[(s.name, s.type, s.arms) for s in compile_spec(load_spec(SPECS / "unscrew.yaml")).skills[4:]],
        ("drop_cap", "SI", ("left", "right")),
        ("carry_bottle", "SC", ("left",)),
        ("pour_water", "SC", ("left",)),
    ]
    by_name = {s.name: s for s in tree.skills}
    assert by_name["grasp_bottle"].gripper_events == {"left": "close"}
    assert by_name["grasp_cap"].gripper_events == {"right": "close"}
    assert by_name["drop_cap"].gripper_events == {"right": "open"}


def test_ood_placements_use_novel_bottles_and_mugs() -> None:
    task = make_task("unscrew+pouring")
    rng = np.random.default_rng(0)
    placements = [task.sample_placement(rng, "ood") for _ in range(30)]
    for name in ("bottle", "mug"):
        variants = {p[name].variant for p in placements}
        assert "demo" not in variants and len(variants) >= 3


def test_one_id_episode_unscrews_and_pours() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(tree, EpisodeConfig(perception="oracle", seed=100, setting="id"))
    assert result.success, result.reason


def test_ood_episode_on_a_short_bottle_unscrews_and_pours() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(
        tree, EpisodeConfig(perception="oracle", seed=102, setting="ood")
    )  # seed 102: the short bottle
    assert result.success, result.reason


@pytest.mark.xfail(
    strict=True,
    reason="tall bottle (seed 104): the cap seen among the open fingers is grounded far off (release_cap_2)",
)
def test_ood_episode_on_a_tall_bottle_unscrews_and_pours() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(
        tree, EpisodeConfig(perception="oracle", seed=104, setting="ood")
    )  # seed 104: the tall bottle
    assert result.success, result.reason


def test_replay_on_a_new_placement_fails() -> None:
    tree = compile_spec(load_spec(SPEC))
    assert not run_episode(
        tree, EpisodeConfig(perception="oracle", seed=100, setting="id", method="replay")
    ).success


def test_mug_stands_on_the_camera_side_clear_of_the_left_hand() -> None:
    task = UnscrewPouringTask()
    rng = np.random.default_rng(1)
    for setting in ("id", "ood"):
        for _ in range(20):
            p = task.sample_placement(rng, setting)
            assert p["mug"].xy_m[0] - p["bottle"].xy_m[0] >= MIN_MUG_GAP_X_M


@pytest.mark.parametrize("variant", ["fat", "square"])
def test_tilted_open_bottle_drains_through_its_shoulder(variant: str) -> None:
    """The widest bottles, uncapped and held at the pour angle, empty within the pour's ~3 s."""
    task = UnscrewPouringTask()
    placement = {
        "bottle": ObjectPlacement((0.06, -0.2), 0.3, variant),
        "mug": ObjectPlacement(MUG_XY, MUG_YAW_RAD),
    }
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    m, d = sim.model, sim.data
    d.qpos[m.joint("bottle/cap_hinge").qposadr[0]] = THREAD_END_RAD  # a full turn: the thread lets go
    task.physics_hook(sim)
    assert not thread_engaged(sim)
    cap_adr = m.joint("bottle_cap/free").qposadr[0]
    d.qpos[cap_adr : cap_adr + 3] = (0.3, -0.2, 0.03)  # the cap set aside on the table
    q_adr, v_adr = m.joint("bottle/free").qposadr[0], m.joint("bottle/free").dofadr[0]
    lift = np.array([0.0, 0.0, 0.3])
    with sim.privileged("interference"):
        sim.move_bodies(task.particle_names, lift)
    for k in range(175):  # tilt over 1 s, then hold 2.5 s; the bottle is placed kinematically
        R = rot_y(POUR_ANGLE_RAD * min(1.0, k / 50)) @ rot_z(0.3)
        d.qpos[q_adr : q_adr + 3] = np.array([0.06, -0.2, 0.0005]) + lift
        d.qpos[q_adr + 3 : q_adr + 7] = matrix_to_quat(R)
        d.qvel[v_adr : v_adr + 6] = 0.0
        task.physics_hook(sim)
        sim.step(0.02)
    with sim.privileged("evaluator"):
        T = sim.object_pose("bottle")
        points = sim.body_positions(task.particle_names)
    local = (T[:3, :3].T @ (points - T[:3, 3]).T).T
    shape = WATER_BOTTLES[variant]
    left = (np.linalg.norm(local[:, :2], axis=1) < 1.5 * shape.radius_m) & (local[:, 2] < shape.cap_bottom_m)
    assert int(left.sum()) <= 4, f"{int(left.sum())} particles stayed in the {variant} bottle"
