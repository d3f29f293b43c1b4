"""Re-observation repairs: a grasp that closed on nothing is tried again, a bounded number of times."""

from __future__ import annotations

from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.tree.context import LeafFailure, RunOptions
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
