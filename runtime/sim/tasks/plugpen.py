"""Plugpen: the right arm puts a cap onto a pen that the left arm holds up.

Both objects lie on the table at first. The pen lies near the left arm, its narrow tip
pointing towards the right arm (world -y); the cap lies near the right arm, its narrow
closed end (the crown) pointing the same way, so its open end faces the pen. The left arm
grasps the pen behind its tip section, the right arm grasps the cap's sleeve, both from
above with the approach tilted 45° towards the table centre (the grasps turn with each
object's yaw, Alg. 1). Both lift, meet above the table centre with the pen tip and the
cap's opening facing each other on one horizontal line, the right arm pushes the cap
onto the tip along that line, lets go and withdraws.

The cap's bore is :data:`BORE_CLEARANCE_M` (4.2 mm) wider than the pen's tip, which
absorbs the few millimetres of perception and grasp error.

Success (judged from simulator state after the episode and a settling time), in the cap's
frame (origin mid-length on its axis, +x from the open end towards the crown):

* the cap's axis (+x) and the pen's tip direction (+x) are within :data:`MAX_AXIS_ANGLE_DEG`
  (15°) of each other;
* the pen's tip point (the end of its centre line) lies in the bore's cross-section
  (|y| and |z| within the bore's half width) and at least :data:`MIN_DEPTH_M` (1 cm) past
  the cap's open end.

Whether the pen is still held does not matter. OOD episodes draw a novel pen (long, short,
flat highlighter, fine tip, long tip, square marker) and a novel cap (long, short, wide, wide
bore, thick walls) from :data:`~vlbc.runtime.sim.props.pens.CAPPED_PENS` and
:data:`~vlbc.runtime.sim.props.pens.CAPS`. Every tip enters every bore with 1.5-5 mm clearance
on each side, but the centre lines differ: the marker's tip lies 3 mm higher than the demo
pen's, the wide-bore cap's bore 1.7 mm and the thick cap's 3 mm higher than the demo cap's.
The cap's grasp follows its centroid anchor, whose height is the middle of the cap's height,
so a cap whose centre line is higher is grasped that much higher; the pen's contact-point
anchor lies on the table, and Eq. 7 lifts its goals by half the observed height change
(:func:`~vlbc.runtime.motion.adaptation.state_change`), so the marker too is grasped as high
above its centre line as the demo pen was, and the replayed meet puts tip and bore on one line.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform
from vlbc.runtime.sim.props.pens import (
    CAPPED_PENS,
    CAPS,
    CapShape,
    PenShape,
    cap,
    cap_footprint_centre_x,
    sliding_pen,
)
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import UP, DemoStep

PENS = CAPPED_PENS
PEN = Prop(
    "pen",
    sliding_pen,
    PENS,
    ("pen", "marker", "highlighter"),
    ObjectPlacement((0.06, 0.15), -np.pi / 2),
    approached_by="left",
)
CAP = Prop(
    "cap", cap, CAPS, ("cap", "lid"), ObjectPlacement((0.06, -0.15), -np.pi / 2), approached_by="right"
)
MAX_AXIS_ANGLE_DEG = 15.0
MIN_DEPTH_M = 0.01
BORE_CLEARANCE_M = 2 * (CAPS.demo.bore_half_m - PENS.demo.tip_half_m)


def expected_depth_m(cap_shape: CapShape) -> float:
    """The insertion depth the demo's push reaches with this cap grasped where the demo's was.

    The cap is grasped at a fixed offset from its footprint centroid, so its open end lies
    ``centroid - open end`` ahead of the grasp; a cap whose open end lies further ahead
    goes deeper onto the tip.
    """
    ahead_demo = cap_footprint_centre_x(CAPS.demo) + CAPS.demo.length_m / 2
    ahead = cap_footprint_centre_x(cap_shape) + cap_shape.length_m / 2
    return INSERT_DEPTH_M + (ahead - ahead_demo)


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


def judge(poses: Mapping[str, Array], placement: Placement) -> Outcome:
    """:func:`cap_on_pen` on the true poses of the pen and the cap."""
    return cap_on_pen(poses["pen"], poses["cap"], PEN.shape(placement), CAP.shape(placement))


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


def plugpen_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's plugpen: grasp both, lift, meet tip to opening, push the cap on, release."""
    T = make_transform
    T_pen, T_cap = poses["pen"], poses["cap"]
    pen_axis, cap_axis = T_pen[:3, 0], T_cap[:3, 0]
    R_left = steps.leaning_grasp_rotation(pen_axis[:2], GRASP_TILT_RAD)  # leans towards the tip
    R_right = steps.leaning_grasp_rotation(-cap_axis[:2], GRASP_TILT_RAD)  # leans towards the open end
    tip = T_pen[:3, 3] + PENS.demo.length_m / 2 * pen_axis  # (3,)
    grip_pen = tip - PEN_GRASP_FROM_TIP_M * pen_axis
    grip_cap = T_cap[:3, 3] + cap_footprint_centre_x(CAPS.demo) * cap_axis
    grasp = {"left": np.array([*grip_pen[:2], GRASP_Z_M]), "right": np.array([*grip_cap[:2], GRASP_Z_M])}
    R = {"left": R_left, "right": R_right}

    # As grasped, both objects keep their place relative to the TCP: the meet translates each
    # grasp so that the tip and the open end lie on one horizontal line.
    open_end = T_cap[:3, 3] - CAPS.demo.length_m / 2 * cap_axis
    u = np.array([*pen_axis[:2], 0.0]) / np.linalg.norm(pen_axis[:2])  # tip direction, horizontal
    meet_r = grasp["right"] + (MEET_TIP_M + MEET_GAP_M * u - open_end)
    pushed_r = meet_r - (MEET_GAP_M + INSERT_DEPTH_M) * u

    def both(pos: Mapping[str, Array]) -> dict[str, Array]:
        return {arm: T(pos[arm], R[arm]) for arm in ("left", "right")}

    return [
        *steps.approach_and_grasp(both({a: p + PREGRASP_M * UP for a, p in grasp.items()}), both(grasp)),
        *steps.move_and_hold(both({a: np.array([*p[:2], LIFT_Z_M]) for a, p in grasp.items()}), 1.4),
        *steps.move_and_hold(both({"left": grasp["left"] + (MEET_TIP_M - tip), "right": meet_r}), 2.6, 0.5),
        *steps.move_and_hold({"right": T(pushed_r, R_right)}, 2.0),
        *steps.release_and_retreat({"right": steps.backed_off(pushed_r, R_right, RETREAT_M)}),
    ]


class PlugpenTask(DeclaredTask):
    """Pen + cap; placements jittered ±8 cm, ±30°."""

    declaration = TaskDeclaration(
        "plugpen", (PEN, CAP), judge, plugpen_demo_script, time_limit_s=45.0, settle_s=1.5
    )


TASK = PlugpenTask
