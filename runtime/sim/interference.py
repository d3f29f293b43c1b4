"""The interference injector: a person moving the task's objects while the robot works.

As the paper defines it, **one interference disturbs every object of the task once**;
``--interference K`` disturbs each declared object K times. Each object's strikes fire at
seeded random points of the approach of the arm that will take it (the fraction of that
arm's initial distance to the object's nearest point that it has covered, uniform in
``[0, max_progress]``), so they land while the object still rests before the approach
begins, early or late in it, not bunched at the start; two strikes on one object are at
least :data:`MIN_GAP_S` apart, so each can be seen.

A strike moves the object (and what it carries, e.g. the water in a bottle) 4–8 cm in a
seeded random direction, on the table top, only while the object rests (slower than
:data:`REST_SPEED_M_S`) and has not been touched by a gripper, and only to a spot that stays
on the table, inside the region the task's trial placements of that object are drawn from
(where the task declares its robot able to work, so a strike never pushes an object out of
the arm's reach), clear of the other objects and of the grippers. Clearance is judged on
footprints: the convex hull of each object's geoms on the table (:mod:`~vlbc.runtime.sim.footprint`;
until stop 26 a bounding circle about its origin, which left P2's long fork and spoon and its large
mat almost never movable). A strike
that finds no such spot, or whose object was taken first, is recorded as skipped.

It is part of the evaluator, not of the runtime: it reads true poses (the
``interference`` privilege) to decide when and where to strike, and is the only code
allowed to displace an object during an episode.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array
from vlbc.runtime.sim.footprint import point_distance_m, polygon_distance_m
from vlbc.runtime.sim.mjcf import TABLE_HALF_XY_M
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import InterferenceSpec, ObjectPlacement

MIN_GAP_S = 0.6
"""Least time between two strikes on one object (three camera periods)."""
REST_SPEED_M_S = 0.02
"""An object moving faster is not at rest and is not struck."""
EDGE_MARGIN_M = 0.02
CLEARANCE_M = 0.01
"""Least gap (m) between a displaced object's footprint and another object's."""
GRIPPER_CLEARANCE_M = 0.07
"""Least distance (m) in xy from a low gripper's TCP to a displaced object's footprint: the open
fingers reach 5.5 cm from it (``open_m`` of every robot here), and 1.5 cm more."""
GRIPPER_ABOVE_M = 0.04
"""A gripper whose TCP is this far (m) above an object's top lets it slide beneath."""
OFFSET_TRIES = 200  # random offsets tried before a strike is skipped (30 skipped 61 of 250 at K = 5)


class NoInterferenceError(VlbcError):
    """``--interference`` was asked of a task that declares no way to disturb its objects.

    Args:
        task: the task's name.
        choices: the tasks that declare disturbances.
    """

    def __init__(self, task: str, choices: Sequence[str]) -> None:
        self.task = task
        self.choices = tuple(choices)
        super().__init__(
            f"task {task} declares no disturbances, so --interference cannot apply"
            f" (tasks that do: {', '.join(self.choices)})"
        )


@dataclass(frozen=True)
class InterferenceEvent:
    """One strike: when, which object, by how much (or why it was skipped)."""

    time_s: float
    offset_m: tuple[float, float, float]
    body: str = ""
    skipped: str = ""


@dataclass(frozen=True)
class Workspace:
    """Where a displaced object may land: a box in x and y (the object's trial region)."""

    lo_xy_m: tuple[float, float]
    hi_xy_m: tuple[float, float]

    @staticmethod
    def around(start: ObjectPlacement, jitter_m: float) -> Workspace:
        """The trial region of an object placed at ``start`` with ``±jitter_m``.

        It used to be widened by the largest strike offset (8 cm): unscrew's bottle was then
        pushed to y = -0.23..-0.25 m, past the left arm's reach (3 of 5 realistic K = 5 failures
        at stop 18 were that arm's planning/IK failure there).
        """
        x, y = start.xy_m
        return Workspace((x - jitter_m, y - jitter_m), (x + jitter_m, y + jitter_m))

    def contains(self, xy_m: Array, footprint_xy: Array) -> bool:
        """Whether an object whose origin lands at ``xy_m`` (2,) is inside the workspace, with its
        footprint (k, 2), in world xy, on the table (:data:`EDGE_MARGIN_M` from its edges)."""
        table = np.asarray(TABLE_HALF_XY_M) - EDGE_MARGIN_M
        inside_table = bool(np.all(np.abs(footprint_xy) <= table))
        return inside_table and bool(np.all(xy_m >= self.lo_xy_m) and np.all(xy_m <= self.hi_xy_m))


@dataclass
class _Target:
    spec: InterferenceSpec
    workspace: Workspace
    progress: list[float]  # the strikes still due, as approach fractions, ascending
    start_dist_m: float | None = None
    last_strike_s: float = -np.inf
    taken: bool = False


class Injector:
    """Disturb each declared object ``count`` times during the episode.

    Args:
        specs: the task's declared disturbances, one per object.
        rng: the episode's randomness for interference.
        count: K of ``--interference K``.
        workspaces: per object body, where it may be moved to.
        approach_from_m: per arm, the TCP position (3,) its approach counts from; None (or an
            arm not in it): where its TCP stands at the first update (the episode's start). A
            trial of a consecutive run that starts with the arm away from its ready posture
            gives the ready posture's TCP: the tree goes there first, then approaches as a
            lone episode's does (:func:`~vlbc.runtime.tree.builder.start_from_ready`).
    """

    def __init__(
        self,
        specs: Sequence[InterferenceSpec],
        rng: np.random.Generator,
        count: int,
        workspaces: Mapping[str, Workspace],
        approach_from_m: Mapping[str, Array] | None = None,
    ) -> None:
        self.rng = rng
        self.approach_from_m = dict(approach_from_m or {})
        self.events: list[InterferenceEvent] = []
        self.skipped: list[InterferenceEvent] = []
        self._targets = [
            _Target(s, workspaces[s.body], sorted(rng.uniform(0.0, s.max_progress, size=count).tolist()))
            for s in specs
        ]
        self.planned = count * len(self._targets)

    def update(self, sim: Simulation) -> None:
        """Strike what is due (called by the episode loop every control period)."""
        with sim.privileged("interference"):
            for target in self._targets:
                if target.progress:
                    self._update_target(sim, target)

    def _update_target(self, sim: Simulation, target: _Target) -> None:
        spec = target.spec
        if sim.touching(spec.body, f"{spec.arm}/") or sim.touching(spec.body, f"{_other(spec.arm)}/"):
            target.taken = True
        if target.taken:
            self._skip_all(sim, target, "the object was already taken by a gripper")
            return
        dist_m = _reach_distance_m(sim, spec.body, sim.tcp_pose(spec.arm)[:3, 3])
        if target.start_dist_m is None:
            start_m = self.approach_from_m.get(spec.arm)
            target.start_dist_m = dist_m if start_m is None else _reach_distance_m(sim, spec.body, start_m)
        progress = 1.0 - dist_m / target.start_dist_m
        due = progress >= target.progress[0] and sim.time_s - target.last_strike_s >= MIN_GAP_S
        if due and sim.body_speed_m_s(spec.body) < REST_SPEED_M_S:
            target.progress.pop(0)
            self._strike(sim, target)

    def _strike(self, sim: Simulation, target: _Target) -> None:
        spec = target.spec
        offset = self._free_offset(sim, target)
        if offset is None:
            self._record_skip(sim, spec.body, "no free spot on the table within the workspace")
            return
        sim.move_bodies((spec.body, *spec.carried), offset)
        target.last_strike_s = sim.time_s
        self.events.append(InterferenceEvent(sim.time_s, _triple(offset), spec.body))

    def _free_offset(self, sim: Simulation, target: _Target) -> Array | None:
        """A random 4–8 cm horizontal offset that lands the object on a free spot (None: none found)."""
        spec = target.spec
        xy_m = sim.object_pose(spec.body)[:2, 3]
        footprint_xy, top_z_m = sim.footprint_xy(spec.body)  # (k, 2)
        obstacles = self._obstacles(sim, spec, top_z_m)
        for _ in range(OFFSET_TRIES):
            angle = self.rng.uniform(-np.pi, np.pi)
            length = self.rng.uniform(spec.min_offset_m, spec.max_offset_m)
            offset = np.array([length * np.cos(angle), length * np.sin(angle), 0.0])
            moved_xy = footprint_xy + offset[:2]
            if target.workspace.contains(xy_m + offset[:2], moved_xy) and _clear(moved_xy, obstacles):
                return offset
        return None

    def _obstacles(
        self, sim: Simulation, spec: InterferenceSpec, top_z_m: float
    ) -> list[tuple[Array, float]]:
        """What the moved footprint must keep clear of: (polygon (k, 2), least distance) per other
        object's footprint, and per gripper low enough to touch an object whose top is at ``top_z_m``
        (its TCP, a point)."""
        obstacles = [
            (sim.footprint_xy(o.spec.body)[0], CLEARANCE_M) for o in self._targets if o.spec.body != spec.body
        ]
        for arm in (spec.arm, _other(spec.arm)):
            p_tcp = sim.tcp_pose(arm)[:3, 3]
            if p_tcp[2] < top_z_m + GRIPPER_ABOVE_M:
                obstacles.append((p_tcp[None, :2], GRIPPER_CLEARANCE_M))
        return obstacles

    def _skip_all(self, sim: Simulation, target: _Target, why: str) -> None:
        for _ in target.progress:
            self._record_skip(sim, target.spec.body, why)
        target.progress.clear()

    def _record_skip(self, sim: Simulation, body: str, why: str) -> None:
        self.skipped.append(InterferenceEvent(sim.time_s, (0.0, 0.0, 0.0), body, why))


def _reach_distance_m(sim: Simulation, body: str, p_tcp_m: Array) -> float:
    """How far (m) a TCP at ``p_tcp_m`` (3,) is from touching ``body``: from the nearest point of its
    footprint in xy, and from its top in height.

    Not from the body's origin: a hand reaches a long spoon's handle or a lying mug's handle
    while still 10 cm from the origin, so strikes planned late in the approach found it taken.
    """
    footprint_xy, top_z_m = sim.footprint_xy(body)
    horizontal_m = point_distance_m(p_tcp_m[:2], footprint_xy)
    return float(np.hypot(horizontal_m, max(0.0, float(p_tcp_m[2]) - top_z_m)))


def _clear(moved_xy: Array, obstacles: list[tuple[Array, float]]) -> bool:
    """Whether a footprint (k, 2) keeps its distance from every obstacle polygon."""
    return all(polygon_distance_m(moved_xy, polygon_xy) >= distance_m for polygon_xy, distance_m in obstacles)


def _other(arm: str) -> str:
    return "right" if arm == "left" else "left"


def _triple(v: Array) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))
