"""Arm kinematics: forward kinematics, Jacobians and inverse kinematics with pinocchio.

One :class:`ArmKinematics` per arm is built programmatically from the robot
description (``robots/<name>.yaml``), the same source the MuJoCo model is built
from, so planner and simulator agree on every frame. Each joint's ``origin``
places the child body in its parent body's frame (like nested MJCF bodies) and
the joint axis is expressed in the child frame; the ``tcp`` frame sits at
``RobotDescription.T_last_tcp`` (the flange, then the gripper's TCP offset) in the last body.

Also here: Cartesian pose interpolation and the progressive IK of Eq. 8, which
turns a straight Cartesian segment into a joint-space waypoint chain.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import (
    Array,
    make_transform,
    matrix_to_quat,
    quat_slerp,
    quat_to_matrix,
)
from vlbc.robots.description import JointSpec, RobotDescription

TCP_FRAME = "tcp"
MAX_JOINT_JUMP_RAD = 1.0  # a chain step moving any joint further than this is treated as a flip

_DAMPING_SQ = 1e-4  # Levenberg damping lambda^2 of the DLS step
_POSTURE_WEIGHT_SQ = 1e-5  # posture regularisation weight^2 (small: a bias, never a goal)
_POSTURE_FADE_M = 0.05  # the posture term fades out linearly as the pose error drops below this
_MAX_STEP_RAD = 0.4  # per-iteration joint step bound
_CONVERGE_FRACTION = 0.1  # iterate until errors are below this fraction of the tolerances
_RESTART_SIGMA_RAD = 0.5  # std-dev of the seed perturbation of the first restarts
_REACH_MARGIN_M = 1e-3
_STALL_ITERS = 30  # an attempt whose best error has not improved by 1 % for this long is abandoned


log = logging.getLogger(__name__)


class UnreachablePoseError(VlbcError):
    """No joint configuration within limits reaches a TCP pose.

    Args:
        arm: which arm ("left" / "right").
        target_pos_m: the requested TCP position in the world frame (3,).
        pos_error_m: the smallest position error any attempt reached.
        rot_error_rad: the rotation error of that best attempt.
        iterations: total DLS iterations spent over all attempts.
        reason: why, in a few words (e.g. beyond reach, joint flip).
        waypoint: index of the failing waypoint in a chain, when solving a path.
        n_waypoints: length of that chain.
    """

    def __init__(
        self,
        arm: str,
        target_pos_m: Array,
        pos_error_m: float,
        rot_error_rad: float,
        iterations: int,
        reason: str = "",
        waypoint: int | None = None,
        n_waypoints: int | None = None,
    ) -> None:
        self.arm = arm
        self.target_pos_m = np.asarray(target_pos_m, dtype=float).copy()
        self.pos_error_m = float(pos_error_m)
        self.rot_error_rad = float(rot_error_rad)
        self.iterations = int(iterations)
        self.reason = reason
        self.waypoint = waypoint
        self.n_waypoints = n_waypoints
        x, y, z = self.target_pos_m
        msg = f"{arm} arm cannot reach [{x:.3f} {y:.3f} {z:.3f}]"
        if waypoint is not None:
            of = f" of {n_waypoints}" if n_waypoints is not None else ""
            msg += f" at waypoint index {waypoint}{of}"
        msg += (
            f": best error {self.pos_error_m:.3f} m / {self.rot_error_rad:.3f} rad "
            f"after {self.iterations} iterations"
        )
        if reason:
            msg += f"; {reason}"
        super().__init__(msg)

    def at_waypoint(self, index: int, count: int) -> UnreachablePoseError:
        """The same error, located at waypoint ``index`` of a ``count``-long chain."""
        return UnreachablePoseError(
            self.arm,
            self.target_pos_m,
            self.pos_error_m,
            self.rot_error_rad,
            self.iterations,
            self.reason,
            waypoint=index,
            n_waypoints=count,
        )


@dataclass(frozen=True, eq=False)
class IKSolution:
    """A converged inverse-kinematics solution.

    Attributes:
        q_rad: joint angles (6,), within the joint limits.
        pos_error_m: remaining TCP position error.
        rot_error_rad: remaining TCP rotation error (geodesic angle).
        iterations: DLS iterations of the successful attempt.
    """

    q_rad: Array  # (6,)
    pos_error_m: float
    rot_error_rad: float
    iterations: int


def _se3(T: Array) -> pin.SE3:
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def _joint_model(axis: Sequence[float]) -> pin.JointModel:
    """The cheapest pinocchio revolute joint about ``axis`` (child-frame coordinates)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    for i, jm in enumerate((pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)):
        if np.allclose(a, np.eye(3)[i]):
            return jm()
    return pin.JointModelRevoluteUnaligned(a[0], a[1], a[2])


class ArmKinematics:
    """Kinematics of one arm of a platform, in the world frame.

    Holds one pinocchio ``Data`` workspace: use one instance per thread.

    Args:
        description: the platform description (``load_robot("p1")``).
        arm: which arm, a key of ``description.arms``.

    Raises:
        KeyError: ``arm`` is not an arm of the description.
    """

    def __init__(self, description: RobotDescription, arm: str) -> None:
        if arm not in description.arms:
            raise KeyError(
                f"robot '{description.name}' has no arm '{arm}' (arms: {sorted(description.arms)})"
            )
        self.arm = arm
        self.description = description
        mount = description.arms[arm]
        joints: list[JointSpec] = list(description.arm_model.joints)
        self.T_world_base: Array = description.T_world_base(arm)  # (4, 4)
        self.joint_names: tuple[str, ...] = tuple(j.name for j in joints)
        self._lower_rad = np.array([j.limit_rad[0] for j in joints])  # (6,)
        self._upper_rad = np.array([j.limit_rad[1] for j in joints])  # (6,)
        self.velocity_limits_rad_s = np.array([j.velocity_rad_s for j in joints])  # (6,)
        self.accel_limits_rad_s2 = np.array([j.accel_rad_s2 for j in joints])  # (6,)
        self._home_rad = np.clip(np.array(mount.home_rad, dtype=float), self._lower_rad, self._upper_rad)
        if self._home_rad.shape != (len(joints),):
            raise ValueError(f"{arm} arm: home_rad has {len(mount.home_rad)} values for {len(joints)} joints")

        self.model = self._build_model(description, joints)
        self.data = self.model.createData()
        self._tcp_frame_id = self.model.getFrameId(TCP_FRAME)
        self._p_world_shoulder_m = (self.T_world_base @ joints[0].origin.transform)[:3, 3]  # (3,)
        self._reach_m = sum(float(np.linalg.norm(j.origin.xyz)) for j in joints[1:]) + float(
            np.linalg.norm(description.T_last_tcp[:3, 3])
        )

    def _build_model(self, description: RobotDescription, joints: list[JointSpec]) -> pin.Model:
        model = pin.Model()
        model.name = f"{description.name}_{self.arm}"
        radius_m = description.arm_model.link_radius_m
        parent_joint, parent_frame = 0, 0
        for i, spec in enumerate(joints):
            T_parent_joint = spec.origin.transform
            if i == 0:
                T_parent_joint = self.T_world_base @ T_parent_joint
            joint_id = model.addJoint(
                parent_joint,
                _joint_model(spec.axis),
                _se3(T_parent_joint),
                spec.name,
                np.array([1e3]),  # max effort (unused)
                np.array([spec.velocity_rad_s]),
                np.array([spec.limit_rad[0]]),
                np.array([spec.limit_rad[1]]),
            )
            model.appendBodyToJoint(
                joint_id, pin.Inertia.FromSphere(spec.mass_kg, radius_m), pin.SE3.Identity()
            )
            joint_frame = model.addJointFrame(joint_id, parent_frame)
            parent_frame = model.addBodyFrame(f"{spec.name}_link", joint_id, pin.SE3.Identity(), joint_frame)
            parent_joint = joint_id
        tcp = pin.Frame(
            TCP_FRAME,
            parent_joint,
            parent_frame,
            _se3(description.T_last_tcp),
            pin.FrameType.OP_FRAME,
        )
        model.addFrame(tcp, False)
        return model

    # -- properties -----------------------------------------------------------------------------

    @property
    def n_joints(self) -> int:
        """Number of actuated joints."""
        return int(self.model.nq)

    @property
    def lower_rad(self) -> Array:
        """Lower joint limits (6,)."""
        return self._lower_rad.copy()

    @property
    def upper_rad(self) -> Array:
        """Upper joint limits (6,)."""
        return self._upper_rad.copy()

    @property
    def home_rad(self) -> Array:
        """Home posture of this arm (6,)."""
        return self._home_rad.copy()

    @property
    def reach_m(self) -> float:
        """Upper bound on the distance from the first joint's origin to the TCP."""
        return self._reach_m

    # -- kinematics -----------------------------------------------------------------------------

    def _check_q(self, q_rad: Array) -> Array:
        q = np.asarray(q_rad, dtype=float).reshape(-1)
        if q.shape != (self.n_joints,):
            raise ValueError(f"{self.arm} arm: expected {self.n_joints} joint values, got shape {q.shape}")
        return q

    def fk(self, q_rad: Array) -> Array:
        """TCP pose in the world frame.

        Args:
            q_rad: joint angles (6,).

        Returns:
            T_world_tcp (4, 4).
        """
        q = self._check_q(q_rad)
        pin.forwardKinematics(self.model, self.data, q)
        return np.array(pin.updateFramePlacement(self.model, self.data, self._tcp_frame_id).homogeneous)

    def frame_pose(self, q_rad: Array, frame: str) -> Array:
        """Pose (4, 4) of any model frame (e.g. ``"elbow_link"``) in the world frame."""
        q = self._check_q(q_rad)
        pin.forwardKinematics(self.model, self.data, q)
        fid = self.model.getFrameId(frame)
        if fid >= self.model.nframes:
            raise KeyError(f"{self.arm} arm has no frame '{frame}'")
        return np.array(pin.updateFramePlacement(self.model, self.data, fid).homogeneous)

    def jacobian(self, q_rad: Array) -> Array:
        """TCP Jacobian (6, 6): rows (v_x, v_y, v_z, w_x, w_y, w_z) in world-aligned axes at the TCP."""
        q = self._check_q(q_rad)
        return np.array(
            pin.computeFrameJacobian(self.model, self.data, q, self._tcp_frame_id, pin.LOCAL_WORLD_ALIGNED)
        )

    def _pose_error(self, q: Array, p_goal_m: Array, R_goal: Array) -> tuple[Array, Array]:
        """Jacobian (6, 6) and world-aligned pose error (6,) at ``q``; updates ``self.data``."""
        J = pin.computeFrameJacobian(self.model, self.data, q, self._tcp_frame_id, pin.LOCAL_WORLD_ALIGNED)
        oMf = pin.updateFramePlacement(self.model, self.data, self._tcp_frame_id)
        err = np.empty(6)
        err[:3] = p_goal_m - oMf.translation
        err[3:] = pin.log3(R_goal @ oMf.rotation.T)
        return J, err

    def _solve_from(
        self,
        q_seed: Array,
        p_goal_m: Array,
        R_goal: Array,
        q_posture: Array,
        pos_tol_m: float,
        rot_tol_rad: float,
        max_iters: int,
        stall_iters: int = _STALL_ITERS,
    ) -> tuple[Array, float, float, int]:
        """One damped-least-squares run; returns the best (q, pos_err, rot_err, iterations)."""
        lower, upper = self._lower_rad, self._upper_rad
        q = np.minimum(np.maximum(q_seed, lower), upper)  # np.clip's arithmetic, without its overhead
        stop_pos, stop_rot = _CONVERGE_FRACTION * pos_tol_m, _CONVERGE_FRACTION * rot_tol_rad
        eye = np.eye(self.n_joints)
        best_q, best_pos, best_rot, best_cost = q.copy(), np.inf, np.inf, np.inf
        it = last_improvement = 0
        while True:
            J, err = self._pose_error(q, p_goal_m, R_goal)
            e_pos, e_rot = err[:3], err[3:]
            pos_err = math.sqrt(e_pos.dot(e_pos))  # np.linalg.norm's arithmetic, without its overhead
            rot_err = math.sqrt(e_rot.dot(e_rot))
            cost = pos_err / pos_tol_m + rot_err / rot_tol_rad
            if cost < best_cost:
                if cost < 0.99 * best_cost:
                    last_improvement = it
                best_q, best_pos, best_rot, best_cost = q.copy(), pos_err, rot_err, cost
            if (pos_err <= stop_pos and rot_err <= stop_rot) or it >= max_iters:
                break
            if it - last_improvement >= stall_iters and best_cost > 2.0:
                break  # stuck in a local minimum (often against a joint limit): let a restart try
            # min |J dq - err|^2 + lambda^2 |dq|^2 + w^2 |q + dq - q_posture|^2, with w^2 fading
            # to 0 with the error so that the posture never biases the converged pose.
            w_sq = _POSTURE_WEIGHT_SQ * min(1.0, (pos_err + rot_err) / _POSTURE_FADE_M)
            A = J.T @ J + (_DAMPING_SQ + w_sq) * eye
            b = J.T @ err + w_sq * (q_posture - q)
            dq = np.linalg.solve(A, b)
            step = float(np.abs(dq).max())
            if step > _MAX_STEP_RAD:
                dq *= _MAX_STEP_RAD / step
            q = np.minimum(np.maximum(q + dq, lower), upper)
            it += 1
        return best_q, best_pos, best_rot, it

    def ik(
        self,
        T_world_tcp_goal: Array,
        q_init: Array,
        q_posture: Array | None = None,
        pos_tol_m: float = 1e-3,
        rot_tol_rad: float = 1e-2,
        max_iters: int = 200,
        restarts: int = 20,
    ) -> IKSolution:
        """Joint angles placing the TCP at a world pose.

        Damped least squares on the world-aligned pose error with a small posture
        term, joint-limit clamping at every step, and up to ``restarts`` further
        attempts from perturbed / random seeds when the first one (from ``q_init``)
        does not converge.

        Args:
            T_world_tcp_goal: goal TCP pose (4, 4).
            q_init: seed joint angles (6,), e.g. the current or previous configuration.
            q_posture: posture the solution is weakly pulled towards (6,); home if None.
            pos_tol_m: accepted position error.
            rot_tol_rad: accepted rotation error.
            max_iters: iterations per attempt.
            restarts: extra attempts after a failed first one (0: purely local).

        Returns:
            The converged solution.

        Raises:
            UnreachablePoseError: no attempt converged within the tolerances.
        """
        T_goal = np.asarray(T_world_tcp_goal, dtype=float)
        p_goal_m = np.ascontiguousarray(T_goal[:3, 3])
        R_goal = np.ascontiguousarray(T_goal[:3, :3])
        q0 = self._check_q(q_init)
        q_post = self._home_rad if q_posture is None else self._check_q(q_posture)

        dist_m = float(np.linalg.norm(p_goal_m - self._p_world_shoulder_m))
        beyond_reach = dist_m > self._reach_m + _REACH_MARGIN_M
        total_iters = 0
        best: tuple[Array, float, float, int] | None = None
        best_cost = np.inf
        for seed in self._seeds(q0, q_post, 0 if beyond_reach else restarts):
            # Beyond reach there is one attempt: run it to the end for a meaningful best error.
            stall_iters = max_iters if beyond_reach else _STALL_ITERS
            q, pos_err, rot_err, iters = self._solve_from(
                seed, p_goal_m, R_goal, q_post, pos_tol_m, rot_tol_rad, max_iters, stall_iters
            )
            total_iters += iters
            if pos_err <= pos_tol_m and rot_err <= rot_tol_rad:
                return IKSolution(q_rad=q, pos_error_m=pos_err, rot_error_rad=rot_err, iterations=iters)
            cost = pos_err / pos_tol_m + rot_err / rot_tol_rad
            if cost < best_cost:
                best, best_cost = (q, pos_err, rot_err, iters), cost
        assert best is not None
        if beyond_reach:
            reason = (
                f"the target is {dist_m:.3f} m from the shoulder, beyond the arm's "
                f"{self._reach_m:.3f} m reach"
            )
        else:
            reason = f"no seed of {restarts + 1} converged within {pos_tol_m:g} m / {rot_tol_rad:g} rad"
        raise UnreachablePoseError(self.arm, p_goal_m, best[1], best[2], total_iters, reason)

    def _seeds(self, q_init: Array, q_posture: Array, restarts: int) -> Iterator[Array]:
        """``q_init`` first, then perturbations of it, the posture, home and uniform random seeds.

        Each seed is drawn only when the attempts before it failed (most goals converge from
        ``q_init``); the sequence is the same as if all were drawn up front.
        """
        yield q_init
        if restarts <= 0:
            return
        rng = np.random.default_rng(0)  # deterministic: the same goal always gets the same answer
        for i in range(restarts):
            if i == 0:
                candidate = q_init + rng.normal(0.0, _RESTART_SIGMA_RAD, self.n_joints)
            elif i == 1:
                candidate = q_posture
            elif i == 2:
                candidate = self._home_rad
            elif i == 3:
                candidate = q_init + rng.normal(0.0, 2 * _RESTART_SIGMA_RAD, self.n_joints)
            else:
                candidate = rng.uniform(self._lower_rad, self._upper_rad)
            yield np.clip(candidate, self._lower_rad, self._upper_rad)


# -- Cartesian interpolation and chained IK ---------------------------------------------------------


def interpolate_poses(T_start: Array, T_goal: Array, n: int) -> list[Array]:
    """Cartesian straight-line poses from ``T_start`` to ``T_goal`` (Eq. 8, SplineInterp).

    Positions are evenly spaced along the straight segment and orientations are
    slerped with the same parameter; the timing (and so the zero end velocities)
    is left to :func:`vlbc.runtime.motion.timing.time_path`.

    Args:
        T_start: start pose (4, 4); not included in the output.
        T_goal: goal pose (4, 4); the last output, exactly.
        n: number of poses, >= 1.

    Returns:
        ``n`` poses (4, 4) strictly after the start, up to and including the goal.
    """
    if n < 1:
        raise ValueError(f"interpolate_poses needs n >= 1, got {n}")
    T0 = np.asarray(T_start, dtype=float)
    T1 = np.asarray(T_goal, dtype=float)
    p0_m, p1_m = T0[:3, 3], T1[:3, 3]
    q0, q1 = matrix_to_quat(T0[:3, :3]), matrix_to_quat(T1[:3, :3])
    poses: list[Array] = []
    for i in range(1, n):
        s = i / n
        poses.append(make_transform((1.0 - s) * p0_m + s * p1_m, quat_to_matrix(quat_slerp(q0, q1, s))))
    poses.append(T1.copy())
    return poses


def _chain_step(
    kin: ArmKinematics, T_goal: Array, q_prev: Array, max_jump_rad: float, depth: int = 0
) -> list[Array]:
    """Joint configurations (>= 1) that reach ``T_goal`` from ``q_prev`` without a joint flip."""
    sol = kin.ik(T_goal, q_prev, q_posture=q_prev)
    jump = np.abs(sol.q_rad - q_prev)
    if float(jump.max()) <= max_jump_rad:
        return [sol.q_rad]
    # Retry purely locally from the previous configuration.
    try:
        local = kin.ik(T_goal, q_prev, q_posture=q_prev, restarts=0)
        if float(np.abs(local.q_rad - q_prev).max()) <= max_jump_rad:
            return [local.q_rad]
    except UnreachablePoseError:
        pass
    # Still a flip (or a large legitimate motion): subdivide the Cartesian segment.
    if depth < 2:
        qs: list[Array] = []
        q = q_prev
        for T_sub in interpolate_poses(kin.fk(q_prev), T_goal, 4):
            qs.extend(_chain_step(kin, T_sub, q, max_jump_rad, depth + 1))
            q = qs[-1]
        return qs
    j = int(np.argmax(jump))
    raise UnreachablePoseError(
        kin.arm,
        np.asarray(T_goal)[:3, 3],
        sol.pos_error_m,
        sol.rot_error_rad,
        sol.iterations,
        f"{JOINT_FLIP}: {kin.joint_names[j]} would jump {jump[j]:.2f} rad (> {max_jump_rad:g} rad)",
    )


def ik_path(
    kin: ArmKinematics, poses: Sequence[Array], q_start: Array, max_jump_rad: float = MAX_JOINT_JUMP_RAD
) -> Array:
    """IK of a pose sequence, each solve warm-started from the previous solution.

    A solution moving any joint more than ``max_jump_rad`` from the previous one is
    rejected as a flip: it is retried locally from the previous configuration, then
    by subdividing the Cartesian step; the kept configuration is the last one of
    the subdivision, so the output has one row per pose.

    Args:
        kin: the arm.
        poses: TCP poses (4, 4) in the world frame, in order.
        q_start: configuration before the first pose (6,).
        max_jump_rad: the flip threshold per joint and step.

    Returns:
        Joint configurations (m, 6), one per pose.

    Raises:
        UnreachablePoseError: a pose is unreachable or only reachable through a flip;
            ``waypoint`` names its index.
    """
    q_prev = np.asarray(q_start, dtype=float).reshape(-1)
    out = np.empty((len(poses), kin.n_joints))  # (m, 6)
    for i, T in enumerate(poses):
        try:
            q_prev = _chain_step(kin, np.asarray(T, dtype=float), q_prev, max_jump_rad)[-1]
        except UnreachablePoseError as exc:
            raise exc.at_waypoint(i, len(poses)) from None
        out[i] = q_prev
    return out


def progressive_ik(kin: ArmKinematics, T_start: Array, T_goal: Array, n: int, q_start: Array) -> Array:
    """Progressive IK along a straight Cartesian segment (Eq. 8).

    Args:
        kin: the arm.
        T_start: segment start pose (4, 4), normally ``kin.fk(q_start)``.
        T_goal: segment goal pose (4, 4).
        n: number of waypoints, >= 1 (see :func:`interpolate_poses`).
        q_start: configuration at the start (6,).

    Returns:
        Joint waypoints (n, 6); the last one reaches ``T_goal``.

    Raises:
        UnreachablePoseError: a waypoint is unreachable; ``waypoint`` names its index.
    """
    return ik_path(kin, interpolate_poses(T_start, T_goal, n), q_start)


JOINT_FLIP = "joint flip"
"""The start of an :class:`UnreachablePoseError` reason when only a flip reaches a pose."""


def approach_path(kin: ArmKinematics, T_start: Array, T_goal: Array, n: int, q_start: Array) -> Array:
    """A free-space approach to a pre-grasp pose: Eq. 8, or joint space where the line needs a flip.

    The straight Cartesian segment of :func:`progressive_ik` is kept whenever it exists. When
    its only solutions flip a joint (the segment crosses a singularity, e.g. an object moved
    close to the arm's base), or one of its intermediate poses is out of reach (a line leaving
    an almost stretched arm), the goal is solved on its own from ``q_start`` and reached by
    ``n`` evenly spaced joint-space waypoints instead: the TCP leaves the straight line, which
    a pre-grasp approach (still clear of the object) may, while a grasp may not.

    Args:
        kin: the arm.
        T_start: segment start pose (4, 4), normally ``kin.fk(q_start)``.
        T_goal: the pre-grasp pose (4, 4).
        n: number of waypoints, >= 1.
        q_start: configuration at the start (6,).

    Returns:
        Joint waypoints (n, 6); the last one reaches ``T_goal``.

    Raises:
        UnreachablePoseError: the goal itself is unreachable (the straight line's error).
    """
    try:
        return progressive_ik(kin, T_start, T_goal, n, q_start)
    except UnreachablePoseError as exc:
        if not _line_blocked(exc):
            raise
        try:
            q_goal = kin.ik(T_goal, q_start, q_posture=q_start).q_rad
        except UnreachablePoseError:
            raise exc from None
        log.info("%s arm: approach through joint space (%s)", kin.arm, exc.reason)
    return joint_line(q_start, q_goal, n)


def _line_blocked(exc: UnreachablePoseError) -> bool:
    """The straight line fails short of its goal: a flip, or an intermediate pose out of reach.

    A line leaving a near-singular posture (a stretched arm) can miss its first poses by a
    few millimetres while the goal is reachable; the goal's own failure is not blocked.
    """
    if exc.reason.startswith(JOINT_FLIP):
        return True
    return exc.waypoint is not None and exc.n_waypoints is not None and exc.waypoint < exc.n_waypoints - 1


def joint_line(q_from: Array, q_to: Array, n: int) -> Array:
    """``n`` evenly spaced joint-space waypoints (n, 6) after ``q_from``, the last one ``q_to``."""
    s = np.linspace(0.0, 1.0, n + 1)[1:, None]  # (n, 1)
    return (1.0 - s) * np.asarray(q_from, dtype=float) + s * np.asarray(q_to, dtype=float)


__all__ = [
    "JOINT_FLIP",
    "MAX_JOINT_JUMP_RAD",
    "TCP_FRAME",
    "ArmKinematics",
    "IKSolution",
    "UnreachablePoseError",
    "approach_path",
    "ik_path",
    "interpolate_poses",
    "joint_line",
    "progressive_ik",
]
