"""`vlbc eval`: seeded trials, identical whatever the number of workers."""

from __future__ import annotations

from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.episode import EpisodeConfig
from vlbc.runtime.evaluation.evaluate import evaluate


def test_one_and_two_workers_give_identical_per_seed_results(pouring_tree: TreeIR) -> None:
    base = EpisodeConfig(seed=10)
    one = evaluate(pouring_tree, base, trials=2, workers=1, progress=False)
    two = evaluate(pouring_tree, base, trials=2, workers=2, progress=False)
    key = [(e.seed, e.success, e.reason, e.sim_time_s, e.repairs) for e in one.episodes]
    assert key == [(e.seed, e.success, e.reason, e.sim_time_s, e.repairs) for e in two.episodes]
    assert [e.seed for e in one.episodes] == [10, 11]
    report = one.to_json()
    assert {"task", "setting", "method", "interference", "trials", "successes", "episodes"} <= set(report)
    assert set(report["episodes"][0]) >= {"seed", "success", "reason", "repairs", "wall_s"}  # type: ignore[index]
