"""The reorient+unscrew task: the lying scene, the reused skills, the compiled tree and one real episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.runtime.episode import EpisodeConfig, run_episode
from vlbc.runtime.robot_description import load_robot
from vlbc.runtime.sim import Simulation
from vlbc.runtime.tasks.registry import make_task
from vlbc.runtime.tasks.reorient_unscrew import ReorientUnscrewTask, upright_tilt_deg

SPECS = Path(__file__).resolve().parents[1] / "specs"
SPEC = SPECS / "reorient_unscrew.yaml"
CAP_SKILLS = ("approach_cap", "grasp_cap", "twist_cap", "lift_cap")


def test_scene_builds_with_the_bottle_lying_on_its_side() -> None:
    task = make_task("reorient+unscrew")
    assert isinstance(task, ReorientUnscrewTask)
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(0.5)
    with sim.privileged("evaluator"):
        T = sim.object_pose("bottle")
    assert abs(upright_tilt_deg(T) - 90.0) < 3.0  # axis horizontal, at rest
    assert T[1, 2] < -0.99  # the cap end points towards the right arm (-y)


def test_untouched_scene_is_judged_a_failure() -> None:
    task = ReorientUnscrewTask()
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(0.5)
    outcome = task.evaluate(sim, task.demo_placement())
    assert outcome.success is False
    assert all(type(v) is float for v in outcome.metrics.values())


def test_ood_placements_draw_novel_bottles() -> None:
    task = make_task("reorient+unscrew")
    rng = np.random.default_rng(0)
    variants = {task.sample_placement(rng, "ood")["bottle"].variant for _ in range(20)}
    assert "demo" not in variants and len(variants) >= 3


def test_spec_reuses_unscrews_bottle_and_skills() -> None:
    spec = load_spec(SPEC).spec
    unscrew = load_spec(SPECS / "unscrew.yaml").spec
    by_name = {s.name: s for s in spec.skills}
    for s in unscrew.skills:  # every unscrew skill is reused with its arm and reference object
        assert by_name[s.name].arm == s.arm and by_name[s.name].object == s.object
    assert spec.objects[0].prompt == unscrew.objects[0].prompt
    assert spec.objects[0].orientation  # the lying bottle's axis by Alg. 1
    assert "reorient_bottle" in by_name


def test_demo_compiles_to_the_expected_skills() -> None:
    tree = compile_spec(load_spec(SPEC))
    got = [(s.name, s.type, s.arms) for s in tree.skills]
    assert got == [
        ("approach_bottle", "SC", ("left",)),
        ("grasp_bottle", "SC", ("left",)),
        ("lift_bottle", "SC", ("left",)),
        ("reorient_bottle", "SI", ("left",)),
        ("present_bottle", "SI", ("left", "right")),
        ("approach_cap", "SI", ("right",)),
        ("grasp_cap", "SI", ("right",)),
        ("twist_cap", "SI", ("right",)),
        ("lift_cap", "SI", ("right",)),
    ]
    by_name = {s.name: s for s in tree.skills}
    assert by_name["grasp_bottle"].gripper_events == {"left": "close"}
    assert by_name["grasp_cap"].gripper_events == {"right": "close"}
    assert by_name["lift_bottle"].holds_object and by_name["approach_bottle"].pregrasp


def test_one_id_episode_stands_the_bottle_up_and_unscrews_the_cap() -> None:
    tree = compile_spec(load_spec(SPEC))
    result = run_episode(tree, EpisodeConfig(seed=0, setting="id"))
    assert result.success, result.reason
