"""Set one object upright (platform P2): the shared family of reorient, upright, flatting, flipping.

One round object (a bottle, a mug) rests on the table in a rest state other than upright
(:mod:`vlbc.runtime.sim.props.rest_states`): lying on its side, or standing upside down. One
arm, the one on the object's side, grasps it, lifts it, turns it upright about the grasp, sets
it down and lets go. The demo is recorded on one side by its arm (declared per task: the right
arm for reorient, flatting and flipping, the left for upright); trials put the object on either
side (:meth:`UprightTask.sample_placement`: half of them mirrored across y = 0), and the specs
declare their skills ``arm: either``, so the runtime picks the arm on the object's side and
mirrors the demo for the other (:mod:`vlbc.runtime.tree.either`).

A task is an :class:`UprightSetup` (the object's
:class:`~vlbc.runtime.sim.tasks.declaration.Prop`, its rest state, the arm, the grasp in the
object's frame, the lift) made a task class by :func:`upright_task`; the four task modules are
those declarations. The specs adapt the approach, the grasp and the lift to the object (SC) and
replay the turn, the set-down and the withdrawal as demonstrated (SI): the object is set down
where the demo set it down, wherever it lay.

The teacher (:func:`upright_demo_script`), from the object's true pose:

- a **lying** object is grasped from above (tool z down, leaning 30 deg towards its top, the
  pre-grasp 20 cm back so that the hand does not hide the object from the head camera), the
  fingers closing horizontally across its axis; it is turned 90 deg about the finger axis, so
  the approach ends pointing where the object's top pointed (inwards, towards the table's
  centre line, in the shipped tasks), 30 deg upwards;
- an **upside-down** object is grasped from the side (tool z horizontal, 80 deg inwards of
  forward), the fingers closing horizontally across it at its middle; it is rolled 180 deg
  about the approach axis (a turn of the wrist, as a person flips a cup), in two 90 deg moves
  so that each move's shortest rotation is the demonstrated sense of the roll.

Either way it is then lowered, where it was grasped, until its base is
:data:`SET_DOWN_CLEARANCE_M` = 2.5 cm above the table, released (it drops that far), and the
arm backs off horizontally and up.

The placements are P2's (found for the demo's side; the mirrored ones are their mirror images,
which P2's mirror-symmetric arms reach alike, though the head camera's stereo pair, its right
camera 12 cm to the right, is not symmetric): where its arms plan every path of the jittered
trials without a joint flip (found by planning the runtime's paths offline on a grid of placements), where the
wrist's links stay above the table on low side grasps, and where the arms' upper links, seen
from the head camera, do not hide the object at the start.

Success (:func:`stands_upright`, judged from the simulator after the settle time): the object's
axis (base to top) within :data:`MAX_TILT_DEG` = 12 deg of the world vertical, pointing up (a
bottle on its base, a mug with its opening up), its base at most :data:`MAX_BASE_HEIGHT_M` =
1 cm above the table top (standing on it, not held up), its centre of mass slower than
:data:`MAX_REST_SPEED_M_S` = 2 cm/s (at rest), and no arm touching it (released).

Simplifications: the object is released 2.5 cm above the table and dropped; the interference
injector (``--interference``) still disturbs the object during the demo arm's approach and
within the trial region of the side the object lies on, on the approach of that side's arm
(:meth:`UprightTask.interference_at`); a novel object of
another height, grasped at its observed middle, is released higher or lower by half the height
difference (a bottle 25 % shorter drops about 4.5 cm, one 27 % taller about 0.5 cm).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, tilt_rad
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.rest_states import RestState, RoundShape, base_point_m
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import InterferenceSpec, ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import UP, DemoStep
from vlbc.runtime.sim.tasks.predicates import arms_touching

MAX_TILT_DEG = 12.0
MAX_BASE_HEIGHT_M = 0.01
MAX_REST_SPEED_M_S = 0.02
SET_DOWN_CLEARANCE_M = 0.025  # the base stops this far above the table when the gripper opens (a novel
# object up to 5 cm taller, grasped at its middle, is not pressed on the table)
PREGRASP_M = 0.10
HIGH_PREGRASP_M = 0.20  # from above, the hand at 10 cm hides a third of the object from the head camera
RETREAT_M = 0.10
RETREAT_UP_M = 0.04
LEAN_RAD = float(np.deg2rad(30.0))  # a lying object's grasp leans this far from the vertical
LYING_YAW_RAD = float(np.deg2rad(75.0))  # a lying object's top points this far inwards of forward
INWARD_YAW_RAD = float(np.deg2rad(80.0))  # an upside-down object's side grasp approaches this far inwards
SETTLE_S = 1.0
TIME_LIMIT_S = 50.0
MIRRORED_SHARE = 0.5  # of the trials, the object lies mirrored, on the other arm's side than the demo's

GraspInObject = Callable[[Any], Array]
"""The grasp of an instance: the TCP pose (4, 4) in the object's centre frame (origin at the
middle of its axis, z from base to top: :mod:`vlbc.runtime.sim.props.rest_states`)."""


@dataclass(frozen=True)
class UprightSetup:
    """One set-upright task, declared.

    Attributes:
        name: the task's registered name.
        prop: the object (its builder poses it in ``state``; ``approached_by`` is ``arm``).
        state: how it rests at the start.
        arm: the arm that sets it upright.
        grasp: the TCP pose (4, 4) in the object's frame for an instance.
        lift_m: how far the grasped object is lifted before it is turned.
        pregrasp_m: how far back along the approach the pre-grasp stands.
        roll_sign: for an upside-down object, the sense of the roll about the approach
            (+1: right-handed about tool z); unused for a lying one.
    """

    name: str
    prop: Prop[Any]
    state: RestState
    arm: str
    grasp: GraspInObject
    lift_m: float
    pregrasp_m: float = PREGRASP_M
    roll_sign: float = -1.0


# --------------------------------------------------------------------------- the success predicate


def stands_upright(
    T_world_object: Array, height_m: float, speed_m_s: float, touching: tuple[str, ...]
) -> Outcome:
    """Whether an object stands upright on the table, at rest and released.

    Args:
        T_world_object: its true pose (4, 4); its centre frame (origin at the middle of its
            axis, z from base to top).
        height_m: its height (the base is half of it below the centre, along z).
        speed_m_s: its centre of mass's linear speed.
        touching: the arms touching it (:func:`~vlbc.runtime.sim.tasks.predicates.arms_touching`).

    Returns:
        Success when its axis is within :data:`MAX_TILT_DEG` of up, its base at most
        :data:`MAX_BASE_HEIGHT_M` above the table, it moves slower than
        :data:`MAX_REST_SPEED_M_S` and no arm touches it.
    """
    tilt_deg = float(np.degrees(tilt_rad(T_world_object)))
    base_m = float(base_point_m(T_world_object, height_m)[2])
    problems = []
    if tilt_deg > MAX_TILT_DEG:
        problems.append(f"tilted {tilt_deg:.0f} deg (upright within {MAX_TILT_DEG:.0f})")
    if base_m > MAX_BASE_HEIGHT_M:
        limit_cm = MAX_BASE_HEIGHT_M * 100
        problems.append(f"base {base_m * 100:.1f} cm above the table (on it within {limit_cm:.0f})")
    if speed_m_s > MAX_REST_SPEED_M_S:
        problems.append(f"moving at {speed_m_s:.2f} m/s")
    if touching:
        problems.append(f"still touched by the {' and '.join(touching)} arm")
    metrics = {"tilt_deg": tilt_deg, "base_height_m": base_m, "speed_m_s": speed_m_s}
    if problems:
        return Outcome(False, "; ".join(problems), metrics)
    return Outcome(True, f"stands upright (tilt {tilt_deg:.1f} deg), released", metrics)


# --------------------------------------------------------------------------- grasp frames


def axis_rotation(axis: Array, angle_rad: float) -> Array:
    """Rotation (3, 3) by ``angle_rad`` about the unit vector ``axis`` (3,) (right-handed)."""
    k = axis / np.linalg.norm(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle_rad) * K + (1.0 - np.cos(angle_rad)) * (K @ K)


def lying_top_down_grasp(point_m: Array, lean_rad: float, fingers_sign: float) -> Array:
    """TCP pose (4, 4), in a lying object's frame, of a grasp from above at ``point_m`` (3,).

    Lying (:func:`~vlbc.runtime.sim.props.rest_states.rest_rotation`), the object's +x is up
    and its z points to its top: the approach (tool z) points down, leaning ``lean_rad``
    towards the top (the hand above the base's side, out of the head camera's view of the
    object; turned upright, the approach points where the top pointed, ``lean_rad`` upwards);
    the fingers close along the object's ``fingers_sign`` y (horizontal, across the axis): the
    sense in which P2's wrist turns the object upright far from its joint limits (+1 for the
    right arm, -1 for the left, found on the arms).
    """
    z = np.array([-np.cos(lean_rad), 0.0, np.sin(lean_rad)])
    y = np.array([0.0, fingers_sign, 0.0])
    return make_transform(np.asarray(point_m, dtype=float), np.column_stack([np.cross(y, z), y, z]))


def upside_down_side_grasp(point_m: Array) -> Array:
    """TCP pose (4, 4), in an upside-down object's frame, of a side grasp at ``point_m`` (3,).

    Upside down, the object's +x is horizontal (its yaw) and its z points down: the approach
    is its +x, the fingers close along its +y (horizontal), tool x along its -z (world up). On
    P2's right arm this sense keeps the wrist roll (joint 6) near 0 at the grasp wherever the
    object stands (the other sense puts it near its 175 deg limit, which jittered placements
    pass); the 180 deg roll (``roll_sign`` -1) then ends near the limit, at the demonstrated
    set-down pose.
    """
    z = np.array([1.0, 0.0, 0.0])
    y = np.array([0.0, 1.0, 0.0])
    return make_transform(np.asarray(point_m, dtype=float), np.column_stack([np.cross(y, z), y, z]))


def middle_side_grasp(shape: RoundShape) -> Array:
    """An upside-down object's side grasp (:func:`upside_down_side_grasp`) on its axis at half its height."""
    return upside_down_side_grasp(np.zeros(3))


# --------------------------------------------------------------------------- the teacher


def turned_upright(T_world_tcp: Array, T_world_object: Array, setup: UprightSetup) -> Array:
    """The rotation (3, 3), in the world, about the TCP that stands the held object upright.

    Lying: about the finger axis (tool y) by the angle that takes the object's axis to up;
    upside down: 180 deg about the approach (tool z), in the sense ``setup.roll_sign``.
    """
    axis_obj = T_world_object[:3, 2]
    if setup.state == "lying":
        y = T_world_tcp[:3, 1]
        angle = np.arctan2(np.dot(np.cross(axis_obj, UP), y), np.dot(axis_obj, UP))
        return axis_rotation(y, float(angle))
    return axis_rotation(T_world_tcp[:3, 2], setup.roll_sign * np.pi)


def upright_demo_script(setup: UprightSetup, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's steps: approach, grasp, lift, turn upright, set down, release and back off.

    Args:
        setup: the task.
        poses: the objects' true poses (4, 4) by body name.
    """
    shape = setup.prop.variants.demo
    T_world_object = poses[setup.prop.name]
    T_object_tcp = setup.grasp(shape)
    T_grasp = T_world_object @ T_object_tcp
    R_grasp = T_grasp[:3, :3]
    lifted = T_grasp[:3, 3] + setup.lift_m * UP
    R_turn = turned_upright(T_grasp, T_world_object, setup)
    R_up = R_turn @ R_grasp
    T_object_up = make_transform(lifted, R_up) @ invert_transform(T_object_tcp)  # the turned object
    base_m = float(base_point_m(T_object_up, shape.height_m)[2])
    set_down = lifted - (base_m - SET_DOWN_CLEARANCE_M) * UP  # its base just above the table
    T = make_transform
    arm = setup.arm
    if setup.state == "lying":
        turn = steps.move_and_hold({arm: T(lifted, R_up)}, 2.4)
    else:  # two quarter rolls, each the shortest rotation in the roll's sense
        R_half = axis_rotation(T_grasp[:3, 2], 0.5 * setup.roll_sign * np.pi) @ R_grasp
        turn = [
            *steps.move_and_hold({arm: T(lifted, R_half)}, 1.6),
            *steps.move_and_hold({arm: T(lifted, R_up)}, 1.6),
        ]
    back = R_up[:3, 2] * np.array([1.0, 1.0, 0.0])  # straight back, horizontally, and up
    retreat = make_transform(set_down - RETREAT_M * back / np.linalg.norm(back) + RETREAT_UP_M * UP, R_up)
    return [
        *steps.approach_and_grasp(
            {arm: steps.backed_off(T_grasp[:3, 3], R_grasp, setup.pregrasp_m)},
            {arm: T_grasp},
            2.2,
            1.4,
        ),
        *steps.move_and_hold({arm: T(lifted, R_grasp)}, 1.4),  # lift
        *turn,
        *steps.move_and_hold({arm: T(set_down, R_up)}, 1.4, 0.5),  # set down (the gripper opens at its end)
        *steps.release_and_retreat({arm: retreat}, 1.2, 0.8),
    ]


# --------------------------------------------------------------------------- the task family


def mirrored_placement(at: ObjectPlacement) -> ObjectPlacement:
    """A placement mirrored across the table's centre line y = 0 (P2's arms' mirror plane):
    ``(x, -y)``, its yaw reflected (``-yaw``); the same instance."""
    return replace(at, xy_m=(at.xy_m[0], -at.xy_m[1]), yaw_rad=-at.yaw_rad)


class UprightTask(DeclaredTask):
    """A task of the family: one object set upright (see the module's docstring)."""

    setup: UprightSetup

    def sample_placement(self, rng: np.random.Generator, setting: str) -> Placement:
        """The object jittered around its demo spot (and, OOD, a novel instance) as for every
        declared task, then on either arm's side: mirrored across y = 0 with probability 1/2
        (a further draw), so that the specs' ``arm: either`` picks either arm."""
        placement = super().sample_placement(rng, setting)
        if rng.uniform() < MIRRORED_SHARE:
            return {name: mirrored_placement(at) for name, at in placement.items()}
        return placement

    def interference_at(self, placement: Placement) -> tuple[tuple[InterferenceSpec, ...], Placement]:
        """A mirrored trial's strikes land in the mirrored trial region and fire on the other
        arm's approach (the arm on the object's side)."""
        name = self.setup.prop.name
        specs, centres = self.interference, self.trial_centres()
        if np.sign(placement[name].xy_m[1]) == np.sign(centres[name].xy_m[1]):
            return specs, centres
        other = {"left": "right", "right": "left"}
        mirrored_specs = tuple(replace(spec, arm=other[spec.arm]) for spec in specs)
        return mirrored_specs, {n: mirrored_placement(at) for n, at in centres.items()}

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        """:func:`stands_upright` on the object's true pose, speed and contacts."""
        name = self.setup.prop.name
        with sim.privileged("evaluator"):
            T = sim.object_pose(name)
            speed = sim.body_speed_m_s(name)
            touching = arms_touching(sim, name)
        return stands_upright(T, self.setup.prop.shape(placement).height_m, speed, touching)


def upright_task(setup: UprightSetup, doc: str) -> type[UprightTask]:
    """The task class of ``setup`` (its declaration, teacher and predicate), documented by ``doc``."""

    def teacher(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return upright_demo_script(setup, poses)

    declaration = TaskDeclaration(
        setup.name, (setup.prop,), None, teacher, time_limit_s=TIME_LIMIT_S, settle_s=SETTLE_S
    )
    cls_name = "".join(part.capitalize() for part in setup.name.split("_")) + "Task"
    return type(cls_name, (UprightTask,), {"declaration": declaration, "setup": setup, "__doc__": doc})
