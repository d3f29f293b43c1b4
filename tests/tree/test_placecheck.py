"""The place's postcondition: a placed object rests where the plan put it, or it is placed again."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.geometry import make_transform
from vlbc.compiler.spec_loader import load_spec
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.tree import builder
from vlbc.runtime.tree.context import RuntimeContext
from vlbc.runtime.tree.placecheck import expected_rest, judge_rest, keeps_up

REPO = Path(__file__).resolve().parents[2]
BOTTLE_EXTENT_M = np.array([0.067, 0.067, 0.15])  # an upright bottle's extent along x, y, z


def _anchor(x_m: float, y_m: float, extent_m: np.ndarray = BOTTLE_EXTENT_M) -> ObjectAnchor:
    return ObjectAnchor(np.array([x_m, y_m, 0.5 * extent_m[2]]), None, extent_m, 500)


def _rot_z(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _places(spec: str) -> list[tuple[str, str, str]]:
    tree = compile_spec(load_spec(REPO / "specs" / f"{spec}.yaml"))
    ctx = cast(RuntimeContext, SimpleNamespace(tree=tree))  # final_places reads only the tree
    return [(p.skill.name, p.arm, p.object) for p in builder.final_places(ctx)]


def test_a_bottle_seen_where_the_plan_put_it_rests_at_its_goal_and_one_5_cm_off_does_not() -> None:
    expected = _anchor(0.10, -0.05)

    assert judge_rest(expected, _anchor(0.11, -0.05)).at_goal
    off = judge_rest(expected, _anchor(0.10, 0.0))
    assert not off.at_goal and off.stands
    assert off.xy_error_m == pytest.approx(0.05)
    assert off.tol_xy_m == pytest.approx(0.0335)  # half the bottle's width (more than 3 cm)


def test_a_bottle_that_fell_over_at_its_goal_does_not_rest_there() -> None:
    lying = ObjectAnchor(np.array([0.10, -0.05, 0.0335]), None, np.array([0.15, 0.067, 0.067]), 500)

    rest = judge_rest(_anchor(0.10, -0.05), lying)

    assert rest.upright and not rest.stands and not rest.at_goal
    assert "does not stand" in rest.describe()


def test_a_pen_the_carry_turned_into_the_cup_is_not_judged_so_the_success_carries_no_failure() -> None:
    tree = compile_spec(load_spec(REPO / "specs" / "inserting.yaml"))
    result = run_episode(tree, EpisodeConfig(seed=100))  # its pen in the cup merged with the cup: 80 mm wide
    assert result.success
    assert result.failure is None


def test_the_object_is_expected_where_the_release_pose_carries_its_place_in_the_gripper() -> None:
    T_grasp = make_transform(np.array([0.10, -0.20, 0.08]), np.eye(3))
    T_release = make_transform(np.array([-0.05, 0.0, 0.09]), _rot_z(np.pi / 2))
    held = _anchor(0.12, -0.20)  # 2 cm along x from the TCP

    expected = expected_rest(T_grasp, held, T_release)

    np.testing.assert_allclose(expected.position_m, [-0.05, 0.02, 0.085], atol=1e-9)  # turned 90 deg about z
    assert keeps_up(T_grasp, T_release)
    tipped = make_transform(np.zeros(3), np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]))
    assert not keeps_up(T_grasp, tipped)  # a lying bottle set upright


def test_the_final_places_are_the_releases_of_carried_objects_and_not_hand_overs() -> None:
    assert _places("place_bottle_mug") == [("place_bottle", "right", "bottle"), ("place_mug", "left", "mug")]
    assert _places("reorient") == [("set_down_bottle", "right", "bottle")]
    assert _places("pouring") == []  # nothing is let go
    assert _places("handover") == []  # the spoon is handed over; the left arm took it by a hand-over
    assert _places("unscrew") == []  # the cap was never lifted between its grasps


def _bench_accounting() -> Any:
    """``accounting`` of benchmarks/bench_speed.py: it fingerprints the final state (``qpos_sha``)."""
    spec = importlib.util.spec_from_file_location("bench_speed", REPO / "benchmarks" / "bench_speed.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.accounting


@pytest.mark.parametrize("perception", ["oracle", "realistic"])
def test_a_place_that_holds_leaves_the_episode_bit_identical(
    perception: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    accounting = _bench_accounting()
    tree = compile_spec(load_spec(REPO / "specs" / "reorient.yaml"))
    outcomes = []
    for checked in (True, False):
        if not checked:
            monkeypatch.setattr(builder, "final_places", lambda ctx: [])  # the tree without the check
        with accounting() as acc:
            result = run_episode(tree, EpisodeConfig(seed=101, perception=perception))
        outcomes.append((result.success, result.sim_time_s, acc["qpos_sha"], acc["steps"]))
    assert outcomes[0] == outcomes[1]
    assert outcomes[0][0]
