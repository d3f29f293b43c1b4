"""The inserting task: its scene, its compiled demo, a real episode and its success predicate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import make_transform, rot_y, rot_z
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.inserting import CUP_BACKOFF_M, CUPS, PENS, InsertingTask, pen_in_cup
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.tree.context import RunOptions

SPEC = Path(__file__).resolve().parents[3] / "specs" / "inserting.yaml"


@pytest.fixture(scope="module")
def inserting_tree() -> TreeIR:
    return compile_spec(load_spec(SPEC))


def _placement(pen_variant: str = "demo", cup_variant: str = "demo") -> dict[str, ObjectPlacement]:
    demo = InsertingTask().demo_placement()
    return {
        "pen": ObjectPlacement(demo["pen"].xy_m, demo["pen"].yaw_rad, pen_variant),
        "cup": ObjectPlacement(demo["cup"].xy_m, demo["cup"].yaw_rad, cup_variant),
    }


def test_registry_makes_the_inserting_task() -> None:
    assert isinstance(make_task("inserting"), InsertingTask)


@pytest.mark.parametrize(
    ("pen_variant", "cup_variant"), [("demo", "demo"), ("long", "wide"), ("marker", "tall")]
)
def test_scene_rests_on_the_table_and_the_camera_sees_pen_and_cup(pen_variant: str, cup_variant: str) -> None:
    task = InsertingTask()
    placement = _placement(pen_variant, cup_variant)
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(0.5)
    with sim.privileged("evaluator"):
        T_pen, T_cup = sim.object_pose("pen"), sim.object_pose("cup")
    grounder = SimGrounder(sim, task.labels, "scene")
    obs = sim.observe("scene")
    visible = {w: int(grounder.ground(w, obs).sum()) for w in ("the blue pen", "the yellow cup")}
    sim.close()
    assert T_pen[2, 3] == pytest.approx(PENS[pen_variant].half_width_m, abs=0.002)
    assert np.linalg.norm(T_pen[:2, 3] - placement["pen"].xy_m) < 0.005
    assert T_cup[2, 2] > 0.999  # the cup stands upright
    assert min(visible.values()) > 100, visible


def test_novel_instances_differ_from_the_demo_by_a_quarter() -> None:
    def differs(a: float, b: float) -> bool:
        return abs(a / b - 1.0) >= 0.25 - 1e-9

    demo_pen, demo_cup = PENS["demo"], CUPS["demo"]
    for name, p in PENS.items():
        if name != "demo":
            assert differs(p.length_m, demo_pen.length_m) or differs(p.half_width_m, demo_pen.half_width_m)
    for name, c in CUPS.items():
        if name != "demo":
            assert differs(c.height_m, demo_cup.height_m) or differs(c.radius_m, demo_cup.radius_m)
    assert len(PENS) >= 4 and len(CUPS) >= 4
    assert min(p.mass_kg for p in PENS.values()) >= 0.05


def test_demo_compiles_to_grasps_lifts_then_replayed_meet_and_insertion(inserting_tree: TreeIR) -> None:
    skills = inserting_tree.skills
    assert [s.name for s in skills] == [
        "approach_pen",
        "approach_cup",
        "grasp_pen",
        "grasp_cup",
        "lift_pen",
        "lift_cup",
        "bring_together",
        "insert_pen",
        "retreat",
    ]
    assert [s.type for s in skills] == ["SC"] * 6 + ["SI"] * 3
    assert inserting_tree.skill("grasp_pen").gripper_events == {"right": "close"}
    assert inserting_tree.skill("grasp_cup").gripper_events == {"left": "close"}
    assert inserting_tree.skill("insert_pen").gripper_events == {"right": "open"}
    assert inserting_tree.skill("bring_together").arms == ("left", "right")
    assert inserting_tree.skill("lift_pen").holds_object
    assert next(o for o in inserting_tree.objects if o.name == "pen").orientation


def test_vlbiman_puts_the_pen_into_the_cup_at_a_new_placement(inserting_tree: TreeIR) -> None:
    result = run_episode(inserting_tree, EpisodeConfig(perception="oracle", seed=100))
    assert result.success, result.reason
    assert result.tree_status == "SUCCESS"
    assert result.failure is None


def test_the_teachers_cup_pre_grasp_holds_the_open_fingers_around_the_cup(inserting_tree: TreeIR) -> None:
    pre = np.array(inserting_tree.skill("approach_cup").poses["left"][-1].pos_m)
    grasp = np.array(inserting_tree.skill("grasp_cup").poses["left"][-1].pos_m)
    pad_reach_m = 0.025  # the pads reach this far beyond the TCP along the approach
    backoff_m = float(np.linalg.norm(pre[:2] - grasp[:2]))
    assert backoff_m == pytest.approx(CUP_BACKOFF_M, abs=0.005)
    assert backoff_m - pad_reach_m < CUPS["demo"].radius_m  # the pad tips already reach past the near wall


def test_a_compensated_approach_takes_a_novel_tall_cup_without_touching_its_rim(
    inserting_tree: TreeIR,
) -> None:
    # seed 120 (OOD, a novel cup 115 mm tall), no retries (a retry would hide a knocked cup).
    # Without Eq. 9 this approach used to sweep the left fingers across the rim and tip the cup
    # 36 deg; since Ground keeps a resting object's last clear view (the arm near the cup no
    # longer moves its anchor), no seed in 120-148 shows that any more, so the ablation's effect
    # is measured in docs/results.md (ablations), not asserted here on one seed.
    options = RunOptions(collision_compensation=True, grasp_retries=0)
    result = run_episode(
        inserting_tree, EpisodeConfig(perception="oracle", seed=120, setting="ood", options=options)
    )
    assert result.success, result.reason
    assert result.metrics["cup_tilt_rad"] < np.deg2rad(5.0)


def test_predicate_rejects_the_untouched_scene() -> None:
    task = InsertingTask()
    placement = task.demo_placement()
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(task.settle_s)
    outcome = task.evaluate(sim, placement)
    sim.close()
    assert not outcome.success
    assert outcome.metrics["tip_radial_m"] > 0.1


def _pen_standing_in(T_cup: np.ndarray, depth_m: float, offset_m: float = 0.0) -> np.ndarray:
    """A pen standing tip-down on the cup's axis (shifted by offset_m), its tip depth_m above the floor."""
    pos = T_cup[:3, 3] + T_cup[:3, :3] @ np.array([offset_m, 0.0, depth_m + PENS["demo"].length_m / 2])
    return make_transform(pos, T_cup[:3, :3] @ rot_y(np.pi / 2))


def test_predicate_accepts_a_pen_standing_in_the_cup_and_rejects_one_beside_or_above_it() -> None:
    pen, cup = PENS["demo"], CUPS["demo"]
    T_cup = make_transform(np.array([0.1, 0.0, 0.08]), rot_z(0.4))
    assert pen_in_cup(_pen_standing_in(T_cup, 0.01), T_cup, pen, cup).success
    assert not pen_in_cup(_pen_standing_in(T_cup, 0.01, offset_m=0.06), T_cup, pen, cup).success
    assert not pen_in_cup(_pen_standing_in(T_cup, cup.height_m + 0.01), T_cup, pen, cup).success
    tipped = make_transform(T_cup[:3, 3], rot_y(np.deg2rad(80.0)))
    assert not pen_in_cup(_pen_standing_in(tipped, 0.01), tipped, pen, cup).success
