"""Placements drawn again until they pass a task's test (objects kept apart, on the table, ...).

The instances are drawn first, once, in declaration order; then every object's placement
is jittered around its start (its demo placement unless declared) in declaration order,
again until the test accepts it.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from vlbc.runtime.sim.tasks.base import Placement, jitter_placement, pick_variant
from vlbc.runtime.sim.tasks.declaration import DeclaredTask


def sample_accepted(
    task: DeclaredTask,
    rng: np.random.Generator,
    setting: str,
    accept: Callable[[Placement], bool],
    max_tries: int | None = None,
) -> Placement:
    """A trial placement of ``task`` that ``accept`` accepts.

    Args:
        task: the declared task (its props, jitter and instance catalogues).
        rng: the trial's random generator.
        setting: ``id`` (demo instances) or ``ood`` (novel instances).
        accept: the test of a candidate placement.
        max_tries: give up after this many candidates and return the demo placement with the
            drawn instances; ``None`` draws until one is accepted.
    """
    props = task.declaration.props
    chosen = {p.name: pick_variant(rng, setting, p.variants) for p in props}
    for _ in itertools.count() if max_tries is None else range(max_tries):
        placement = {
            p.name: replace(
                jitter_placement(rng, p.start or p.demo, task.jitter_m, task.jitter_yaw_rad),
                variant=chosen[p.name],
            )
            for p in props
        }
        if accept(placement):
            return placement
    return {p.name: replace(p.demo, variant=chosen[p.name]) for p in props}
