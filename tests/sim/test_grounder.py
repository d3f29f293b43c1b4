"""The simulated grounder among look-alikes: it picks by the prompt's attributes, from the image."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from vlbc.robots.description import load_robot
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.sim.clutter import PALETTE, Clutter, Distractor, footprint, recoloured
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.mask_errors import MaskErrorModel
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import GroundingLabel, ObjectPlacement
from vlbc.runtime.sim.tasks.pouring import MUG, PouringTask

CAMERA = "scene"


@pytest.fixture(scope="module")
def two_mugs() -> Simulation:
    """Pouring's scene (the red mug at its demo spot) with a blue mug beside it."""
    task = PouringTask()
    placement = task.demo_placement()
    blue = recoloured(MUG.element({"mug": ObjectPlacement((0.25, 0.2), 0.0)}), PALETTE["blue"])
    blue = replace(blue, name="clutter/0")
    lookalike = Distractor(blue, GroundingLabel("clutter/0", MUG.words), "lookalike", "blue", footprint(blue))
    sim = Simulation(load_robot("p1"), Clutter((lookalike,)).scene(task.build_scene(placement)))
    sim.step(0.3)
    yield sim
    sim.close()


def _grounder(sim: Simulation, pick_seed: int = 0, errors: MaskErrorModel | None = None) -> SimGrounder:
    task = PouringTask()
    return SimGrounder(
        sim,
        task.labels,
        CAMERA,
        rng=np.random.default_rng(7),
        errors=errors,
        distractors=(GroundingLabel("clutter/0", MUG.words),),
        pick_rng=np.random.default_rng(pick_seed),
    )


def _pixels_of(sim: Simulation, body: str) -> np.ndarray:
    return sim.render_body_ids(CAMERA) == sim.body_id(body)


def test_the_red_mug_is_picked_over_a_blue_one_from_the_image(two_mugs: Simulation) -> None:
    grounder = _grounder(two_mugs)
    mask = grounder.ground("the red mug", two_mugs.observe(CAMERA))
    assert mask.any()
    assert np.all(_pixels_of(two_mugs, "mug")[mask])
    assert grounder.events["wrong_pick"] == 0
    assert grounder.events["lookalike_rejected"] == 1


def test_the_blue_mug_prompt_returns_the_lookalike_as_a_wrong_pick(two_mugs: Simulation) -> None:
    grounder = _grounder(two_mugs)
    mask = grounder.ground("the blue mug", two_mugs.observe(CAMERA))
    assert np.all(_pixels_of(two_mugs, "clutter/0")[mask])
    assert grounder.events["wrong_pick"] == 1


def test_a_prompt_without_attributes_draws_and_reports_a_wrong_pick(two_mugs: Simulation) -> None:
    picks = {}
    for seed in range(8):
        grounder = _grounder(two_mugs, pick_seed=seed)
        mask = grounder.ground("the mug", two_mugs.observe(CAMERA))
        on_lookalike = bool(np.all(_pixels_of(two_mugs, "clutter/0")[mask]))
        assert grounder.events["ambiguous"] == 1
        assert grounder.events["wrong_pick"] == int(on_lookalike)
        picks[seed] = on_lookalike
        again = grounder.ground("the mug", two_mugs.observe(CAMERA))
        assert np.array_equal(again, mask)  # the drawn segment is kept (tracked) while it stays seen
    assert set(picks.values()) == {True, False}


def test_without_distractors_the_grounder_is_unchanged(two_mugs: Simulation) -> None:
    errors = MaskErrorModel()
    old = SimGrounder(two_mugs, PouringTask().labels, CAMERA, rng=np.random.default_rng(3), errors=errors)
    new = SimGrounder(
        two_mugs,
        PouringTask().labels,
        CAMERA,
        rng=np.random.default_rng(3),
        errors=errors,
        distractors=(),
        pick_rng=np.random.default_rng(99),
    )
    obs = two_mugs.observe(CAMERA)
    for prompt in ("the red mug", "the water bottle", "the mug"):
        assert np.array_equal(old.ground(prompt, obs), new.ground(prompt, obs))
    assert old.events == new.events
    assert "wrong_pick" not in new.events


def test_no_candidate_of_the_prompts_colour_is_a_lost_object(two_mugs: Simulation) -> None:
    grounder = _grounder(two_mugs)
    with pytest.raises(ObjectLostError, match="no mug in view is green"):
        grounder.ground("the green mug", two_mugs.observe(CAMERA))
    assert grounder.events["no_match"] == 1
