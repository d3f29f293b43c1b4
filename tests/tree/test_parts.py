"""Parts of an object (``part_of`` with ``orientation: true``): their whole's yaw, a merged segment,
and a re-observation of a resting object seen taller than planned (vlbc.runtime.tree)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from py_trees.common import Status

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import Placement
from vlbc.runtime.sim.tasks.unscrew import UnscrewTask
from vlbc.runtime.sim.tasks.zip_penbag import ZipPenBagTask
from vlbc.runtime.tree import leaves
from vlbc.runtime.tree.context import RunOptions, RuntimeContext
from vlbc.runtime.tree.leaves import seen_taller

P2ContextFactory = Callable[[TreeIR, Placement, RunOptions], RuntimeContext]  # conftest's p2_context
SPEC = Path(__file__).resolve().parents[2] / "specs" / "zip_penbag.yaml"
TURN_RAD = float(np.deg2rad(20.0))


@pytest.fixture()
def ctx(p2_context: P2ContextFactory) -> RuntimeContext:
    """The zip_penbag tree on its scene with the bag turned 20 deg from the demo's (oracle perception)."""
    placement = ZipPenBagTask().demo_placement()
    bag = placement["pen_bag"]
    turned = {"pen_bag": replace(bag, yaw_rad=bag.yaw_rad + TURN_RAD)}
    return p2_context(compile_spec(load_spec(SPEC)), turned, RunOptions())


def test_a_part_takes_its_wholes_yaw_and_its_own_position(ctx: RuntimeContext) -> None:
    bag, pull = ctx.perceive("pen_bag"), ctx.perceive("pen_bag_pull")
    assert bag.yaw_rad is not None and pull.yaw_rad == bag.yaw_rad
    axis = np.array([np.cos(bag.yaw_rad), np.sin(bag.yaw_rad)])
    true_axis = np.array([np.cos(-np.pi / 2 + TURN_RAD), np.sin(-np.pi / 2 + TURN_RAD)])
    assert abs(float(axis @ true_axis)) > np.cos(np.deg2rad(3.0))  # the track's line (its sense is open)
    assert np.linalg.norm(pull.position_m[:2] - bag.position_m[:2]) > 0.015  # 2 cm off the bag's centre


def test_a_parts_segment_merged_with_its_whole_counts_as_not_seen(
    ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    ground = ctx.io.ground
    monkeypatch.setattr(ctx.io, "ground", lambda prompt, obs: ground("the blue pen bag", obs))
    with pytest.raises(ObjectLostError, match="merged"):
        ctx.perceive("pen_bag_pull")


def _anchor(z_m: float, height_m: float) -> ObjectAnchor:
    return ObjectAnchor(np.array([0.0, 0.0, z_m]), None, np.array([0.3, 0.06, height_m]), 500)


def test_a_resting_object_seen_taller_than_planned_is_not_trusted() -> None:
    planned = _anchor(0.014, 0.028)  # resting: its bottom on the table
    assert seen_taller(_anchor(0.035, 0.07), planned)  # a hand over it lent it points
    assert not seen_taller(_anchor(0.015, 0.030), planned)
    assert not seen_taller(_anchor(0.035, 0.07), _anchor(0.2, 0.028))  # the plan's object was held up


UNSCREW_SPEC = SPEC.parent / "unscrew.yaml"


@pytest.fixture()
def unscrew_on_p2(
    p2_context: P2ContextFactory, p2_sims: list[Simulation]
) -> tuple[RuntimeContext, Simulation]:
    """Unscrew's tree (its P1 demo) on P2's scene at the demo placement, and its simulation."""
    ctx = p2_context(compile_spec(load_spec(UNSCREW_SPEC)), UnscrewTask().demo_placement(), RunOptions())
    return ctx, p2_sims[-1]


def _unseen(skill: object) -> ObjectAnchor:
    raise ObjectLostError("the green cap", "the object is not visible from the camera")


def _ground_until_done(leaf: leaves.Ground, sim: Simulation) -> Status:
    leaf.tick_once()
    while leaf.status == Status.RUNNING:
        sim.step(0.02)
        leaf.tick_once()
    return leaf.status


SEEN_WITH_TCPS_KEY = "/objects/bottle_cap/seen_with_tcps_m"


def _cap_seen_then_hidden(
    ctx: RuntimeContext, sim: Simulation, monkeypatch: pytest.MonkeyPatch, left_moved_m: float
) -> tuple[ObjectAnchor, leaves.Ground]:
    """The cap grounded once (its anchor), the left arm taken as moved ``left_moved_m`` up since,
    then grasp_cap's Ground ticked to its end with the cap unseen."""
    first = leaves.Ground("ground the cap", ctx, ctx.tree.skill("approach_cap"))
    assert _ground_until_done(first, sim) == Status.SUCCESS
    then_m = first.bb.get(SEEN_WITH_TCPS_KEY)
    first.bb.set(SEEN_WITH_TCPS_KEY, {**then_m, "left": then_m["left"] + np.array([0.0, 0.0, left_moved_m])})
    monkeypatch.setattr(ctx, "perceive_for", _unseen)
    later = leaves.Ground("ground the hidden cap", ctx, ctx.tree.skill("grasp_cap"))  # the right arm's
    _ground_until_done(later, sim)
    return first.bb.anchor, later


def test_a_hidden_part_keeps_its_last_view_while_the_other_arm_stands_still(
    unscrew_on_p2: tuple[RuntimeContext, Simulation], monkeypatch: pytest.MonkeyPatch
) -> None:
    seen, later = _cap_seen_then_hidden(*unscrew_on_p2, monkeypatch, left_moved_m=0.0)
    assert later.status == Status.SUCCESS
    assert np.array_equal(later.bb.anchor.position_m, seen.position_m)
    assert "the left arm still since it was last seen" in later.feedback_message


def test_a_hidden_part_is_lost_once_the_arm_that_may_hold_its_whole_has_moved(
    unscrew_on_p2: tuple[RuntimeContext, Simulation], monkeypatch: pytest.MonkeyPatch
) -> None:
    _, later = _cap_seen_then_hidden(*unscrew_on_p2, monkeypatch, left_moved_m=0.05)
    assert later.status == Status.FAILURE
    assert "lost" in later.feedback_message
