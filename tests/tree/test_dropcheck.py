"""The carry's postcondition: fingers that close on nothing mid-carry are a named failure or a regrasp."""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.common import Status

from vlbc.compiler.tree_ir import node_ids
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.tree.builder import build_behaviour
from vlbc.runtime.tree.context import RunOptions, RuntimeContext
from vlbc.runtime.tree.dropcheck import DROPPED, DropCheck

ContextFactory = Callable[[RunOptions], RuntimeContext]  # the make_context fixture (conftest.py)


def _built(ctx: RuntimeContext) -> dict[str, py_trees.behaviour.Behaviour]:
    """Each skill's whole subtree, built (the first of its nodes, depth first)."""
    subtrees = {}
    for node_id, node in node_ids(ctx.tree.root).items():
        if node.skill is not None and node.skill not in subtrees:
            subtrees[node.skill] = (node_id, node)
    return {skill: build_behaviour(node, ctx, i) for skill, (i, node) in subtrees.items()}


def _close_on_nothing(sim: Simulation, arm: str) -> None:
    sim.set_gripper(arm, True)
    sim.step(1.0)


def test_every_skill_that_carries_a_lifted_object_watches_the_fingers_of_its_carrying_arms(
    ctx: RuntimeContext,
) -> None:
    built = _built(ctx)

    checks = {skill: b for skill, b in built.items() if isinstance(b, DropCheck)}

    assert {skill: check.carried for skill, check in checks.items()} == {
        "bring_together": {"left": "mug", "right": "bottle"},
        "pour": {"left": "mug", "right": "bottle"},
    }
    assert checks["pour"].name == "check that the left gripper keeps mug and the right gripper keeps bottle"


def test_fingers_closed_on_nothing_mid_carry_without_retries_fail_naming_the_arm_and_object(
    make_context: ContextFactory, sim: Simulation
) -> None:
    ctx = make_context(RunOptions(grasp_retries=0))
    check = _built(ctx)["pour"]
    _close_on_nothing(sim, "right")

    check.tick_once()

    assert check.status == Status.FAILURE
    assert ctx.failures[0].failure_class == "execution/grasp"
    assert "the right gripper lost bottle during pour" in ctx.failures[0].message
    assert ctx.repairs == []


def test_fingers_closed_on_nothing_mid_carry_take_the_object_again_then_run_the_skill_anew(
    make_context: ContextFactory, sim: Simulation
) -> None:
    ctx = make_context(RunOptions(grasp_retries=1))
    check = _built(ctx)["pour"]
    assert isinstance(check, DropCheck)
    _close_on_nothing(sim, "right")

    check.tick_once()

    assert check.status == Status.RUNNING
    assert [r.cause for r in ctx.repairs] == [DROPPED]
    retry = check.holder.children[0]
    assert retry.name == "take bottle again, then pour (attempt 2)"
    names = [c.name for c in retry.children]
    assert names[0] == "open right gripper"
    assert names[-2:] == ["watch the fingers again", "pour (SI)"]
    assert not check.watching  # the regrasp's own closing is not judged as a drop
