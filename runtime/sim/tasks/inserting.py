"""Inserting: the right arm puts a pen into a cup that the left arm holds up.

The pen lies on the table near the right arm, its narrow tip pointing towards the
robot's right base; the cup stands near the left arm. The left arm side-grasps the cup
and lifts it (its demonstrated pre-grasp is tight, the open fingers already around the cup, as people
do: see :data:`CUP_BACKOFF_M`); the right arm grasps the pen from above (tilted 35°) at its middle (the
grasp turns with the pen's yaw, Alg. 1), lifts it, turns it tip-down while the two arms
meet above the table centre, lowers the tip 3 cm below the rim and lets go.

Success (judged from simulator state after the episode and a settling time): the pen's
lower end (the lower of the two ends of its centre line) lies inside the cup, expressed
in the cup's frame:

* radially within the cup's inner radius (outer radius − wall),
* above the cup's floor (z > 0 in the cup frame) and below its rim (z < cup height),
* and the cup is upright: its axis within :data:`MAX_CUP_TILT_RAD` (35°) of vertical.

Whether the pen is still held or released does not matter.

Objects are data (:class:`PenShape`, :class:`~vlbc.runtime.sim.tasks.library.ContainerShape`):
:data:`PENS` and :data:`CUPS` hold the demo instance and novel (OOD) instances that
differ from it by at least 25 % in a main dimension (length, thickness, height, radius).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, tilt_rad
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, SceneSpec
from vlbc.runtime.sim.tasks.base import (
    GroundingLabel,
    InterferenceSpec,
    ObjectPlacement,
    Outcome,
    Placement,
    Task,
)
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo, side_grasp_rotation
from vlbc.runtime.sim.tasks.library import ContainerShape
from vlbc.runtime.sim.tasks.objects import container_geoms

CUP_WALL_M = 0.004
CUP_MASS_KG = 0.15
MAX_CUP_TILT_RAD = np.deg2rad(35.0)
PEN_RGBA = (0.15, 0.35, 0.85, 1.0)
PEN_TIP_RGBA = (0.95, 0.95, 0.95, 1.0)
CUP_RGBA = (0.95, 0.75, 0.15, 1.0)


@dataclass(frozen=True)
class PenShape:
    """A pen lying on the table: a square-section body with a narrower tip section.

    The body frame sits at the middle of the pen's length on its centre line; +x points
    to the tip. The tip section (``tip_fraction`` of the length, ``tip_ratio`` of the
    body's width) makes the front end narrower, so Alg. 1 finds the tip as the front.
    """

    length_m: float
    half_width_m: float
    mass_kg: float = 0.06
    tip_fraction: float = 0.3
    tip_ratio: float = 0.55


PENS: dict[str, PenShape] = {
    "demo": PenShape(0.14, 0.008),
    "long": PenShape(0.18, 0.008, mass_kg=0.07),  # +29 % length
    "short": PenShape(0.10, 0.008, mass_kg=0.055),  # -29 % length
    "marker": PenShape(0.14, 0.011, mass_kg=0.08),  # +38 % thickness
}

CUPS: dict[str, ContainerShape] = {
    "demo": ContainerShape(0.039, 0.09),
    "short": ContainerShape(0.039, 0.065),  # -28 % height
    "tall": ContainerShape(0.039, 0.115),  # +28 % height
    "wide": ContainerShape(0.049, 0.09),  # +26 % radius
}


def pen_geoms(shape: PenShape) -> tuple[GeomSpec, ...]:
    """The pen's geoms in its body frame (centre line at z = 0)."""
    L, w = shape.length_m, shape.half_width_m
    tip_len = shape.tip_fraction * L
    body_len = L - tip_len
    tip_mass = 0.15 * shape.mass_kg
    body = GeomSpec(
        "box",
        (body_len / 2, w, w),
        pos=(-L / 2 + body_len / 2, 0.0, 0.0),
        mass_kg=shape.mass_kg - tip_mass,
        rgba=PEN_RGBA,
    )
    tip = GeomSpec(
        "box",
        (tip_len / 2, shape.tip_ratio * w, shape.tip_ratio * w),
        pos=(L / 2 - tip_len / 2, 0.0, 0.0),
        mass_kg=tip_mass,
        rgba=PEN_TIP_RGBA,
    )
    return (body, tip)


def pen(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: PenShape) -> BodySpec:
    """A pen lying on the table, tip along the body's +x."""
    return BodySpec(name, pen_geoms(shape), (xy_m[0], xy_m[1], shape.half_width_m + 0.0005), yaw_rad)


def cup(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """An open hollow cup standing upright (its bottom's underside at body z = 0)."""
    geoms = container_geoms(shape.radius_m, shape.height_m, CUP_WALL_M, CUP_MASS_KG, CUP_RGBA, shape.sides)
    return BodySpec(name, geoms, (xy_m[0], xy_m[1], 0.0005), yaw_rad)


def pen_ends(T_world_pen: Array, shape: PenShape) -> Array:
    """The two ends (2, 3) of the pen's centre line in the world: back end, tip."""
    half = shape.length_m / 2
    local = np.array([[-half, 0.0, 0.0, 1.0], [half, 0.0, 0.0, 1.0]])  # (2, 4)
    ends: Array = (T_world_pen @ local.T).T[:, :3]
    return ends


def pen_in_cup(
    T_world_pen: Array, T_world_cup: Array, pen_shape: PenShape, cup_shape: ContainerShape
) -> Outcome:
    """The success predicate from the two true poses (see the module docstring)."""
    ends = pen_ends(T_world_pen, pen_shape)  # (2, 3)
    lower = ends[int(np.argmin(ends[:, 2]))]
    T_cup_world = invert_transform(T_world_cup)
    local = T_cup_world[:3, :3] @ lower + T_cup_world[:3, 3]  # (3,)
    radial = float(np.linalg.norm(local[:2]))
    inner_r = cup_shape.radius_m - CUP_WALL_M
    tilt = tilt_rad(T_world_cup)
    inside_radius = radial < inner_r
    inside_height = 0.0 < float(local[2]) < cup_shape.height_m
    upright = tilt < float(MAX_CUP_TILT_RAD)
    ok = bool(inside_radius and inside_height and upright)
    reason = (
        f"pen's lower end {radial * 1000:.0f} mm from the cup axis (inner radius {inner_r * 1000:.0f} mm), "
        f"{local[2] * 1000:.0f} mm above the cup floor (rim at {cup_shape.height_m * 1000:.0f} mm), "
        f"cup tilted {np.rad2deg(tilt):.0f} deg"
    )
    if ok:
        reason = "pen in the cup: " + reason
    metrics = {"tip_radial_m": radial, "tip_height_m": float(local[2]), "cup_tilt_rad": tilt}
    return Outcome(ok, reason, metrics)


class InsertingTask(Task):
    """Pen + cup; placements jittered ±8 cm, ±30°.

    OOD episodes draw a novel pen (long, short, thick marker) and a novel cup
    (short, tall, wide) from :data:`PENS` and :data:`CUPS`.
    """

    name = "inserting"
    time_limit_s = 40.0
    settle_s = 1.5
    instances: ClassVar[Mapping[str, Mapping[str, object]]] = {"pen": PENS, "cup": CUPS}

    def demo_placement(self) -> Placement:
        return {
            "pen": ObjectPlacement((0.06, -0.15), -np.pi / 2),
            "cup": ObjectPlacement((0.06, 0.17), 0.0),
        }

    def build_scene(self, placement: Placement) -> SceneSpec:
        p, c = placement["pen"], placement["cup"]
        return SceneSpec(
            bodies=(
                pen("pen", p.xy_m, p.yaw_rad, PENS[p.variant]),
                cup("cup", c.xy_m, c.yaw_rad, CUPS[c.variant]),
            )
        )

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            T_pen = sim.object_pose("pen")
            T_cup = sim.object_pose("cup")
        return pen_in_cup(T_pen, T_cup, PENS[placement["pen"].variant], CUPS[placement["cup"].variant])

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (
            GroundingLabel("pen", ("pen", "marker")),
            GroundingLabel("cup", ("cup", "mug")),
        )

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return inserting_demo_script(poses)

    @property
    def interference(self) -> InterferenceSpec:
        return InterferenceSpec(body="pen", carried=(), arm="right")


def _pen_grasp_rotation(pen_axis_world: Array, tilt_rad: float) -> Array:
    """Tool orientation (3, 3) of a grasp across a lying pen from above.

    The fingers close across the pen (tool y horizontal, perpendicular to it); the approach
    (tool z) points down, tilted by ``tilt_rad`` towards the pen's back end, so the wrist
    stays on the tip's side, nearer the arm. Tool x lies in the vertical plane of the pen,
    against the tip; turning the tool about its y by ``pi/2 - tilt_rad`` stands the pen tip-down.
    """
    a = np.array([pen_axis_world[0], pen_axis_world[1], 0.0])
    a /= np.linalg.norm(a)
    up = np.array([0.0, 0.0, 1.0])
    x = -np.cos(tilt_rad) * a + np.sin(tilt_rad) * up
    z = -np.sin(tilt_rad) * a - np.cos(tilt_rad) * up
    return np.column_stack([x, np.cross(z, x), z])


def _pen_vertical_rotation(tilt_rad: float) -> Array:
    """Tool orientation (3, 3) that stands a pen grasped by :func:`_pen_grasp_rotation` tip-down.

    The demo pen lies with its tip towards -y; the tool turns about its y (world x) until
    the pen's axis, at ``tilt_rad`` from tool -x towards tool -z, points straight down.
    """
    c, s = np.cos(tilt_rad), np.sin(tilt_rad)
    x = np.array([0.0, -s, c])
    z = np.array([0.0, c, s])
    return np.column_stack([x, np.cross(z, x), z])


PEN_GRASP_TILT_RAD = np.deg2rad(35.0)  # a straight top-down grasp is out of reach beyond y = -0.15
GRASP_Z_PEN_M = 0.030  # TCP height of the pen grasp: the pads' lowest corners 3 mm above the table
GRASP_Z_CUP_M = 0.065  # high enough that a short cup (x0.72) keeps the gripper body off the table
PEN_PREGRASP_M = 0.08
CUP_BACKOFF_M = 0.035  # the teacher's tight pre-grasp: the open pads already reach 3 cm past the cup's near
# wall (the fingers pass 6 mm beside a wide cup's); Eq. 9 adds the clearance a new placement's approach needs
LIFT_Z_M = 0.13
CUP_MEET_M = np.array([0.10, 0.0, 0.13])  # left TCP (the cup's axis) where the arms meet
ABOVE_RIM_M = 0.05  # pen tip above the rim before the insertion
INTO_CUP_M = 0.03  # pen tip below the rim after the insertion (the fingers stay ~1.3 cm above the rim)
RETREAT_M = 0.07


def inserting_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's inserting: grasp both, lift, meet with the pen tip-down above the cup, insert."""
    T = make_transform
    T_pen, T_cup = poses["pen"], poses["cup"]
    pen_shape, cup_shape = PENS["demo"], CUPS["demo"]
    R_pen = _pen_grasp_rotation(T_pen[:3, 0], PEN_GRASP_TILT_RAD)
    R_cup = side_grasp_rotation(np.array([0.0, -1.0, 0.0]))
    R_vertical = _pen_vertical_rotation(PEN_GRASP_TILT_RAD)

    grasp_r = T(np.array([*T_pen[:2, 3], GRASP_Z_PEN_M]), R_pen)
    grasp_l = np.array([*T_cup[:2, 3], T_cup[2, 3] + GRASP_Z_CUP_M])
    up_r = np.array([0.0, 0.0, PEN_PREGRASP_M])
    back_l = np.array([0.0, CUP_BACKOFF_M, 0.0])
    lift_r = T(np.array([*grasp_r[:2, 3], LIFT_Z_M]), R_pen)
    lift_l = np.array([*grasp_l[:2], LIFT_Z_M])

    # The pen in the hand (as grasped): its tip in the TCP frame; after the turn the tip hangs below.
    T_tcp_pen = invert_transform(grasp_r) @ T_pen
    tip_in_tcp = (T_tcp_pen @ np.array([pen_shape.length_m / 2, 0.0, 0.0, 1.0]))[:3]  # (3,)
    rim_z = CUP_MEET_M[2] - GRASP_Z_CUP_M + cup_shape.height_m
    cup_axis = CUP_MEET_M[:2]

    def tcp_for_tip(tip_z: float) -> Array:
        tcp = np.array([*cup_axis, tip_z]) - R_vertical @ tip_in_tcp
        return T(tcp, R_vertical)

    above = tcp_for_tip(rim_z + ABOVE_RIM_M)
    inside = tcp_for_tip(rim_z - INTO_CUP_M)
    retreat = T(inside[:3, 3] + np.array([0.0, 0.0, RETREAT_M]), R_vertical)
    return [
        Hold(0.5),
        MoveTo({"right": T(grasp_r[:3, 3] + up_r, R_pen), "left": T(grasp_l + back_l, R_cup)}, 2.2),
        Hold(0.4),
        MoveTo({"right": grasp_r, "left": T(grasp_l, R_cup)}, 1.4),
        Hold(0.3),
        Grip({"right": True, "left": True}, 0.8),
        MoveTo({"right": lift_r, "left": T(lift_l, R_cup)}, 1.4),
        Hold(0.4),
        MoveTo({"right": above, "left": T(CUP_MEET_M, R_cup)}, 2.6),
        Hold(0.4),
        MoveTo({"right": inside}, 1.6),
        Hold(0.4),
        Grip({"right": False}, 0.8),
        MoveTo({"right": retreat}, 1.2),
        Hold(1.0),
    ]


TASK = InsertingTask
