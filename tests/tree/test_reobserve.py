"""Re-observation repairs: a grasp that closed on nothing is tried again, a bounded number of times."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vlbc.compiler.tree_ir import TreeIR, node_ids
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.tree.builder import build_behaviour
from vlbc.runtime.tree.context import LeafFailure, RunOptions, RuntimeContext
from vlbc.runtime.tree.reobserve import missed_grasp_cause

# Seed 114 with one interference: an object is moved while its arm approaches it and the
# gripper then closes on nothing (seen with grasp_retries=0 below).
DISTURBED = EpisodeConfig(perception="oracle", seed=114, interference=1)


def test_a_grasp_that_closed_on_nothing_is_tried_again_and_the_task_succeeds(pouring_tree: TreeIR) -> None:
    result = run_episode(pouring_tree, DISTURBED)
    assert result.success, result.reason
    causes = [r.cause for r in result.repair_log]
    assert "empty grasp" in causes
    assert result.failure is None  # the answered failure is not the episode's


def test_without_retries_the_same_disturbed_grasp_fails_as_a_recovery(pouring_tree: TreeIR) -> None:
    config = EpisodeConfig(perception="oracle", seed=114, interference=1, options=RunOptions(grasp_retries=0))
    result = run_episode(pouring_tree, config)
    assert not result.success
    assert result.failure is not None and "closed on nothing" in result.failure
    assert result.failure_class == "recovery"
    assert all(r.cause != "empty grasp" for r in result.repair_log)


def test_an_empty_or_an_edge_close_is_a_missed_grasp_and_other_failures_are_not() -> None:
    def failure(message: str) -> LeafFailure:
        return LeafFailure("grasp_bottle", "close right gripper", "execution/grasp", message, ("right",))

    assert missed_grasp_cause(failure("the right gripper closed on nothing")) == "empty grasp"
    edge = "the right gripper closed on an edge: fingers 23 mm apart, the demo's 66 mm"
    assert missed_grasp_cause(failure(edge)) == "edge grasp"
    assert missed_grasp_cause(failure("right arm cannot reach [0.1 0.2 0.3]")) is None


def test_a_re_observation_that_sees_too_little_of_the_object_is_not_trusted(
    ctx: RuntimeContext, sim: Simulation, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen = ctx.perceive("bottle")
    moved = ObjectAnchor(seen.position_m + np.array([0.0, 0.05, 0.0]), None, seen.extent_m, seen.n_points)
    hidden = dataclasses.replace(moved, n_points=int(0.4 * seen.n_points))  # an arm in front of it
    views = iter([seen, hidden, moved])
    monkeypatch.setattr(ctx, "perceive_for", lambda skill: next(views))
    node_id, node = next(
        (i, n)
        for i, n in node_ids(ctx.tree.root).items()
        if n.kind == "reobserve" and n.skill == "approach_bottle"
    )
    watch = build_behaviour(node, ctx, node_id)
    statuses = []
    for _ in range(40):  # past two camera periods: the grounding, then two re-observations
        watch.tick_once()
        statuses.append(watch.feedback_message)
        sim.step(0.02)
        if ctx.repairs:
            break
    assert any("bottle mostly hidden" in m for m in statuses), statuses
    assert [r.cause for r in ctx.repairs] == ["moved"]  # only the view that saw it whole repaired
    assert ctx.repairs[0].deviation_m == pytest.approx(0.05, abs=1e-6)
