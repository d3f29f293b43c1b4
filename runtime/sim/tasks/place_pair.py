"""Two objects placed side by side on a mat (P2): place bottle_mug's and fork_spoon's family.

Two objects stand (or lie) on the table, one on each arm's side, beyond a flat green mat
(:mod:`vlbc.runtime.sim.props.mats`), the target, which lies between them at the table's
centre. (Nearer the robot, at |y| ~ 0.2, the objects stood beside the arms' upper links in the
head camera's view, and stereo matching there gave a bottle a 26 cm height: realistic seed 101
failed; a mat farther forward puts the set-downs at the edge of the arms' reach.) Each arm
grasps the object on its side (the right arm the right object), lifts it, carries it to the
mat in one straight move that ends with the object :data:`SET_DOWN_CLEARANCE_M` above its goal
on the mat (the lift clears it of the table; the runtime plans an SC skill as one straight
line to its adapted end, so the teacher moves as it will), releases it and backs off up and
away from it. The goal of each object is a pose relative to the mat's centre: an offset on the
mat and a yaw in the world (the mat's own turn does not count: a round mat has none, a person
sets a square one's contents square to themselves, not to the mat). In a *sequential* task the
left arm's carry waits until the right arm has withdrawn (the two objects end too close
together for both hands at once); otherwise both arms carry at once.

A task is a :class:`PairSetup` (the two :class:`Role` records, the mat, the lift and the
order) made a task class by :func:`pair_task`. The specs adapt the approach, the grasp and the
lift to each object (SC, its anchor and, for an object with a direction, its yaw by Alg. 1),
the placing to the mat (SC: the demonstrated end moved with the mat's anchor, grounded once,
before the held objects come over the mat and hide part of it) and the withdrawal to the
object just placed (SC: its anchor, seen beside the open hand). Held with the demonstrated
grasp, an object reaches the demonstrated pose relative to the mat wherever it stood.

Trial placements (:meth:`PairTask.sample_placement`) jitter every object +-8 cm and +-30 deg
(the mat too) and are drawn again until each object's footprint keeps
:data:`START_CLEARANCE_M` from the mat's outline, so that nothing starts on the mat.

Success (:func:`judge_pair`, from the simulator after the settle time): each object rests on
the mat (its reference point over the mat, its bottom at most :data:`MAX_BASE_ABOVE_MAT_M`
above the mat's top, within its role's tilt of its resting orientation, slower than
:data:`MAX_REST_SPEED_M_S`, no arm touching it); the two stand side by side (their reference
points :attr:`PairSetup.spacing_m` apart, the right object on the right: the direction from
the left one to the right one within :data:`MAX_SIDE_DEG` of the demo's) and the task's own
yaw checks hold (:attr:`PairSetup.yaw_checks`).

Simplifications: each object is released :data:`SET_DOWN_CLEARANCE_M` above the mat (as the
demo grasped it: a novel object of another height, grasped at its observed middle, is released
higher or lower by half the height difference, or pressed on the mat where it is more than 2
cm taller); the mat's contacts are soft (:data:`~vlbc.runtime.sim.props.mats.MAT_SOLREF_S`, a
rubber mat: stiff, it kept the objects on it trembling).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, rot_z, tilt_rad
from vlbc.robots.description import load_robot
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.mats import MatShape, inset_m
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import UP, DemoStep, Hold
from vlbc.runtime.sim.tasks.predicates import arms_touching
from vlbc.runtime.sim.tasks.rejection_sampling import sample_accepted

MAX_BASE_ABOVE_MAT_M = 0.01
MAX_REST_SPEED_M_S = 0.02
MAX_SIDE_DEG = 45.0
SET_DOWN_CLEARANCE_M = 0.01  # the object's bottom stops this far above the mat when the gripper opens
START_CLEARANCE_M = 0.03  # trial objects start at least this far outside the mat's outline
PREGRASP_M = 0.10
RETREAT_UP_M = 0.08
SETTLE_S = 1.0
TIME_LIMIT_S = 70.0

GraspOf = Callable[[Array, Any], Array]
"""The teacher's grasp: the TCP pose (4, 4) in the world for the object's true pose (4, 4) and instance."""

PointOf = Callable[[Array, Any], Array]
"""An object's reference point (3,) in the world (a base's middle, a footprint's centre) for its pose."""

FootprintOf = Callable[[Array, Any], tuple[Array, Array, float]]
"""An object's footprint for its pose (4, 4) and instance: a segment's ends (2,) and a radius about it."""


def segment_distance_m(point: Array, a: Array, b: Array) -> float:
    """The distance from ``point`` (2,) to the segment from ``a`` to ``b`` (2,)."""
    ab = b - a
    t = float(np.clip(np.dot(point - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(point - (a + t * ab)))


@dataclass(frozen=True)
class Role:
    """One of the two objects, declared: what it is, who moves it, where it goes.

    Attributes:
        prop: the object (its ``approached_by`` is ``arm``).
        arm: the arm that places it.
        grasp: the teacher's grasp for its true pose and instance.
        point: its reference point (judged on the mat, measured for the spacing).
        footprint: its footprint seen from above, for its pose and instance, as a segment (its
            two ends (2,)) and a radius about it (for the start clearance).
        goal_xy_m: where its reference point goes, from the mat's centre (m, world axes).
        goal_yaw_rad: its body's yaw once placed (world).
        max_tilt_deg: how far its z axis may lean from vertical once placed.
    """

    prop: Prop[Any]
    arm: str
    grasp: GraspOf
    point: PointOf
    footprint: FootprintOf
    goal_xy_m: tuple[float, float]
    goal_yaw_rad: float
    max_tilt_deg: float


YawChecks = Callable[[Array, Array, Placement], tuple[dict[str, bool], dict[str, float]]]
"""A task's own checks on the right and left objects' true poses (4, 4): (checks, metrics)."""


@dataclass(frozen=True)
class PairSetup:
    """One place-side-by-side task, declared.

    Attributes:
        name: the task's registered name.
        right / left: the objects the right and the left arm place.
        mat: the target.
        spacing_m: the accepted distance range (min, max) of the two reference points.
        yaw_checks: the task's checks of the objects' directions.
        lift_m: how far each grasped object is lifted before it is carried.
        sequential: the left arm carries only after the right one withdrew.
        retreat_back_m: how far each hand backs off horizontally (against its approach) as it
            withdraws :data:`RETREAT_UP_M` upwards.
        ready_up_m: when positive, the right arm first rises this far from its home, a
            motion the spec adapts to the mat (SC): so that the mat is first seen while both
            arms are at home (see :func:`pair_demo_script`).
    """

    name: str
    right: Role
    left: Role
    mat: Prop[MatShape]
    spacing_m: tuple[float, float]
    yaw_checks: YawChecks
    lift_m: float = 0.08
    sequential: bool = False
    retreat_back_m: float = 0.06
    ready_up_m: float = 0.0

    @property
    def roles(self) -> tuple[Role, Role]:
        """The right and the left role."""
        return (self.right, self.left)


# --------------------------------------------------------------------------- the success predicate


@dataclass(frozen=True)
class Placed:
    """What the evaluator reads of one object at the end: pose (4, 4), speed, touching arms."""

    T_world: Array
    speed_m_s: float
    touching: tuple[str, ...]


def object_checks(
    role: Role, shape: Any, placed: Placed, T_world_mat: Array, mat: MatShape
) -> tuple[dict[str, bool], dict[str, float]]:
    """Whether one object rests on the mat, level, still and released: (checks, metrics).

    The metrics also say how far its reference point ended from its goal (world x and y), which
    is not judged: a person asks for it on the mat, not at a spot of it.
    """
    name = role.prop.name
    point = role.point(placed.T_world, shape)
    inset = inset_m(T_world_mat, mat, point)
    tilt_deg = float(np.degrees(tilt_rad(placed.T_world)))
    above_m = float(placed.T_world[2, 3] - (T_world_mat[2, 3] + mat.thickness_m))
    checks = {
        f"{name} {inset * 100:.1f} cm inside the mat's edge": inset >= 0.0,
        f"{name} tilted {tilt_deg:.0f} deg (max {role.max_tilt_deg:.0f})": tilt_deg <= role.max_tilt_deg,
        f"{name}'s bottom {above_m * 100:.1f} cm above the mat (max {MAX_BASE_ABOVE_MAT_M * 100:.0f})": (
            above_m <= MAX_BASE_ABOVE_MAT_M
        ),
        f"{name} moving at {placed.speed_m_s:.2f} m/s": placed.speed_m_s <= MAX_REST_SPEED_M_S,
        f"{name} released"
        if not placed.touching
        else f"{name} touched by the {' and '.join(placed.touching)} arm": (not placed.touching),
    }
    goal = T_world_mat[:2, 3] + np.asarray(role.goal_xy_m)
    metrics = {
        f"{name}_goal_dx_m": float(point[0] - goal[0]),
        f"{name}_goal_dy_m": float(point[1] - goal[1]),
        f"{name}_inset_m": inset,
        f"{name}_tilt_deg": tilt_deg,
        f"{name}_above_mat_m": above_m,
        f"{name}_speed_m_s": placed.speed_m_s,
    }
    return checks, metrics


def side_by_side_checks(
    setup: PairSetup, right_point: Array, left_point: Array
) -> tuple[dict[str, bool], dict[str, float]]:
    """Whether the two reference points are ``spacing_m`` apart, the right object on the demo's side."""
    d = np.asarray(right_point[:2]) - np.asarray(left_point[:2])
    spacing = float(np.linalg.norm(d))
    demo = np.asarray(setup.right.goal_xy_m) - np.asarray(setup.left.goal_xy_m)
    cos = float(np.dot(d, demo) / max(spacing * float(np.linalg.norm(demo)), 1e-9))
    side_deg = float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    lo, hi = setup.spacing_m
    checks = {
        f"{spacing * 100:.1f} cm apart ({lo * 100:.0f}-{hi * 100:.0f})": lo <= spacing <= hi,
        f"side by side {side_deg:.0f} deg off the demo's line (max {MAX_SIDE_DEG:.0f})": side_deg
        <= MAX_SIDE_DEG,
    }
    return checks, {"spacing_m": spacing, "side_deg": side_deg}


def judge_pair(
    setup: PairSetup, placement: Placement, placed: Mapping[str, Placed], T_world_mat: Array
) -> Outcome:
    """The family's success predicate (see the module's docstring) on what the evaluator read.

    Args:
        setup: the task.
        placement: the trial's placement (the instances).
        placed: per object body name, its final pose, speed and touching arms.
        T_world_mat: the mat's final pose (4, 4).
    """
    mat = setup.mat.shape(placement)
    checks: dict[str, bool] = {}
    metrics: dict[str, float] = {}
    for role in setup.roles:
        c, m = object_checks(role, role.prop.shape(placement), placed[role.prop.name], T_world_mat, mat)
        checks |= c
        metrics |= m
    right, left = setup.right, setup.left
    T_right, T_left = placed[right.prop.name].T_world, placed[left.prop.name].T_world
    c, m = side_by_side_checks(
        setup,
        right.point(T_right, right.prop.shape(placement)),
        left.point(T_left, left.prop.shape(placement)),
    )
    checks |= c
    metrics |= m
    c, m = setup.yaw_checks(T_right, T_left, placement)
    checks |= c
    metrics |= m
    ok = all(checks.values())
    reason = "; ".join(checks) if ok else "; ".join(k for k, v in checks.items() if not v)
    return Outcome(ok, ("placed side by side: " if ok else "not placed: ") + reason, metrics)


def yaw_error_deg(T_world: Array, yaw_rad: float) -> float:
    """The angle (deg, 0..180) between a body's x axis, seen from above, and the direction ``yaw_rad``."""
    yaw = float(np.arctan2(T_world[1, 0], T_world[0, 0]))
    return float(np.degrees(abs(np.angle(np.exp(1j * (yaw - yaw_rad))))))


# --------------------------------------------------------------------------- the teacher


def goal_pose(role: Role, shape: Any, T_world_mat: Array, mat: MatShape, clearance_m: float) -> Array:
    """The object's pose (4, 4) above its goal on ``mat``: its reference point over the goal, its
    body origin (its bottom) ``clearance_m`` above the mat, its yaw the goal's."""
    z = float(T_world_mat[2, 3]) + mat.thickness_m + clearance_m
    T = make_transform(np.array([0.0, 0.0, z]), rot_z(role.goal_yaw_rad))
    goal_xy = T_world_mat[:2, 3] + np.asarray(role.goal_xy_m)
    T[:2, 3] = goal_xy - role.point(T, shape)[:2]  # the point's offset from the body origin, removed
    return T


def carried_tcp(T_world_object: Array, T_world_tcp: Array, T_world_object_goal: Array) -> Array:
    """The TCP pose (4, 4) that puts the held object at ``T_world_object_goal`` with the grasp unchanged."""
    return T_world_object_goal @ invert_transform(T_world_object) @ T_world_tcp


def arm_plan(setup: PairSetup, role: Role, poses: Mapping[str, Array]) -> dict[str, Array]:
    """One arm's teacher poses (4, 4): pregrasp, grasp, lifted, set_down, retreat."""
    T_object = poses[role.prop.name]
    shape = role.prop.variants.demo  # the teacher works in the demo scene, with the demo's mat
    T_grasp = role.grasp(T_object, shape)
    R = T_grasp[:3, :3]
    T_goal = goal_pose(role, shape, poses[setup.mat.name], setup.mat.variants.demo, SET_DOWN_CLEARANCE_M)
    set_down = carried_tcp(T_object, T_grasp, T_goal)
    back = set_down[:3, 2] * np.array([1.0, 1.0, 0.0])
    norm = float(np.linalg.norm(back))
    back_dir = back / norm if norm > 1e-6 else np.zeros(3)
    retreat_pos = set_down[:3, 3] - setup.retreat_back_m * back_dir + RETREAT_UP_M * UP
    return {
        "pregrasp": steps.backed_off(T_grasp[:3, 3], R, PREGRASP_M),
        "grasp": T_grasp,
        "lifted": make_transform(T_grasp[:3, 3] + setup.lift_m * UP, R),
        "set_down": set_down,
        "retreat": make_transform(retreat_pos, set_down[:3, :3]),
    }


def _place(plans: Mapping[str, Mapping[str, Array]]) -> list[DemoStep]:
    """For the named arms together: place (carry and lower in one straight move; the grippers
    open at its end), then withdraw."""
    return [
        *steps.move_and_hold({arm: p["set_down"] for arm, p in plans.items()}, 2.6, 0.5),  # place
        *steps.release_and_retreat({arm: p["retreat"] for arm, p in plans.items()}, 1.2, 0.6),  # withdraw
    ]


def home_tcp(arm: str) -> Array:
    """The TCP pose (4, 4) of P2's ``arm`` at its home posture."""
    kin = ArmKinematics(load_robot("p2"), arm)
    T: Array = kin.fk(kin.home_rad)
    return T


def pair_demo_script(setup: PairSetup, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's steps: both arms approach, grasp and lift together, then place.

    With :attr:`PairSetup.ready_up_m`, the right arm first rises from its home: the spec's
    first skill, adapted to the mat, so the runtime sees the mat first while both arms are
    at home. The runtime keeps a resting object's first-seen size for the episode
    (:meth:`~vlbc.runtime.tree.leaves.Ground._first_size`); seen first at the fork's placing,
    the mat measured 15 cm tall where stereo matched its pixels next to an arm (realistic
    place_fork_spoon seed 102), and Eq. 7 then scaled the set-down heights by 16.

    Args:
        setup: the task.
        poses: the objects' true poses (4, 4) by body name.
    """
    plans = {role.arm: arm_plan(setup, role, poses) for role in setup.roles}
    ready: list[DemoStep] = []
    if setup.ready_up_m > 0.0:
        T_home = home_tcp("right")
        T_ready = make_transform(T_home[:3, 3] + setup.ready_up_m * UP, T_home[:3, :3])
        ready = [Hold(0.5), *steps.move_and_hold({"right": T_ready}, 0.8)]
    head = [
        *ready,
        *steps.approach_and_grasp(
            {arm: p["pregrasp"] for arm, p in plans.items()},
            {arm: p["grasp"] for arm, p in plans.items()},
            2.2,
            1.4,
        ),
        *steps.move_and_hold({arm: p["lifted"] for arm, p in plans.items()}, 1.4),  # lift
    ]
    if not setup.sequential:
        return [*head, *_place(plans)]
    return [*head, *_place({"right": plans["right"]}), Hold(0.2), *_place({"left": plans["left"]})]


# --------------------------------------------------------------------------- the task family


class PairTask(DeclaredTask):
    """A task of the family: two objects placed side by side on a mat (see the module's docstring)."""

    setup: PairSetup

    def sample_placement(self, rng: np.random.Generator, setting: str) -> Placement:
        """Jittered placements (:class:`~vlbc.runtime.sim.tasks.declaration.DeclaredTask`) drawn
        again until every object starts :data:`START_CLEARANCE_M` outside the mat."""
        return sample_accepted(self, rng, setting, self.starts_clear)

    def starts_clear(self, placement: Placement) -> bool:
        """Whether every object's footprint keeps :data:`START_CLEARANCE_M` from the mat's outline."""
        at = placement[self.setup.mat.name]
        mat = self.setup.mat.shape(placement)
        T_mat = make_transform(np.array([*at.xy_m, 0.0]), rot_z(at.yaw_rad))
        outer_m = mat.radius_m * (1.0 if mat.sides == 0 else np.sqrt(2.0))
        for role in self.setup.roles:
            o = placement[role.prop.name]
            a, b, radius_m = role.footprint(
                make_transform(np.array([*o.xy_m, 0.0]), rot_z(o.yaw_rad)), role.prop.shape(placement)
            )
            if segment_distance_m(T_mat[:2, 3], a, b) < outer_m + radius_m + START_CLEARANCE_M:
                return False
        return True

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        """:func:`judge_pair` on the objects' and the mat's true poses, speeds and contacts."""
        placed = {}
        with sim.privileged("evaluator"):
            for role in self.setup.roles:
                name = role.prop.name
                placed[name] = Placed(
                    sim.object_pose(name), sim.body_speed_m_s(name), arms_touching(sim, name)
                )
            T_mat = sim.object_pose(self.setup.mat.name)
        return judge_pair(self.setup, placement, placed, T_mat)


def pair_task(setup: PairSetup, doc: str) -> type[PairTask]:
    """The task class of ``setup`` (its declaration, teacher and predicate), documented by ``doc``."""

    def teacher(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return pair_demo_script(setup, poses)

    props = (setup.right.prop, setup.left.prop, setup.mat)
    declaration = TaskDeclaration(
        setup.name, props, None, teacher, time_limit_s=TIME_LIMIT_S, settle_s=SETTLE_S
    )
    cls_name = "".join(part.capitalize() for part in setup.name.split("_")) + "Task"
    return type(cls_name, (PairTask,), {"declaration": declaration, "setup": setup, "__doc__": doc})
