"""Task interface (dm_control style): a scene, a placement sampler, a success predicate.

Tasks are registered by factory in :mod:`vlbc.runtime.sim.tasks.registry`; physics
lives in :mod:`vlbc.runtime.sim.physics`, the environment loop in :mod:`vlbc.runtime.evaluation.episode`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from vlbc.compiler.geometry import Array
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import SceneSpec
from vlbc.runtime.sim.tasks.demo_steps import DemoStep

SETTINGS = ("id", "ood")
"""ID: the demo's objects at new placements; OOD: novel object instances at new placements."""


@dataclass(frozen=True)
class ObjectPlacement:
    """Where one object stands on the table: position (m), yaw (rad) and which instance it is."""

    xy_m: tuple[float, float]
    yaw_rad: float
    variant: str = "demo"


Placement = Mapping[str, ObjectPlacement]


@dataclass(frozen=True)
class Outcome:
    """A judged episode: success, the reason in words, and the measured quantities."""

    success: bool
    reason: str
    metrics: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class InterferenceSpec:
    """How one object of a task may be disturbed (:mod:`vlbc.runtime.sim.interference`).

    Attributes:
        body: the object's body.
        carried: bodies that move with it (e.g. the water in a bottle).
        arm: the arm that approaches it; strikes fire at random fractions of that arm's approach.
        min_offset_m / max_offset_m: the range of a strike's horizontal displacement.
        max_progress: the latest fraction of the approach a strike may fire at.
    """

    body: str
    carried: tuple[str, ...]
    arm: str
    min_offset_m: float = 0.04
    max_offset_m: float = 0.08
    max_progress: float = 0.8


@dataclass(frozen=True)
class GroundingLabel:
    """The words by which the simulated grounder recognises a scene body.

    Attributes:
        body: the scene body.
        words: the prompt words that name it.
        parts: other bodies seen as part of it wherever their image touches its own (a capped
            bottle's cap, while it sits on the bottle), as one segment of a segmenter.
    """

    body: str
    words: tuple[str, ...]
    parts: tuple[str, ...] = ()


class Task(ABC):
    """A simulated task: scene, randomisation, success predicate."""

    name: str
    time_limit_s: float
    settle_s: float

    @abstractmethod
    def demo_placement(self) -> Placement:
        """The canonical scene of the demonstration."""

    jitter_m: float = 0.08
    jitter_yaw_rad: float = float(np.deg2rad(30.0))
    instances: ClassVar[Mapping[str, Mapping[str, object]]] = {}
    """Per object name, its instances by variant name (``demo`` and the novel OOD ones)."""

    def sample_placement(self, rng: np.random.Generator, setting: str) -> Placement:
        """A randomised placement for one trial of ``setting``.

        Every object is jittered within ``±jitter_m`` and ``±jitter_yaw_rad`` of its demo
        placement; in the OOD setting it is also a novel instance from :attr:`instances`.
        """
        placement = {}
        for name, base in self.demo_placement().items():
            jittered = jitter_placement(rng, base, self.jitter_m, self.jitter_yaw_rad)
            placement[name] = replace(jittered, variant=pick_variant(rng, setting, self.instances[name]))
        return placement

    @abstractmethod
    def build_scene(self, placement: Placement) -> SceneSpec:
        """The bodies of the scene for a placement."""

    @abstractmethod
    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        """Judge the episode of ``placement`` from simulator state (privileged)."""

    @property
    @abstractmethod
    def labels(self) -> tuple[GroundingLabel, ...]:
        """What the simulated grounder can find in this scene."""

    @abstractmethod
    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        """The scripted teacher's steps, given the objects' true poses (4, 4) by body name."""

    def physics_hook(self, sim: Simulation) -> None:
        """Called every control period with the simulation, for object physics that
        MuJoCo cannot express statically (e.g. a thread that disengages after enough
        turns: toggling ``sim.data.eq_active``). It is part of the simulated world, never
        of the runtime, and must not move objects. Default: nothing."""
        return None

    @property
    def interference(self) -> tuple[InterferenceSpec, ...]:
        """How each object may be disturbed; one interference disturbs each of them once.

        Empty: the task cannot be disturbed (``--interference`` is then refused)."""
        return ()

    def trial_centres(self) -> Placement:
        """Where trial placements are drawn around (the demo placement unless a task says otherwise)."""
        return self.demo_placement()

    def interference_at(self, placement: Placement) -> tuple[tuple[InterferenceSpec, ...], Placement]:
        """How each object of this trial's placement may be disturbed, and the centres of the
        regions its strikes land in (:attr:`interference` and :meth:`trial_centres` unless a task
        puts trials elsewhere, e.g. mirrored onto the other arm's side)."""
        return self.interference, self.trial_centres()


def jitter_placement(
    rng: np.random.Generator, base: ObjectPlacement, radius_m: float, yaw_range_rad: float
) -> ObjectPlacement:
    """A placement uniformly within ``±radius_m`` in x and y and ``±yaw_range_rad`` of ``base``."""
    dx, dy = rng.uniform(-radius_m, radius_m, size=2)
    dyaw = rng.uniform(-yaw_range_rad, yaw_range_rad)
    return ObjectPlacement((base.xy_m[0] + dx, base.xy_m[1] + dy), base.yaw_rad + dyaw, base.variant)


def pick_variant(rng: np.random.Generator, setting: str, variants: Mapping[str, object]) -> str:
    """``demo`` in the ID setting; a uniformly drawn novel instance in the OOD setting."""
    if setting == "id":
        return "demo"
    novel = sorted(k for k in variants if k != "demo")
    return novel[int(rng.integers(len(novel)))]
