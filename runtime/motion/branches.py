"""IK branches of a pre-grasp pose, chosen for the grasp and the lift that follow it.

A 6-DoF arm reaches most poses in several configurations (elbow up or down, the wrist one way
or the other: its IK branches). The approach to a pre-grasp pose ends on the branch that the
chain from the arm's current joints leads to (Eq. 8's progressive IK), and the grasp and the
lift then start from it, along straight Cartesian lines. From some branches those lines cross a
singularity: P2's right arm, grasping a lying mug's handle 28 cm out on its side, reaches the
pre-grasp and the grasp, but lifting the mug 9 cm from there turns the elbow over (joint 3 by
4.65 rad); from five of the pre-grasp's other seven branches the same grasp and lift chain
without a flip. :func:`approach_for` keeps the natural approach wherever the lines ahead chain
from its end, and otherwise reaches the nearest branch from which they do through joint space
(the hand is still clear of the object, as :func:`~vlbc.runtime.motion.kinematics.approach_path`
allows).

The branches come from IK seeded at :data:`BRANCH_SEEDS` joint configurations drawn by a
generator of fixed seed: the same goal gives the same branches in every run.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

import numpy as np

from vlbc.compiler.geometry import Array
from vlbc.runtime.motion.kinematics import (
    ArmKinematics,
    UnreachablePoseError,
    approach_path,
    ik_path,
    interpolate_poses,
    joint_line,
)

log = logging.getLogger(__name__)

PathCheck = Callable[[Array], bool]
"""A check of a joint path (m, 6): whether to keep it."""

BRANCH_SEEDS = 48
"""Random joint seeds searched for the branches of a pre-grasp pose."""
BRANCH_SEED = 0
"""The seed of their generator (fixed: reproducible branches)."""
DISTINCT_RAD = 0.2
"""Two IK solutions whose joints all lie within this of each other are one branch."""


def lines_ahead(T_goal: Array, ahead: Sequence[Array], n: int) -> list[Array]:
    """The straight Cartesian poses (4, 4) from ``T_goal`` through each pose of ``ahead`` in turn,
    ``n`` per segment (as the grasp's and the lift's Eq. 8 lines interpolate them)."""
    poses: list[Array] = []
    for T_from, T_to in zip([T_goal, *ahead[:-1]], ahead, strict=True):
        poses.extend(interpolate_poses(T_from, T_to, n))
    return poses


def chains(kin: ArmKinematics, q_start: Array, poses: Sequence[Array]) -> bool:
    """Whether ``poses`` are reached one after the other from ``q_start`` without a joint flip."""
    try:
        ik_path(kin, poses, q_start)
    except UnreachablePoseError:
        return False
    return True


def _kept(kin: ArmKinematics, line: Array, poses: Sequence[Array], keep: PathCheck | None) -> bool:
    """Whether ``poses`` chain from the end of the joint-space ``line`` (n, 6) without a flip,
    and ``keep`` (where given) keeps the line and the chain."""
    try:
        chain = ik_path(kin, poses, line[-1])  # (m, 6)
    except UnreachablePoseError:
        return False
    return keep is None or keep(np.vstack([line, chain]))


def ik_branches(kin: ArmKinematics, T_goal: Array, q_near: Array, n_seeds: int = BRANCH_SEEDS) -> list[Array]:
    """The distinct IK solutions (6,) of ``T_goal`` found from seeded random starts, the nearest
    to ``q_near`` (in the largest joint difference) first."""
    rng = np.random.default_rng(BRANCH_SEED)
    found: list[Array] = []
    for q_seed in rng.uniform(kin.lower_rad, kin.upper_rad, size=(n_seeds, kin.n_joints)):
        try:
            q_rad = kin.ik(T_goal, q_seed, q_posture=q_seed, restarts=0).q_rad
        except UnreachablePoseError:
            continue
        if all(float(np.abs(q_rad - other).max()) > DISTINCT_RAD for other in found):
            found.append(q_rad)
    return sorted(found, key=lambda q: float(np.abs(q - q_near).max()))


def approach_for(
    kin: ArmKinematics,
    T_start: Array,
    T_goal: Array,
    n: int,
    q_start: Array,
    ahead: Sequence[Array] = (),
    then: Sequence[Array] = (),
    keep: PathCheck | None = None,
) -> Array:
    """A free-space approach to a pre-grasp pose that ends on a branch the skills ahead can follow.

    Args:
        kin: the arm.
        T_start: the approach's start pose (4, 4), normally ``kin.fk(q_start)``.
        T_goal: the pre-grasp pose (4, 4).
        n: waypoints per segment, >= 1.
        q_start: configuration at the start (6,).
        ahead: the goals (4, 4) the next skills reach from the pre-grasp along straight lines
            (the grasp, the lift); empty: the approach of :func:`approach_path`.
        then: poses (4, 4) reached after the lines ahead, in order (the demo's motion while the
            arm holds the object); a branch from which they chain too is preferred.
        keep: a check of another branch's joint path (m, 6): the joint-space line to it and the
            chain from it (e.g. the links above the table); None: any path is kept.

    Returns:
        Joint waypoints (n, 6): :func:`approach_path`'s where the lines ahead (and ``then``)
        chain from its end (or from no branch at all), else a joint-space line to the nearest
        branch they chain from (with ``then`` where one does, else without).

    Raises:
        UnreachablePoseError: the pre-grasp pose itself is unreachable.
    """
    path = approach_path(kin, T_start, T_goal, n, q_start)  # (n, 6)
    if not ahead:
        return path
    line = lines_ahead(T_goal, ahead, n)
    branches: list[Array] | None = None
    goals = [(line + list(then), "the held motion chains")] if then else []
    for poses, what in [*goals, (line, "the grasp and lift chain")]:
        if chains(kin, path[-1], poses):
            return path
        branches = ik_branches(kin, T_goal, q_start) if branches is None else branches
        for q_goal in branches:
            to_branch = joint_line(q_start, q_goal, n)  # (n, 6)
            if _kept(kin, to_branch, poses, keep):
                log.info("%s arm: pre-grasp on another IK branch, from which %s", kin.arm, what)
                return to_branch
    return path
