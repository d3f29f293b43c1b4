"""``vlbc eval``: many seeded episodes, optionally on a process pool, one report."""

from __future__ import annotations

import multiprocessing
import sys
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

from tqdm import tqdm

from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.environment import environment
from vlbc.runtime.evaluation.episode import EpisodeConfig, EpisodeResult, run_episode


@dataclass(frozen=True)
class EvalReport:
    """All episodes of one task × setting × method."""

    task: str
    config: EpisodeConfig
    episodes: tuple[EpisodeResult, ...]

    @property
    def successes(self) -> int:
        """Number of successful episodes."""
        return int(sum(bool(e.success) for e in self.episodes))

    def to_json(self) -> dict[str, object]:
        """The eval JSON: ``{task, setting, method, interference, perception, options, trials, successes,
        environment, episodes}``; ``environment`` is :func:`.environment.environment`'s object."""
        return {
            "task": self.task,
            "setting": self.config.setting,
            "method": self.config.method,
            "interference": self.config.interference,
            "perception": self.config.perception,
            "options": self.config.options.__dict__,
            "trials": len(self.episodes),
            "successes": self.successes,
            "environment": environment(),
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
    return evaluate_many([(tree, base)], trials, workers, progress)[0]


def evaluate_many(
    groups: Sequence[tuple[TreeIR, EpisodeConfig]], trials: int, workers: int = 1, progress: bool = True
) -> list[EvalReport]:
    """Evaluate several task × setting × method groups on one process pool.

    Args:
        groups: per group, the tree and the base config (its seed is the first seed).
        trials: episodes per group.
        workers: processes (1: in this process).
        progress: show a progress bar on stderr.
    """
    jobs = [(tree, replace(base, seed=base.seed + i)) for tree, base in groups for i in range(trials)]
    bar = tqdm(total=len(jobs), desc="episodes", unit="ep", file=sys.stderr, disable=not progress)
    results: list[EpisodeResult] = []
    for result in _results(jobs, workers):
        results.append(result)
        _tick(bar, results)
    bar.close()
    return [
        EvalReport(
            tree.task, base, tuple(sorted(results[g * trials : (g + 1) * trials], key=lambda r: r.seed))
        )
        for g, (tree, base) in enumerate(groups)
    ]


def _results(jobs: Sequence[tuple[TreeIR, EpisodeConfig]], workers: int) -> Iterator[EpisodeResult]:
    if workers <= 1:
        yield from map(_run, jobs)
        return
    # spawn, not fork: a forked child would inherit the parent's GL contexts and threads.
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        yield from pool.map(_run, jobs)


def _tick(bar: tqdm, results: Sequence[EpisodeResult]) -> None:
    bar.update(1)
    bar.set_postfix(success=f"{sum(r.success for r in results)}/{len(results)}")
