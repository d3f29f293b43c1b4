"""``vlbc eval``: many seeded episodes, optionally on a process pool, one report."""

from __future__ import annotations

import multiprocessing
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

from tqdm import tqdm

from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.episode import EpisodeConfig, EpisodeResult, run_episode


@dataclass(frozen=True)
class EvalReport:
    """All episodes of one task × setting × method."""

    task: str
    config: EpisodeConfig
    episodes: tuple[EpisodeResult, ...]

    @property
    def successes(self) -> int:
        """Number of successful episodes."""
        return sum(e.success for e in self.episodes)

    def to_json(self) -> dict[str, object]:
        """The eval JSON: ``{task, setting, method, interference, trials, successes, episodes}``."""
        return {
            "task": self.task,
            "setting": self.config.setting,
            "method": self.config.method,
            "interference": self.config.interference,
            "options": self.config.options.__dict__,
            "trials": len(self.episodes),
            "successes": self.successes,
            "episodes": [e.summary() for e in self.episodes],
        }


def _run(args: tuple[TreeIR, EpisodeConfig]) -> EpisodeResult:
    tree, config = args
    return run_episode(tree, config)


def evaluate(
    tree: TreeIR, base: EpisodeConfig, trials: int, workers: int = 1, progress: bool = True
) -> EvalReport:
    """Run ``trials`` episodes with seeds ``base.seed, base.seed + 1, ...``.

    Each episode depends only on its own seed, so results are identical for any
    number of workers.
    """
    configs = [replace(base, seed=base.seed + i) for i in range(trials)]
    jobs = [(tree, c) for c in configs]
    bar = tqdm(
        total=trials,
        desc=f"{tree.task} {base.setting} {base.method}",
        unit="ep",
        file=sys.stderr,
        disable=not progress,
    )
    results: list[EpisodeResult] = []
    if workers <= 1:
        for job in jobs:
            results.append(_run(job))
            _tick(bar, results)
    else:
        # spawn, not fork: a forked child would inherit the parent's GL contexts and threads.
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            for result in pool.map(_run, jobs):
                results.append(result)
                _tick(bar, results)
    bar.close()
    return EvalReport(tree.task, base, tuple(sorted(results, key=lambda r: r.seed)))


def _tick(bar: tqdm, results: Sequence[EpisodeResult]) -> None:
    bar.update(1)
    bar.set_postfix(success=f"{sum(r.success for r in results)}/{len(results)}")
