"""Instantiate a compiled tree IR as a py_trees tree bound to one episode's context."""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.behaviour import Behaviour

from vlbc.compiler.tree_ir import NodeIR
from vlbc.runtime import leaves
from vlbc.runtime.context import RuntimeContext
from vlbc.runtime.reobserve import ReObserve

LeafFactory = Callable[[NodeIR, RuntimeContext], Behaviour]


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


LEAF_FACTORIES: dict[str, LeafFactory] = {
    "ground": _skill_leaf(leaves.Ground),
    "adapt": _skill_leaf(leaves.Adapt),
    "compensate": _skill_leaf(leaves.Compensate),
    "plan_approach": _skill_leaf(leaves.PlanApproach),
    "plan_replay": _skill_leaf(leaves.PlanReplay),
    "time": _skill_leaf(leaves.TimeTrajectory),
    "follow": _skill_leaf(leaves.Follow),
    "gripper": _gripper,
}


def build_behaviour(node: NodeIR, ctx: RuntimeContext) -> Behaviour:
    """The py_trees behaviour of an IR node and everything below it."""
    if node.kind == "sequence":
        return py_trees.composites.Sequence(
            node.name, memory=True, children=[build_behaviour(c, ctx) for c in node.children]
        )
    if node.kind == "parallel":
        policy = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True)
        return py_trees.composites.Parallel(
            node.name, policy=policy, children=[build_behaviour(c, ctx) for c in node.children]
        )
    if node.kind == "reobserve":
        return _reobserve(node, ctx)
    return LEAF_FACTORIES[node.kind](node, ctx)


def _reobserve(node: NodeIR, ctx: RuntimeContext) -> Behaviour:
    assert node.skill is not None
    body = node.children[0]

    def rebuild() -> Behaviour:
        return build_behaviour(body, ctx)

    holder = py_trees.composites.Sequence(f"current plan of {node.skill}", memory=True, children=[rebuild()])
    return ReObserve(node.name, holder, ctx, ctx.tree.skill(node.skill), rebuild)


def build_tree(ctx: RuntimeContext) -> py_trees.trees.BehaviourTree:
    """The whole runnable tree of ``ctx.tree``."""
    py_trees.blackboard.Blackboard.clear()
    return py_trees.trees.BehaviourTree(build_behaviour(ctx.tree.root, ctx))
