"""The other-arm fallback of an ``arm: either`` tree (failure-aware recovery).

:class:`~vlbc.runtime.tree.either.ChooseArm` picks the arm once, from where the object lies.
The picked arm can still fail to take it: its grasp retries run out (closed on nothing or on
an edge, the lift left the object behind, no grasp path), or an approach, grasp or lift finds
no path (a named ``planning/IK`` failure). Where either arm may do the task, an
:class:`OtherArm` decorator around each of the tree's stages then hands the task to the other
arm, once per episode:

1. the failed arm opens its gripper, lifts its TCP clear and goes back to its ready posture
   (the retries' retreat), out of the camera's view of the object;
2. a :class:`SwitchArm` leaf grounds the object again (camera only) and, when the other arm
   finds IK for its adapted approach, grasp and lift goals
   (:func:`~vlbc.runtime.tree.either.first_goals`), swaps in the other arm's variant of the
   compiled tree (:func:`~vlbc.runtime.tree.either.arm_variant`: the demo mirrored, or as
   recorded) as ``ctx.tree`` with its demo anchors, and clears the skills' blackboard keys;
   where it finds none, the leaf fails by name (the first arm's failure and the other's miss);
3. the stage is rebuilt from the new tree from its first skill on: the approach (with its
   re-observation), the grasp (with its own retries), the lift (with its hold check) and the
   rest.

The line: only before the object is held and lifted. The fallback answers failures of the
tree's leading state-conditioned skills (approach, grasp, lift: those
:func:`~vlbc.runtime.tree.either.first_goals` adapts) and is disarmed for good once a later
skill has started, i.e. once the lift's hold check judged the object up with the gripper. From
then on the arm carries, turns and sets it down; a drop there is the drop check's (the same
arm takes it again), and a failure there fails by name: the object no longer lies as the other
arm's mirrored demo starts.

The switch is a :class:`~vlbc.runtime.tree.context.Repair` with cause :data:`OTHER_ARM`;
``ctx.arm_choice`` becomes the other arm with the reason (which arm failed which skill, and
how), and the :class:`~vlbc.runtime.tree.either.ChooseArm` leaf's feedback (so the trace) says
it. It is part of the recovery: off with ``--no-recovery`` (``RunOptions.grasp_retries`` 0),
``--no-repair`` and ``--no-closed-loop``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from vlbc.compiler.tree_ir import SkillIR, TreeIR
from vlbc.runtime.tree.context import ArmChoice, LeafFailure, Repair, RunOptions, RuntimeContext, xyz
from vlbc.runtime.tree.either import (
    ChooseArm,
    SightingLeaf,
    arm_variant,
    first_goals,
    other_arm,
    side_arm,
    unreachable_goal,
)
from vlbc.runtime.tree.leaves import SkillLeaf

log = logging.getLogger(__name__)

OTHER_ARM = "other arm"
"""The repair cause of a task handed to the other arm."""
FALLBACK_CLASSES = ("planning/IK", "execution/grasp")
"""The failure classes the fallback answers (no path or no reach; a grasp that did not hold)."""

Retreat = Callable[[SkillIR, str], list[Behaviour]]
"""Builds the steps that open an arm's gripper and take it back to its ready posture, planned in
a skill's namespace: (skill, arm)."""


def fallback_on(options: RunOptions) -> bool:
    """Whether the run's recovery includes the other-arm fallback (off without grasp retries,
    ``--no-recovery``, or without the closed loop's repair)."""
    return options.retries_left(0)


def taking_skills(tree: TreeIR) -> tuple[str, ...]:
    """The skills that take the object before it is held and lifted: the tree's leading
    state-conditioned skills (approach, grasp, lift), whose goals the arm choice checks."""
    names = []
    for skill in tree.skills:
        if skill.type != "SC":
            break
        names.append(skill.name)
    return tuple(names)


class SwitchArm(SightingLeaf):
    """Ground the object again and hand the task to the other arm (see the module).

    Args:
        name: the node's name.
        ctx: the episode context (its ``tree``, ``demo_anchors`` and ``arm_choice`` are set here).
        skill: the skill the first arm failed.
        failure: that failure.
        choose: the tree's arm-choice leaf (the compiled tree; its feedback tells the switch).
        rebuild: builds the stage anew from ``ctx.tree`` (called after the switch).
    """

    def __init__(
        self,
        name: str,
        ctx: RuntimeContext,
        skill: SkillIR,
        failure: LeafFailure,
        choose: ChooseArm,
        rebuild: Callable[[], None],
    ) -> None:
        super().__init__(name, ctx, skill)
        self.failure = failure
        self.choose = choose
        self.rebuild = rebuild

    def act(self) -> Status:
        tree, _ = self.choose.compiled
        assert tree.either is not None and self.ctx.arm_choice is not None
        seen = self.sight(tree.either.object)
        if seen is None:
            return Status.RUNNING
        failed, plane = self.ctx.arm_choice.arm, self.choose.plane
        arm = other_arm(failed)
        variant = arm_variant(self.ctx, arm, plane, self.choose.compiled)
        goals = first_goals(variant.tree, variant.demo_anchors, seen, self.ctx.options)
        missed = unreachable_goal(self.ctx.kinematics[arm], self.ctx.io.arm_q(arm), goals)
        what = f"the {failed} arm failed {self.failure.skill} ({self.failure.message})"
        if missed is not None:
            miss = f"the other-arm fallback found no IK for the {arm} arm's {missed} goal"
            return self.fail(self.failure.failure_class, f"{what}; {miss}")
        side = side_arm(plane, seen.position_m, tree.either.demo_arm)
        reason = f"{what}; the {arm} arm takes over (other-arm fallback)"
        choice = ArmChoice(arm, variant.half_turn, side, plane.signed_distance_m(seen.position_m), reason)
        self.ctx.arm_choice = choice
        self.ctx.tree, self.ctx.demo_anchors = variant.tree, variant.demo_anchors
        clear_skill_keys(variant.tree)
        self.rebuild()
        self.feedback_message = self.choose.feedback_message = choice.describe()
        log.info("%s: %s", variant.tree.task, self.feedback_message)
        return Status.SUCCESS


def clear_skill_keys(tree: TreeIR) -> None:
    """Unset every blackboard key of the tree's skills and objects (a fresh start's blackboard):
    the other arm's stage plans, watches and adapts from what it observes itself."""
    prefixes = ("/objects/", *(f"/{s.name}/" for s in tree.skills))
    for key in [k for k in py_trees.blackboard.Blackboard.storage if k.startswith(prefixes)]:
        py_trees.blackboard.Blackboard.unset(key)


class OtherArm(py_trees.decorators.Decorator):
    """Hand an ``either`` tree's stage to the other arm when the picked arm fails to take the
    object (see the module); at most once.

    Args:
        name: node name.
        holder: a one-child sequence holding the stage (the repair target).
        ctx: the episode context.
        choose: the tree's arm-choice leaf.
        build_stage: builds the stage from ``ctx.tree``.
        retreat: builds the failed arm's release and retreat.
    """

    def __init__(
        self,
        name: str,
        holder: py_trees.composites.Sequence,
        ctx: RuntimeContext,
        choose: ChooseArm,
        build_stage: Callable[[], Behaviour],
        retreat: Retreat,
    ) -> None:
        super().__init__(name=name, child=holder)
        self.holder = holder
        self.ctx = ctx
        self.choose = choose
        self.build_stage = build_stage
        self.retreat = retreat
        self.armed = True
        self._since = 0

    def initialise(self) -> None:
        self._since = len(self.ctx.failures)

    def update(self) -> Status:
        status = self.decorated.status
        if not self.armed:
            return status
        if status == Status.FAILURE:
            failure = self._answered()
            if failure is not None:
                self._switch(failure)
                return Status.RUNNING
        elif self._past_the_lift():
            self.armed = False
        return status

    def _past_the_lift(self) -> bool:
        """Whether a skill after the taking skills has started (the object is held and up)."""
        tip = self.decorated.tip()
        return isinstance(tip, SkillLeaf) and tip.skill.name not in taking_skills(self.ctx.tree)

    def _answered(self) -> LeafFailure | None:
        """The stage's failure when the fallback answers it (see the module), else None."""
        choice, failures = self.ctx.arm_choice, self.ctx.failures[self._since :]
        if not fallback_on(self.ctx.options) or choice is None or not failures:
            return None
        last = failures[-1]
        if last.failure_class not in FALLBACK_CLASSES or last.arms != (choice.arm,):
            return None
        return last if last.skill in taking_skills(self.ctx.tree) else None

    def _switch(self, failure: LeafFailure) -> None:
        self.armed = False
        del self.ctx.failures[self._since :]  # answered by the other arm; its own failure counts
        arm, skill = failure.arms[0], self.ctx.tree.skill(failure.skill)
        p_tcp = xyz(self.ctx.kinematics[arm].fk(self.ctx.io.arm_q(arm))[:3, 3])
        self.ctx.repairs.append(Repair(skill.name, self.ctx.io.time_s, 0.0, p_tcp, p_tcp, OTHER_ARM))
        log.info(
            "hand %s to the %s arm at %.2f s: %s", skill.object, other_arm(arm), self.ctx.io.time_s, failure
        )
        steps = self.retreat(skill, arm)
        takeover = py_trees.composites.Sequence(
            f"take {skill.object} with the {other_arm(arm)} arm", memory=True, children=steps
        )

        def rebuild() -> None:
            takeover.replace_child(takeover.children[-1], self.build_stage())

        name = f"ground {skill.object} again and switch to the {other_arm(arm)} arm"
        takeover.add_children(
            [SwitchArm(name, self.ctx, skill, failure, self.choose, rebuild), self.build_stage()]
        )
        self.holder.replace_child(self.holder.children[0], takeover)
        self.holder.stop(Status.INVALID)
        self.feedback_message = f"{failure}; the {other_arm(arm)} arm takes over"
