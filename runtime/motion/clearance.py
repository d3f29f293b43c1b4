"""Clearance of an arm's links from the other objects on the table (part of Eq. 9).

Eq. 9 lifts and pulls back a pre-grasp goal so that the gripper clears its own object. It says
nothing of the arm behind the gripper. A demo recorded on one platform and run on another
(``--robot``) keeps its grasps' directions, and another body reaching the same grasp can lay
its forearm across the table: P2 reaching unscrew+pouring's bottle from the side, as P1's
left arm did in the demo, lays its forearm on the mug, 7-17 mm deep, and MuJoCo's contact
then diverges (5 of 10 episodes at stop 26).

This module checks an arm's links (the capsules the robot description draws between its joints)
against the perceived objects (each a box: the anchor's centre and robust extent, from the table
up), and searches, for a round object (one whose grasp may turn about its vertical axis without
changing the grasp), the smallest turn of the approach, the grasp and the lift about the
object's axis whose links clear every other object by :data:`CLEARANCE_M`.

The gripper is not checked (it is at its own object, by design); nor is the other arm.

The same search keeps the demo's motion while the arm holds the object within the joint limits.
The approach first ends on an IK branch of the pre-grasp from which the grasp, the lift and that
held motion chain (:func:`~vlbc.runtime.motion.branches.approach_for`'s ``then``): ALOHA's pour,
from the natural branch, turned its wrist roll past +-180 deg (9 of 10 pours at stop 27), and
P2's plugpen push and reorient's mirrored turn met an elbow flip. Where no branch does, a
parallel gripper, which cannot tell its fingers apart, may take the grasp with the hand turned
half a turn about its approach axis (:data:`~vlbc.runtime.motion.mirror.HALF_TURN`): it holds
the object as the demo's did, and the round object's turns are tried with it.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from vlbc.compiler.geometry import Array, invert_transform
from vlbc.runtime.motion.adaptation import vertical_turn
from vlbc.runtime.motion.branches import PathCheck, approach_for, lines_ahead
from vlbc.runtime.motion.kinematics import ArmKinematics, UnreachablePoseError, ik_path
from vlbc.runtime.motion.mirror import HALF_TURN
from vlbc.runtime.perception.anchors import ObjectAnchor

log = logging.getLogger(__name__)

CLEARANCE_M = 0.01
"""The least distance kept between a link's surface and an object's box."""
SAMPLES_PER_LINK = 9
"""Points along each link's axis at which its distance to a box is taken."""
TURN_STEP_RAD = float(np.deg2rad(15.0))
"""The step of the turns tried about a round object's axis."""
MAX_TURN_RAD = float(np.deg2rad(90.0))
"""The largest turn tried (a quarter turn each way)."""
TABLE_CLEARANCE_M = 0.005
"""The least height kept between a link's surface and the table top on another IK branch."""
SLIM_LINKS_FROM = 3
"""Links from this index on are drawn 0.8 times as thick (as :mod:`~vlbc.runtime.sim.mjcf` draws them)."""


class Obstacle(NamedTuple):
    """A perceived object as an axis-aligned box standing on the table."""

    name: str
    lower_m: Array  # (3,)
    upper_m: Array  # (3,)


class Contact(NamedTuple):
    """The closest a link of a configuration comes to an obstacle (negative: it goes in)."""

    link: int
    obstacle: str
    distance_m: float


def obstacle_from_anchor(name: str, anchor: ObjectAnchor, table_z_m: float = 0.0) -> Obstacle:
    """The box of an object seen at ``anchor``: its centre and extent, down to the table."""
    half_m = 0.5 * np.asarray(anchor.extent_m, dtype=float)  # (3,)
    lower_m = anchor.position_m - half_m
    upper_m = anchor.position_m + half_m
    lower_m[2] = min(float(lower_m[2]), table_z_m)
    return Obstacle(name, lower_m, upper_m)


def link_segments(kin: ArmKinematics, q_rad: Array) -> list[tuple[Array, Array, float]]:
    """Each link's axis ends (3,), (3,) in the world and its radius, for configuration ``q_rad``.

    Link i runs from joint i's origin to joint i+1's (the last one to the flange), as the
    MuJoCo model draws it.
    """
    pin.forwardKinematics(kin.model, kin.data, np.asarray(q_rad, dtype=float))
    model = kin.description.arm_model
    ends = [np.array(kin.data.oMi[i + 1].translation) for i in range(kin.n_joints)]
    T_world_last = np.array(kin.data.oMi[kin.n_joints].homogeneous)
    ends.append((T_world_last @ np.append(np.asarray(model.flange.xyz, dtype=float), 1.0))[:3])
    radius_m = model.link_radius_m
    return [
        (ends[i], ends[i + 1], radius_m * (0.8 if i >= SLIM_LINKS_FROM else 1.0)) for i in range(kin.n_joints)
    ]


def _point_box_distance_m(p_m: Array, box: Obstacle) -> float:
    """Distance from a point (3,) to a box: 0 inside it."""
    gap_m = np.maximum(box.lower_m - p_m, 0.0) + np.maximum(p_m - box.upper_m, 0.0)  # (3,)
    return float(np.linalg.norm(gap_m))


def segment_box_distance_m(p0_m: Array, p1_m: Array, box: Obstacle) -> float:
    """Distance (sampled along the segment) from a segment's axis to a box."""
    ts = np.linspace(0.0, 1.0, SAMPLES_PER_LINK)
    return min(_point_box_distance_m(p0_m + t * (p1_m - p0_m), box) for t in ts)


def closest_contact(kin: ArmKinematics, q_rad: Array, obstacles: Sequence[Obstacle]) -> Contact | None:
    """The closest any link of ``q_rad`` comes to any obstacle (link surface to box); None
    without obstacles."""
    best: Contact | None = None
    for i, (p0, p1, radius_m) in enumerate(link_segments(kin, q_rad)):
        for box in obstacles:
            d = segment_box_distance_m(p0, p1, box) - radius_m
            if best is None or d < best.distance_m:
                best = Contact(i, box.name, d)
    return best


def path_clearance(kin: ArmKinematics, path: Array, obstacles: Sequence[Obstacle]) -> Contact | None:
    """The closest contact over the configurations (n, 6) of a path; None without obstacles."""
    contacts = [c for q in path if (c := closest_contact(kin, q, obstacles)) is not None]
    return min(contacts, key=lambda c: c.distance_m, default=None)


def above_table(kin: ArmKinematics, path: Array, table_z_m: float = 0.0) -> bool:
    """Whether every link of every configuration of ``path`` (m, 6) keeps
    :data:`TABLE_CLEARANCE_M` above the table top."""
    for q_rad in path:
        for p0_m, p1_m, radius_m in link_segments(kin, q_rad):
            if min(p0_m[2], p1_m[2]) - radius_m < table_z_m + TABLE_CLEARANCE_M:
                return False
    return True


def clears(contact: Contact | None) -> bool:
    """Whether a path's closest contact keeps :data:`CLEARANCE_M`."""
    return contact is None or contact.distance_m >= CLEARANCE_M


def turn_candidates_rad() -> list[float]:
    """0, then +-15 deg, +-30 deg, ... up to +-90 deg: the smallest turns first."""
    steps = round(MAX_TURN_RAD / TURN_STEP_RAD)
    out = [0.0]
    for k in range(1, steps + 1):
        out.extend([k * TURN_STEP_RAD, -k * TURN_STEP_RAD])
    return out


def turn_about(T_world: Array, pivot_m: Array, angle_rad: float) -> Array:
    """A pose (4, 4) turned by ``angle_rad`` about the vertical axis through ``pivot_m`` (3,)."""
    return vertical_turn(pivot_m, angle_rad) @ T_world


class ClearApproach(NamedTuple):
    """An approach's joint waypoints (n, 6), the turn about the object's axis it was planned for,
    its closest contact (None: no obstacles) and whether the hand is turned half a turn about
    its approach axis (:data:`~vlbc.runtime.motion.mirror.HALF_TURN`, after the turn)."""

    path: Array
    turn_rad: float
    contact: Contact | None
    half_turn: bool = False


def tcp_turn(T_world_grasp: Array, pivot_m: Array | None, turn_rad: float, half_turn: bool = False) -> Array:
    """The turn (4, 4) about the vertical axis through ``pivot_m`` (3,), in the frame of the grasp
    pose ``T_world_grasp`` (4, 4), then the hand's half turn where ``half_turn``:
    ``T_world_grasp @ tcp_turn(...)`` is the grasp turned about the object, and any later pose of
    the hand holding it, times the same, holds it where the unturned one would."""
    T_tcp = np.eye(4)
    if pivot_m is not None and turn_rad != 0.0:
        T_tcp = invert_transform(T_world_grasp) @ vertical_turn(pivot_m, turn_rad) @ T_world_grasp
    return T_tcp @ HALF_TURN if half_turn else T_tcp


class Approach(NamedTuple):
    """What a pre-grasp approach is planned for (:func:`clear_approach`'s arguments)."""

    kin: ArmKinematics
    T_start: Array  # (4, 4)
    T_goal: Array  # (4, 4) the pre-grasp
    n: int
    q_start: Array  # (6,)
    ahead: Sequence[Array]  # (4, 4) each: the grasp, the lift
    held: Sequence[Array]  # (4, 4) each: the demo's motion while holding
    obstacles: Sequence[Obstacle]

    def turned(self, pivot_m: Array | None, turn_rad: float, half_turn: bool) -> Approach:
        """The same approach with the grasp turned about ``pivot_m`` (then the hand's half turn
        where ``half_turn``): the pre-grasp, the goals ahead and the held motion."""
        goals = _turned_goals(self.T_goal, self.ahead, pivot_m, turn_rad, half_turn)
        T_turn = tcp_turn(self.ahead[0] if self.ahead else self.T_goal, pivot_m, turn_rad, half_turn)
        return self._replace(T_goal=goals[0], ahead=goals[1:], held=[T @ T_turn for T in self.held])


def _on_table(a: Approach) -> PathCheck:
    """The check that keeps a path's links above the table."""
    return lambda path: above_table(a.kin, path)


def _turned_plan(a: Approach) -> ClearApproach:
    """The approach to ``a.T_goal`` and the closest contact of it, the lines ahead and the motion
    holding the object (``a.held``, chained from the lines' end) with the obstacles.

    Raises:
        UnreachablePoseError: the pre-grasp pose, the lines ahead or the held motion are
            unreachable, or need a joint flip, or the held motion lays a link on the table.
    """
    kin = a.kin
    path = approach_for(kin, a.T_start, a.T_goal, a.n, a.q_start, a.ahead, a.held, _on_table(a))  # (n, 6)
    lines = ik_path(kin, lines_ahead(a.T_goal, a.ahead, a.n), path[-1]) if a.ahead else np.empty((0, 6))
    q_end = lines[-1] if len(lines) else path[-1]
    carried = ik_path(kin, list(a.held), q_end) if a.held else np.empty((0, 6))
    if a.held and not above_table(kin, carried):
        reason = "the held motion lays a link on the table"
        raise UnreachablePoseError(kin.arm, a.held[0][:3, 3], 0.0, 0.0, 0, reason)
    return ClearApproach(path, 0.0, path_clearance(kin, np.vstack([path, lines, carried]), a.obstacles))


def clear_approach(
    kin: ArmKinematics,
    T_start: Array,
    T_goal: Array,
    n: int,
    q_start: Array,
    ahead: Sequence[Array],
    obstacles: Sequence[Obstacle],
    pivot_m: Array | None = None,
    held: Sequence[Array] = (),
) -> ClearApproach:
    """A pre-grasp approach whose links clear the obstacles, and so do the grasp's and lift's
    after it and the demo's motion while the arm holds the object.

    Args:
        kin: the arm.
        T_start: the approach's start pose (4, 4).
        T_goal: the pre-grasp pose (4, 4).
        n: waypoints per segment, >= 1.
        q_start: configuration at the start (6,).
        ahead: the goals (4, 4) the next skills reach from the pre-grasp (the grasp, the lift).
        obstacles: the other objects.
        pivot_m: a round object's centre (3,): the grasp may turn about the vertical axis through
            it (:func:`turn_candidates_rad`, the smallest turn that clears first); None: no turn.
        held: the demo's TCP poses (4, 4) while the arm holds the object after the lift (a
            turned grasp turns them by :func:`tcp_turn` of the grasp, the first of ``ahead``).
            Where they chain only past a joint flip from the unturned grasp, the hand's half turn
            is tried (:func:`_holding_plan`).

    Returns:
        The first plan that clears (and whose held motion chains, where the unturned one's
        does or a turned one's can); where none does, the unturned one
        (:func:`~vlbc.runtime.motion.branches.approach_for`'s).

    Raises:
        UnreachablePoseError: the unturned pre-grasp pose is unreachable.
    """
    a = Approach(kin, T_start, T_goal, n, q_start, ahead, held, obstacles)
    if not obstacles and not held:
        return ClearApproach(approach_for(kin, T_start, T_goal, n, q_start, ahead), 0.0, None)
    plain, held_checked = _plain_plan(a)
    if held and not held_checked:
        holding = _holding_plan(a, pivot_m)
        how = "a half turn" if holding is not None and holding.half_turn else "a turn"
        outcome = "no turn chains it" if holding is None else f"{how} chains it"
        log.info("%s arm: the held motion needs a joint flip from the unturned grasp; %s", kin.arm, outcome)
        if holding is not None:
            return holding
    if (clears(plain.contact) and (plain.contact is not None or not obstacles)) or pivot_m is None:
        return plain
    found = _first_clear(a if held_checked else a._replace(held=()), pivot_m)
    return plain if found is None else found


def _turned_goals(
    T_goal: Array, ahead: Sequence[Array], pivot_m: Array | None, turn_rad: float, half_turn: bool
) -> list[Array]:
    """The pre-grasp goal and the goals ahead (4, 4) turned about the object's vertical axis
    through ``pivot_m`` (None: not turned), then each the hand's half turn where ``half_turn``."""
    turned = [turn_about(T, pivot_m, turn_rad) if pivot_m is not None else T for T in (T_goal, *ahead)]
    return [T @ HALF_TURN for T in turned] if half_turn else turned


def _first_clear(
    a: Approach, pivot_m: Array | None, half_turn: bool = False, turns_rad: Sequence[float] | None = None
) -> ClearApproach | None:
    """The first of the turns (default: :func:`turn_candidates_rad` past 0) whose plan chains
    (``a.held`` too, turned with the grasp) and clears the obstacles; None: none does."""
    for turn_rad in turn_candidates_rad()[1:] if turns_rad is None else turns_rad:
        try:
            plan = _turned_plan(a.turned(pivot_m, turn_rad, half_turn))
        except UnreachablePoseError:
            continue
        if clears(plan.contact):
            return plan._replace(turn_rad=turn_rad, half_turn=half_turn)
    return None


def _holding_plan(a: Approach, pivot_m: Array | None) -> ClearApproach | None:
    """Where the held motion does not chain from the unturned grasp: the first plan whose held
    motion chains and whose links clear, trying the hand's half turn, then (a round object) the
    turns about its axis with and without it; None: none does."""
    turns_rad = turn_candidates_rad() if pivot_m is not None else [0.0]
    half = _first_clear(a, pivot_m, True, turns_rad)
    if half is not None or pivot_m is None:
        return half
    return _first_clear(a, pivot_m)


def _plain_plan(a: Approach) -> tuple[ClearApproach, bool]:
    """The unturned plan, checked as far as it chains (with the held motion, else without it,
    else :func:`~vlbc.runtime.motion.branches.approach_for`'s approach unchecked: contact None),
    and whether the held motion was checked.

    Raises:
        UnreachablePoseError: the pre-grasp pose is unreachable.
    """
    for held in [a.held, []] if a.held else [[]]:
        try:
            return _turned_plan(a._replace(held=held)), bool(held)
        except UnreachablePoseError:
            continue
    return ClearApproach(approach_for(a.kin, a.T_start, a.T_goal, a.n, a.q_start, a.ahead), 0.0, None), False
