"""Time-optimal timing of joint-space paths with TOPP-RA.

:func:`time_path` turns joint waypoints (one arm, or both arms stacked so that
their relative motion is kept) into a :class:`TimedTrajectory` sampled at the
control period, at rest at both ends and within the per-joint velocity and
acceleration limits.
"""

from __future__ import annotations

import importlib
import logging
import math
import sys
import types
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
from scipy.interpolate import PchipInterpolator, PPoly

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array


class _DeferredModule(types.ModuleType):
    """A stand-in for a module that is imported for real at the first use of one of its attributes."""

    def __getattr__(self, name: str) -> Any:
        if sys.modules.get(self.__name__) is self:  # still standing in: importing would find itself
            raise AttributeError(f"module {self.__name__!r} is deferred while toppra is imported")
        return getattr(importlib.import_module(self.__name__), name)


@contextmanager
def _deferred(names: tuple[str, ...]) -> Iterator[None]:
    """While inside, importing one of ``names`` (not yet imported) binds a :class:`_DeferredModule`.

    toppra imports ``matplotlib.pyplot`` at module level for its debugging plots only, which
    costs most of toppra's import time; the stand-ins leave ``sys.modules`` on exit, so any
    later import of matplotlib (and a toppra plot, through the stand-in) gets the real module.
    """
    stubs = {name: _DeferredModule(name) for name in names if name not in sys.modules}
    for name, stub in stubs.items():
        parent, _, child = name.rpartition(".")
        if parent in stubs:
            setattr(stubs[parent], child, stub)  # `import a.b as c` reads b as an attribute of a
        sys.modules[name] = stub
    try:
        yield
    finally:
        for name, stub in stubs.items():
            if sys.modules.get(name) is stub:
                del sys.modules[name]


with _deferred(("matplotlib", "matplotlib.pyplot")):
    import toppra
    import toppra.algorithm
    import toppra.constants as toppra_constants
    import toppra.constraint
    import toppra.exceptions
    import toppra.interpolator
    from toppra.solverwrapper.cy_seidel_solverwrapper import seidelWrapper

logging.getLogger("toppra").setLevel(logging.ERROR)

DUPLICATE_TOL_RAD = 1e-6  # consecutive waypoints closer than this (joint-space norm) are merged
SHORT_PATH_RAD = 0.01  # a path shorter than this that TOPP-RA cannot time is a straight joint move
_OVERSHOOT_FRACTION = 0.1  # a spline leaving a segment's box by more than this fraction of it overshoots
_OVERSHOOT_MIN_RAD = 1e-3
_LIMIT_MARGIN = 0.98  # limits handed to toppra, which enforces them at gridpoints only
_MIN_GRIDPOINTS = 100
"""Grid intervals over the whole path at the least (see :func:`time_path`'s ``min_gridpoints``)."""
_MAX_GRIDPOINTS = 1000
_MAX_REFINEMENTS = 3
_MIN_CHECKED_INTERVAL_S = 1e-3
_GRID_ERR_RAD = 1e-3  # gridpoint spacing target: local quadratic interpolation error of the path
_GRID_PER_SEGMENT = 4  # at least this many grid intervals per waypoint segment


class TimingError(VlbcError):
    """A path cannot be time-parameterised.

    Args:
        n_waypoints: number of (deduplicated) waypoints of the path.
        length_rad: joint-space length of the path.
        reason: what failed.
    """

    def __init__(self, n_waypoints: int, length_rad: float, reason: str) -> None:
        self.n_waypoints = n_waypoints
        self.length_rad = float(length_rad)
        self.reason = reason
        super().__init__(
            f"cannot time a path of {n_waypoints} waypoint(s), {self.length_rad:.3f} rad long in joint "
            f"space: {reason}"
        )


@dataclass(frozen=True, eq=False)
class TimedTrajectory:
    """A joint trajectory sampled on a uniform time grid.

    Attributes:
        t_s: sample times (k,), from 0, every control period.
        q_rad: joint positions (k, d).
        qd_rad_s: joint velocities (k, d); zero at both ends.
    """

    t_s: Array  # (k,)
    q_rad: Array  # (k, d)
    qd_rad_s: Array  # (k, d)

    @property
    def duration_s(self) -> float:
        """Time of the last sample."""
        return float(self.t_s[-1] - self.t_s[0])

    @property
    def n_samples(self) -> int:
        """Number of samples k."""
        return int(self.t_s.shape[0])

    def stretched(self, min_duration_s: float, dt_s: float) -> TimedTrajectory:
        """The same path slowed uniformly to last at least ``min_duration_s``, sampled every ``dt_s``.

        Uniform time scaling by k >= 1 divides every velocity by k and every acceleration by
        k^2, so the slowed trajectory stays within the limits it was timed under.
        """
        if self.duration_s <= 0.0 or self.duration_s >= min_duration_s:
            return self
        k = min_duration_s / self.duration_s
        t_s = np.arange(0.0, min_duration_s + 0.5 * dt_s, dt_s)  # (k',)
        t_s[-1] = min_duration_s
        q = np.array([self.sample(t / k) for t in t_s])  # (k', d)
        qd = np.gradient(q, t_s, axis=0)
        qd[0], qd[-1] = 0.0, 0.0
        return TimedTrajectory(t_s=t_s, q_rad=q, qd_rad_s=qd)

    def sample(self, t: float) -> Array:
        """Joint positions (d,) at time ``t`` (linear between samples, clamped to the ends)."""
        if t <= self.t_s[0]:
            return self.q_rad[0].copy()
        if t >= self.t_s[-1]:
            return self.q_rad[-1].copy()
        i = int(np.searchsorted(self.t_s, t, side="right")) - 1
        a = (t - self.t_s[i]) / (self.t_s[i + 1] - self.t_s[i])
        return (1.0 - a) * self.q_rad[i] + a * self.q_rad[i + 1]


class _WaypointPath(toppra.interpolator.AbstractGeometricPath):
    """A path through joint waypoints (m, d) at path parameters ``ss`` (m,), evaluated by order.

    Subclasses set ``_orders``: the interpolant and its first and second derivatives.
    """

    _orders: tuple[Any, Any, Any]

    def __init__(self, ss: Array, waypoints: Array) -> None:
        self._ss = ss
        self._waypoints = waypoints

    def __call__(self, path_positions: float | Array, order: int = 0) -> Array:
        if order not in (0, 1, 2):
            raise ValueError(f"invalid order {order}")
        return np.asarray(self._orders[order](path_positions))

    @property
    def dof(self) -> int:
        return int(self._waypoints.shape[1])

    @property
    def path_interval(self) -> Array:
        return np.array([self._ss[0], self._ss[-1]])

    @property
    def waypoints(self) -> tuple[Array, Array]:
        return self._ss, self._waypoints


class _PchipPath(_WaypointPath):
    """Shape-preserving (no overshoot) C1 interpolation of the waypoints, for toppra."""

    def __init__(self, ss: Array, waypoints: Array) -> None:
        super().__init__(ss, waypoints)
        p = PchipInterpolator(ss, waypoints, axis=0)
        pd = p.derivative()
        self._orders = (p, pd, pd.derivative())


class _CubicPath(_WaypointPath):
    """The not-a-knot cubic spline through the waypoints (scipy's ``CubicSpline`` default), for toppra.

    The same interpolant as ``toppra.interpolator.SplineInterpolator``, equal to it bit for
    bit, built for less: scipy's ``CubicSpline`` goes through its array-API layer and checks
    its input, and toppra derives two more splines from it, which together cost more than a
    short path's whole parameterisation. Here the same system is solved directly and the
    derivatives' coefficients are the spline's, scaled as ``PPoly.derivative`` scales them.
    """

    def __init__(self, ss: Array, waypoints: Array) -> None:
        super().__init__(ss, waypoints)
        c = _not_a_knot_coefficients(ss, waypoints)  # (4, m-1, d), highest power first
        cd = c[:3] * np.array([3.0, 2.0, 1.0])[:, None, None]  # (3, m-1, d)
        cdd = cd[:2] * np.array([2.0, 1.0])[:, None, None]  # (2, m-1, d)
        self._orders = (
            PPoly.construct_fast(c, ss),
            PPoly.construct_fast(cd, ss),
            PPoly.construct_fast(cdd, ss),
        )


def _not_a_knot_slopes(ss: Array, W: Array) -> Array:
    """Knot slopes dq/ds (m, d) of the not-a-knot cubic spline through ``W`` (m, d) at ``ss`` (m,), m >= 3.

    scipy's ``CubicSpline(bc_type="not-a-knot")`` system, solved by the same LAPACK routines
    (banded for m > 3, a parabola's dense 3 x 3 for m = 3), so that the slopes are equal to
    scipy's to the last bit and the timed trajectories to toppra's spline path.
    """
    m = len(ss)
    dx = np.diff(ss)  # (m-1,)
    slope = np.diff(W, axis=0) / dx[:, None]  # (m-1, d)
    if m == 3:  # a parabola: both end conditions tie all three slopes
        A = np.array([[1.0, 1.0, 0.0], [dx[1], 2.0 * (dx[0] + dx[1]), dx[0]], [0.0, 1.0, 1.0]])
        b = np.stack([2.0 * slope[0], 3.0 * (dx[0] * slope[1] + dx[1] * slope[0]), 2.0 * slope[1]])
        return np.asarray(scipy.linalg.solve(A, b, overwrite_a=True, overwrite_b=True, check_finite=False))
    ab = np.zeros((3, m))  # banded: upper diagonal, diagonal, lower diagonal
    ab[1, 1:-1] = 2.0 * (dx[:-1] + dx[1:])
    ab[0, 2:] = dx[:-1]
    ab[-1, :-2] = dx[1:]
    b = np.empty_like(W)
    b[1:-1] = 3.0 * (dx[1:, None] * slope[:-1] + dx[:-1, None] * slope[1:])
    d0, d1 = ss[2] - ss[0], ss[-1] - ss[-3]
    ab[1, 0], ab[0, 1] = dx[1], d0
    ab[1, -1], ab[-1, -2] = dx[-2], d1
    b[0] = ((dx[0] + 2.0 * d0) * dx[1] * slope[0] + dx[0] ** 2 * slope[1]) / d0
    b[-1] = (dx[-1] ** 2 * slope[-2] + (2.0 * d1 + dx[-1]) * dx[-2] * slope[-1]) / d1
    return np.asarray(
        scipy.linalg.solve_banded((1, 1), ab, b, overwrite_ab=True, overwrite_b=True, check_finite=False)
    )


def _not_a_knot_coefficients(ss: Array, W: Array) -> Array:
    """Per-segment cubic coefficients (4, m-1, d) in powers of (s - ss[i]), highest first.

    Two waypoints give the straight line (scipy's not-a-knot spline of two points).
    """
    dx = np.diff(ss)[:, None]  # (m-1, 1)
    slope = np.diff(W, axis=0) / dx  # (m-1, d)
    if len(ss) == 2:
        zeros = np.zeros_like(slope)
        return np.stack([zeros, zeros, slope, W[:-1]])
    dq = _not_a_knot_slopes(ss, W)  # (m, d)
    t = (dq[:-1] + dq[1:] - 2.0 * slope) / dx
    return np.stack([t / dx, (slope - dq[:-1]) / dx - t, dq[:-1], W[:-1]])


def _dedupe(waypoints_rad: Array) -> Array:
    """Waypoints (m', d) without consecutive near-duplicates; the first and last are kept exactly."""
    kept = [waypoints_rad[0]]
    for q in waypoints_rad[1:]:
        if np.linalg.norm(q - kept[-1]) > DUPLICATE_TOL_RAD:
            kept.append(q)
    if len(kept) > 1 and np.linalg.norm(waypoints_rad[-1] - kept[-1]) > 0.0:
        kept[-1] = waypoints_rad[-1]  # a merged near-duplicate tail: end on the true last waypoint
    return np.array(kept)


def _overshoots(path: toppra.interpolator.AbstractGeometricPath, ss: Array, waypoints_rad: Array) -> bool:
    """Whether the interpolant leaves the per-joint box of some segment by a noticeable margin."""
    n_sub = 8
    a = np.linspace(0.0, 1.0, n_sub + 1)[1:-1]  # (n_sub - 1,)
    s_dense = (ss[:-1, None] + (ss[1:] - ss[:-1])[:, None] * a[None, :]).reshape(-1)
    q_dense = np.asarray(path(s_dense)).reshape(len(ss) - 1, n_sub - 1, -1)  # (m-1, n_sub-1, d)
    lo = np.minimum(waypoints_rad[:-1], waypoints_rad[1:])  # (m-1, d)
    hi = np.maximum(waypoints_rad[:-1], waypoints_rad[1:])
    seg_len = np.linalg.norm(waypoints_rad[1:] - waypoints_rad[:-1], axis=1)  # (m-1,)
    margin = np.maximum(_OVERSHOOT_FRACTION * seg_len, _OVERSHOOT_MIN_RAD)[:, None, None]
    return bool(np.any(q_dense < lo[:, None, :] - margin) or np.any(q_dense > hi[:, None, :] + margin))


def _gridpoints(
    path: toppra.interpolator.AbstractGeometricPath, ss: Array, min_gridpoints: int = _MIN_GRIDPOINTS
) -> Array:
    """Gridpoints (N,) on [0, 1] sized to the path: every waypoint's ``s`` plus a per-segment subdivision.

    Each segment gets enough intervals that the quadratic interpolation error
    ``0.5 |q''(s)| ds^2`` stays below ``_GRID_ERR_RAD`` (the criterion of
    ``toppra.interpolator.propose_gridpoints``, evaluated vectorised), with at least
    ``_GRID_PER_SEGMENT`` intervals per segment and ``min_gridpoints`` in all.
    """
    seg = np.diff(ss)  # (m-1,)
    a = np.linspace(0.0, 1.0, 9)
    s_dense = (ss[:-1, None] + seg[:, None] * a[None, :]).reshape(-1)
    qdd = np.abs(np.asarray(path(s_dense, 2))).reshape(len(seg), len(a), -1)  # (m-1, 9, d)
    curvature = qdd.max(axis=(1, 2))  # (m-1,)
    err_rad = _GRID_ERR_RAD
    while True:
        n_sub = np.maximum(np.ceil(seg * np.sqrt(0.5 * curvature / err_rad)), _GRID_PER_SEGMENT)
        n_sub = np.maximum(n_sub, np.ceil(seg * min_gridpoints))
        if n_sub.sum() <= _MAX_GRIDPOINTS or err_rad > 1.0:
            break
        err_rad *= 2.0
    counts = n_sub.astype(int)
    parts = [s0 + (s1 - s0) * np.arange(n) / n for s0, s1, n in zip(ss[:-1], ss[1:], counts, strict=True)]
    return np.concatenate([*parts, [1.0]])


def _limit_ratios(
    path: toppra.interpolator.AbstractGeometricPath,
    grid: Array,
    sd: Array,
    velocity_limits: Array,
    accel_limits: Array,
) -> tuple[Array, Array]:
    """Peak |qd| / limit and |qdd| / limit (N-1,) inside each grid interval of a const-accel profile."""
    ds = np.diff(grid)  # (N-1,)
    x0, x1 = sd[:-1] ** 2, sd[1:] ** 2
    u = (x1 - x0) / (2.0 * ds)  # path acceleration, constant per interval
    a = np.array([1e-9, 0.25, 0.5, 0.75, 1.0 - 1e-9])
    s = grid[:-1, None] + ds[:, None] * a[None, :]  # (N-1, 5)
    x = x0[:, None] + (x1 - x0)[:, None] * a[None, :]  # sd^2, linear in s
    qs = np.asarray(path(s.reshape(-1), 1)).reshape(*s.shape, -1)  # (N-1, 5, d)
    qss = np.asarray(path(s.reshape(-1), 2)).reshape(*s.shape, -1)
    qd = qs * np.sqrt(x)[..., None]
    qdd = qss * x[..., None] + qs * u[:, None, None]
    return (
        (np.abs(qd) / velocity_limits).max(axis=(1, 2)),
        (np.abs(qdd) / accel_limits).max(axis=(1, 2)),
    )


_CONSTRAINT_CACHE: dict[tuple[bytes, bytes], list[toppra.constraint.LinearConstraint]] = {}
_CONSTRAINT_CACHE_SIZE = 16


def _constraints(velocity_limits: Array, accel_limits: Array) -> list[toppra.constraint.LinearConstraint]:
    """toppra's joint velocity and acceleration constraints for these limits, built once per limits.

    The constraint objects hold only their limits (toppra evaluates them on each path and
    grid anew), and building one formats its limits into a description string, which costs
    more than a short path's whole parameterisation.
    """
    key = (np.asarray(velocity_limits, float).tobytes(), np.asarray(accel_limits, float).tobytes())
    constraints = _CONSTRAINT_CACHE.get(key)
    if constraints is None:
        if len(_CONSTRAINT_CACHE) >= _CONSTRAINT_CACHE_SIZE:
            _CONSTRAINT_CACHE.pop(next(iter(_CONSTRAINT_CACHE)))  # the oldest
        constraints = [
            toppra.constraint.JointVelocityConstraint(np.column_stack([-velocity_limits, velocity_limits])),
            toppra.constraint.JointAccelerationConstraint(np.column_stack([-accel_limits, accel_limits])),
        ]
        _CONSTRAINT_CACHE[key] = constraints
    return constraints


def _seidel_solver(
    path: toppra.interpolator.AbstractGeometricPath, grid: Array, velocity_limits: Array, accel_limits: Array
) -> Any:
    """The seidel solver wrapper that ``toppra.algorithm.TOPPRA(..., solver_wrapper="seidel")`` builds.

    Built directly: the algorithm object's constructor also probes the installed solver
    packages on every call, which :func:`_rest_to_rest` does not need.

    Raises:
        ValueError: the grid does not span the path or is not increasing (as toppra).
    """
    lo_s, hi_s = path.path_interval
    if grid[0] != lo_s or grid[-1] != hi_s or np.any(np.diff(grid) <= 0):
        raise ValueError("Bad input gridpoints.")
    constraints = _constraints(velocity_limits, accel_limits)
    return seidelWrapper(constraints, path, np.array(grid), solve_lp1d=True)


def _rest_to_rest(solver: Any) -> tuple[Array, str]:
    """TOPP-RA's path velocities sd (N,) from rest to rest, and why it failed ("" if it did not).

    The same computation, solver calls and floating-point operations as toppra's
    ``TOPPRA.compute_parameterization(0, 0)`` (controllable sets backwards, then the greedy
    forward pass with its small-reduction retries), without its per-stage Python overhead
    (argument checks, fresh arrays, debug-log tests), which costs as much as the solver
    itself; ``tests/motion/test_timing.py`` holds the results equal to toppra's, bit for bit.

    Args:
        solver: the ``seidel`` solver wrapper of a ``toppra.algorithm.TOPPRA`` instance.
    """
    n_stages, n_vars = solver.get_no_stages(), solver.get_no_vars()
    nan, tiny, solve = math.nan, toppra_constants.TINY, solver.solve_stagewise_optim
    # Python floats rather than numpy scalars: the same IEEE double arithmetic, cheaper to index.
    k_lo, k_hi = [0.0] * (n_stages + 1), [0.0] * (n_stages + 1)  # controllable sd^2; the last is {0}
    g_upper = np.zeros(n_vars)
    g_upper[0], g_upper[1] = 1e-9, -1
    g_lower = -g_upper
    solver.setup_solver()
    for i in range(n_stages - 1, -1, -1):
        lo, hi = k_lo[i + 1], k_hi[i + 1]
        x_upper = float(solve(i, None, g_upper, nan, nan, lo, hi)[1])
        x_lower = float(solve(i, None, g_lower, nan, nan, lo, hi)[1])
        k_lo[i], k_hi[i] = (0.0 if x_lower < 0 else x_lower), x_upper
        if math.isnan(x_lower) or math.isnan(x_upper):
            return np.full(n_stages + 1, nan), "uncontrollable"
    solver.close_solver()
    if k_lo[0] > toppra_constants.SMALL or k_hi[0] + toppra_constants.SMALL < 0.0:
        return np.full(n_stages + 1, nan), "uncontrollable from rest"
    deltas = [float(x) for x in solver.get_deltas()]
    xs = [0.0] * (n_stages + 1)
    g = np.zeros(n_vars)
    g[1] = -1
    tries = i = 0
    solver.setup_solver()
    while i < n_stages:
        x = xs[i]
        if math.isnan(x):
            optimum = nan
        else:
            g[0] = -2 * deltas[i]
            optimum = float(solve(i, None, g, x, x, k_lo[i + 1], k_hi[i + 1])[0])
        if math.isnan(optimum):
            if tries < toppra_constants.MAX_TRIES:
                xs[i] = max(x - tiny, 0.999 * x)
                tries += 1
                continue
            xs[i + 1 :] = [nan] * (n_stages - i)
            break
        tries = 0
        x_next = x + 2 * deltas[i] * optimum
        x_next = max(x_next - tiny, 0.9999 * x_next)
        xs[i + 1] = min(k_hi[i + 1], max(k_lo[i + 1], x_next))
        i += 1
    solver.close_solver()
    sd = np.sqrt(np.array(xs))
    return sd, ("forward pass failed" if np.isnan(sd).any() else "")


def _toppra(
    path: toppra.interpolator.AbstractGeometricPath,
    grid: Array,
    velocity_limits: Array,
    accel_limits: Array,
) -> Array:
    """Path velocities sd (N,) of TOPP-RA on ``grid``, rest to rest; RuntimeError on failure."""
    sd_vec, failure = _rest_to_rest(_seidel_solver(path, grid, velocity_limits, accel_limits))
    if failure:
        raise RuntimeError(f"toppra found no parameterisation on {len(grid)} gridpoints ({failure})")
    sd = np.maximum(np.asarray(sd_vec, dtype=float), 0.0)  # (N,)
    if not np.all(np.isfinite(sd)) or np.any((sd[:-1] + sd[1:]) <= 0.0):
        raise RuntimeError("toppra returned a path velocity profile that stalls")
    return sd


def _parameterize(
    path: toppra.interpolator.AbstractGeometricPath,
    ss: Array,
    velocity_limits: Array,
    accel_limits: Array,
    min_gridpoints: int = _MIN_GRIDPOINTS,
) -> tuple[Array, Array]:
    """Gridpoints (N,) and path velocities sd (N,) within the limits everywhere, not only at gridpoints.

    TOPP-RA enforces the (slightly tightened) limits at the gridpoints; intervals
    where the continuous profile still exceeds them are subdivided and the problem
    re-solved, and any remaining excess is removed by a uniform slow-down.
    """
    vmax = _LIMIT_MARGIN * velocity_limits
    amax = _LIMIT_MARGIN * accel_limits
    grid = _gridpoints(path, ss, min_gridpoints)
    if isinstance(path, _PchipPath):
        # q'' jumps at the knots: constrain both sides of every interior knot.
        seg = np.diff(ss)
        before = ss[1:-1] - 1e-3 * np.minimum(seg[:-1], seg[1:])
        grid = np.unique(np.concatenate([grid, before]))
    refinements = 0
    while True:
        sd = _toppra(path, grid, vmax, amax)
        v_ratio, a_ratio = _limit_ratios(path, grid, sd, velocity_limits, accel_limits)
        # Intervals lasting under a millisecond (the one just before a PCHIP knot where q' = 0)
        # cannot change any joint velocity noticeably: their peaks are not held against the profile.
        brief = 2.0 * np.diff(grid) / (sd[:-1] + sd[1:]) < _MIN_CHECKED_INTERVAL_S
        v_ratio[brief], a_ratio[brief] = 0.0, 0.0
        bad = (v_ratio > 1.0) | (a_ratio > 1.0)
        if not bad.any() or refinements == _MAX_REFINEMENTS or len(grid) > 2 * _MAX_GRIDPOINTS:
            break
        mids = [grid[:-1][bad] + f * np.diff(grid)[bad] for f in (0.25, 0.5, 0.75)]
        grid = np.unique(np.concatenate([grid, *mids]))
        refinements += 1
    scale = max(1.0, float(v_ratio.max()), float(np.sqrt(a_ratio.max())))
    return grid, sd / scale


def _sample(
    path: toppra.interpolator.AbstractGeometricPath, grid: Array, sd: Array, dt_s: float
) -> tuple[Array, Array, Array]:
    """Sample a constant-path-acceleration profile every ``dt_s``: t (k,), q (k, d), qd (k, d)."""
    ds = np.diff(grid)  # (N-1,)
    t_grid = np.concatenate([[0.0], np.cumsum(2.0 * ds / (sd[:-1] + sd[1:]))])  # (N,)
    sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)  # (N-1,), constant per interval
    duration_s = float(t_grid[-1])
    k = math.ceil(duration_s / dt_s - 1e-9) + 1
    t_s = np.arange(k) * dt_s  # (k,)
    t_eval = np.minimum(t_s, duration_s)
    idx = np.clip(np.searchsorted(t_grid, t_eval, side="right") - 1, 0, len(ds) - 1)
    tau = t_eval - t_grid[idx]
    s = np.clip(grid[idx] + sd[idx] * tau + 0.5 * sdd[idx] * tau**2, 0.0, 1.0)
    s_dot = np.maximum(sd[idx] + sdd[idx] * tau, 0.0)
    q = np.asarray(path(s))  # (k, d)
    qd = np.asarray(path(s, 1)) * s_dot[:, None]  # (k, d)
    return t_s, q, qd


def _interpolants(ss: Array, W: Array) -> Iterator[toppra.interpolator.AbstractGeometricPath]:
    """The cubic spline through the waypoints unless it overshoots, then the PCHIP interpolant.

    Each is built only when the one before it could not be timed.
    """
    spline = _CubicPath(ss, W)
    if not _overshoots(spline, ss, W):
        yield spline
    yield _PchipPath(ss, W)


def time_path(
    waypoints_rad: Array,
    velocity_limits: Array,
    accel_limits: Array,
    dt_s: float,
    min_gridpoints: int = _MIN_GRIDPOINTS,
) -> TimedTrajectory:
    """Time-optimal, rest-to-rest timing of a joint-space path.

    The waypoints are interpolated by a cubic spline over a path parameter
    proportional to the cumulative joint-space distance (a shape-preserving PCHIP
    interpolant when the spline overshoots, e.g. around very close waypoints),
    timed by TOPP-RA under per-joint velocity and acceleration limits, and sampled
    every ``dt_s``. Consecutive duplicate waypoints are merged.

    Args:
        waypoints_rad: joint waypoints (m, d), m >= 1; d = 6 (one arm) or 12 (two arms).
        velocity_limits: per-joint velocity limits (d,), rad/s.
        accel_limits: per-joint acceleration limits (d,), rad/s^2.
        dt_s: sample period, e.g. the control period.
        min_gridpoints: grid intervals of TOPP-RA over the whole path at the least (each
            segment also gets as many as its curvature needs, and at least four). The
            default, 100, is what every shipped result used. 30 times a six-waypoint approach
            in about 60 % of the time within the same limits (intervals whose continuous
            profile exceeds them are refined), durations +0.2 % in the median, but the
            slightly different profile turns marginal episodes (inserting OOD seed 120's
            compensated approach knocks the tall cup), so it stays opt-in
            (``benchmarks/bench_speed.py`` measures both).

    Returns:
        The trajectory; its first and last samples are exactly the first and last
        waypoints, at zero velocity. A path with a single distinct waypoint gives a
        one-sample trajectory.

    Raises:
        ValueError: inconsistent shapes or non-positive limits / period.
        TimingError: toppra cannot parameterise the path.
    """
    W = np.atleast_2d(np.asarray(waypoints_rad, dtype=float))  # (m, d)
    if W.ndim != 2 or W.shape[0] == 0:
        raise ValueError(f"waypoints must be (m, d) with m >= 1, got shape {np.shape(waypoints_rad)}")
    d = W.shape[1]
    vmax = np.asarray(velocity_limits, dtype=float).reshape(-1)  # (d,)
    amax = np.asarray(accel_limits, dtype=float).reshape(-1)  # (d,)
    if vmax.shape != (d,) or amax.shape != (d,):
        raise ValueError(f"limits must have shape ({d},), got {vmax.shape} and {amax.shape}")
    if np.any(vmax <= 0) or np.any(amax <= 0) or dt_s <= 0:
        raise ValueError("velocity / acceleration limits and dt_s must be positive")
    if not np.all(np.isfinite(W)):
        raise ValueError("waypoints must be finite")

    W = _dedupe(W)
    if W.shape[0] == 1:
        return TimedTrajectory(t_s=np.zeros(1), q_rad=W.copy(), qd_rad_s=np.zeros((1, d)))

    seg_rad = np.linalg.norm(np.diff(W, axis=0), axis=1)  # (m-1,)
    length_rad = float(seg_rad.sum())
    ss = np.concatenate([[0.0], np.cumsum(seg_rad)]) / length_rad  # (m,)
    ss[-1] = 1.0

    reasons: list[str] = []
    for path in _interpolants(ss, W):
        try:
            grid, sd = _parameterize(path, ss, vmax, amax, min_gridpoints)
        except (RuntimeError, ValueError, toppra.exceptions.ToppraError) as exc:
            reasons.append(f"{type(path).__name__.strip('_')}: {exc}")
            continue
        t_s, q, qd = _sample(path, grid, sd, dt_s)
        q[0], q[-1] = W[0], W[-1]
        qd[0], qd[-1] = 0.0, 0.0
        return TimedTrajectory(t_s=t_s, q_rad=q, qd_rad_s=qd)
    if length_rad < SHORT_PATH_RAD:
        return _short_move(W[0], W[-1], vmax, amax, dt_s)
    raise TimingError(W.shape[0], length_rad, "; ".join(reasons))


def _short_move(q0: Array, q1: Array, vmax: Array, amax: Array, dt_s: float) -> TimedTrajectory:
    """A rest-to-rest cubic from ``q0`` to ``q1`` (d,), for a path too short for TOPP-RA.

    A few IK waypoints a millimetre apart (an approach that starts at its goal) leave TOPP-RA
    no controllable parameterisation; the straight joint move between the ends is then timed
    so that the cubic's peak velocity 1.5 |dq| / T and acceleration 6 |dq| / T^2 keep within the
    limits on every joint.
    """
    dq = np.abs(q1 - q0)  # (d,)
    duration_s = max(float(np.max(1.5 * dq / vmax)), float(np.sqrt(np.max(6.0 * dq / amax))), dt_s)
    k = math.ceil(duration_s / dt_s - 1e-9) + 1
    t_s = np.minimum(np.arange(k) * dt_s, duration_s)  # (k,)
    u = t_s / duration_s
    q = q0 + np.outer(3 * u**2 - 2 * u**3, q1 - q0)  # (k, d)
    qd = np.outer((6 * u - 6 * u**2) / duration_s, q1 - q0)  # (k, d)
    return TimedTrajectory(t_s=t_s, q_rad=q, qd_rad_s=qd)


__all__ = ["DUPLICATE_TOL_RAD", "TimedTrajectory", "TimingError", "time_path"]
