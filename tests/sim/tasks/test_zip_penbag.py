"""Zip the pen bag (P2, articulated): scene, parts' segments and yaw, predicate, teacher, an episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.demo import load_demo
from vlbc.compiler.geometry import make_transform, rot_z
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.demo_recorder import record_judged_demo
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.mjcf import build_mjcf
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import penbags
from vlbc.runtime.sim.props.penbags import PEN_BAGS
from vlbc.runtime.sim.tasks.zip_penbag import (
    BAG,
    MIN_TRAVEL_FRACTION,
    ZipPenBagTask,
    ZipState,
    judge_zip,
    slider_travel_m,
)
from vlbc.runtime.tree.context import demo_anchors

SPECS = Path(__file__).resolve().parents[3] / "specs"
P2 = load_robot("p2")
SHAPE = PEN_BAGS.demo


def test_the_slider_rides_a_slide_joint_over_the_track_and_the_scene_has_no_equality() -> None:
    task = ZipPenBagTask()
    scene = task.build_scene(task.demo_placement())
    xml = build_mjcf(P2, scene)
    sim = Simulation(P2, scene)
    try:
        joint = sim.model.joint(penbags.zipper_joint(BAG.name))
        assert joint.type[0] == 2  # mjJNT_SLIDE
        np.testing.assert_allclose(joint.range, [0.0, SHAPE.track_m])
        assert sim.model.neq == 0  # nothing ties a finger to the slider
        for part in (penbags.pull_name(BAG.name), penbags.end_name(BAG.name)):
            assert sim.model.body(part).rootid[0] == sim.model.body(BAG.name).id  # parts of the bag
    finally:
        sim.close()
    assert "<weld" not in xml and "<connect" not in xml


def test_an_untouched_bag_stays_open() -> None:
    task = ZipPenBagTask()
    placement = task.demo_placement()
    sim = Simulation(P2, task.build_scene(placement))
    try:
        sim.step(1.0)
        outcome = task.evaluate(sim, placement)
    finally:
        sim.close()
    assert not outcome.success
    assert abs(outcome.metrics["travel_m"]) < 0.002  # the joint's friction holds the slider


@pytest.mark.parametrize(
    ("fraction", "touching", "zipped"),
    [
        (1.0, (), True),
        (MIN_TRAVEL_FRACTION + 0.01, (), True),
        (MIN_TRAVEL_FRACTION - 0.01, (), False),
        (1.0, ("right",), False),
    ],
)
def test_the_predicate_needs_90_percent_of_the_track_and_both_grippers_released(
    fraction: float, touching: tuple[str, ...], zipped: bool
) -> None:
    outcome = judge_zip(ZipState(fraction * SHAPE.track_m, touching), SHAPE)
    assert outcome.success is zipped, outcome.reason
    assert outcome.metrics["travel_fraction"] == pytest.approx(fraction)


def test_the_travel_is_measured_along_the_track_in_the_bags_frame() -> None:
    T_bag = make_transform(np.array([0.03, 0.01, 0.0]), rot_z(-1.2))
    along = 0.1
    T_pull = T_bag @ make_transform(np.array([SHAPE.track_start_x_m + along, 0.0, SHAPE.height_m]), np.eye(3))
    assert slider_travel_m(T_bag, T_pull, SHAPE) == pytest.approx(along)


def test_ood_bags_differ_in_their_track_length() -> None:
    tracks = {name: PEN_BAGS[name].track_m for name in PEN_BAGS}
    assert tracks["short"] < tracks["demo"] < tracks["wide"] < tracks["long"]
    assert tracks["demo"] == pytest.approx(0.155)


def test_the_grounder_segments_the_pull_and_the_end_loop_apart_from_the_bag() -> None:
    task = ZipPenBagTask()
    sim = Simulation(P2, task.build_scene(task.demo_placement()))
    try:
        sim.step(0.2)
        grounder = SimGrounder(sim, task.labels, "scene")
        obs = sim.observe("scene")
        masks = {p: grounder.ground(p, obs) for p in ("the pen bag", "the zipper pull", "the end loop")}
    finally:
        sim.close()
    assert all(m.sum() >= 60 for m in masks.values())
    bag, pull, end = masks.values()
    assert not (bag & pull).any() and not (bag & end).any()


def test_the_parts_take_the_bags_yaw_and_a_turned_bag_turns_them() -> None:
    spec = load_spec(SPECS / "zip_penbag.yaml")
    tree = compile_spec(spec)
    anchors = demo_anchors(tree, load_demo(SPECS / "zip_penbag_demo.npz"))
    bag, pull, end = (anchors[s] for s in ("approach_bag", "approach_pull", "zip"))
    assert bag.yaw_rad is not None and not bag.front_decided  # the box's two ends look alike
    assert pull.yaw_rad == bag.yaw_rad and end.yaw_rad == bag.yaw_rad
    assert np.sin(2 * (bag.yaw_rad - BAG.demo.yaw_rad)) == pytest.approx(0.0, abs=0.05)  # its track's line


def test_the_teacher_zips_the_bag_by_friction() -> None:
    task = ZipPenBagTask()
    judged = record_judged_demo(task, P2, task.demo_script)
    assert judged.outcome.success, judged.outcome.reason


def test_one_realistic_episode_zips_the_bag() -> None:
    """Seed 100 (about 20 s wall, 8 s simulated on the 2-core machine)."""
    tree = compile_spec(load_spec(SPECS / "zip_penbag.yaml"))
    result = run_episode(tree, EpisodeConfig(seed=100))
    assert result.success, result.reason
