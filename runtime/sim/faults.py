"""Declared execution faults (``--fault``): the held object slips out once, or is shoved once placed.

A fault is, like interference (:mod:`vlbc.runtime.sim.interference`), a declared
disturbance of the world that the runtime must notice by itself. ``slip``: once per
episode, a seeded moment after an object has been lifted off the table in a gripper, the
friction of that object's surfaces drops to :data:`SLIP_FRICTION` for :data:`SLIP_S`
seconds, so it slides out of the fingers under its own weight, as a wet or dusty object
would; then its friction is restored. Nothing is moved, welded or teleported: the object
falls where physics takes it (it may tumble, roll or break the task).

``misplace``: once per episode, once an object that a gripper carried (lifted, touching it)
has been let go and the hand has drawn :data:`MISPLACE_CLEARANCE_M` away from it, the object
is shoved :data:`MISPLACE_M` across the table, at rest, as a person bumping it would: in a
seeded direction within :data:`MISPLACE_SPREAD_RAD` of straight away from the hand that let it
go (not under the withdrawn hand, whose way back to its ready posture would sweep it off the
table), turned on in 15 degree steps where that would put it
on another object or within :data:`MISPLACE_CLEARANCE_M` of the robot (tried again every
:data:`MISPLACE_RETRY_S` while no direction is free). It is the one fault that writes object
state (``move_bodies``), as declared interference does.

Only this injector (role ``"interference"``), the success evaluator and the demo recorder
read object state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from vlbc.compiler.errors import VlbcError
from vlbc.runtime.sim.physics import Simulation

FAULTS = ("slip", "misplace")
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


MISPLACE_M = 0.10
"""How far a placed object is shoved (``misplace``): beyond the place check's tolerance and
(on place_bottle_mug) beyond the task's (6 cm left the pair on the mat and side by side)."""
MISPLACE_SPREAD_RAD = float(np.deg2rad(60.0))
"""The shove's direction lies within this of straight away from the releasing hand's TCP."""
MISPLACE_CLEARANCE_M = 0.03
"""The shove comes once the robot is this far from the released object (the hand withdrew)."""
MISPLACE_RETRY_S = 0.1
"""With no free direction, the shove is tried again this much later (the hand draws away)."""
MISPLACE_GAP_M = 0.01
"""The shoved object's footprint keeps this gap to other objects' (those it does not rest on)."""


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


class Fault:
    """A declared fault: its injector is updated every control period and logs what it delivered."""

    events: list[FaultEvent]

    def update(self, sim: Simulation) -> None:
        """Advance the fault (called every control period, before the physics steps)."""
        raise NotImplementedError


class SlipFault(Fault):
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


class MisplaceFault(Fault):
    """Shove the first object a gripper carried and let go, once the hand withdrew from it.

    Args:
        bodies: the task's object bodies.
        arms: the robot's arms.
        rng: the episode's randomness for faults (the shove's direction).
    """

    def __init__(self, bodies: Sequence[str], arms: Sequence[str], rng: np.random.Generator) -> None:
        self.bodies, self.arms = tuple(bodies), tuple(arms)
        self.turn_rad = float(rng.uniform(-MISPLACE_SPREAD_RAD, MISPLACE_SPREAD_RAD))
        self.events: list[FaultEvent] = []
        self._rest: dict[str, np.ndarray] = {}  # body -> (3,) where it rested at the start
        self._carried: dict[str, str] = {}  # body -> the arm seen carrying it
        self._next_try_s = 0.0  # no direction was free: look again then

    def update(self, sim: Simulation) -> None:
        """Advance the fault (called every control period, before the physics steps)."""
        if self.events:
            return
        with sim.privileged("interference"):
            if not self._rest:
                self._rest = {b: sim.object_pose(b)[:3, 3].copy() for b in self.bodies}
            for body in self.bodies:
                if not self.events:
                    self._watch(sim, body)

    def _watch(self, sim: Simulation, body: str) -> None:
        held_by = next((a for a in self.arms if sim.touching(body, f"{a}/")), None)
        if body not in self._carried:
            lifted = sim.object_pose(body)[2, 3] - self._rest[body][2] >= LIFTED_M
            if held_by is not None and lifted:
                self._carried[body] = held_by
            return
        if held_by is not None or sim.time_s < self._next_try_s:
            return
        if sim.clearance_to_robot_m(body, MISPLACE_CLEARANCE_M) >= MISPLACE_CLEARANCE_M:
            self._shove(sim, body)

    def _shove(self, sim: Simulation, body: str) -> None:
        xy_m = sim.object_pose(body)[:2, 3]
        radius_m = sim.footprint_radius_m(body)
        others = [
            (sim.object_pose(b)[:2, 3], sim.footprint_radius_m(b))
            for b in self.bodies
            if b != body and not sim.touching(body, b)
        ]
        back = self._rest[body][:2] - xy_m
        for k in range(12):  # 0, +15, -15, +30, ... degrees
            angle = (
                float(np.arctan2(back[1], back[0]))
                + self.turn_rad
                + np.deg2rad(15.0 * ((k + 1) // 2)) * (-1) ** k
            )
            offset_m = MISPLACE_M * np.array([np.cos(angle), np.sin(angle), 0.0])
            new_xy = xy_m + offset_m[:2]
            if not all(np.linalg.norm(new_xy - c) > radius_m + r + MISPLACE_GAP_M for c, r in others):
                continue
            sim.move_bodies([body], offset_m)
            if sim.clearance_to_robot_m(body, MISPLACE_CLEARANCE_M) >= MISPLACE_CLEARANCE_M:
                self.events.append(FaultEvent("misplace", body, self._carried[body], sim.time_s))
                return
            sim.move_bodies([body], -offset_m)  # against the hand: try the next direction
        self._next_try_s = sim.time_s + MISPLACE_RETRY_S


def _body_geoms(sim: Simulation, body: str) -> np.ndarray:
    """The ids of the geoms of a free body and of the bodies attached under it."""
    root = sim.model.body(body).id
    owners = np.flatnonzero(np.asarray(sim.model.body_rootid) == root)
    return np.flatnonzero(np.isin(np.asarray(sim.model.geom_bodyid), owners))


def make_fault(fault: str, bodies: Sequence[str], arms: Sequence[str], rng: np.random.Generator) -> Fault:
    """The injector of ``fault``.

    Raises:
        UnknownFaultError: for a fault not in :data:`FAULTS`.
    """
    if fault == "slip":
        return SlipFault(bodies, arms, rng)
    if fault == "misplace":
        return MisplaceFault(bodies, arms, rng)
    raise UnknownFaultError(fault)
