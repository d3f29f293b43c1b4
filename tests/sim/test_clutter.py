"""Clutter: seeded distractors set out around a task's targets (``--clutter N``)."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.robots.description import load_robot
from vlbc.runtime.sim.clutter import (
    MAX_CLUTTER,
    TARGET_MARGIN_M,
    Clutter,
    ClutterError,
    check_count,
    clutter_rng,
    footprint,
    outline_xy,
    place_clutter,
)
from vlbc.runtime.sim.tasks.registry import make_task

SEEDS = (100, 101, 102, 103, 104, 105)


def _clutter(task_name: str, robot: str, seed: int, n: int = 5) -> tuple[Clutter, dict, object]:
    task = make_task(task_name)
    placement = task.sample_placement(np.random.default_rng(seed), "id")
    return place_clutter(task, placement, load_robot(robot), n, clutter_rng(seed)), placement, task


@pytest.mark.parametrize(("task_name", "robot"), [("pouring", "p1"), ("inserting", "p1"), ("reorient", "p2")])
def test_clutter_5_places_5_free_bodies_off_the_targets(task_name: str, robot: str) -> None:
    for seed in SEEDS:
        clutter, placement, task = _clutter(task_name, robot, seed)
        assert len(clutter.distractors) == 5
        names = [d.body.name for d in clutter.distractors]
        assert len(set(names)) == 5
        for d in clutter.distractors:
            assert d.body.joints is None  # the default free joint: resting under physics, no weld
        for prop in task.declaration.props:
            target = footprint(prop.element(placement))
            for d in clutter.distractors:
                apart_m = np.min(np.linalg.norm(outline_xy(d.body) - np.array(target.xy_m), axis=1))
                assert apart_m - target.radius_m > 0.0, (seed, d.role, prop.name)
                if d.role != "occluder":
                    assert apart_m - target.radius_m >= TARGET_MARGIN_M - 1e-9, (seed, d.role, prop.name)


@pytest.mark.parametrize(("task_name", "robot"), [("pouring", "p1"), ("inserting", "p1"), ("reorient", "p2")])
def test_clutter_has_a_lookalike_of_each_target_in_another_colour(task_name: str, robot: str) -> None:
    clutter, _, task = _clutter(task_name, robot, 100)
    lookalikes = [d for d in clutter.distractors if d.role == "lookalike"]
    assert [d.label.words for d in lookalikes] == [p.words for p in task.declaration.props]
    roles = [d.role for d in clutter.distractors]
    assert "occluder" in roles and "path" in roles


def test_clutter_is_seeded_and_deterministic() -> None:
    a, _, _ = _clutter("pouring", "p1", 101)
    b, _, _ = _clutter("pouring", "p1", 101)
    c, _, _ = _clutter("pouring", "p1", 102)
    assert a == b
    assert a != c


def test_clutter_draws_nothing_from_the_episode_stream() -> None:
    task = make_task("pouring")
    rng = np.random.default_rng(103)
    placement = task.sample_placement(rng, "id")
    before = rng.bit_generator.state
    place_clutter(task, placement, load_robot("p1"), 5, clutter_rng(103))
    assert rng.bit_generator.state == before


def test_clutter_0_leaves_the_scene_as_it_was() -> None:
    task = make_task("pouring")
    placement = task.sample_placement(np.random.default_rng(104), "id")
    clutter = place_clutter(task, placement, load_robot("p1"), 0, clutter_rng(104))
    scene = task.build_scene(placement)
    assert clutter == Clutter()
    assert clutter.scene(scene) == scene


@pytest.mark.parametrize("n", [-1, MAX_CLUTTER + 1])
def test_a_clutter_count_out_of_range_is_a_named_error(n: int) -> None:
    with pytest.raises(ClutterError, match="give 0 to 8"):
        check_count(n)


@pytest.mark.slow
def test_a_cluttered_pouring_episode_runs_and_records_its_picks() -> None:
    from vlbc.compiler.compile import compile_spec
    from vlbc.compiler.spec_loader import load_spec
    from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode

    tree = compile_spec(load_spec("specs/pouring.yaml"))
    result = run_episode(tree, EpisodeConfig(seed=100, clutter=5))
    picks = result.mask_errors.get("wrong_pick", 0) + result.mask_errors.get("lookalike_rejected", 0)
    assert picks > 0  # the red mug among two mugs, the bottle among two bottles
    if result.mask_errors.get("wrong_pick", 0) and not result.success:
        assert result.failure_class == "perception"


def test_vlbc_run_refuses_a_clutter_count_out_of_range(capsys: pytest.CaptureFixture[str]) -> None:
    from vlbc.runtime.cli import main

    assert main(["run", "specs/pouring.yaml", "--clutter", "9"]) == 2
    assert "--clutter: 9 distractors (give 0 to 8)" in capsys.readouterr().err
