"""Tests of the TOPP-RA path timing (runtime/timing.py)."""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

import numpy as np
import pytest
import toppra.algorithm
import toppra.interpolator

import vlbc.runtime.motion.timing as timing
from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array
from vlbc.robots.description import RobotDescription, load_robot
from vlbc.runtime.motion.kinematics import ArmKinematics, progressive_ik
from vlbc.runtime.motion.timing import TimedTrajectory, TimingError, time_path

DT_S = 0.02


@pytest.fixture(scope="module")
def robot() -> RobotDescription:
    return load_robot("p1")


@pytest.fixture(scope="module")
def vlim(robot: RobotDescription) -> Array:
    return robot.velocity_limits_rad_s


@pytest.fixture(scope="module")
def alim(robot: RobotDescription) -> Array:
    return robot.accel_limits_rad_s2


def _assert_within_limits(traj: TimedTrajectory, vlim: Array, alim: Array) -> None:
    assert np.all(np.abs(traj.qd_rad_s) <= 1.02 * vlim)
    dt = np.diff(traj.t_s)[:, None]
    assert np.all(np.abs(np.diff(traj.q_rad, axis=0) / dt) <= 1.02 * vlim)
    assert np.all(np.abs(np.diff(traj.qd_rad_s, axis=0) / dt) <= 1.1 * alim)


def _random_path(rng: np.random.Generator, m: int, d: int, spread_rad: float) -> Array:
    return np.cumsum(rng.normal(0.0, spread_rad, (m, d)), axis=0)  # (m, d)


def test_time_path_respects_velocity_and_acceleration_limits(vlim: Array, alim: Array) -> None:
    rng = np.random.default_rng(0)
    for m in (2, 5, 20):
        traj = time_path(_random_path(rng, m, 6, 0.3), vlim, alim, DT_S)
        _assert_within_limits(traj, vlim, alim)


def test_time_path_uses_the_limits_nearly_fully_on_a_long_straight_move(vlim: Array, alim: Array) -> None:
    W = np.array([np.zeros(6), np.full(6, 2.0)])
    traj = time_path(W, vlim, alim, DT_S)
    peak_ratio = np.max(np.abs(traj.qd_rad_s) / vlim)
    assert 0.9 <= peak_ratio <= 1.02
    # Bang-coast-bang on the slowest joint: 2 rad at 2 rad/s with 6 rad/s^2 takes 1.333 s.
    assert traj.duration_s == pytest.approx(2.0 / 2.0 + 2.0 / 6.0, rel=0.05)


def test_time_path_starts_and_ends_at_the_waypoints_at_rest(vlim: Array, alim: Array) -> None:
    rng = np.random.default_rng(1)
    W = _random_path(rng, 8, 6, 0.25)
    traj = time_path(W, vlim, alim, DT_S)
    np.testing.assert_array_equal(traj.q_rad[0], W[0])
    np.testing.assert_array_equal(traj.q_rad[-1], W[-1])
    np.testing.assert_allclose(traj.qd_rad_s[0], 0.0, atol=1e-9)
    np.testing.assert_allclose(traj.qd_rad_s[-1], 0.0, atol=1e-9)
    # One period in, the velocity is at most what the acceleration limit allows.
    assert np.all(np.abs(traj.qd_rad_s[1]) <= 1.1 * alim * DT_S)
    assert np.all(np.abs(traj.qd_rad_s[-2]) <= 1.1 * alim * DT_S)


def test_time_path_samples_every_dt_and_passes_through_the_waypoints(vlim: Array, alim: Array) -> None:
    W = np.array([np.zeros(6), np.full(6, 0.5), np.array([1.0, 0.5, 0.0, 0.5, 1.0, 0.5])])
    traj = time_path(W, vlim, alim, DT_S)
    np.testing.assert_allclose(np.diff(traj.t_s), DT_S)
    assert traj.t_s[0] == 0.0
    dense = np.array([traj.sample(t) for t in np.linspace(0.0, traj.duration_s, 2000)])
    for w in W:
        assert np.min(np.linalg.norm(dense - w, axis=1)) < 0.02


def test_time_path_for_two_arms_keeps_both_within_limits_and_synchronised(
    robot: RobotDescription, vlim: Array, alim: Array
) -> None:
    rng = np.random.default_rng(2)
    W = _random_path(rng, 6, 12, 0.2)
    vlim12, alim12 = np.tile(vlim, 2), np.tile(alim, 2)
    traj = time_path(W, vlim12, alim12, DT_S)
    assert traj.q_rad.shape[1] == 12 and traj.qd_rad_s.shape[1] == 12
    _assert_within_limits(traj, vlim12, alim12)
    np.testing.assert_array_equal(traj.q_rad[-1], W[-1])
    # Both arms start and stop together.
    np.testing.assert_allclose(traj.qd_rad_s[[0, -1]], 0.0, atol=1e-9)


def test_time_path_of_one_waypoint_or_repeated_waypoints_is_a_single_sample(vlim: Array, alim: Array) -> None:
    q = np.array([0.1, -1.0, 1.5, 0.0, 1.2, 0.0])
    for W in (q[None, :], np.repeat(q[None, :], 4, axis=0), q):
        traj = time_path(W, vlim, alim, DT_S)
        assert traj.t_s.shape == (1,)
        assert traj.duration_s == 0.0
        np.testing.assert_array_equal(traj.q_rad, q[None, :])
        np.testing.assert_array_equal(traj.qd_rad_s, np.zeros((1, 6)))
        np.testing.assert_array_equal(traj.sample(1.0), q)


def test_time_path_merges_consecutive_duplicate_waypoints(vlim: Array, alim: Array) -> None:
    W = np.array([np.zeros(6), np.zeros(6), np.full(6, 0.5), np.full(6, 0.5), np.full(6, 1.0)])
    traj = time_path(W, vlim, alim, DT_S)
    _assert_within_limits(traj, vlim, alim)
    np.testing.assert_array_equal(traj.q_rad[-1], W[-1])


def test_time_path_with_very_close_waypoints_does_not_overshoot(vlim: Array, alim: Array) -> None:
    W = np.zeros((4, 6))
    W[1, 0], W[2, 0], W[3, 0] = 1.0, 1.0 + 1e-4, 1.0 + 2e-4
    W[3, 1] = 1.0
    traj = time_path(W, vlim, alim, DT_S)
    _assert_within_limits(traj, vlim, alim)
    assert np.all(traj.q_rad[:, 0] <= 1.0 + 2e-4 + 0.02)
    assert np.all(traj.q_rad[:, 0] >= -0.02)


def test_time_path_of_a_sharp_corner_stays_within_limits(vlim: Array, alim: Array) -> None:
    W = np.zeros((3, 6))
    W[1, 0] = 1.0
    W[2, 0], W[2, 1] = 1.0, 1.0
    traj = time_path(W, vlim, alim, DT_S)
    _assert_within_limits(traj, vlim, alim)


def test_time_path_of_a_progressive_ik_segment_is_timed_within_limits(
    robot: RobotDescription, vlim: Array, alim: Array
) -> None:
    kin = ArmKinematics(robot, "right")
    T_start = kin.fk(kin.home_rad)
    T_goal = T_start.copy()
    T_goal[:3, 3] += [0.1, 0.05, 0.1]
    Q = progressive_ik(kin, T_start, T_goal, 20, kin.home_rad)
    traj = time_path(np.vstack([kin.home_rad, Q]), vlim, alim, DT_S)
    _assert_within_limits(traj, vlim, alim)
    np.testing.assert_array_equal(traj.q_rad[-1], Q[-1])
    assert 0.1 < traj.duration_s < 5.0


def test_sample_is_clamped_and_interpolates_between_samples(vlim: Array, alim: Array) -> None:
    W = np.array([np.zeros(6), np.full(6, 1.0)])
    traj = time_path(W, vlim, alim, DT_S)
    np.testing.assert_array_equal(traj.sample(-1.0), W[0])
    np.testing.assert_array_equal(traj.sample(traj.duration_s + 5.0), W[-1])
    t_mid = 0.5 * (traj.t_s[3] + traj.t_s[4])
    np.testing.assert_allclose(traj.sample(t_mid), 0.5 * (traj.q_rad[3] + traj.q_rad[4]))


def test_time_path_rejects_inconsistent_shapes(vlim: Array, alim: Array) -> None:
    with pytest.raises(ValueError):
        time_path(np.zeros((3, 6)), vlim[:5], alim, DT_S)
    with pytest.raises(ValueError):
        time_path(np.zeros((0, 6)), vlim, alim, DT_S)
    with pytest.raises(ValueError):
        time_path(np.zeros((3, 6)), vlim, alim, 0.0)


def test_toppra_failure_raises_timing_error_naming_the_path_length(
    monkeypatch: pytest.MonkeyPatch, vlim: Array, alim: Array
) -> None:
    def fail(*_args: object, **_kwargs: object) -> Array:
        raise RuntimeError("infeasible")

    monkeypatch.setattr(timing, "_toppra", fail)
    W = np.array([np.zeros(6), np.full(6, 0.5), np.full(6, 1.0)])
    with pytest.raises(TimingError) as info:
        time_path(W, vlim, alim, DT_S)
    assert isinstance(info.value, VlbcError)
    assert info.value.n_waypoints == 3
    assert "3 waypoint(s)" in str(info.value)
    assert f"{np.linalg.norm(np.full(6, 1.0)):.3f} rad" in str(info.value)
    assert "infeasible" in str(info.value)


def test_time_path_with_fewer_gridpoints_stays_within_limits_and_about_as_fast(
    vlim: Array, alim: Array
) -> None:
    rng = np.random.default_rng(101)
    for m in (3, 7, 20):
        W = _random_path(rng, m, 6, 0.2)
        coarse = time_path(W, vlim, alim, DT_S, min_gridpoints=20)
        _assert_within_limits(coarse, vlim, alim)
        assert np.array_equal(coarse.q_rad[[0, -1]], W[[0, -1]])
        assert coarse.duration_s == pytest.approx(time_path(W, vlim, alim, DT_S).duration_s, rel=0.03)


def test_time_path_default_grid_is_the_shipped_one(vlim: Array, alim: Array) -> None:
    W = _random_path(np.random.default_rng(102), 7, 6, 0.2)
    default, explicit = time_path(W, vlim, alim, DT_S), time_path(W, vlim, alim, DT_S, min_gridpoints=100)
    assert np.array_equal(default.q_rad, explicit.q_rad) and np.array_equal(default.t_s, explicit.t_s)


def test_toppra_constraints_are_built_once_per_limits(vlim: Array, alim: Array) -> None:
    first = timing._constraints(vlim, alim)
    assert timing._constraints(vlim.copy(), alim.copy()) is first
    assert timing._constraints(vlim * 0.5, alim) is not first


def test_a_deferred_module_is_the_real_module_at_first_use() -> None:
    import json

    assert timing._DeferredModule("json").dumps is json.dumps


def test_deferred_imports_bind_a_stand_in_that_leaves_sys_modules_on_exit() -> None:
    name = "colorsys"
    if name in sys.modules:
        pytest.skip(f"{name} is already imported in this process")
    with timing._deferred((name,)):
        stand_in = importlib.import_module(name)
        assert isinstance(stand_in, timing._DeferredModule)
        with pytest.raises(AttributeError, match="deferred"):
            stand_in.rgb_to_hsv  # noqa: B018
    assert name not in sys.modules
    assert stand_in.rgb_to_hsv(1.0, 0.0, 0.0) == (0.0, 1.0, 1.0)  # the real module, imported now
    assert isinstance(sys.modules[name], types.ModuleType)
    assert not isinstance(sys.modules[name], timing._DeferredModule)


class _FlakySolver:
    """A toppra solver wrapper whose forward-pass solves at one stage fail (NaN) a number of times."""

    def __init__(self, solver: Any, stage: int, failures: int) -> None:
        self.solver, self.stage, self.failures = solver, stage, failures

    def __getattr__(self, name: str) -> Any:
        return getattr(self.solver, name)

    def solve_stagewise_optim(self, i: int, H: Any, g: Array, x_min: float, *rest: float) -> Array:
        result = np.asarray(self.solver.solve_stagewise_optim(i, H, g, x_min, *rest))
        if i == self.stage and not np.isnan(x_min) and self.failures > 0:
            self.failures -= 1
            return np.full_like(result, np.nan)
        return result


def _path_and_grid(W: Array) -> tuple[Any, Array]:
    seg = np.linalg.norm(np.diff(W, axis=0), axis=1)
    ss = np.concatenate([[0.0], np.cumsum(seg)]) / seg.sum()
    ss[-1] = 1.0
    path = next(timing._interpolants(ss, W))
    return path, timing._gridpoints(path, ss)


def _toppra_instance(W: Array, vlim: Array, alim: Array) -> Any:
    path, grid = _path_and_grid(W)
    return toppra.algorithm.TOPPRA(
        timing._constraints(vlim, alim), path, gridpoints=grid, solver_wrapper="seidel"
    )


def _lean_solver(W: Array, vlim: Array, alim: Array) -> Any:
    return timing._seidel_solver(*_path_and_grid(W), vlim, alim)


def test_the_lean_toppra_loop_gives_toppras_own_path_velocities_bit_for_bit(vlim: Array, alim: Array) -> None:
    rng = np.random.default_rng(103)
    for m, d, spread in ((2, 6, 0.3), (5, 6, 0.05), (12, 12, 0.2), (25, 6, 0.01)):
        W = _random_path(rng, m, d, spread)
        limits = (np.tile(vlim, d // 6), np.tile(alim, d // 6))
        _, reference, _ = _toppra_instance(W, *limits).compute_parameterization(0.0, 0.0)
        lean, failure = timing._rest_to_rest(_lean_solver(W, *limits))
        assert failure == "" and np.array_equal(lean, reference)


@pytest.mark.parametrize("failures", [3, 50])
def test_the_lean_toppra_loop_retries_and_fails_as_toppra_does(
    vlim: Array, alim: Array, failures: int
) -> None:
    W = _random_path(np.random.default_rng(104), 6, 6, 0.2)
    instance = _toppra_instance(W, vlim, alim)
    instance.solver_wrapper = _FlakySolver(instance.solver_wrapper, stage=7, failures=failures)
    _, reference, _ = instance.compute_parameterization(0.0, 0.0)
    lean, failure = timing._rest_to_rest(_FlakySolver(_lean_solver(W, vlim, alim), 7, failures))
    assert np.array_equal(lean, reference, equal_nan=True)
    assert (failure == "forward pass failed") == bool(np.isnan(reference).any()) == (failures > 10)


def test_the_lean_solver_rejects_a_grid_toppra_rejects(vlim: Array, alim: Array) -> None:
    path, grid = _path_and_grid(_random_path(np.random.default_rng(105), 4, 6, 0.2))
    for bad in (grid[1:], grid[::-1], np.concatenate([grid[:3], grid[2:]])):
        with pytest.raises(ValueError):
            timing._seidel_solver(path, bad, vlim, alim)


def test_a_stretched_trajectory_lasts_the_minimum_with_the_same_ends_and_slower_velocities() -> None:
    W = np.array([[0.0] * 6, [0.3, -0.2, 0.1, 0.0, 0.2, 0.0], [0.5, -0.1, 0.3, 0.1, 0.2, 0.1]])  # (3, 6)
    fast = time_path(W, np.full(6, 2.0), np.full(6, 8.0), 0.01)
    slow = fast.stretched(3.0 * fast.duration_s, 0.01)
    assert slow.duration_s == pytest.approx(3.0 * fast.duration_s)
    assert np.allclose(slow.q_rad[0], W[0]) and np.allclose(slow.q_rad[-1], W[-1])
    assert np.abs(slow.qd_rad_s).max() == pytest.approx(np.abs(fast.qd_rad_s).max() / 3.0, rel=0.05)
    assert fast.stretched(0.5 * fast.duration_s, 0.01) is fast  # already slow enough


def test_a_millimetre_zigzag_toppra_cannot_time_is_a_straight_rest_to_rest_move_within_the_limits() -> None:
    # seven IK waypoints of an approach that starts at its goal, 0.001 rad of zigzag in all
    W = np.zeros((7, 6))
    W[1::2, 0] = 2e-4
    W[-1] = [1e-4, 1e-4, 0.0, 0.0, 0.0, 0.0]
    vlim, alim = np.full(6, 2.0), np.full(6, 6.0)
    traj = time_path(W, vlim, alim, 0.02)
    assert np.allclose(traj.q_rad[0], W[0]) and np.allclose(traj.q_rad[-1], W[-1])
    assert np.all(np.abs(traj.qd_rad_s) <= vlim + 1e-9)
    assert traj.qd_rad_s[0] == pytest.approx(np.zeros(6)) and traj.qd_rad_s[-1] == pytest.approx(np.zeros(6))


@pytest.mark.parametrize("m", [2, 3, 4, 7, 25])
def test_the_cubic_path_is_toppras_spline_bit_for_bit(m: int) -> None:
    rng = np.random.default_rng(100 + m)
    W = _random_path(rng, m, 6, 0.2)
    seg = np.linalg.norm(np.diff(W, axis=0), axis=1)
    ss = np.concatenate([[0.0], np.cumsum(seg)]) / seg.sum()
    ss[-1] = 1.0
    ours, theirs = timing._CubicPath(ss, W), toppra.interpolator.SplineInterpolator(ss, W)
    s = np.concatenate([np.linspace(0.0, 1.0, 57), [0.37]])  # (58,)
    for order in (0, 1, 2):
        np.testing.assert_array_equal(ours(s, order), theirs(s, order))
    np.testing.assert_array_equal(ours(0.37), theirs(0.37))
    np.testing.assert_allclose(ours(1.0), W[-1], rtol=0, atol=1e-12)
