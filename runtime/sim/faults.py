"""Declared execution faults (``--fault``): the held object slips out of the gripper once.

A fault is, like interference (:mod:`vlbc.runtime.sim.interference`), a declared
disturbance of the world that the runtime must notice by itself. ``slip``: once per
episode, a seeded moment after an object has been lifted off the table in a gripper, the
friction of that object's surfaces drops to :data:`SLIP_FRICTION` for :data:`SLIP_S`
seconds, so it slides out of the fingers under its own weight, as a wet or dusty object
would; then its friction is restored. Nothing is moved, welded or teleported: the object
falls where physics takes it (it may tumble, roll or break the task).

Only this injector (role ``"interference"``), the success evaluator and the demo recorder
read object state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from vlbc.compiler.errors import VlbcError
from vlbc.runtime.sim.physics import Simulation

FAULTS = ("slip",)
"""The faults ``--fault`` accepts."""
LIFTED_M = 0.04
"""An object counts as carried once it is this far above where it rested, touching a gripper."""
SLIP_DELAY_S = (0.2, 1.5)
"""The slip comes this long (uniform, seeded) after the object is first seen carried."""
SLIP_S = 0.5
"""How long the object's friction stays low."""
SLIP_FRICTION = 0.0
"""The sliding friction of the slipping object's surfaces (MuJoCo ``geom_friction[:, 0]``)."""
SLIP_PRIORITY = 100
"""The slipping object's geoms' ``geom_priority`` meanwhile: MuJoCo takes a contact's friction from
the geom of higher priority (by default, the larger of the two), so lowering only the object's
friction would leave the pads' in force."""


class UnknownFaultError(VlbcError):
    """``--fault`` named a fault that does not exist."""

    def __init__(self, fault: str) -> None:
        self.fault = fault
        super().__init__(f"unknown fault '{fault}'; valid choices: {', '.join(FAULTS)}")


@dataclass(frozen=True)
class FaultEvent:
    """One delivered fault.

    Attributes:
        fault: its kind (``slip``).
        body: the object it struck.
        arm: the gripper that held it.
        t_s: when it began (simulated seconds).
    """

    fault: str
    body: str
    arm: str
    t_s: float


class SlipFault:
    """Make the first carried object slip out of its gripper once.

    Args:
        bodies: the task's object bodies (any of them may be the carried one).
        arms: the robot's arms.
        rng: the episode's randomness for faults.
    """

    def __init__(self, bodies: Sequence[str], arms: Sequence[str], rng: np.random.Generator) -> None:
        self.bodies, self.arms = tuple(bodies), tuple(arms)
        self.delay_s = float(rng.uniform(*SLIP_DELAY_S))
        self.events: list[FaultEvent] = []
        self._rest_z: dict[str, float] = {}
        self._carried: tuple[str, str, float] | None = None  # (body, arm, first seen carried at)
        self._saved: np.ndarray | None = None  # the slipping body's geoms' friction, (n, 3)
        self._saved_priority = np.zeros(0, np.int32)
        self._geoms = np.zeros(0, np.int64)
        self._until_s = 0.0

    def update(self, sim: Simulation) -> None:
        """Advance the fault (called every control period, before the physics steps)."""
        with sim.privileged("interference"):
            if not self._rest_z:
                self._rest_z = {b: float(sim.object_pose(b)[2, 3]) for b in self.bodies}
            if self._saved is not None:
                self._restore_when_due(sim)
            elif not self.events:
                self._watch(sim)

    def _watch(self, sim: Simulation) -> None:
        if self._carried is None:
            self._carried = self._find_carried(sim)
            return
        body, arm, since_s = self._carried
        if not self._still_carried(sim, body, arm):
            self._carried = None
        elif sim.time_s - since_s >= self.delay_s:
            self._slip(sim, body, arm)

    def _find_carried(self, sim: Simulation) -> tuple[str, str, float] | None:
        for body in self.bodies:
            for arm in self.arms:
                if self._still_carried(sim, body, arm):
                    return body, arm, sim.time_s
        return None

    def _still_carried(self, sim: Simulation, body: str, arm: str) -> bool:
        lifted = sim.object_pose(body)[2, 3] - self._rest_z[body] >= LIFTED_M
        return bool(lifted and sim.touching(body, f"{arm}/"))

    def _slip(self, sim: Simulation, body: str, arm: str) -> None:
        geoms = _body_geoms(sim, body)
        self._saved = sim.model.geom_friction[geoms].copy()
        self._saved_priority = sim.model.geom_priority[geoms].copy()
        sim.model.geom_friction[geoms, 0] = SLIP_FRICTION
        sim.model.geom_priority[geoms] = SLIP_PRIORITY  # its friction, not the pads', rules the contacts
        self._geoms, self._until_s = geoms, sim.time_s + SLIP_S
        self.events.append(FaultEvent("slip", body, arm, sim.time_s))

    def _restore_when_due(self, sim: Simulation) -> None:
        if sim.time_s >= self._until_s and self._saved is not None:
            sim.model.geom_friction[self._geoms] = self._saved
            sim.model.geom_priority[self._geoms] = self._saved_priority
            self._saved = None


def _body_geoms(sim: Simulation, body: str) -> np.ndarray:
    """The ids of the geoms of a free body and of the bodies attached under it."""
    root = sim.model.body(body).id
    owners = np.flatnonzero(np.asarray(sim.model.body_rootid) == root)
    return np.flatnonzero(np.isin(np.asarray(sim.model.geom_bodyid), owners))


def make_fault(fault: str, bodies: Sequence[str], arms: Sequence[str], rng: np.random.Generator) -> SlipFault:
    """The injector of ``fault``.

    Raises:
        UnknownFaultError: for a fault not in :data:`FAULTS`.
    """
    if fault != "slip":
        raise UnknownFaultError(fault)
    return SlipFault(bodies, arms, rng)
