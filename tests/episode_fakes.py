"""Stand-in episodes for the evaluation's bookkeeping tests (streaming, resume, CLI checks).

A fake episode's outcome depends only on its seed, as a real one does, and costs nothing;
tests that need physics run real episodes instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation import episode, evaluate
from vlbc.runtime.evaluation.episode import EpisodeConfig, EpisodeResult


@dataclass
class FakeEpisodes:
    """Replaces ``run_episode``: even seeds succeed; ``interrupt_at`` raises Ctrl-C at that seed.

    Its predicate's one metric, ``fake_fraction``, is the seed / 1000.
    """

    interrupt_at: int | None = None
    seeds_run: list[int] = field(default_factory=list)

    def __call__(self, tree: TreeIR, config: EpisodeConfig, **_: object) -> EpisodeResult:
        if config.seed == self.interrupt_at:
            raise KeyboardInterrupt
        self.seeds_run.append(config.seed)
        ok = config.seed % 2 == 0
        return EpisodeResult(
            seed=config.seed,
            success=ok,
            reason="fake: placed" if ok else "fake: dropped",
            failure_class=None if ok else "execution/grasp",
            repairs=config.seed % 3,
            wall_s=0.01,
            sim_time_s=1.0 + config.seed / 100,
            tree_status="SUCCESS" if ok else "FAILURE",
            failure=None,
            repair_log=(),
            interference_log=(),
            metrics={"fake_fraction": config.seed / 1000},
        )


def install(monkeypatch: pytest.MonkeyPatch, fake: FakeEpisodes) -> FakeEpisodes:
    """Make ``vlbc eval`` and ``vlbc run`` (in this process) run ``fake`` instead of episodes."""
    monkeypatch.setattr(evaluate, "run_episode", fake)
    monkeypatch.setattr(episode, "run_episode", fake)
    return fake
