"""The interference injector: moves an object once during an arm's approach.

It is part of the evaluator, not of the runtime: it reads true poses (the
``interference`` privilege) to decide when to strike, and is the only code
allowed to displace an object during an episode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import InterferenceSpec


@dataclass(frozen=True)
class InterferenceEvent:
    """What the injector did: when, and by how much."""

    time_s: float
    offset_m: tuple[float, float, float]


class Injector:
    """Displace ``spec.body`` (and what it carries) by 4–8 cm once the arm is part-way there.

    Args:
        spec: the task's declared interference.
        rng: the episode's randomness.
        count: how many displacements to apply (``--interference K``).
    """

    def __init__(self, spec: InterferenceSpec, rng: np.random.Generator, count: int) -> None:
        self.spec = spec
        self.rng = rng
        self.remaining = count
        self.events: list[InterferenceEvent] = []
        self._start_dist_m: float | None = None

    def _distance_m(self, sim: Simulation) -> float:
        p_obj = sim.object_pose(self.spec.body)[:3, 3]
        return float(np.linalg.norm(sim.tcp_pose(self.spec.arm)[:3, 3] - p_obj))

    def update(self, sim: Simulation) -> None:
        """Check the trigger and strike (called by the episode loop every control period)."""
        if self.remaining <= 0:
            return
        with sim.privileged("interference"):
            dist = self._distance_m(sim)
            if self._start_dist_m is None:
                self._start_dist_m = dist
            progress = 1.0 - dist / self._start_dist_m
            done = len(self.events)
            if progress >= self.spec.trigger_fraction * (done + 1) / (self.remaining + done):
                self._strike(sim)

    def _offset(self) -> Array:
        angle = self.rng.uniform(-np.pi, np.pi)
        length = self.rng.uniform(self.spec.min_offset_m, self.spec.max_offset_m)
        return np.array([length * np.cos(angle), length * np.sin(angle), 0.0])

    def _strike(self, sim: Simulation) -> None:
        offset = self._offset()
        sim.move_bodies((self.spec.body, *self.spec.carried), offset)
        self.events.append(InterferenceEvent(sim.time_s, tuple(float(v) for v in offset)))  # type: ignore[arg-type]
        self.remaining -= 1
