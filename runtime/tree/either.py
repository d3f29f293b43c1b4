"""``arm: either``: the runtime picks the arm of a one-arm task and mirrors the demo for it.

A spec whose skills are all ``arm: either`` compiles to a tree of its demo arm (the IR's
:class:`~vlbc.compiler.tree_ir.EitherIR`). Before its first skill a :class:`ChooseArm` leaf
grounds the deciding object (camera only) and picks the arm:

1. the arm on the object's side of the arms' mirror plane
   (:meth:`~vlbc.runtime.motion.mirror.MirrorPlane.between_arms`; P2: y = 0, left for y > 0);
2. the other arm when the side's arm cannot reach the object: IK, from the arm's current
   joints, of each adapted goal (Eq. 7, with Eq. 9's clearance where it applies) of the skills
   that move towards the object before holding it (approach, grasp, lift);
3. the side's arm when neither reaches (its planning leaf then fails by name).

Picking the demo's arm leaves the tree as compiled. Picking the other arm swaps in the
mirrored tree (:func:`mirrored_tree`: every demo TCP pose mirrored, see
:mod:`vlbc.runtime.motion.mirror`; the arms' names swapped) and the mirrored demo anchors
(Eq. 7's change is then measured against the mirrored demo), and rebuilds the stages after
the leaf from it: every later leaf, repair and retry plans the mirrored motion. The choice is
made once per episode and kept in :attr:`~vlbc.runtime.tree.context.RuntimeContext.arm_choice`;
the leaf's feedback message (in the trace) and the log (``vlbc run -v``) say which arm and why.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from vlbc.compiler.geometry import Array, matrix_to_quat, quat_to_matrix
from vlbc.compiler.spec import ARMS
from vlbc.compiler.tree_ir import NodeIR, PoseSample, SkillIR, TreeIR
from vlbc.runtime.motion.adaptation import adapt_pose, compensate, state_change
from vlbc.runtime.motion.branches import ik_branches
from vlbc.runtime.motion.kinematics import ArmKinematics, UnreachablePoseError, ik_path
from vlbc.runtime.motion.mirror import MirrorPlane
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.tree.context import ArmChoice, RunOptions, RuntimeContext, skill_pose
from vlbc.runtime.tree.leaves import LOST_PATIENCE_S, SkillLeaf

log = logging.getLogger(__name__)


def other_arm(arm: str) -> str:
    """The other arm of a bimanual robot."""
    return ARMS[1 - ARMS.index(arm)]


def side_arm(plane: MirrorPlane, p_world_m: Array, tie: str) -> str:
    """The arm on whose side of ``plane`` a point (3,) lies (``tie`` on the plane itself)."""
    distance_m = plane.signed_distance_m(p_world_m)
    if distance_m == 0.0:
        return tie
    return ARMS[0] if distance_m > 0.0 else ARMS[1]


# --------------------------------------------------------------------------- the mirrored tree


def _mirrored_samples(samples: Sequence[PoseSample], plane: MirrorPlane, half_turn: bool) -> list[PoseSample]:
    out = []
    for sample in samples:
        T = np.eye(4)
        T[:3, :3] = _quat_matrix(sample.quat_wxyz)
        T[:3, 3] = sample.pos_m
        T_mirrored = plane.tcp_pose(T, half_turn)
        out.append(
            PoseSample(
                t_s=sample.t_s,
                pos_m=tuple(float(v) for v in T_mirrored[:3, 3]),
                quat_wxyz=tuple(float(v) for v in matrix_to_quat(T_mirrored[:3, :3])),
            )
        )
    return out


def _quat_matrix(quat_wxyz: Sequence[float]) -> Array:
    return quat_to_matrix(np.asarray(quat_wxyz, dtype=float))


def _renamed(mapping: Mapping[str, object], arm: str, to: str) -> dict[str, object]:
    return {to if key == arm else key: value for key, value in mapping.items()}


def mirrored_skill(skill: SkillIR, plane: MirrorPlane, arm: str, to: str, half_turn: bool = True) -> SkillIR:
    """A one-arm skill of ``arm`` as ``to`` performs it: its demo poses mirrored about ``plane``
    (:meth:`~vlbc.runtime.motion.mirror.MirrorPlane.tcp_pose`, with or without the half turn)."""
    poses = {to if a == arm else a: _mirrored_samples(p, plane, half_turn) for a, p in skill.poses.items()}
    return skill.model_copy(
        update={
            "arms": tuple(to if a == arm else a for a in skill.arms),
            "poses": poses,
            "gripper_events": _renamed(skill.gripper_events, arm, to),
            "grasp_opening_m": _renamed(skill.grasp_opening_m, arm, to),
            "bound_objects": _renamed(skill.bound_objects, arm, to),
        }
    )


def _mirrored_node(node: NodeIR, arm: str, to: str) -> NodeIR:
    name = node.name
    if node.kind == "sequence" and name == f"{arm} arm":
        name = f"{to} arm"
    elif node.kind == "gripper":
        name = name.replace(f" {arm} gripper", f" {to} gripper")
    return node.model_copy(
        update={
            "name": name,
            "arms": tuple(to if a == arm else a for a in node.arms),
            "children": [_mirrored_node(c, arm, to) for c in node.children],
        }
    )


def mirrored_tree(tree: TreeIR, plane: MirrorPlane, to: str, half_turn: bool = True) -> TreeIR:
    """An ``either`` tree as the other arm ``to`` performs it: the same nodes (and node ids).

    Every skill's demo TCP poses are mirrored about ``plane``, and its arms, gripper events,
    grasp openings and bound objects, and the nodes' arms and lane names, name ``to``. The
    result names its arm like a compiled tree (``either`` None): it is not chosen again.

    Raises:
        ValueError: ``tree`` is no ``either`` tree, or ``to`` is its demo arm.
    """
    if tree.either is None or to == tree.either.demo_arm:
        raise ValueError(f"mirrored_tree: {tree.task} is no `either` tree of another arm than {to}")
    arm = tree.either.demo_arm
    return tree.model_copy(
        update={
            "skills": [mirrored_skill(s, plane, arm, to, half_turn) for s in tree.skills],
            "root": _mirrored_node(tree.root, arm, to),
            "either": None,
        }
    )


def mirrored_anchors(anchors: Mapping[str, ObjectAnchor], plane: MirrorPlane) -> dict[str, ObjectAnchor]:
    """Per skill, the demo anchor as the mirrored demo shows it."""
    return {skill: plane.anchor(anchor) for skill, anchor in anchors.items()}


def demo_path(tree: TreeIR, arm: str) -> list[Array]:
    """Every demo TCP pose (4, 4) of a one-arm tree's skills, in order (its segments end to end)."""
    return [skill_pose(s, arm, i) for s in tree.skills if arm in s.arms for i in range(len(s.poses[arm]))]


def pick_half_turn(tree: TreeIR, plane: MirrorPlane, kin: ArmKinematics, q_now: Array) -> bool:
    """Whether an ``either`` tree is mirrored for ``kin``'s arm with the fingers' half turn.

    Each way, the whole mirrored demo path is solved by the runtime's chained IK
    (:func:`~vlbc.runtime.motion.kinematics.ik_path`) from the arm's joints ``q_now``; the way
    whose path keeps the larger least margin to the joint limits is taken (the half turn on a
    tie, or where neither solves it: on P2 it is the exact joint mirror, ``q -> -q``, with the
    demo's own margins). Least joint travel chose ``M T M`` for upright's left-arm demo (the
    homes are each other's ``M T M``), whose wrist then ran within 5 deg of joint 6's limit:
    33 of 40 jittered placements planned their approach, grasp and lift, against 40 of 40 with
    the half turn (and for the demo arm).
    """
    assert tree.either is not None
    poses = demo_path(tree, tree.either.demo_arm)
    margin_rad: dict[bool, float] = {}
    for half_turn in (True, False):
        try:
            path = ik_path(kin, [plane.tcp_pose(T, half_turn) for T in poses], q_now)  # (N, 6)
        except UnreachablePoseError:
            continue
        margin_rad[half_turn] = float(np.min(np.minimum(path - kin.lower_rad, kin.upper_rad - path)))
    return max(margin_rad, key=margin_rad.__getitem__) if margin_rad else True


# --------------------------------------------------------------------------- the choice


def first_goals(
    tree: TreeIR, demo_anchors: Mapping[str, ObjectAnchor], seen: ObjectAnchor, options: RunOptions
) -> list[tuple[str, Array]]:
    """The goals (skill, T_world_tcp (4, 4)) of a tree's leading state-conditioned skills for an
    object seen at ``seen`` (approach, grasp, lift): each skill's demo end pose moved by Eq. 7's
    change from its demo anchor to ``seen``, with Eq. 9's clearance on a pre-grasp goal when
    compensation is on (as the Adapt and Compensate leaves will make them)."""
    goals = []
    settings = tree.settings
    tol = settings.geometry_m if options.state_aware else np.inf
    for skill in tree.skills:
        if skill.type != "SC":
            break
        change = state_change(demo_anchors[skill.name], seen, tol, use_yaw=options.state_aware)
        for arm in skill.arms:
            T_goal = adapt_pose(change, skill_pose(skill, arm, -1))
            if skill.pregrasp and options.collision_compensation:
                T_goal = compensate(T_goal, settings.compensation_base_m, settings.compensation_z_m)
            goals.append((skill.name, T_goal))
    return goals


def unreachable_goal(kin: ArmKinematics, q_now: Array, goals: Sequence[tuple[str, Array]]) -> str | None:
    """The first goal's skill that ``kin`` finds no IK for, chained from ``q_now`` (None: all reached).

    Where the chain from the first goal's natural solution misses a later goal, the first goal's
    other IK branches are tried (:func:`~vlbc.runtime.motion.branches.ik_branches`), as the
    pre-grasp approach would (:func:`~vlbc.runtime.motion.branches.approach_for`).
    """
    missed = _first_missed(kin, q_now, goals)
    if missed is None or missed == goals[0][0]:
        return missed
    for q_first in ik_branches(kin, goals[0][1], q_now):
        if _first_missed(kin, q_first, goals[1:]) is None:
            return None
    return missed


def _first_missed(kin: ArmKinematics, q_now: Array, goals: Sequence[tuple[str, Array]]) -> str | None:
    """The first goal's skill with no IK, each goal solved from the previous solution."""
    q = q_now
    for skill, T_goal in goals:
        try:
            q = kin.ik(T_goal, q).q_rad
        except UnreachablePoseError:
            return skill
    return None


@dataclass(frozen=True)
class ArmVariant:
    """An ``either`` tree as one arm performs it.

    Attributes:
        arm: the arm.
        tree: the compiled tree (the demo arm) or its mirror (the other arm).
        demo_anchors: per skill, the demo anchor (mirrored with the tree).
        half_turn: how the tree was mirrored (:func:`pick_half_turn`); None: not mirrored.
    """

    arm: str
    tree: TreeIR
    demo_anchors: dict[str, ObjectAnchor]
    half_turn: bool | None


def arm_variant(
    ctx: RuntimeContext,
    arm: str,
    plane: MirrorPlane,
    compiled: tuple[TreeIR, Mapping[str, ObjectAnchor]] | None = None,
) -> ArmVariant:
    """An ``either`` tree as ``arm`` performs it: ``compiled`` (the compiled tree and its demo
    anchors), by default ``ctx.tree`` and ``ctx.demo_anchors``."""
    tree, anchors = compiled if compiled is not None else (ctx.tree, ctx.demo_anchors)
    assert tree.either is not None
    if arm == tree.either.demo_arm:
        return ArmVariant(arm, tree, dict(anchors), None)
    half_turn = pick_half_turn(tree, plane, ctx.kinematics[arm], ctx.io.arm_q(arm))
    mirrored = mirrored_tree(tree, plane, arm, half_turn)
    return ArmVariant(arm, mirrored, mirrored_anchors(anchors, plane), half_turn)


def choose_arm(ctx: RuntimeContext, seen: ObjectAnchor, plane: MirrorPlane) -> tuple[ArmChoice, ArmVariant]:
    """Which arm performs an ``either`` tree (``ctx.tree``) for an object seen at ``seen``, and how.

    The arm on the object's side of ``plane`` when its leading goals are reachable
    (:func:`first_goals`, :func:`unreachable_goal`), else the other arm when its are, else the
    side's arm.
    """
    tree = ctx.tree
    assert tree.either is not None
    side = side_arm(plane, seen.position_m, tree.either.demo_arm)
    distance_m = plane.signed_distance_m(seen.position_m)
    misses: dict[str, str] = {}
    for arm in (side, other_arm(side)):
        variant = arm_variant(ctx, arm, plane)
        goals = first_goals(variant.tree, variant.demo_anchors, seen, ctx.options)
        missed = unreachable_goal(ctx.kinematics[arm], ctx.io.arm_q(arm), goals)
        if missed is None:
            reason = f"the {side} arm cannot reach its {misses[side]} goal" if misses else "it reaches it"
            return ArmChoice(arm, variant.half_turn, side, distance_m, reason), variant
        misses[arm] = missed
    other = other_arm(side)
    reason = f"neither arm reaches it ({side}: {misses[side]} goal, {other}: {misses[other]} goal); it tries"
    variant = arm_variant(ctx, side, plane)
    return ArmChoice(side, variant.half_turn, side, distance_m, reason), variant


class SightingLeaf(SkillLeaf):
    """A leaf that grounds an object before it acts, looking again at camera rate while it is
    not seen (up to ``LOST_PATIENCE_S``, then the loss is its named failure)."""

    failure_class = "perception"

    def initialise(self) -> None:
        self._t0 = self._next_s = self.ctx.io.time_s

    def sight(self, obj: str) -> ObjectAnchor | None:
        """``obj``'s anchor now; None while the leaf waits to look again (it stays RUNNING).

        Raises:
            ObjectLostError: ``obj`` not seen for ``LOST_PATIENCE_S``.
        """
        if self.ctx.io.time_s + 1e-9 < self._next_s:
            return None
        try:
            return self.ctx.perceive(obj)
        except ObjectLostError as exc:
            if self.ctx.io.time_s - self._t0 >= LOST_PATIENCE_S:
                raise
            self._next_s = self.ctx.io.time_s + self.ctx.options.camera_period_s
            self.feedback_message = f"looking for {obj} again: {exc}"
            return None


class ChooseArm(SightingLeaf):
    """Ground an ``either`` tree's object, pick the arm (see the module) and, for the other arm
    than the demo's, swap in the mirrored tree.

    Args:
        name: the node's name.
        ctx: the episode context (its ``tree``, ``demo_anchors`` and ``arm_choice`` are set here).
        skill: the tree's first skill (the leaf grounds its object for it).
        rebuild: builds the stages after the leaf from ``ctx.tree`` (called after a mirror).
        plane: the arms' mirror plane.

    Attributes:
        compiled: the compiled tree and its demo anchors, as the context held them when the leaf
            was made (the other-arm fallback, :mod:`vlbc.runtime.tree.armswitch`, mirrors them).
    """

    def __init__(
        self,
        name: str,
        ctx: RuntimeContext,
        skill: SkillIR,
        rebuild: Callable[[], None],
        plane: MirrorPlane,
    ) -> None:
        super().__init__(name, ctx, skill)
        self.rebuild = rebuild
        self.plane = plane
        self.compiled: tuple[TreeIR, Mapping[str, ObjectAnchor]] = (ctx.tree, dict(ctx.demo_anchors))

    def act(self) -> Status:
        if self.ctx.arm_choice is not None:
            self.feedback_message = self.ctx.arm_choice.describe()
            return Status.SUCCESS
        assert self.ctx.tree.either is not None
        seen = self.sight(self.ctx.tree.either.object)
        if seen is None:
            return Status.RUNNING
        choice, variant = choose_arm(self.ctx, seen, self.plane)
        self.ctx.arm_choice = choice
        if choice.mirrored:
            self.ctx.tree, self.ctx.demo_anchors = variant.tree, variant.demo_anchors
            self.rebuild()
        self.feedback_message = choice.describe()
        log.info("%s: %s", self.ctx.tree.task, self.feedback_message)
        return Status.SUCCESS


def arm_choice_of(root: Behaviour) -> ArmChoice | None:
    """The arm choice of the tree under ``root`` (None: no ``either`` tree, or not chosen yet)."""
    leaf = next((b for b in root.iterate() if isinstance(b, ChooseArm)), None)
    return None if leaf is None else leaf.ctx.arm_choice
