"""The set-upright family on P2 (reorient, upright, flatting, flipping): predicate, grasps, scenes,
specs and real episodes."""

from __future__ import annotations

from dataclasses import fields, is_dataclass
from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import make_transform, rot_x, rot_y, tilt_rad
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import CAMERA, EpisodeConfig, EpisodeObserver, EpisodeStart, run_episode
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.rest_states import rest_pose
from vlbc.runtime.sim.tasks import set_upright
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.sim.tasks.set_upright import UprightTask, mirrored_placement, stands_upright
from vlbc.runtime.tree.context import ArmChoice
from vlbc.runtime.tree.either import arm_choice_of

SPECS = Path(__file__).resolve().parents[3] / "specs"
TASKS = ("reorient", "upright", "flatting", "flipping")
ARMS = {"reorient": "right", "upright": "left", "flatting": "right", "flipping": "right"}
H_M = 0.15  # a made-up object's height
UPRIGHT = make_transform(np.array([0.0, 0.0, H_M / 2]), np.eye(3))  # its centre frame, standing


def _task(name: str) -> UprightTask:
    task = make_task(name)
    assert isinstance(task, UprightTask)
    return task


@pytest.fixture(scope="module", params=TASKS)
def tree(request: pytest.FixtureRequest) -> TreeIR:
    return compile_spec(load_spec(SPECS / f"{request.param}.yaml"))


# --------------------------------------------------------------------------- the success predicate


def _resting(R: np.ndarray) -> np.ndarray:
    """The made-up object's centre frame (4, 4) turned by ``R`` (3, 3), its base's middle on the table."""
    return make_transform(0.5 * H_M * R[:, 2], R)


def test_an_upright_object_at_rest_and_released_stands_upright() -> None:
    outcome = stands_upright(UPRIGHT, H_M, 0.0, ())
    assert outcome.success, outcome.reason
    assert outcome.metrics == {"tilt_deg": 0.0, "base_height_m": 0.0, "speed_m_s": 0.0}


def test_an_object_tilted_past_12_deg_does_not_stand_upright() -> None:
    assert stands_upright(_resting(rot_x(np.deg2rad(11.0))), H_M, 0.0, ()).success
    outcome = stands_upright(_resting(rot_x(np.deg2rad(13.0))), H_M, 0.0, ())
    assert not outcome.success and "tilted 13 deg" in outcome.reason


def test_an_upside_down_or_lying_object_does_not_stand_upright() -> None:
    for R, tilt in ((rot_x(np.pi), 180.0), (rot_y(np.pi / 2), 90.0)):
        outcome = stands_upright(_resting(R), H_M, 0.0, ())
        assert not outcome.success
        assert outcome.metrics["tilt_deg"] == pytest.approx(tilt)


def test_an_object_held_above_the_table_moving_or_touched_does_not_stand_upright() -> None:
    held = stands_upright(make_transform(np.array([0.0, 0.0, H_M / 2 + 0.02]), np.eye(3)), H_M, 0.0, ())
    assert not held.success and "base 2.0 cm above the table" in held.reason
    moving = stands_upright(UPRIGHT, H_M, 0.05, ())
    assert not moving.success and "moving" in moving.reason
    touched = stands_upright(UPRIGHT, H_M, 0.0, ("right",))
    assert not touched.success and "touched by the right arm" in touched.reason


# --------------------------------------------------------------------------- grasps and turns


def test_the_lying_grasp_leans_towards_the_top_with_fingers_across_the_axis() -> None:
    lean = set_upright.LEAN_RAD
    T = set_upright.lying_top_down_grasp(np.zeros(3), lean, 1.0)
    R = T[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    # object frame lying: +x up, +z to the top; the approach points down and towards the top
    assert R[0, 2] == pytest.approx(-np.cos(lean)) and R[2, 2] == pytest.approx(np.sin(lean))
    assert abs(R[2, 1]) < 1e-12  # the fingers close across the axis


@pytest.mark.parametrize("name", TASKS)
def test_the_teachers_turn_stands_the_held_object_upright(name: str) -> None:
    task = _task(name)
    setup, shape = task.setup, task.setup.prop.variants.demo
    at = setup.prop.demo
    T_object = rest_pose(setup.state, at.xy_m, at.yaw_rad, shape)
    T_tcp = T_object @ setup.grasp(shape)
    R_turn = set_upright.turned_upright(T_tcp, T_object, setup)
    turned = R_turn @ T_object[:3, :3]
    assert float(np.degrees(tilt_rad(make_transform(np.zeros(3), turned)))) == pytest.approx(0.0, abs=1e-6)


# --------------------------------------------------------------------------- declarations and scenes


@pytest.mark.parametrize("name", TASKS)
def test_registry_builds_each_task_with_its_arm_approaching_its_object(name: str) -> None:
    task = _task(name)
    [interference] = task.interference
    assert interference.body == task.setup.prop.name
    assert interference.arm == ARMS[name] == task.setup.arm
    assert task.time_limit_s == set_upright.TIME_LIMIT_S


@pytest.mark.parametrize("name", TASKS)
def test_every_novel_instance_differs_from_the_demos_in_its_named_dimension(name: str) -> None:
    variants = _task(name).setup.prop.variants
    demo = variants.demo
    assert is_dataclass(demo) and len(variants.novel) >= 3
    for key, novel in variants.novel.items():
        assert novel.dimension in {f.name for f in fields(demo)} | {"height_m"}, key
        assert getattr(novel.shape, novel.dimension) != getattr(demo, novel.dimension), key


@pytest.mark.parametrize("name", TASKS)
def test_ood_placements_draw_only_novel_instances(name: str) -> None:
    task = _task(name)
    rng = np.random.default_rng(100)
    drawn = {task.sample_placement(rng, "ood")[task.setup.prop.name].variant for _ in range(30)}
    assert drawn == set(task.setup.prop.variants.novel)


@pytest.mark.parametrize("name", TASKS)
def test_trials_put_the_object_on_either_arms_side_mirroring_the_jittered_placement(name: str) -> None:
    task = _task(name)
    body = task.setup.prop.name
    demo_y_m = task.setup.prop.demo.xy_m[1]
    ys = [task.sample_placement(np.random.default_rng(seed), "id")[body].xy_m[1] for seed in range(100, 130)]
    assert sum(y * demo_y_m > 0 for y in ys) >= 8 and sum(y * demo_y_m < 0 for y in ys) >= 8
    again = task.sample_placement(np.random.default_rng(100), "id")[body]
    assert again == task.sample_placement(np.random.default_rng(100), "id")[body]  # seeded
    mirrored = mirrored_placement(again)
    assert mirrored.xy_m == (again.xy_m[0], -again.xy_m[1]) and mirrored.yaw_rad == -again.yaw_rad
    assert mirrored.variant == again.variant


@pytest.mark.parametrize("name", TASKS)
def test_the_start_scene_is_visible_from_the_head_camera_and_judged_a_failure(name: str) -> None:
    task = _task(name)
    placement = task.demo_placement()
    sim = Simulation(load_robot("p2"), task.build_scene(placement))
    sim.step(0.5)
    obs = sim.observe(CAMERA)
    prompt = {"reorient": "the capped bottle", "flatting": "the bottle"}.get(name, "the red mug")
    mask = SimGrounder(sim, task.labels, CAMERA).ground(prompt, obs)
    outcome = task.evaluate(sim, placement)
    sim.close()
    assert mask.sum() > 500
    assert not outcome.success
    expected = 90.0 if task.setup.state == "lying" else 180.0
    assert outcome.metrics["tilt_deg"] == pytest.approx(expected, abs=3.0)


# --------------------------------------------------------------------------- specs and episodes


def test_each_spec_compiles_to_approach_grasp_lift_then_the_demonstrated_turn(tree: TreeIR) -> None:
    spec = load_spec(SPECS / f"{tree.task}.yaml").spec
    assert spec.robot == "p2"
    assert [o.orientation for o in spec.objects] == [_task(tree.task).setup.state == "lying"]
    types = [s.type for s in tree.skills]
    assert types[:3] == ["SC"] * 3 and set(types[3:]) == {"SI"}
    assert {s.arms for s in tree.skills} == {(ARMS[tree.task],)}
    grip = [(s.name, s.gripper_events) for s in tree.skills if s.gripper_events]
    arm = ARMS[tree.task]
    assert [g for _, g in grip] == [{arm: "close"}, {arm: "open"}]
    assert grip[1][0].startswith("set_down_")
    assert tree.skills[2].holds_object and tree.skills[0].pregrasp


def test_one_realistic_episode_sets_the_object_upright(tree: TreeIR) -> None:
    result = run_episode(tree, EpisodeConfig(seed=101))
    assert result.success, result.reason


class _ArmWatcher(EpisodeObserver):
    """Keeps the running tree, to read its arm choice at the end."""

    def begin(self, start: EpisodeStart) -> None:
        self.root = start.tree.root

    @property
    def choice(self) -> ArmChoice | None:
        return arm_choice_of(self.root)


@pytest.mark.parametrize(("seed", "arm"), [(100, "left"), (101, "right")])
def test_reorient_is_done_by_the_arm_on_the_bottles_side_mirrored_or_as_recorded(seed: int, arm: str) -> None:
    tree = compile_spec(load_spec(SPECS / "reorient.yaml"))
    watcher = _ArmWatcher()
    result = run_episode(tree, EpisodeConfig(seed=seed), observers=[watcher])
    assert watcher.choice is not None and watcher.choice.arm == arm
    assert watcher.choice.mirrored == (arm != "right")
    assert result.arm_choice == watcher.choice
    assert result.summary()["arm_choice"]["arm"] == arm  # the eval JSON records it
    assert result.success, result.reason


@pytest.mark.slow
def test_one_oracle_ood_episode_sets_a_novel_object_upright(tree: TreeIR) -> None:
    result = run_episode(tree, EpisodeConfig(seed=102, setting="ood", perception="oracle"))
    assert result.success, result.reason


def _farthest_seed(name: str, seeds: range) -> int:
    """The seed whose ID placement puts the object farthest from its demo spot."""
    task = _task(name)
    demo_xy = np.asarray(task.setup.prop.demo.xy_m)

    def offset_m(seed: int) -> float:
        at = task.sample_placement(np.random.default_rng(seed), "id")[task.setup.prop.name]
        return float(np.linalg.norm(np.asarray(at.xy_m) - demo_xy))

    return max(seeds, key=offset_m)


@pytest.mark.slow
def test_replaying_the_demo_on_the_farthest_placement_fails(tree: TreeIR) -> None:
    seed = _farthest_seed(tree.task, range(100, 106))
    result = run_episode(tree, EpisodeConfig(seed=seed, method="replay", perception="oracle"))
    assert not result.success, seed


@pytest.mark.parametrize("name", TASKS)
def test_a_mirrored_trials_strikes_land_on_its_side_on_that_sides_arms_approach(name: str) -> None:
    task = _task(name)
    body = task.setup.prop.name
    as_demo = task.demo_placement()
    mirrored = {n: mirrored_placement(at) for n, at in as_demo.items()}

    specs, centres = task.interference_at(mirrored)
    same_specs, same_centres = task.interference_at(as_demo)

    assert same_specs == task.interference and same_centres == task.trial_centres()
    assert centres[body].xy_m[1] == pytest.approx(-task.trial_centres()[body].xy_m[1])
    assert {s.arm for s in specs} == {"left", "right"} - {s.arm for s in task.interference}
