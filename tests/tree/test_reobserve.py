"""Re-observation repairs: a grasp that closed on nothing is tried again, a bounded number of times."""

from __future__ import annotations

from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.tree.context import RunOptions

# Seed 100 with one interference: the mug is moved while the left arm approaches it and the
# left gripper then closes on nothing (seen with grasp_retries=0 below).
DISTURBED = EpisodeConfig(perception="oracle", seed=100, interference=1)


def test_a_grasp_that_closed_on_nothing_is_tried_again_and_the_task_succeeds(pouring_tree: TreeIR) -> None:
    result = run_episode(pouring_tree, DISTURBED)
    assert result.success, result.reason
    causes = [r.cause for r in result.repair_log]
    assert "empty grasp" in causes
    assert result.failure is None  # the answered failure is not the episode's


def test_without_retries_the_same_disturbed_grasp_fails_as_a_recovery(pouring_tree: TreeIR) -> None:
    config = EpisodeConfig(perception="oracle", seed=100, interference=1, options=RunOptions(grasp_retries=0))
    result = run_episode(pouring_tree, config)
    assert not result.success
    assert result.failure is not None and "closed on nothing" in result.failure
    assert result.failure_class == "recovery"
    assert all(r.cause != "empty grasp" for r in result.repair_log)
