"""The reorient+unscrew task: the lying scene, the reused skills, the compiled tree and one real episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.demo import load_demo
from vlbc.compiler.geometry import wrap_angle_rad
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import CAMERA, EpisodeConfig, run_episode
from vlbc.runtime.perception.anchors import compute_anchor
from vlbc.runtime.robot.io import RobotIO
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.threaded import UNSCREW_XY
from vlbc.runtime.sim.robot import MujocoRobot
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.sim.tasks.reorient_unscrew import BOTTLES, LYING_XY, ReorientUnscrewTask, upright_tilt_deg
from vlbc.runtime.tree.context import demo_anchors

SPECS = Path(__file__).resolve().parents[3] / "specs"
SPEC = SPECS / "reorient_unscrew.yaml"


def _unscrew_cap_skills() -> list[tuple[str, str, tuple[str, ...]]]:
    """unscrew's right-arm skills (the cap's), as compiled from its own demo."""
    tree = compile_spec(load_spec(SPECS / "unscrew.yaml"))
    return [(s.name, s.type, s.arms) for s in tree.skills if s.arms == ("right",)]


def test_scene_builds_with_the_bottle_lying_on_its_side() -> None:
    task = make_task("reorient+unscrew")
    assert isinstance(task, ReorientUnscrewTask)
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(0.5)
    with sim.privileged("evaluator"):
        T = sim.object_pose("bottle")
    assert abs(upright_tilt_deg(T) - 90.0) < 3.0  # axis horizontal, at rest
    assert T[1, 2] < -0.99  # the cap end points towards the right arm (-y)


def test_untouched_scene_is_judged_a_failure() -> None:
    task = ReorientUnscrewTask()
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(0.5)
    outcome = task.evaluate(sim, task.demo_placement())
    assert outcome.success is False
    assert all(type(v) is float for v in outcome.metrics.values())


def test_ood_placements_draw_novel_bottles() -> None:
    task = make_task("reorient+unscrew")
    rng = np.random.default_rng(0)
    variants = {task.sample_placement(rng, "ood")["bottle"].variant for _ in range(20)}
    assert "demo" not in variants and len(variants) >= 3


def test_alg1_finds_the_cap_end_of_every_lying_bottle() -> None:
    """The front (narrower end) is the cap for every bottle at the corners of the yaw range."""
    task = ReorientUnscrewTask()
    robot = load_robot("p1")
    for variant in BOTTLES:
        for dyaw_deg, dxy in ((-30.0, (0.08, -0.08)), (30.0, (-0.08, 0.08))):
            yaw = -np.pi / 2 + np.deg2rad(dyaw_deg)
            xy = (LYING_XY[0] + dxy[0], LYING_XY[1] + dxy[1])
            placement = {"bottle": ObjectPlacement(xy, yaw, variant)}
            sim = Simulation(robot, task.build_scene(placement))
            sim.step(0.3)
            io = RobotIO(
                MujocoRobot(sim), SimGrounder(sim, task.labels, CAMERA, 0, np.random.default_rng(0)), CAMERA
            )
            obs = io.observe()
            anchor = compute_anchor(io.ground("the capped bottle", obs), obs, "centroid", True)
            assert anchor.yaw_rad is not None
            assert abs(wrap_angle_rad(anchor.yaw_rad - yaw)) < np.deg2rad(15.0), (variant, dyaw_deg)


def test_spec_reuses_unscrews_bottle_and_skills() -> None:
    spec = load_spec(SPEC).spec
    unscrew = load_spec(SPECS / "unscrew.yaml").spec
    by_name = {s.name: s for s in spec.skills}
    for s in unscrew.skills:  # every unscrew skill is reused with its arm, type and reference object
        assert by_name[s.name].arm == s.arm and by_name[s.name].object == s.object
        assert by_name[s.name].type == s.type
    assert spec.objects[0].prompt == unscrew.objects[0].prompt
    assert spec.objects[0].orientation  # the lying bottle's axis by Alg. 1
    assert "reorient_bottle" in by_name


def test_demo_compiles_to_the_expected_skills() -> None:
    tree = compile_spec(load_spec(SPEC))
    got = [(s.name, s.type, s.arms) for s in tree.skills]
    assert got == [
        ("approach_bottle", "SC", ("left",)),
        ("grasp_bottle", "SC", ("left",)),
        ("lift_bottle", "SC", ("left",)),
        ("reorient_bottle", "SI", ("left",)),
        ("present_bottle", "SI", ("left", "right")),
        *_unscrew_cap_skills(),
    ]
    by_name = {s.name: s for s in tree.skills}
    assert by_name["grasp_bottle"].gripper_events == {"left": "close"}
    assert by_name["grasp_cap"].gripper_events == {"right": "close"}
    assert by_name["lift_bottle"].holds_object and by_name["approach_bottle"].pregrasp
    assert {s.object for s in tree.skills if s.arms == ("right",)} == {"bottle_cap"}
    assert {o.name: o.part_of for o in tree.objects} == {"bottle": None, "bottle_cap": "bottle"}


def test_cap_demo_anchor_is_carried_with_the_bottle_stood_up() -> None:
    """The cap is part_of the bottle: its demo anchor at approach_cap is where the standing cap was."""
    tree = compile_spec(load_spec(SPEC))
    demo = load_demo(Path(tree.demo_path))
    anchors = demo_anchors(tree, demo)
    cap = anchors["approach_cap"].position_m
    bottle = anchors["present_bottle"].position_m
    assert cap[2] > 0.1  # well above the lying cap (its centre ~3 cm above the table)
    assert np.hypot(*(cap[:2] - np.asarray(UNSCREW_XY))) < 0.02  # above the unscrew spot
    assert cap[2] > bottle[2]


def test_ood_episode_on_a_short_bottle_stands_it_up_and_unscrews_the_cap() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(
        tree, EpisodeConfig(perception="oracle", seed=101, setting="ood")
    )  # seed 101: the short bottle
    assert result.success, result.reason


@pytest.mark.xfail(
    strict=True,
    reason="the tall bottle (seed 106): reorient_bottle's demo replay needs a wrist_3 flip of 3.14 rad",
)
def test_ood_episode_on_a_tall_bottle_stands_it_up_and_unscrews_the_cap() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(
        tree, EpisodeConfig(perception="oracle", seed=106, setting="ood")
    )  # seed 106: the tall bottle
    assert result.success, result.reason


def test_replay_on_a_new_placement_fails() -> None:
    tree = compile_spec(load_spec(SPEC))
    assert not run_episode(
        tree, EpisodeConfig(perception="oracle", seed=100, setting="id", method="replay")
    ).success


def test_one_id_episode_stands_the_bottle_up_and_unscrews_the_cap() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(tree, EpisodeConfig(perception="oracle", seed=100, setting="id"))
    assert result.success, result.reason
