"""Plugpen: the right arm puts a cap onto a pen that the left arm holds up.

Both objects lie on the table at first. The pen lies near the left arm, its narrow tip
pointing towards the right arm (world -y); the cap lies near the right arm, its narrow
closed end (the crown) pointing the same way, so its open end faces the pen. The left arm
grasps the pen behind its tip section, the right arm grasps the cap's sleeve, both from
above with the approach tilted 35° towards the table centre (the grasps turn with each
object's yaw, Alg. 1). Both lift, meet above the table centre with the pen tip and the
cap's opening facing each other on one horizontal line, the right arm pushes the cap
onto the tip along that line, lets go and withdraws.

The cap is a square sleeve of four wall boxes with an end wall and a thin crown; its
bore is :data:`BORE_CLEARANCE_M` (4.2 mm) wider than the pen's tip, which absorbs the
few millimetres of perception and grasp error.

Success (judged from simulator state after the episode and a settling time), in the cap's
frame (origin mid-length on its axis, +x from the open end towards the crown):

* the cap's axis (+x) and the pen's tip direction (+x) are within :data:`MAX_AXIS_ANGLE_DEG`
  (15°) of each other;
* the pen's tip point (the end of its centre line) lies in the bore's cross-section
  (|y| and |z| within the bore's half width) and at least :data:`MIN_DEPTH_M` (1 cm) past
  the cap's open end.

Whether the pen is still held does not matter.

Objects are data (:class:`PenShape`, :class:`CapShape`): :data:`PENS` and :data:`CAPS` hold
the demo instance and novel (OOD) instances that differ from it by at least 25 % in a main
dimension (length, width). All instances of a class share the height of their centre line
above the table, so the tip and the bore meet on one line whichever pair is drawn.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform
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
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo

PEN_RGBA = (0.15, 0.35, 0.85, 1.0)
PEN_TIP_RGBA = (0.95, 0.95, 0.95, 1.0)
CAP_RGBA = (0.85, 0.2, 0.2, 1.0)
MAX_AXIS_ANGLE_DEG = 15.0
MIN_DEPTH_M = 0.01
# Object friction, with contact priority so that it (not the table's 0.8) applies: a nearly square
# section pushed sideways by the first pad to touch it would tip over (roll in the grasp) when
# friction x push height exceeds its half width; at 0.4 it slides into the grasp instead.
OBJECT_FRICTION = 0.4

# --------------------------------------------------------------------------- objects


@dataclass(frozen=True)
class PenShape:
    """A pen lying on the table: a box body and a narrower square tip section along +x.

    The body frame sits on the centre line at the middle of the total length; +x points to
    the tip. The body's half height sets the centre line's height above the table.
    """

    body_length_m: float
    half_width_m: float  # body, across the pen (horizontal)
    half_height_m: float = 0.008  # body, vertical: the centre line's height when lying
    tip_length_m: float = 0.045
    tip_half_m: float = 0.0044
    mass_kg: float = 0.06

    @property
    def length_m(self) -> float:
        return self.body_length_m + self.tip_length_m


@dataclass(frozen=True)
class CapShape:
    """A pen cap lying on the table: a square sleeve open at -x, an end wall and a crown at +x.

    The sleeve's four walls surround a square bore of half width ``bore_half_m``; the end
    wall (``wall_m`` thick) closes it, and the crown (a thin square finial on the axis,
    ``crown_length_m`` long) makes the closed end narrower so that Alg. 1 finds it as the
    front. Alg. 1 measures each end's width within a quarter of the length of its extreme
    point, so the crown is narrower (6 mm) than a quarter of the shortest cap (11 mm) and
    longer than that quarter. The body frame sits on the axis at the middle of the total length.
    """

    sleeve_length_m: float
    crown_length_m: float = 0.02
    crown_half_m: float = 0.003
    bore_half_m: float = 0.0065
    wall_m: float = 0.003  # top, bottom and end walls
    side_wall_m: float = 0.003
    mass_kg: float = 0.06

    @property
    def length_m(self) -> float:
        return self.sleeve_length_m + self.crown_length_m

    @property
    def half_height_m(self) -> float:
        return self.bore_half_m + self.wall_m

    @property
    def half_width_m(self) -> float:
        return self.bore_half_m + self.side_wall_m

    @property
    def bore_depth_m(self) -> float:
        return self.sleeve_length_m - self.wall_m


PENS: dict[str, PenShape] = {
    "demo": PenShape(0.095, 0.008),
    "long": PenShape(0.135, 0.008, mass_kg=0.075),  # length 0.18: +29 %
    "short": PenShape(0.055, 0.008, mass_kg=0.05),  # length 0.10: -29 %
    "flat": PenShape(0.095, 0.012, mass_kg=0.08),  # a highlighter: body width +50 %
}

CAPS: dict[str, CapShape] = {
    "demo": CapShape(0.04),
    "long": CapShape(0.052, crown_length_m=0.024, mass_kg=0.07),  # length 0.076: +27 %
    "short": CapShape(0.03, crown_length_m=0.015, mass_kg=0.05),  # length 0.045: -25 %
    "wide": CapShape(0.04, side_wall_m=0.006, mass_kg=0.08),  # width 25 mm: +32 %
}

BORE_CLEARANCE_M = 2 * (CAPS["demo"].bore_half_m - PENS["demo"].tip_half_m)


def pen_geoms(shape: PenShape) -> tuple[GeomSpec, ...]:
    """The pen's body and tip geoms in its body frame (centre line at z = 0)."""
    half = shape.length_m / 2
    tip_mass = 0.15 * shape.mass_kg
    body = GeomSpec(
        "box",
        (shape.body_length_m / 2, shape.half_width_m, shape.half_height_m),
        pos=(-half + shape.body_length_m / 2, 0.0, 0.0),
        mass_kg=shape.mass_kg - tip_mass,
        rgba=PEN_RGBA,
        friction=OBJECT_FRICTION,
        priority=1,
    )
    tip = GeomSpec(
        "box",
        (shape.tip_length_m / 2, shape.tip_half_m, shape.tip_half_m),
        pos=(half - shape.tip_length_m / 2, 0.0, 0.0),
        mass_kg=tip_mass,
        rgba=PEN_TIP_RGBA,
        friction=OBJECT_FRICTION,
        priority=1,
    )
    return (body, tip)


def cap_geoms(shape: CapShape) -> tuple[GeomSpec, ...]:
    """The cap's walls, end wall and crown in its body frame (axis at y = z = 0)."""
    x0 = -shape.length_m / 2  # the open end
    b, w, sw = shape.bore_half_m, shape.wall_m, shape.side_wall_m
    sleeve_x = x0 + shape.sleeve_length_m / 2
    m = shape.mass_kg / 6

    def box(half: tuple[float, float, float], pos: tuple[float, float, float], mass: float) -> GeomSpec:
        return GeomSpec(
            "box", half, pos=pos, mass_kg=mass, rgba=CAP_RGBA, friction=OBJECT_FRICTION, priority=1
        )

    half_len = shape.sleeve_length_m / 2
    walls = (
        box((half_len, b + sw, w / 2), (sleeve_x, 0.0, b + w / 2), m),  # top
        box((half_len, b + sw, w / 2), (sleeve_x, 0.0, -b - w / 2), m),  # bottom
        box((half_len, sw / 2, b), (sleeve_x, b + sw / 2, 0.0), m),  # sides
        box((half_len, sw / 2, b), (sleeve_x, -b - sw / 2, 0.0), m),
    )
    end_x = x0 + shape.sleeve_length_m - w / 2
    end_wall = box((w / 2, b, b), (end_x, 0.0, 0.0), m)
    crown_x = x0 + shape.sleeve_length_m + shape.crown_length_m / 2
    c = shape.crown_half_m
    crown = box((shape.crown_length_m / 2, c, c), (crown_x, 0.0, 0.0), m)
    return (*walls, end_wall, crown)


def pen(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: PenShape) -> BodySpec:
    """A pen lying on the table, tip along the body's +x."""
    return BodySpec(name, pen_geoms(shape), (xy_m[0], xy_m[1], shape.half_height_m + 0.0005), yaw_rad)


def cap(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: CapShape) -> BodySpec:
    """A cap lying on the table, its crown along the body's +x (open end at -x)."""
    return BodySpec(name, cap_geoms(shape), (xy_m[0], xy_m[1], shape.half_height_m + 0.0005), yaw_rad)


def footprint_centre_x(shape: CapShape) -> float:
    """Body-frame x of the centroid of the cap's top-down footprint (what the centroid anchor sees)."""
    x0 = -shape.length_m / 2
    a_sleeve = shape.sleeve_length_m * 2 * shape.half_width_m
    a_crown = shape.crown_length_m * 2 * shape.crown_half_m
    x_sleeve = x0 + shape.sleeve_length_m / 2
    x_crown = x0 + shape.sleeve_length_m + shape.crown_length_m / 2
    return (a_sleeve * x_sleeve + a_crown * x_crown) / (a_sleeve + a_crown)


def expected_depth_m(cap_shape: CapShape) -> float:
    """The insertion depth the demo's push reaches with this cap grasped where the demo's was.

    The cap is grasped at a fixed offset from its footprint centroid, so its open end lies
    ``centroid - open end`` ahead of the grasp; a cap whose open end lies further ahead
    goes deeper onto the tip.
    """
    demo = CAPS["demo"]
    ahead_demo = footprint_centre_x(demo) + demo.length_m / 2
    ahead = footprint_centre_x(cap_shape) + cap_shape.length_m / 2
    return INSERT_DEPTH_M + (ahead - ahead_demo)


# --------------------------------------------------------------------------- success


def cap_on_pen(T_world_pen: Array, T_world_cap: Array, pen_shape: PenShape, cap_shape: CapShape) -> Outcome:
    """The success predicate from the two true poses (see the module docstring)."""
    tip_world = T_world_pen @ np.array([pen_shape.length_m / 2, 0.0, 0.0, 1.0])
    tip = (invert_transform(T_world_cap) @ tip_world)[:3]  # (3,) in the cap frame
    cos_angle = float(np.clip(T_world_pen[:3, 0] @ T_world_cap[:3, 0], -1.0, 1.0))
    angle_deg = float(np.rad2deg(np.arccos(cos_angle)))
    depth = float(tip[0] + cap_shape.length_m / 2)  # past the open end, along the bore
    off_axis = float(max(abs(tip[1]), abs(tip[2])))
    checks = {
        f"axes {angle_deg:.0f} deg apart (max {MAX_AXIS_ANGLE_DEG:.0f})": angle_deg <= MAX_AXIS_ANGLE_DEG,
        f"tip {depth * 1000:.0f} mm past the cap's open end (min {MIN_DEPTH_M * 1000:.0f})": depth
        >= MIN_DEPTH_M,
        f"tip {off_axis * 1000:.1f} mm off the cap's axis (bore half width "
        f"{cap_shape.bore_half_m * 1000:.1f})": off_axis <= cap_shape.bore_half_m,
    }
    ok = bool(all(checks.values()))
    shown = list(checks) if ok else [k for k, v in checks.items() if not v]
    reason = ("cap on the pen: " if ok else "cap not on the pen: ") + "; ".join(shown)
    metrics = {"axis_angle_deg": angle_deg, "tip_depth_m": depth, "tip_off_axis_m": off_axis}
    return Outcome(ok, reason, metrics)


# --------------------------------------------------------------------------- the task


class PlugpenTask(Task):
    """Pen + cap; placements jittered ±8 cm, ±30°.

    OOD episodes draw a novel pen (long, short, flat highlighter) and a novel cap (long,
    short, wide) from :data:`PENS` and :data:`CAPS`.
    """

    name = "plugpen"
    time_limit_s = 45.0
    settle_s = 1.5
    instances: ClassVar[Mapping[str, Mapping[str, object]]] = {"pen": PENS, "cap": CAPS}

    def demo_placement(self) -> Placement:
        return {
            "pen": ObjectPlacement((0.06, 0.15), -np.pi / 2),
            "cap": ObjectPlacement((0.06, -0.15), -np.pi / 2),
        }

    def build_scene(self, placement: Placement) -> SceneSpec:
        p, c = placement["pen"], placement["cap"]
        return SceneSpec(
            bodies=(
                pen("pen", p.xy_m, p.yaw_rad, PENS[p.variant]),
                cap("cap", c.xy_m, c.yaw_rad, CAPS[c.variant]),
            )
        )

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            T_pen = sim.object_pose("pen")
            T_cap = sim.object_pose("cap")
        return cap_on_pen(T_pen, T_cap, PENS[placement["pen"].variant], CAPS[placement["cap"].variant])

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (
            GroundingLabel("pen", ("pen", "marker", "highlighter")),
            GroundingLabel("cap", ("cap", "lid")),
        )

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return plugpen_demo_script(poses)

    @property
    def interference(self) -> InterferenceSpec:
        return InterferenceSpec(body="cap", carried=(), arm="right")


# --------------------------------------------------------------------------- the teacher

GRASP_TILT_RAD = np.deg2rad(45.0)  # approach tilted from vertical towards the table centre (35 deg: the
# right elbow stretches out before the push ends)
GRASP_Z_M = 0.029  # TCP height of both grasps: the tilted pads' lowest corners 3 mm above the table
PEN_GRASP_FROM_TIP_M = 0.065  # the left grasp: this far behind the pen's tip end (on the body)
PREGRASP_M = 0.13  # high enough that the open fingers hide no part of the object from the camera
LIFT_Z_M = 0.12
MEET_TIP_M = np.array([0.06, -0.025, 0.13])  # the pen's tip where the arms meet
MEET_GAP_M = 0.02  # between the tip and the cap's open end before the push
INSERT_DEPTH_M = 0.028  # tip past the cap's open end after the push
RETREAT_M = 0.07


def grasp_rotation(lean_xy: Array, tilt_rad: float = GRASP_TILT_RAD) -> Array:
    """Tool orientation (3, 3) of a grasp across a lying object from above.

    The approach (tool z) points down, tilted by ``tilt_rad`` towards the horizontal
    direction ``lean_xy`` (along the object's axis, towards the table centre), so the
    wrist stays on the arm's side; the fingers close (tool y) horizontally across the object,
    tool y chosen along +world x (both arms' home wrist branch).
    """
    d = np.array([lean_xy[0], lean_xy[1], 0.0])
    d /= np.linalg.norm(d)
    up = np.array([0.0, 0.0, 1.0])
    c, s = np.cos(tilt_rad), np.sin(tilt_rad)
    z = s * d - c * up
    x = c * d + s * up
    y = np.cross(z, x)
    if y[0] < 0:  # the same grasp turned half a turn about the approach
        x, y = -x, -y
    return np.column_stack([x, y, z])


def plugpen_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's plugpen: grasp both, lift, meet tip to opening, push the cap on, release."""
    T = make_transform
    T_pen, T_cap = poses["pen"], poses["cap"]
    pen_shape, cap_shape = PENS["demo"], CAPS["demo"]
    pen_axis, cap_axis = T_pen[:3, 0], T_cap[:3, 0]
    R_left = grasp_rotation(pen_axis[:2])  # leans towards the tip
    R_right = grasp_rotation(-cap_axis[:2])  # leans towards the open end
    tip = T_pen[:3, 3] + pen_shape.length_m / 2 * pen_axis  # (3,)
    grip_pen = tip - PEN_GRASP_FROM_TIP_M * pen_axis
    grip_cap = T_cap[:3, 3] + footprint_centre_x(cap_shape) * cap_axis
    grasp_l = np.array([*grip_pen[:2], GRASP_Z_M])
    grasp_r = np.array([*grip_cap[:2], GRASP_Z_M])
    up = np.array([0.0, 0.0, 1.0])

    # As grasped, both objects keep their place relative to the TCP: the meet translates each
    # grasp so that the tip and the open end lie on one horizontal line.
    open_end = T_cap[:3, 3] - cap_shape.length_m / 2 * cap_axis
    u = np.array([*pen_axis[:2], 0.0]) / np.linalg.norm(pen_axis[:2])  # tip direction, horizontal
    meet_l = grasp_l + (MEET_TIP_M - tip)
    meet_r = grasp_r + (MEET_TIP_M + MEET_GAP_M * u - open_end)
    pushed_r = meet_r - (MEET_GAP_M + INSERT_DEPTH_M) * u
    retreat_r = pushed_r - RETREAT_M * R_right[:, 2]
    return [
        Hold(0.5),
        MoveTo(
            {"left": T(grasp_l + PREGRASP_M * up, R_left), "right": T(grasp_r + PREGRASP_M * up, R_right)},
            2.2,
        ),
        Hold(0.4),
        MoveTo({"left": T(grasp_l, R_left), "right": T(grasp_r, R_right)}, 1.4),
        Hold(0.3),
        Grip({"left": True, "right": True}, 0.8),
        MoveTo(
            {
                "left": T(np.array([*grasp_l[:2], LIFT_Z_M]), R_left),
                "right": T(np.array([*grasp_r[:2], LIFT_Z_M]), R_right),
            },
            1.4,
        ),
        Hold(0.4),
        MoveTo({"left": T(meet_l, R_left), "right": T(meet_r, R_right)}, 2.6),
        Hold(0.5),
        MoveTo({"right": T(pushed_r, R_right)}, 2.0),
        Hold(0.4),
        Grip({"right": False}, 0.8),
        MoveTo({"right": T(retreat_r, R_right)}, 1.2),
        Hold(1.0),
    ]


TASK = PlugpenTask
