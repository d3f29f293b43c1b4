"""Compiling the shipped pouring spec and its demo into a tree IR."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

from vlbc.compiler.compile import build_root, compile_spec
from vlbc.compiler.demo import load_demo, save_demo
from vlbc.compiler.errors import SpecError
from vlbc.compiler.spec_loader import load_spec, parse_spec_text
from vlbc.compiler.tree_ir import NodeIR, TreeIR, load_tree, save_tree, tree_problems


def _kinds(node: NodeIR) -> list[str]:
    return [node.kind] + [k for c in node.children for k in _kinds(c)]


def test_pouring_compiles_to_eight_skills_in_demo_order(pouring_tree: TreeIR) -> None:
    names = [s.name for s in pouring_tree.skills]
    assert names == [
        "approach_bottle",
        "approach_mug",
        "grasp_bottle",
        "grasp_mug",
        "lift_bottle",
        "lift_mug",
        "bring_together",
        "pour",
    ]
    assert [s.type for s in pouring_tree.skills] == ["SC"] * 6 + ["SI"] * 2
    starts = [s.start_s for s in pouring_tree.skills]
    assert starts == sorted(starts)


def test_grasps_close_the_gripper_and_bind_the_object(pouring_tree: TreeIR) -> None:
    assert pouring_tree.skill("grasp_bottle").gripper_events == {"right": "close"}
    assert pouring_tree.skill("grasp_mug").gripper_events == {"left": "close"}
    assert pouring_tree.skill("pour").bound_objects == {"left": "mug", "right": "bottle"}


def test_only_unbound_sc_skills_are_reobserved_and_only_pregrasps_compensated(pouring_tree: TreeIR) -> None:
    monitored = {s.name for s in pouring_tree.skills if s.monitored}
    assert monitored == {"approach_bottle", "approach_mug", "grasp_bottle", "grasp_mug"}
    assert {s.name for s in pouring_tree.skills if s.pregrasp} == {"approach_bottle", "approach_mug"}
    assert {s.name for s in pouring_tree.skills if s.holds_object} == {
        "lift_bottle",
        "lift_mug",
        "bring_together",
        "pour",
    }


def test_tree_runs_both_arms_in_parallel_then_both_arm_skills_in_sequence(pouring_tree: TreeIR) -> None:
    root = pouring_tree.root
    assert root.kind == "sequence"
    assert [c.kind for c in root.children] == ["parallel", "sequence", "sequence"]
    lanes = root.children[0].children
    assert [lane.arms for lane in lanes] == [("left",), ("right",)]
    kinds = _kinds(root)
    assert kinds.count("reobserve") == 4
    assert kinds.count("plan_replay") == 2
    assert kinds.count("gripper") == 2


def test_sc_skill_expands_into_ground_adapt_compensate_plan_time_follow(pouring_tree: TreeIR) -> None:
    right = pouring_tree.root.children[0].children[1]
    approach = right.children[0]
    assert approach.kind == "reobserve"
    assert [leaf.kind for leaf in approach.children[0].children] == [
        "ground",
        "adapt",
        "compensate",
        "plan_approach",
        "time",
        "follow",
    ]


def test_tree_file_round_trips_and_carries_the_source_hash(pouring_tree: TreeIR, tmp_path: Path) -> None:
    path = tmp_path / "pouring.tree.json"
    save_tree(pouring_tree, path)
    loaded = load_tree(path)
    assert loaded == pouring_tree
    assert len(loaded.source_hash) == 64


def test_misspelled_object_in_a_skill_fails_with_location_and_declared_names(
    tmp_path: Path, pouring_spec_path: Path
) -> None:
    text = pouring_spec_path.read_text().replace(
        "{name: grasp_mug, arm: left, type: state_conditioned, object: mug}",
        "{name: grasp_mug, arm: left, type: state_conditioned, object: mugg}",
    )
    spec = tmp_path / "pouring.yaml"
    spec.write_text(text)
    line = next(i for i, t in enumerate(text.splitlines(), 1) if "object: mugg" in t)
    col = text.splitlines()[line - 1].index("mugg") + 1
    with pytest.raises(SpecError) as err:
        load_spec(spec)
    message = str(err.value)
    assert f"pouring.yaml:{line}:{col}" in message
    assert "mugg" in message and "bottle" in message and "mug" in message


def test_spec_for_another_robot_than_the_demo_is_rejected_at_the_robot_field(
    tmp_path: Path, pouring_spec_path: Path
) -> None:
    shutil.copy(pouring_spec_path.parent / "pouring_demo.npz", tmp_path / "pouring_demo.npz")
    (tmp_path / "pouring.yaml").write_text(pouring_spec_path.read_text().replace("robot: p1", "robot: p2"))
    with pytest.raises(SpecError, match=r"pouring.yaml:\d+:\d+: the demo was recorded on robot 'p1'"):
        compile_spec(load_spec(tmp_path / "pouring.yaml"))


# --------------------------------------------------------------------------- after: synchronisation


def _pouring_after(pouring_spec_path: Path, skill: str, after: str) -> TreeIR:
    text = pouring_spec_path.read_text()
    start = text.index(f"{{name: {skill},")
    end = text.index("}", start)
    return compile_spec(
        parse_spec_text(text[:end] + f", after: {after}" + text[end:], str(pouring_spec_path))
    )


def test_after_puts_a_wait_before_the_skill_and_a_signal_after_the_awaited_one(
    pouring_spec_path: Path, pouring_tree: TreeIR
) -> None:
    tree = _pouring_after(pouring_spec_path, "lift_mug", "[approach_bottle, grasp_bottle]")

    left, right = tree.root.children[0].children
    assert [(c.kind, c.skill) for c in left.children] == [
        ("reobserve", "approach_mug"),
        ("reobserve", "grasp_mug"),
        ("wait", "approach_bottle"),
        ("wait", "grasp_bottle"),
        ("sequence", "lift_mug"),
    ]
    assert [c.arms for c in left.children if c.kind == "wait"] == [("left",), ("left",)]
    assert [(c.kind, c.skill) for c in right.children] == [
        ("reobserve", "approach_bottle"),
        ("signal", "approach_bottle"),
        ("reobserve", "grasp_bottle"),
        ("signal", "grasp_bottle"),
        ("sequence", "lift_bottle"),
    ]
    assert tree_problems(tree) == []
    # everything else is the tree without `after`
    assert tree.root.children[1:] == pouring_tree.root.children[1:]


def test_a_spec_without_after_compiles_to_no_wait_or_signal(pouring_tree: TreeIR) -> None:
    assert not {"wait", "signal"} & set(_kinds(pouring_tree.root))


def test_after_a_skill_of_an_earlier_stage_adds_nothing(pouring_tree: TreeIR) -> None:
    retreat = pouring_tree.skill("lift_bottle").model_copy(update={"name": "retreat"})

    root = build_root("pouring", [*pouring_tree.skills, retreat], 6, 0.01, {"retreat": ["lift_mug"]})

    # `bring_together` and `pour` (both-arm skills) already lie between lift_mug and retreat
    assert [c.name for c in root.children[-1].children] == ["retreat (SC)"]
    assert not {"wait", "signal"} & set(_kinds(root))


def test_the_compiled_grasps_keep_the_demos_settled_finger_opening(pouring_tree: TreeIR) -> None:
    openings = {s.name: s.grasp_opening_m for s in pouring_tree.skills if s.grasp_opening_m}
    assert set(openings) == {"grasp_bottle", "grasp_mug"}
    assert openings["grasp_bottle"]["right"] == pytest.approx(0.066, abs=0.003)  # the 60 mm bottle
    assert openings["grasp_mug"]["left"] == pytest.approx(0.084, abs=0.003)


def test_a_demo_without_gripper_openings_compiles_with_no_grasp_opening(
    tmp_path: Path, pouring_spec_path: Path
) -> None:
    demo = load_demo(pouring_spec_path.parent / "pouring_demo.npz")
    save_demo(tmp_path / "pouring_demo.npz", dataclasses.replace(demo, gripper_opening_m=None))
    shutil.copy(pouring_spec_path, tmp_path / "pouring.yaml")
    tree = compile_spec(load_spec(tmp_path / "pouring.yaml"))
    assert all(skill.grasp_opening_m == {} for skill in tree.skills)
