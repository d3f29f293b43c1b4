"""The other-arm fallback of an ``arm: either`` tree: the decorator's switch, its line, and real
episodes on P2 whose picked arm cannot move."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import py_trees
import pytest
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import SkillIR, TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.debug.trace import TraceRecorder
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import Placement
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.tree import armswitch, either
from vlbc.runtime.tree.builder import build_tree
from vlbc.runtime.tree.context import REPAIR_CAUSES, RunOptions, RuntimeContext
from vlbc.runtime.tree.leaves import SkillLeaf

SPECS = Path(__file__).resolve().parents[2] / "specs"
P2ContextFactory = Callable[[TreeIR, Placement, RunOptions], RuntimeContext]  # conftest's p2_context
P2 = load_robot("p2")


@pytest.fixture(scope="module")
def reorient_tree() -> TreeIR:
    return compile_spec(load_spec(SPECS / "reorient.yaml"))


@pytest.fixture()
def options() -> RunOptions:
    return RunOptions()


@pytest.fixture()
def ctx(reorient_tree: TreeIR, options: RunOptions, p2_context: P2ContextFactory) -> RuntimeContext:
    """An episode context of reorient on its demo scene (the bottle on the right arm's side)."""
    return p2_context(reorient_tree, make_task(reorient_tree.task).demo_placement(), options)


class _Fails(SkillLeaf):
    """A stage that fails as the picked arm's exhausted grasp does (a named grasp failure)."""

    def __init__(self, ctx: RuntimeContext, skill: SkillIR, failure_class: str = "execution/grasp") -> None:
        super().__init__(f"{skill.name} fails", ctx, skill)
        self.failure_class = failure_class

    def act(self) -> Status:
        arm = self.skill.arms[0]
        return self.fail(self.failure_class, f"the {arm} gripper closed on nothing")


class _Runs(SkillLeaf):
    """A stage whose skill keeps running (its tip is one of the skill's leaves)."""

    def act(self) -> Status:
        return Status.RUNNING


class _Fallback:
    """An :class:`~vlbc.runtime.tree.armswitch.OtherArm` around a stub stage, after the arm choice."""

    def __init__(self, ctx: RuntimeContext, stage: Behaviour) -> None:
        self.ctx = ctx
        choose = build_tree(ctx).root.children[0]
        assert isinstance(choose, either.ChooseArm)
        choose.tick_once()
        self.choose = choose
        self.retreats: list[tuple[str, str]] = []
        self.builds: list[TreeIR] = []
        holder = py_trees.composites.Sequence("stage", memory=True, children=[stage])
        self.check = armswitch.OtherArm("fallback", holder, ctx, choose, self._build, self._retreat)

    def _build(self) -> Behaviour:
        self.builds.append(self.ctx.tree)
        return py_trees.behaviours.Success("the stage, built anew")

    def _retreat(self, skill: SkillIR, arm: str) -> list[Behaviour]:
        self.retreats.append((skill.name, arm))
        return [py_trees.behaviours.Success(f"open and retreat the {arm} arm")]


def test_a_grasp_that_the_picked_arm_could_not_take_is_handed_to_the_other_arm(ctx: RuntimeContext) -> None:
    compiled = ctx.tree
    fallback = _Fallback(ctx, _Fails(ctx, compiled.skill("grasp_bottle")))
    assert ctx.arm_choice is not None and ctx.arm_choice.arm == "right"  # the bottle's side
    fallback.check.tick_once()
    assert fallback.check.status == Status.RUNNING
    assert not ctx.failures  # answered by the fallback
    repair = ctx.repairs[-1]
    assert (repair.skill, repair.cause) == (
        "grasp_bottle",
        armswitch.OTHER_ARM,
    ) and repair.cause in REPAIR_CAUSES
    assert fallback.retreats == [("grasp_bottle", "right")]  # the failed arm opens and goes back first
    fallback.check.tick_once()
    assert fallback.check.status == Status.SUCCESS
    choice = ctx.arm_choice
    assert (choice.arm, choice.side, choice.half_turn) == ("left", "right", True)
    assert "the right arm failed grasp_bottle (the right gripper closed on nothing)" in choice.reason
    assert ctx.tree is not compiled and {s.arms for s in ctx.tree.skills} == {("left",)}
    assert fallback.builds[-1] is ctx.tree  # the stage was rebuilt from the left arm's tree
    assert fallback.choose.feedback_message == choice.describe()
    assert fallback.choose.feedback_message.startswith("left arm (the demo mirrored")
    switch = next(b for b in fallback.check.iterate() if isinstance(b, armswitch.SwitchArm))
    assert switch.status == Status.SUCCESS and switch.feedback_message == choice.describe()


def test_the_fallback_fires_once_per_episode(ctx: RuntimeContext) -> None:
    fallback = _Fallback(ctx, _Fails(ctx, ctx.tree.skill("approach_bottle"), "planning/IK"))
    fallback.check.tick_once()
    fallback.check.tick_once()
    assert ctx.arm_choice is not None and ctx.arm_choice.arm == "left"
    stage = py_trees.composites.Sequence(
        "left stage", memory=True, children=[_Fails(ctx, ctx.tree.skills[1])]
    )
    fallback.check.holder.replace_child(fallback.check.holder.children[0], stage)
    fallback.check.tick_once()
    assert fallback.check.status == Status.FAILURE
    assert [r.cause for r in ctx.repairs] == [armswitch.OTHER_ARM]
    assert ctx.failures[-1].arms == ("left",)


def test_past_the_lift_a_failure_is_not_handed_over(ctx: RuntimeContext) -> None:
    tree = ctx.tree
    assert armswitch.taking_skills(tree) == ("approach_bottle", "grasp_bottle", "lift_bottle")
    turning = _Runs("turn the bottle", ctx, tree.skill("turn_bottle"))
    fallback = _Fallback(ctx, turning)
    fallback.check.tick_once()
    assert fallback.check.status == Status.RUNNING and not fallback.check.armed  # held and up: the line
    failing = _Fails(ctx, tree.skill("grasp_bottle"))  # a drop check's regrasp failing after it
    fallback.check.holder.replace_child(fallback.check.holder.children[0], failing)
    fallback.check.tick_once()
    assert fallback.check.status == Status.FAILURE and not ctx.repairs
    assert ctx.arm_choice is not None and ctx.arm_choice.arm == "right"


@pytest.mark.parametrize("options", [RunOptions(grasp_retries=0), RunOptions(repair=False)])
def test_without_recovery_the_picked_arms_failure_stands(ctx: RuntimeContext) -> None:
    fallback = _Fallback(ctx, _Fails(ctx, ctx.tree.skill("grasp_bottle")))
    fallback.check.tick_once()
    assert fallback.check.status == Status.FAILURE and not ctx.repairs
    assert ctx.failures[-1].message == "the right gripper closed on nothing"


def test_an_other_arm_that_cannot_reach_either_fails_by_name(
    ctx: RuntimeContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    fallback = _Fallback(ctx, _Fails(ctx, ctx.tree.skill("grasp_bottle")))
    monkeypatch.setattr(armswitch, "unreachable_goal", lambda kin, q, goals: goals[0][0])
    fallback.check.tick_once()
    fallback.check.tick_once()
    assert fallback.check.status == Status.FAILURE
    failure = ctx.failures[-1]
    assert failure.failure_class == "execution/grasp" and failure.arms == ("right",)
    assert "the right arm failed grasp_bottle" in failure.message
    assert "no IK for the left arm's approach_bottle goal" in failure.message
    assert ctx.arm_choice is not None and ctx.arm_choice.arm == "right"


# --------------------------------------------------------------------------- real episodes


@pytest.fixture()
def frozen_right_arm(monkeypatch: pytest.MonkeyPatch) -> None:
    """A declared hardware fault: the right arm's joint drives hold its home posture whatever
    they are commanded (each actuator's control range shrunk to its home angle). Nothing is
    welded or moved; the runtime is not told: it sees the arm only through its joint state."""
    original = Simulation.__init__

    def init(sim: Simulation, *args: object, **kwargs: object) -> None:
        original(sim, *args, **kwargs)  # type: ignore[arg-type]
        home = sim.description.arms["right"].home_rad
        for name, q_rad in zip(sim.description.arm_joint_names("right"), home, strict=True):
            actuator = sim.model.actuator(name).id
            sim.model.actuator_ctrlrange[actuator] = (q_rad, q_rad)

    monkeypatch.setattr(Simulation, "__init__", init)


@pytest.mark.usefixtures("frozen_right_arm")
def test_the_left_arm_flattens_the_bottle_the_frozen_right_arm_could_not_grasp(tmp_path: Path) -> None:
    tree = compile_spec(load_spec(SPECS / "flatting.yaml"))
    trace = tmp_path / "flatting.jsonl"
    # seed 105: the bottle stands 7 cm on the right arm's side of the mirror plane
    config = EpisodeConfig(seed=105, options=RunOptions(grasp_retries=1))
    result = run_episode(tree, config, observers=[TraceRecorder(trace)])
    causes = [(r.skill, r.cause) for r in result.repair_log]
    assert causes[:2] == [("grasp_bottle", "empty grasp"), ("grasp_bottle", armswitch.OTHER_ARM)]
    choice = result.arm_choice
    assert choice is not None and (choice.arm, choice.side, choice.mirrored) == ("left", "right", True)
    assert "the right arm failed grasp_bottle (the right gripper closed on nothing)" in choice.reason
    assert result.success, result.reason
    assert result.failure is None
    records = [json.loads(line) for line in trace.read_text().splitlines()]
    repairs = [r["cause"] for r in records if r.get("type") == "repair"]
    assert repairs[1].startswith("other arm: ")  # the viewer's banner reads it
    told = [r["feedback"] for r in records if r.get("type") == "status" and r["node"] == "0.arm"]
    assert told[0].startswith("right arm") and told[-1] == choice.describe()


@pytest.mark.usefixtures("frozen_right_arm")
def test_without_recovery_the_frozen_right_arm_fails_the_grasp_by_name() -> None:
    tree = compile_spec(load_spec(SPECS / "flatting.yaml"))
    result = run_episode(tree, EpisodeConfig(seed=105, options=RunOptions(grasp_retries=0)))
    assert not result.success and not result.repair_log
    assert result.failure_class == "execution/grasp"
    assert (
        result.failure
        == "grasp_bottle / close right gripper: execution/grasp: the right gripper closed on nothing"
    )
    assert result.arm_choice is not None and result.arm_choice.arm == "right"


@pytest.mark.usefixtures("frozen_right_arm")
def test_on_reorient_the_left_arm_takes_the_bottle_but_its_mirrored_turn_finds_no_path() -> None:
    """Reorient's turn is state-invariant: the other arm carries the bottle to the mirrored demo's
    turn, 11 cm and more across the plane from seed 105's bottle, and its bridge meets a joint
    flip (a limit of the mirrored demo here, not of the fallback): it fails by name. (Another IK
    branch of the left pre-grasp from which the turn chains stood the bottle up at 305acc4; the
    table check, 5 mm between every link and the table, refuses it since c822b30.)"""
    tree = compile_spec(load_spec(SPECS / "reorient.yaml"))
    result = run_episode(tree, EpisodeConfig(seed=105, options=RunOptions(grasp_retries=1)))
    assert [r.cause for r in result.repair_log][:2] == ["empty grasp", armswitch.OTHER_ARM]
    assert result.arm_choice is not None and result.arm_choice.arm == "left"
    assert not result.success and result.failure_class == "planning/IK"
    assert result.failure is not None and result.failure.startswith("turn_bottle / plan demo replay")


def test_a_stage_that_never_fails_is_untouched_by_its_fallback(ctx: RuntimeContext) -> None:
    fallback = _Fallback(ctx, py_trees.behaviours.Success("the right arm's stage"))
    fallback.check.tick_once()
    assert fallback.check.status == Status.SUCCESS
    assert not ctx.repairs and not fallback.retreats and not fallback.builds
    assert fallback.check.armed  # nothing past the lift ran: it would still answer a failure
