"""The acceptance numbers for pouring (slow: `pytest -m slow`), on seeds 200+ (not the published 0-24)."""

from __future__ import annotations

import pytest

from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.episode import EpisodeConfig
from vlbc.runtime.evaluation.evaluate import evaluate

pytestmark = pytest.mark.slow


def test_vlbiman_succeeds_in_at_least_22_of_25_id_trials(pouring_tree: TreeIR) -> None:
    report = evaluate(
        pouring_tree, EpisodeConfig(perception="oracle", seed=200), trials=25, workers=2, progress=False
    )
    assert report.successes >= 22


def test_replay_succeeds_in_at_most_5_of_25_id_trials(pouring_tree: TreeIR) -> None:
    report = evaluate(
        pouring_tree,
        EpisodeConfig(perception="oracle", seed=200, method="replay"),
        trials=25,
        workers=2,
        progress=False,
    )
    assert report.successes <= 5


def test_closed_loop_recovers_from_interference_in_at_least_8_of_10(pouring_tree: TreeIR) -> None:
    report = evaluate(
        pouring_tree,
        EpisodeConfig(perception="oracle", seed=200, interference=1),
        trials=10,
        workers=2,
        progress=False,
    )
    assert report.successes >= 8
    assert all(e.repairs >= 1 for e in report.episodes)
