"""The place-side-by-side family on P2 (place bottle_mug, place fork_spoon): predicate, goals,
declarations, scenes, specs and real episodes."""

from __future__ import annotations

from dataclasses import fields, is_dataclass
from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import make_transform, rot_x, rot_z
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import CAMERA, EpisodeConfig, run_episode
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.mats import MATS, MatShape, inset_m, on_mat
from vlbc.runtime.sim.tasks import place_pair
from vlbc.runtime.sim.tasks.place_pair import PairTask, Placed, judge_pair
from vlbc.runtime.sim.tasks.registry import make_task

SPECS = Path(__file__).resolve().parents[3] / "specs"
TASKS = ("place_bottle_mug", "place_fork_spoon")
BODIES = {"place_bottle_mug": ("bottle", "mug"), "place_fork_spoon": ("fork", "spoon")}
PROMPTS = {"bottle": "the bottle", "mug": "the red mug", "fork": "the fork", "spoon": "the spoon"}


def _task(name: str) -> PairTask:
    task = make_task(name)
    assert isinstance(task, PairTask)
    return task


@pytest.fixture(scope="module", params=TASKS)
def tree(request: pytest.FixtureRequest) -> TreeIR:
    return compile_spec(load_spec(SPECS / f"{request.param}.yaml"))


def _placed_as_demonstrated(task: PairTask, T_world_mat: np.ndarray) -> dict[str, Placed]:
    """Both objects at their goals on a mat at ``T_world_mat``, resting, released."""
    setup, placement = task.setup, task.demo_placement()
    placed = {}
    for role in setup.roles:
        shape = role.prop.shape(placement)
        T = place_pair.goal_pose(role, shape, T_world_mat, setup.mat.shape(placement), 0.0)
        placed[role.prop.name] = Placed(T, 0.0, ())
    return placed


def _shifted(placed: Placed, dx_m: float = 0.0, dy_m: float = 0.0) -> Placed:
    T = placed.T_world.copy()
    T[:2, 3] += (dx_m, dy_m)
    return Placed(T, placed.speed_m_s, placed.touching)


MAT_AT = make_transform(np.array([0.03, -0.02, 0.0]), np.eye(3))


# --------------------------------------------------------------------------- the mat


def test_a_point_is_on_a_round_mat_within_its_radius_and_on_a_square_one_within_its_sides() -> None:
    T = make_transform(np.array([0.1, 0.0, 0.0]), rot_z(np.pi / 4))
    assert inset_m(T, MatShape(0.12), np.array([0.1, 0.11])) == pytest.approx(0.01)
    assert not on_mat(T, MatShape(0.12), np.array([0.1, 0.13]))
    square = MatShape(0.11, sides=4)  # turned 45 deg: its corners lie on the axes, 15.6 cm out
    assert on_mat(T, square, np.array([0.1 + 0.15, 0.0]))
    assert not on_mat(T, square, np.array([0.1 + 0.09, 0.09]))


def test_every_novel_mat_differs_from_the_demos_in_its_named_dimension() -> None:
    assert set(MATS.novel) == {"large", "square", "thick"}
    for key, novel in MATS.novel.items():
        assert getattr(novel.shape, novel.dimension) != getattr(MATS.demo, novel.dimension), key


# --------------------------------------------------------------------------- the success predicate


@pytest.mark.parametrize("name", TASKS)
def test_both_objects_resting_at_their_goals_are_placed_side_by_side(name: str) -> None:
    task = _task(name)
    outcome = judge_pair(task.setup, task.demo_placement(), _placed_as_demonstrated(task, MAT_AT), MAT_AT)
    assert outcome.success, outcome.reason
    right, left = BODIES[name]
    assert outcome.metrics[f"{right}_goal_dx_m"] == pytest.approx(0.0, abs=1e-9)
    assert outcome.metrics[f"{left}_goal_dy_m"] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("name", TASKS)
def test_an_object_off_the_mat_tilted_held_up_moving_or_touched_is_not_placed(name: str) -> None:
    task = _task(name)
    setup, placement = task.setup, task.demo_placement()
    right = setup.right.prop.name
    base = _placed_as_demonstrated(task, MAT_AT)
    T = base[right].T_world
    cases = {
        "inside the mat's edge": _shifted(base[right], dy_m=-0.2),
        "tilted": Placed(T @ make_transform(np.zeros(3), rot_x(np.deg2rad(20.0))), 0.0, ()),
        "above the mat": Placed(make_transform(T[:3, 3] + [0.0, 0.0, 0.03], T[:3, :3]), 0.0, ()),
        "moving": Placed(T, 0.1, ()),
        "touched by the right arm": Placed(T, 0.0, ("right",)),
    }
    for words, changed in cases.items():
        outcome = judge_pair(setup, placement, {**base, right: changed}, MAT_AT)
        assert not outcome.success, words
        assert words in outcome.reason, outcome.reason


@pytest.mark.parametrize("name", TASKS)
def test_objects_too_far_apart_or_swapped_are_not_side_by_side(name: str) -> None:
    task = _task(name)
    setup, placement = task.setup, task.demo_placement()
    right, left = (r.prop.name for r in setup.roles)
    base = _placed_as_demonstrated(task, MAT_AT)
    apart = np.asarray(setup.right.goal_xy_m) - np.asarray(setup.left.goal_xy_m)
    far = {**base, right: _shifted(base[right], *(0.6 * apart)), left: _shifted(base[left], *(-0.6 * apart))}
    outcome = judge_pair(setup, placement, far, MAT_AT)
    assert not outcome.success and "apart" in outcome.reason, outcome.reason
    swapped = {
        right: _shifted(base[right], *(-apart)),
        left: _shifted(base[left], *apart),
    }
    outcome = judge_pair(setup, placement, swapped, MAT_AT)
    assert not outcome.success and "off the demo's line" in outcome.reason, outcome.reason


def test_a_mug_whose_handle_points_elsewhere_is_not_placed_as_demonstrated() -> None:
    task = _task("place_bottle_mug")
    base = _placed_as_demonstrated(task, MAT_AT)
    mug = base["mug"]
    turned = Placed(mug.T_world @ make_transform(np.zeros(3), rot_z(np.deg2rad(35.0))), 0.0, ())
    outcome = judge_pair(task.setup, task.demo_placement(), {**base, "mug": turned}, MAT_AT)
    assert not outcome.success and "handle 35 deg off" in outcome.reason, outcome.reason
    assert outcome.metrics["handle_error_deg"] == pytest.approx(35.0)


def test_a_fork_and_a_spoon_not_parallel_are_not_placed() -> None:
    task = _task("place_fork_spoon")
    base = _placed_as_demonstrated(task, MAT_AT)
    fork = base["fork"]
    turned = Placed(fork.T_world @ make_transform(np.zeros(3), rot_z(np.deg2rad(20.0))), 0.0, ())
    outcome = judge_pair(task.setup, task.demo_placement(), {**base, "fork": turned}, MAT_AT)
    assert not outcome.success and "20 deg from parallel" in outcome.reason, outcome.reason
    assert outcome.metrics["parallel_deg"] == pytest.approx(20.0)


# --------------------------------------------------------------------------- the teacher's goals


@pytest.mark.parametrize("name", TASKS)
def test_the_carried_grasp_puts_each_object_at_its_goal_above_the_mat(name: str) -> None:
    task = _task(name)
    setup, placement = task.setup, task.demo_placement()
    poses = {k: make_transform(np.array([*v.xy_m, 0.0]), rot_z(v.yaw_rad)) for k, v in placement.items()}
    for role in setup.roles:
        plan = place_pair.arm_plan(setup, role, poses)
        T_object = poses[role.prop.name]
        T_placed = plan["set_down"] @ np.linalg.inv(plan["grasp"]) @ T_object  # held as grasped
        point = role.point(T_placed, role.prop.variants.demo)
        goal = poses["mat"][:2, 3] + np.asarray(role.goal_xy_m)
        np.testing.assert_allclose(point[:2], goal, atol=1e-9)
        assert T_placed[2, 3] == pytest.approx(MATS.demo.thickness_m + place_pair.SET_DOWN_CLEARANCE_M)


# --------------------------------------------------------------------------- declarations and scenes


@pytest.mark.parametrize("name", TASKS)
def test_registry_builds_each_task_with_its_arms_approaching_their_objects_and_the_mat(name: str) -> None:
    task = _task(name)
    right, left = BODIES[name]
    assert {(s.body, s.arm) for s in task.interference} == {
        (right, "right"),
        (left, "left"),
        ("mat", "right"),
    }
    assert task.time_limit_s == place_pair.TIME_LIMIT_S


@pytest.mark.parametrize("name", TASKS)
def test_every_novel_instance_differs_from_the_demos_in_its_named_dimension(name: str) -> None:
    for role in _task(name).setup.roles:
        variants = role.prop.variants
        demo = variants.demo
        assert is_dataclass(demo) and len(variants.novel) >= 3
        for key, novel in variants.novel.items():
            assert novel.dimension in {f.name for f in fields(demo)}, key
            assert getattr(novel.shape, novel.dimension) != getattr(demo, novel.dimension), key


@pytest.mark.parametrize("name", TASKS)
def test_trial_placements_draw_novel_instances_out_of_the_demo_and_start_clear_of_the_mat(name: str) -> None:
    task = _task(name)
    rng = np.random.default_rng(100)
    ood = [task.sample_placement(rng, "ood") for _ in range(30)]
    for role in task.setup.roles:
        assert {p[role.prop.name].variant for p in ood} == set(role.prop.variants.novel)
    assert {p["mat"].variant for p in ood} == set(MATS.novel)
    assert all(task.starts_clear(p) for p in ood)


@pytest.mark.parametrize("name", TASKS)
def test_the_start_scene_is_visible_from_the_head_camera_and_judged_a_failure(name: str) -> None:
    task = _task(name)
    placement = task.demo_placement()
    sim = Simulation(load_robot("p2"), task.build_scene(placement))
    sim.step(0.5)
    obs = sim.observe(CAMERA)
    grounder = SimGrounder(sim, task.labels, CAMERA)
    masks = {body: grounder.ground(PROMPTS[body], obs) for body in BODIES[name]}
    mat_mask = grounder.ground("the green mat", obs)
    outcome = task.evaluate(sim, placement)
    sim.close()
    assert all(mask.sum() > 150 for mask in masks.values()), {k: int(m.sum()) for k, m in masks.items()}
    assert mat_mask.sum() > 2000
    assert not outcome.success and "inside the mat's edge" in outcome.reason


# --------------------------------------------------------------------------- specs and episodes


def test_each_spec_grasps_and_lifts_by_its_objects_then_places_by_the_mat(tree: TreeIR) -> None:
    spec = load_spec(SPECS / f"{tree.task}.yaml").spec
    assert spec.robot == "p2"
    assert {o.name for o in spec.objects} == {*BODIES[tree.task], "mat"}
    by_name = {s.name: s for s in tree.skills}
    ready = [s for s in tree.skills if s.name == "ready_right"]  # fork_spoon's first look at the mat
    assert all(s.object == "mat" and s.type == "SC" and not s.gripper_events for s in ready)
    for arm, body in zip(("right", "left"), BODIES[tree.task], strict=True):
        mine = [s for s in tree.skills if s.arms == (arm,) and s.name != "ready_right"]
        assert [s.type for s in mine] == ["SC"] * 5
        assert [s.object for s in mine[:3]] == [body] * 3
        place = by_name[f"place_{body}"]
        assert place.object == "mat" and place.gripper_events == {arm: "open"}
        assert mine[1].gripper_events == {arm: "close"} and mine[2].holds_object


def test_the_specs_reuse_the_grasps_of_the_tasks_they_include() -> None:
    bottle_mug = load_spec(SPECS / "place_bottle_mug.yaml").spec
    flatting = load_spec(SPECS / "flatting.yaml").spec
    pouring = load_spec(SPECS / "pouring.yaml").spec
    skills = {s.name: s for s in bottle_mug.skills}
    for reused in flatting.skills[:3]:  # flatting's are `arm: either`; here the right arm's
        assert skills[reused.name] == reused.model_copy(update={"arm": "right"})
    for reused in pouring.skills[1:6:2]:
        assert skills[reused.name] == reused
    fork_spoon = load_spec(SPECS / "place_fork_spoon.yaml").spec
    handover = {s.name: s for s in load_spec(SPECS / "handover.yaml").spec.skills}
    for name in ("approach_spoon", "grasp_spoon", "lift_spoon"):
        mine = next(s for s in fork_spoon.skills if s.name == name)
        assert (
            mine.arm == "left" and mine.type == handover[name].type and mine.object == handover[name].object
        )


def test_one_realistic_episode_places_the_bottle_and_the_mug() -> None:
    tree = compile_spec(load_spec(SPECS / "place_bottle_mug.yaml"))
    result = run_episode(tree, EpisodeConfig(seed=101))
    assert result.success, result.reason


@pytest.mark.slow
def test_one_realistic_episode_places_the_fork_and_the_spoon() -> None:
    tree = compile_spec(load_spec(SPECS / "place_fork_spoon.yaml"))
    result = run_episode(tree, EpisodeConfig(seed=101))
    assert result.success, result.reason


@pytest.mark.slow
def test_one_realistic_ood_episode_places_novel_objects(tree: TreeIR) -> None:
    result = run_episode(tree, EpisodeConfig(seed=100, setting="ood"))
    assert result.success, result.reason


@pytest.mark.slow
def test_replaying_the_demo_open_loop_fails(tree: TreeIR) -> None:
    result = run_episode(tree, EpisodeConfig(seed=100, method="replay", perception="oracle"))
    assert not result.success
