"""The plugpen task: its scene, its compiled demo, a real episode and its success predicate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import make_transform, rot_z
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.plugpen import CAPS, PENS, PlugpenTask, cap_on_pen, expected_depth_m
from vlbc.runtime.sim.tasks.registry import make_task

SPEC = Path(__file__).resolve().parents[3] / "specs" / "plugpen.yaml"


@pytest.fixture(scope="module")
def plugpen_tree() -> TreeIR:
    return compile_spec(load_spec(SPEC))


def _placement(pen_variant: str = "demo", cap_variant: str = "demo") -> dict[str, ObjectPlacement]:
    demo = PlugpenTask().demo_placement()
    return {
        "pen": ObjectPlacement(demo["pen"].xy_m, demo["pen"].yaw_rad, pen_variant),
        "cap": ObjectPlacement(demo["cap"].xy_m, demo["cap"].yaw_rad, cap_variant),
    }


def test_registry_makes_the_plugpen_task() -> None:
    assert isinstance(make_task("plugpen"), PlugpenTask)


@pytest.mark.parametrize(
    ("pen_variant", "cap_variant"), [("demo", "demo"), ("long", "short"), ("flat", "wide")]
)
def test_scene_rests_on_the_table_and_the_camera_sees_pen_and_cap(pen_variant: str, cap_variant: str) -> None:
    task = PlugpenTask()
    placement = _placement(pen_variant, cap_variant)
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(0.5)
    with sim.privileged("evaluator"):
        T_pen, T_cap = sim.object_pose("pen"), sim.object_pose("cap")
    grounder = SimGrounder(sim, task.labels, "scene")
    obs = sim.observe("scene")
    visible = {w: int(grounder.ground(w, obs).sum()) for w in ("the blue pen", "the red cap")}
    sim.close()
    assert T_pen[2, 3] == pytest.approx(PENS[pen_variant].half_height_m, abs=0.002)
    assert T_cap[2, 3] == pytest.approx(CAPS[cap_variant].half_height_m, abs=0.002)
    assert np.linalg.norm(T_pen[:2, 3] - placement["pen"].xy_m) < 0.005
    assert np.linalg.norm(T_cap[:2, 3] - placement["cap"].xy_m) < 0.005
    assert T_pen[2, 2] > 0.999 and T_cap[2, 2] > 0.999  # both lie flat
    assert min(visible.values()) > 100, visible


def test_novel_instances_differ_from_the_demo_by_a_quarter_in_their_declared_dimension() -> None:
    for catalogue in (PENS, CAPS):
        for name, novel in catalogue.novel.items():
            ratio = getattr(novel.shape, novel.dimension) / getattr(catalogue.demo, novel.dimension)
            assert abs(ratio - 1.0) >= 0.25 - 1e-9, name
    assert len(PENS) >= 7 and len(CAPS) >= 6
    assert min(s.mass_kg for s in (*PENS.values(), *CAPS.values())) >= 0.05


def test_every_cap_takes_the_tip_deep_enough_and_every_tip_fits_the_bore_with_clearance() -> None:
    for c in CAPS.values():
        assert 0.015 <= expected_depth_m(c) <= c.bore_depth_m - 0.004
        for p in PENS.values():
            assert 0.0015 <= c.bore_half_m - p.tip_half_m <= 0.0055  # on each side


def test_demo_compiles_to_grasps_lifts_then_replayed_meet_and_push(plugpen_tree: TreeIR) -> None:
    skills = plugpen_tree.skills
    assert [s.name for s in skills] == [
        "approach_pen",
        "approach_cap",
        "grasp_pen",
        "grasp_cap",
        "lift_pen",
        "lift_cap",
        "bring_together",
        "push_cap",
        "retreat",
    ]
    assert [s.type for s in skills] == ["SC"] * 6 + ["SI"] * 3
    assert plugpen_tree.skill("grasp_pen").gripper_events == {"left": "close"}
    assert plugpen_tree.skill("grasp_cap").gripper_events == {"right": "close"}
    assert plugpen_tree.skill("push_cap").gripper_events == {"right": "open"}
    assert plugpen_tree.skill("bring_together").arms == ("left", "right")
    assert plugpen_tree.skill("lift_pen").holds_object and plugpen_tree.skill("lift_cap").holds_object
    assert all(o.orientation for o in plugpen_tree.objects)


def test_vlbiman_puts_the_cap_on_the_pen_at_a_new_placement(plugpen_tree: TreeIR) -> None:
    result = run_episode(plugpen_tree, EpisodeConfig(perception="oracle", seed=100))
    assert result.success, result.reason


def test_vlbiman_caps_the_pen_under_realistic_perception(plugpen_tree: TreeIR) -> None:
    # stereo depth: the lying pen and cap get their footprints from their masks on a plane
    result = run_episode(plugpen_tree, EpisodeConfig(perception="realistic", seed=101))
    assert result.success, result.reason


@pytest.mark.parametrize(
    ("seed", "pen", "cap"), [(103, "long_tip", "wide_bore"), (101, "long", "thick"), (106, "marker", "thick")]
)
def test_vlbiman_caps_a_novel_tip_bore_or_centre_line_height(
    plugpen_tree: TreeIR, seed: int, pen: str, cap: str
) -> None:
    drawn = PlugpenTask().sample_placement(np.random.default_rng(seed), "ood")
    assert (drawn["pen"].variant, drawn["cap"].variant) == (pen, cap)
    result = run_episode(plugpen_tree, EpisodeConfig(perception="oracle", seed=seed, setting="ood"))
    assert result.success, result.reason
    assert result.tree_status == "SUCCESS"
    assert result.failure is None


def test_predicate_rejects_the_untouched_scene() -> None:
    task = PlugpenTask()
    placement = task.demo_placement()
    sim = Simulation(load_robot("p1"), task.build_scene(placement))
    sim.step(task.settle_s)
    outcome = task.evaluate(sim, placement)
    sim.close()
    assert not outcome.success
    assert isinstance(outcome.success, bool)
    assert all(isinstance(v, float) for v in outcome.metrics.values())
    # The demo scene lays both on one line: the tip points at the cap's opening but lies 15 cm short of it.
    assert outcome.metrics["tip_depth_m"] < -0.1


def _cap_on(T_pen: np.ndarray, depth_m: float, side_m: float = 0.0, yaw_rad: float = 0.0) -> np.ndarray:
    """A cap whose open end lies depth_m past the pen's tip along its axis (shifted side_m sideways)."""
    pen, cap = PENS["demo"], CAPS["demo"]
    tip = T_pen[:3, 3] + pen.length_m / 2 * T_pen[:3, 0]
    R = T_pen[:3, :3] @ rot_z(yaw_rad)
    centre = tip + (cap.length_m / 2 - depth_m) * R[:, 0] + side_m * T_pen[:3, 1]
    return make_transform(centre, R)


def test_predicate_accepts_a_cap_on_the_tip_and_rejects_one_beside_short_of_or_across_it() -> None:
    pen, cap = PENS["demo"], CAPS["demo"]
    T_pen = make_transform(np.array([0.06, 0.03, 0.13]), rot_z(-np.pi / 2))
    assert cap_on_pen(T_pen, _cap_on(T_pen, 0.02), pen, cap).success
    assert cap_on_pen(T_pen, _cap_on(T_pen, 0.02, yaw_rad=np.deg2rad(10.0)), pen, cap).success
    assert not cap_on_pen(T_pen, _cap_on(T_pen, 0.02, side_m=0.03), pen, cap).success  # beside the pen
    assert not cap_on_pen(T_pen, _cap_on(T_pen, 0.005), pen, cap).success  # only 5 mm on
    assert not cap_on_pen(T_pen, _cap_on(T_pen, 0.02, yaw_rad=np.deg2rad(25.0)), pen, cap).success
