"""Placements drawn again until accepted: instances first, then jittered placements, in declaration order."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from vlbc.runtime.sim.props import containers
from vlbc.runtime.sim.tasks.base import ObjectPlacement, jitter_placement, pick_variant
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.rejection_sampling import sample_accepted

MUG = Prop("mug", containers.mug, containers.MUGS, ("mug",), ObjectPlacement((0.0, 0.1), 0.0))
BOTTLE = Prop("bottle", containers.bottle, containers.BOTTLES, ("bottle",), ObjectPlacement((0.0, -0.1), 0.0))


class _Task(DeclaredTask):
    declaration = TaskDeclaration("two_things", (MUG, BOTTLE), time_limit_s=1.0, settle_s=0.1)


def test_instances_are_drawn_once_then_placements_until_accepted() -> None:
    task, calls = _Task(), []

    def accept(placement) -> bool:
        calls.append(placement)
        return len(calls) == 3

    got = sample_accepted(task, np.random.default_rng(5), "ood", accept)
    rng = np.random.default_rng(5)
    variants = [pick_variant(rng, "ood", p.variants) for p in (MUG, BOTTLE)]
    for _ in range(3):
        expected = {
            p.name: replace(jitter_placement(rng, p.demo, task.jitter_m, task.jitter_yaw_rad), variant=v)
            for p, v in zip((MUG, BOTTLE), variants, strict=True)
        }
    assert got == expected
    assert all(c["mug"].variant == variants[0] for c in calls)


def test_gives_up_with_the_demo_placement_and_the_drawn_instances() -> None:
    got = sample_accepted(_Task(), np.random.default_rng(0), "ood", lambda _: False, max_tries=4)
    assert got["mug"].xy_m == MUG.demo.xy_m and got["bottle"].xy_m == BOTTLE.demo.xy_m
    assert got["mug"].variant != "demo"
