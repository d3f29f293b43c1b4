"""Instantiate a compiled tree IR as a py_trees tree bound to one episode's context."""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.behaviour import Behaviour

from vlbc.compiler.tree_ir import NodeIR, SkillIR, node_ids
from vlbc.runtime.motion.mirror import MirrorPlane
from vlbc.runtime.tree import leaves, sync
from vlbc.runtime.tree.armswitch import OtherArm
from vlbc.runtime.tree.context import RuntimeContext
from vlbc.runtime.tree.dropcheck import DropCheck
from vlbc.runtime.tree.either import ChooseArm, mirrored_skill
from vlbc.runtime.tree.holdcheck import MIN_LIFT_M, HoldCheck, Note, demo_rise_m
from vlbc.runtime.tree.placecheck import Place, PlaceCheck
from vlbc.runtime.tree.reobserve import GraspRetry, ReObserve

LeafFactory = Callable[[NodeIR, RuntimeContext], Behaviour]

NODE_ID_ATTR = "vlbc_node_id"
PLAN_SUFFIX = ".plan"
RETRY_SUFFIX = ".retry"
HELD_SUFFIX = ".held"
KEPT_SUFFIX = ".kept"
ARM_SUFFIX = ".arm"
OTHER_SUFFIX = ".other"
PLACED_SUFFIX = ".placed"
PLACE_CHECK_ID = "0" + PLACED_SUFFIX
"""The id of the :class:`~vlbc.runtime.tree.placecheck.PlaceCheck`, the last child of the root."""


def node_id_of(behaviour: Behaviour) -> str | None:
    """The stable IR node id (:func:`~vlbc.compiler.tree_ir.node_ids`) a behaviour was built from.

    The runtime-only holder inside a ReObserve decorator has its decorator's id plus
    ``.plan``; behaviours not built from the IR (the replay baseline) have None.
    """
    node_id = getattr(behaviour, NODE_ID_ATTR, None)
    return node_id if isinstance(node_id, str) else None


def _tag(behaviour: Behaviour, node_id: str) -> Behaviour:
    setattr(behaviour, NODE_ID_ATTR, node_id)
    return behaviour


LEAF_CLASSES: dict[str, type[leaves.SkillLeaf]] = {
    "ground": leaves.Ground,
    "adapt": leaves.Adapt,
    "compensate": leaves.Compensate,
    "plan_approach": leaves.PlanApproach,
    "plan_replay": leaves.PlanReplay,
    "time": leaves.TimeTrajectory,
    "follow": leaves.Follow,
    "gripper": leaves.Gripper,
    "wait": sync.WaitFor,
    "signal": sync.SignalDone,
}
"""The leaf class of each IR leaf kind; their ``reads``/``writes`` are the tree IR's
:data:`~vlbc.compiler.tree_ir.LEAF_READS`/:data:`~vlbc.compiler.tree_ir.LEAF_WRITES`."""


def _skill_leaf(cls: type[leaves.SkillLeaf]) -> LeafFactory:
    def make(node: NodeIR, ctx: RuntimeContext) -> Behaviour:
        assert node.skill is not None
        return cls(node.name, ctx, ctx.tree.skill(node.skill))

    return make


def _gripper(node: NodeIR, ctx: RuntimeContext) -> Behaviour:
    assert node.skill is not None
    skill = ctx.tree.skill(node.skill)
    arm = node.arms[0]
    return leaves.Gripper(node.name, ctx, skill, arm, closed=skill.gripper_events[arm] == "close")


def _wait(node: NodeIR, ctx: RuntimeContext) -> Behaviour:
    assert node.skill is not None
    return sync.WaitFor(node.name, ctx, ctx.tree.skill(node.skill), arm=node.arms[0])


LEAF_FACTORIES: dict[str, LeafFactory] = {
    kind: _gripper if cls is leaves.Gripper else _wait if cls is sync.WaitFor else _skill_leaf(cls)
    for kind, cls in LEAF_CLASSES.items()
}


def build_behaviour(node: NodeIR, ctx: RuntimeContext, node_id: str = "0") -> Behaviour:
    """The py_trees behaviour of an IR node and everything below it.

    Args:
        node: the IR node.
        ctx: the episode context.
        node_id: the node's stable id; each behaviour carries it (see :func:`node_id_of`).
    """
    grasp = _grasp_before(node, ctx) if node.kind == "sequence" else None
    if grasp is not None:
        return _hold_check(node, grasp, ctx, node_id)
    carried = _carried_after_lift(node, ctx) if node.kind == "sequence" else {}
    if carried:
        return _drop_check(node, carried, ctx, node_id)
    return _build_plain(node, ctx, node_id)


def _build_plain(node: NodeIR, ctx: RuntimeContext, node_id: str) -> Behaviour:
    """:func:`build_behaviour` without the lift's hold check."""
    if node.kind in ("sequence", "parallel"):
        children = [build_behaviour(c, ctx, f"{node_id}.{i}") for i, c in enumerate(node.children)]
        if node.kind == "sequence":
            return _tag(py_trees.composites.Sequence(node.name, memory=True, children=children), node_id)
        policy = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True)
        return _tag(py_trees.composites.Parallel(node.name, policy=policy, children=children), node_id)
    if node.kind == "reobserve":
        return _tag(_reobserve(node, ctx, node_id), node_id)
    return _tag(LEAF_FACTORIES[node.kind](node, ctx), node_id)


def _reobserve(node: NodeIR, ctx: RuntimeContext, node_id: str) -> Behaviour:
    assert node.skill is not None
    body = node.children[0]

    def rebuild() -> Behaviour:
        return build_behaviour(body, ctx, f"{node_id}.0")

    holder = py_trees.composites.Sequence(f"current plan of {node.skill}", memory=True, children=[rebuild()])
    _tag(holder, node_id + PLAN_SUFFIX)
    skill = ctx.tree.skill(node.skill)
    retry = _grasp_retry(skill, body, ctx, node_id) if "close" in skill.gripper_events.values() else None
    return ReObserve(node.name, holder, ctx, skill, rebuild, retry)


def _grasp_retry(skill: SkillIR, body: NodeIR, ctx: RuntimeContext, node_id: str) -> GraspRetry:
    """The retry of a grasp skill: open, lift clear, the approach skill again (if any), the grasp again.

    The approach is rebuilt with its own re-observation, so the object is watched again while
    the arm comes back; the grasp body runs inside this decorator, which watches the grasp.
    """
    approach = _approach_of(skill, ctx)
    subtrees = _skill_subtrees(ctx.tree.root)
    closing = [a for a, event in sorted(skill.gripper_events.items()) if event == "close"]

    def build(attempt: int) -> Behaviour:
        retry_id = f"{node_id}{RETRY_SUFFIX}{attempt}"
        leaves.forget_clear_views(skill.object)
        steps = _release_and_retreat(ctx, skill, closing, skill)
        if approach is not None:  # re-observed again, as the first time
            approach_node, approach_id = subtrees[approach.name]
            steps.append(build_behaviour(approach_node, ctx, approach_id))
        steps.append(build_behaviour(body, ctx, f"{node_id}.0"))
        name = f"try {skill.name} again (attempt {attempt + 1})"
        return _tag(py_trees.composites.Sequence(name, memory=True, children=steps), retry_id)

    clearance_m = ctx.tree.settings.compensation_base_m
    return GraspRetry(build, approach.name if approach is not None else None, clearance_m)


def _release_and_retreat(
    ctx: RuntimeContext, grasp: SkillIR, arms: list[str], retreat: SkillIR
) -> list[Behaviour]:
    """The first steps of taking an object again: open the arms' grippers (the grasp's), then
    lift each TCP clear and back to its ready posture (planned in ``retreat``'s namespace)."""
    steps: list[Behaviour] = [
        leaves.Gripper(f"open {arm} gripper", ctx, grasp, arm, closed=False) for arm in arms
    ]
    return [
        *steps,
        leaves.PlanRetreat(f"plan lift ({ctx.options.retreat_m * 1000:.0f} mm) and back", ctx, retreat),
        leaves.TimeTrajectory("time with TOPP-RA", ctx, retreat),
        leaves.Follow("follow trajectory", ctx, retreat),
    ]


def _grasp_before(node: NodeIR, ctx: RuntimeContext) -> SkillIR | None:
    """The grasp whose postcondition a skill's subtree checks: it is the first skill after that
    grasp on the same single arm, holds the grasped object and lifts it (its demo TCP rises
    at least ``MIN_LIFT_M``); None for every other subtree."""
    if node.skill is None:
        return None
    skill = ctx.tree.skill(node.skill)
    if len(skill.arms) != 1 or skill.bound_objects.get(skill.arms[0]) != skill.object:
        return None
    if ctx.tree.object(skill.object).anchor == "quantile":  # a cable lifted by its end: most stays down
        return None
    arm = skill.arms[0]
    skills = ctx.tree.skills
    index = next(i for i, s in enumerate(skills) if s.name == skill.name)
    earlier = next((s for s in reversed(skills[:index]) if arm in s.arms), None)
    if earlier is None or earlier.gripper_events.get(arm) != "close" or earlier.object != skill.object:
        return None
    return earlier if demo_rise_m(skill, arm) >= MIN_LIFT_M else None


def _hold_check(node: NodeIR, grasp: SkillIR, ctx: RuntimeContext, node_id: str) -> Behaviour:
    """A lift wrapped in its grasp's postcondition (see :mod:`~vlbc.runtime.tree.holdcheck`)."""
    assert node.skill is not None
    skill = ctx.tree.skill(node.skill)
    arm, check_id = skill.arms[0], node_id + HELD_SUFFIX
    subtrees = _skill_subtrees(ctx.tree.root)
    approach = _approach_of(grasp, ctx)

    def regrasp(attempt: int) -> list[Behaviour]:
        return _take_again(ctx, grasp, arm, skill, (approach, grasp), subtrees)

    def rebuild() -> Behaviour:
        return _build_plain(node, ctx, node_id)

    holder = py_trees.composites.Sequence(f"lift of {skill.name}", memory=True, children=[rebuild()])
    _tag(holder, check_id + PLAN_SUFFIX)
    check = HoldCheck(f"check that {skill.object} came up", holder, ctx, skill, regrasp, rebuild)
    return _tag(check, check_id)


def _take_again(
    ctx: RuntimeContext,
    grasp: SkillIR,
    arm: str,
    retreat: SkillIR,
    taken: tuple[SkillIR | None, ...],
    subtrees: dict[str, tuple[NodeIR, str]],
) -> list[Behaviour]:
    """The steps that take an arm's object again: release and retreat (planned in ``retreat``'s
    namespace), then the subtrees of ``taken`` (its approach, grasp and maybe lift), the grasp
    planning afresh."""
    for key in ("anchor", "trajectory"):
        py_trees.blackboard.Blackboard.unset(f"/{grasp.name}/{key}")
    leaves.forget_clear_views(grasp.object)
    steps = _release_and_retreat(ctx, grasp, [arm], retreat)
    for skill in taken:
        if skill is not None:
            taken_node, taken_id = subtrees[skill.name]
            steps.append(build_behaviour(taken_node, ctx, taken_id))
    return steps


def _carried_after_lift(node: NodeIR, ctx: RuntimeContext) -> dict[str, str]:
    """Per arm of a skill's subtree that carries an object it grasped and lifted before (see
    :func:`_taking_of`), that object; empty for every other subtree (the lift itself has the
    hold check)."""
    if node.skill is None:
        return {}
    skill = ctx.tree.skill(node.skill)
    carried = {}
    for arm in skill.arms:
        held = skill.bound_objects.get(arm)
        taking = _taking_of(skill, arm, ctx) if held is not None else None
        if taking is not None and taking[2].name != skill.name:
            carried[arm] = str(held)
    return carried


def _taking_of(
    skill: SkillIR, arm: str, ctx: RuntimeContext
) -> tuple[SkillIR | None, SkillIR, SkillIR] | None:
    """(approach, grasp, lift) that took the object ``arm`` holds in ``skill``: the arm's last
    close on it before the skill, its approach (if any) and the first skill after it on the arm,
    which lifts it (see :func:`_grasp_before`); None when the object was not taken so."""
    held = skill.bound_objects.get(arm)
    skills = ctx.tree.skills
    index = next(i for i, s in enumerate(skills) if s.name == skill.name)
    grasp_at = next(
        (i for i in range(index - 1, -1, -1) if skills[i].gripper_events.get(arm) == "close"), None
    )
    if grasp_at is None or skills[grasp_at].object != held:
        return None
    lift = next((s for s in skills[grasp_at + 1 : index + 1] if arm in s.arms), None)
    if lift is None or len(lift.arms) != 1 or demo_rise_m(lift, arm) < MIN_LIFT_M:
        return None
    grasp = skills[grasp_at]
    return _approach_of(grasp, ctx), grasp, lift


def _drop_check(node: NodeIR, carried: dict[str, str], ctx: RuntimeContext, node_id: str) -> Behaviour:
    """A carrying skill wrapped in its fingers' watch (see :mod:`~vlbc.runtime.tree.dropcheck`)."""
    assert node.skill is not None
    skill = ctx.tree.skill(node.skill)
    check_id = node_id + KEPT_SUFFIX
    subtrees = _skill_subtrees(ctx.tree.root)

    def regrasp(arm: str, attempt: int) -> list[Behaviour]:
        taking = _taking_of(skill, arm, ctx)
        assert taking is not None
        _, grasp, lift = taking
        return _take_again(ctx, grasp, arm, lift, taking, subtrees)

    def rebuild() -> Behaviour:
        return _build_plain(node, ctx, node_id)

    holder = py_trees.composites.Sequence(f"carry of {skill.name}", memory=True, children=[rebuild()])
    _tag(holder, check_id + PLAN_SUFFIX)
    arms = " and ".join(f"the {arm} gripper keeps {obj}" for arm, obj in carried.items())
    check = DropCheck(f"check that {arms}", holder, ctx, skill, carried, regrasp, rebuild)
    return _tag(check, check_id)


def _approach_of(skill: SkillIR, ctx: RuntimeContext) -> SkillIR | None:
    """The pre-grasp approach right before a grasp skill on the same arms, if any."""
    skills = ctx.tree.skills
    index = next(i for i, s in enumerate(skills) if s.name == skill.name)
    for earlier in reversed(skills[:index]):
        if earlier.arms == skill.arms:
            return earlier if earlier.pregrasp else None
    return None


def _skill_subtrees(root: NodeIR) -> dict[str, tuple[NodeIR, str]]:
    """Each skill's whole subtree (its re-observation, if it has one) with its node id."""
    subtrees: dict[str, tuple[NodeIR, str]] = {}
    for node_id, node in node_ids(root).items():  # depth-first: a re-observation before its body
        if node.kind in ("reobserve", "sequence") and node.skill is not None and node.skill not in subtrees:
            subtrees[node.skill] = (node, node_id)
    return subtrees


def final_places(ctx: RuntimeContext) -> list[Place]:
    """The places whose objects should rest where they were put at the end of the tree: an arm
    opens its gripper on the object it took (grasped and lifted, :func:`_taking_of`), no other
    arm closes in that skill (a hand-over) and no later skill binds the object again."""
    skills, places = ctx.tree.skills, []
    for i, skill in enumerate(skills):
        for arm, event in sorted(skill.gripper_events.items()):
            held = skill.bound_objects.get(arm)
            taking = _taking_of(skill, arm, ctx) if event == "open" and held is not None else None
            handed = any(e == "close" for a, e in skill.gripper_events.items() if a != arm)
            again = any(held in s.bound_objects.values() for s in skills[i + 1 :])
            laid = held is not None and ctx.tree.object(held).anchor == "quantile"  # a cable: no rest pose
            if taking is not None and held is not None and not handed and not again and not laid:
                places.append(Place(skill, arm, held, taking[1]))
    return places


def _place_check(root: Behaviour, ctx: RuntimeContext) -> Behaviour:
    """The tree with its places' postcondition last (see :mod:`~vlbc.runtime.tree.placecheck`):
    added to the root sequence (a root of another kind is put in one first); the tree itself
    when it places nothing."""
    if not final_places(ctx):
        return root
    check_id = PLACE_CHECK_ID
    done = Note("every skill done", lambda: None)
    holder = _tag(
        py_trees.composites.Sequence("judge the places", memory=True, children=[done]), check_id + PLAN_SUFFIX
    )

    def redo(place: Place, attempt: int) -> list[Behaviour] | str:
        return _place_again(ctx, place)

    name = "check that the placed objects rest at their goals"
    check = _tag(PlaceCheck(name, holder, ctx, lambda: final_places(ctx), redo), check_id)
    if not isinstance(root, py_trees.composites.Sequence):
        return py_trees.composites.Sequence(root.name, memory=True, children=[root, check])
    root.add_child(check)
    return root


def _place_again(ctx: RuntimeContext, place: Place) -> list[Behaviour] | str:
    """The fallback of a misplaced object: take it again where it lies (release, retreat, its
    approach, grasp and lift), then the arm's skills after the lift again (the carry, the place,
    the withdrawal); or why it cannot be redone so."""
    skills, arm = ctx.tree.skills, place.arm
    taking = _taking_of(place.skill, arm, ctx)
    assert taking is not None
    approach, grasp, lift = taking
    names = [s.name for s in skills]
    first, at = names.index((approach or grasp).name), names.index(place.skill.name)
    own = [s for s in skills[first:] if arm in s.arms]
    both = next((s.name for s in own if s.arms != (arm,)), None)
    if both is not None:
        return f"{both} moves more arms than the {arm} one: it cannot be redone alone"
    used = next(
        (
            s.name
            for s in skills[at + 1 :]
            if arm not in s.arms and place.object in (s.object, *s.bound_objects.values())
        ),
        None,
    )
    if used is not None:
        return f"{used} used {place.object} after it was placed"
    holding = next((s.name for s in skills[at + 1 :] if arm in s.arms and s.bound_objects.get(arm)), None)
    if holding is not None:
        return f"the {arm} arm holds an object again in {holding}"
    subtrees = _skill_subtrees(ctx.tree.root)  # _take_again forgets its clear views and sizes
    steps = _take_again(ctx, grasp, arm, lift, taking, subtrees)
    for skill in own[own.index(lift) + 1 :]:
        node, node_id = subtrees[skill.name]
        steps.append(build_behaviour(node, ctx, node_id))
    return steps


READY_TOL_RAD = 0.05
"""An arm whose joints all lie this close to its ready (home) posture starts from it."""


def build_tree(ctx: RuntimeContext) -> py_trees.trees.BehaviourTree:
    """The whole runnable tree of ``ctx.tree`` (an ``either`` tree picks its arm first).

    An arm that does not start from its ready posture with its gripper open (the start of a
    trial of a long-duration run, ``vlbc eval --consecutive``: the arm stands where the last
    task left it, over the table, in the camera's view of the objects) is first brought
    back (:func:`start_from_ready`), as from the joint state alone; where every arm starts
    ready (a lone episode) the tree is the compiled tree's alone.
    """
    py_trees.blackboard.Blackboard.clear()
    root = build_behaviour(ctx.tree.root, ctx)
    if ctx.tree.either is not None:
        assert isinstance(root, py_trees.composites.Sequence)
        _add_arm_choice(root, ctx)
    root = _place_check(root, ctx)
    prologue = start_from_ready(ctx)
    if prologue:
        root = py_trees.composites.Sequence(
            "start from the ready posture", memory=True, children=[*prologue, root]
        )
    return py_trees.trees.BehaviourTree(root)


def _add_arm_choice(root: py_trees.composites.Sequence, ctx: RuntimeContext, node_id: str = "0") -> None:
    """Put a :class:`~vlbc.runtime.tree.either.ChooseArm` first in an ``either`` tree's root
    sequence (id ``node_id + ARM_SUFFIX``); after a mirror it rebuilds the stages from the
    mirrored ``ctx.tree``, which keep their ids. Each stage is wrapped in its other-arm fallback
    (:func:`_other_arm`)."""
    either = ctx.tree.either
    assert either is not None

    def rebuild() -> None:
        for i in range(len(ctx.tree.root.children)):
            root.replace_child(root.children[i + 1], _other_arm(ctx, leaf, f"{node_id}.{i}", i))

    name = f"choose the arm for {either.object} (either; demo by the {either.demo_arm} arm)"
    leaf = ChooseArm(name, ctx, ctx.tree.skills[0], rebuild, MirrorPlane.between_arms(ctx.description))
    stages = list(root.children)
    root.remove_all_children()
    root.add_child(_tag(leaf, node_id + ARM_SUFFIX))
    root.add_children([_other_arm(ctx, leaf, f"{node_id}.{i}", i, stage) for i, stage in enumerate(stages)])


def _other_arm(
    ctx: RuntimeContext, choose: ChooseArm, stage_id: str, index: int, built: Behaviour | None = None
) -> Behaviour:
    """An ``either`` tree's stage ``index`` of ``ctx.tree`` (``built``, or built now) wrapped in
    its other-arm fallback (see :mod:`~vlbc.runtime.tree.armswitch`; id ``stage_id + OTHER_SUFFIX``)."""

    def build() -> Behaviour:
        return build_behaviour(ctx.tree.root.children[index], ctx, stage_id)

    def retreat(skill: SkillIR, arm: str) -> list[Behaviour]:
        return _release_and_retreat(ctx, skill, [arm], skill)

    stage = built if built is not None else build()
    check_id = stage_id + OTHER_SUFFIX
    holder = py_trees.composites.Sequence(f"current plan of {stage.name}", memory=True, children=[stage])
    _tag(holder, check_id + PLAN_SUFFIX)
    either = choose.compiled[0].either
    assert either is not None
    name = f"{stage.name}, or the other arm if it cannot take {either.object}"
    return _tag(OtherArm(name, holder, ctx, choose, build, retreat), check_id)


def away_from_ready(ctx: RuntimeContext, arm: str) -> bool:
    """Whether ``arm``'s measured joints are off its ready posture or its gripper is not open."""
    q_rad, home_rad = ctx.io.arm_q(arm), ctx.kinematics[arm].home_rad
    opening_m = float(sum(ctx.io.finger_positions_m(arm)))
    is_open = opening_m >= leaves.open_gripper_m(ctx.description)
    return bool(max(abs(q_rad - home_rad)) > READY_TOL_RAD) or not is_open


def _first_skill_of(ctx: RuntimeContext, arm: str) -> SkillIR | None:
    """The first skill that moves ``arm``; in an ``either`` tree, for the arm other than the
    demo's, the demo arm's first skill mirrored for it (either arm may do the task)."""
    first = next((s for s in ctx.tree.skills if arm in s.arms), None)
    either = ctx.tree.either
    if first is not None or either is None:
        return first
    demo_first = next((s for s in ctx.tree.skills if either.demo_arm in s.arms), None)
    if demo_first is None:
        return None
    return mirrored_skill(demo_first, MirrorPlane.between_arms(ctx.description), either.demo_arm, arm)


def start_from_ready(ctx: RuntimeContext) -> list[Behaviour]:
    """The steps that bring each arm the tree may move and that starts away from ready back to it.

    Per such arm, in the namespace of the first skill that moves it: open its gripper, lift
    the TCP straight up, go to the ready posture through joint space (the retry's retreat,
    :class:`~vlbc.runtime.tree.leaves.PlanRetreat`), so that the first observation sees the
    objects unhidden and the first approach plans from where the demo's did. Empty where
    every arm starts ready.
    """
    steps: list[Behaviour] = []
    for arm in ctx.description.arms:
        first = _first_skill_of(ctx, arm)
        if first is not None and away_from_ready(ctx, arm):
            alone = first if first.arms == (arm,) else first.model_copy(update={"arms": (arm,)})
            steps += _release_and_retreat(ctx, alone, [arm], alone)
    return steps
