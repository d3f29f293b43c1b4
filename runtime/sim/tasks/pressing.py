"""Pressing: the right arm presses a pump bottle's head while the left arm holds a cup under its nozzle.

The pump bottle (:mod:`vlbc.runtime.sim.props.pumps`) is articulated: a heavy free body with
a child head on a spring-loaded slide joint ``pump/head``. The demo: the left arm
side-grasps the cup, lifts it slightly and carries it under the nozzle outlet; the right
arm comes from above, grips the head's cap with its pads and, once the cup is in place,
pushes the head down and keeps it down (the teacher presses 25 mm, to the head's stop, as a
person pushes a pump all the way down). OOD episodes draw a novel pump
bottle (slim, wide, square, and x0.75 / x1.25 height, whose head and nozzle lie 4 cm lower /
higher) and a novel cup (tall, short, wide). Eq. 7 scales the goals within the bottle's
height with it, the press stroke included: on the x0.75 bottle the commanded stroke is
0.75 x 25 mm (the head still goes down 14 mm of the 12 mm needed on seed 104).

Success, judged from sim state at episode end (privileged, :meth:`PressingTask.evaluate`):

- the head is pressed at least :data:`PRESS_THRESHOLD_M` (12 mm of its 25 mm travel)
  below its rest position, measured in the bottle's frame;
- the cup's opening lies under the nozzle outlet: the outlet's xy is within the cup's
  inner radius less :data:`OPENING_MARGIN_M` (5 mm) of the rim centre, the outlet is
  above the cup's floor, and the cup stands upright (tilt below :data:`MAX_CUP_TILT_DEG`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, rot_x, rot_z, tilt_rad
from vlbc.runtime.sim.props import pumps
from vlbc.runtime.sim.props.containers import GLASS_LOOK, GLASSES, ContainerShape, glass
from vlbc.runtime.sim.props.pumps import PUMPS, PumpShape
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Hold, MoveTo, side_grasp_rotation

CUPS = GLASSES
PUMP = Prop(
    "pump",
    pumps.pump_bottle,
    PUMPS,
    ("pump", "dispenser", "soap"),
    ObjectPlacement((0.06, -0.12), 0.0),
    approached_by="right",
)
CUP = Prop("cup", glass, CUPS, ("cup", "glass"), ObjectPlacement((0.06, 0.18), 0.0), approached_by="left")
PRESS_THRESHOLD_M = 0.012
OPENING_MARGIN_M = 0.005
MAX_CUP_TILT_DEG = 25.0
CUP_WALL_M = GLASS_LOOK.wall_m


def pressed_into_cup(
    T_pump: Array, T_head: Array, T_cup: Array, pump_shape: PumpShape, cup_shape: ContainerShape
) -> Outcome:
    """The success predicate from the true poses (4, 4) of the bottle, its head and the cup."""
    travel = float(pumps.head_rest_z_m(pump_shape) - (invert_transform(T_pump) @ T_head)[2, 3])
    outlet = (T_head @ np.array([*pumps.outlet_local_m(pump_shape), 1.0]))[:3]
    rim = (T_cup @ np.array([0.0, 0.0, cup_shape.height_m, 1.0]))[:3]
    offset = float(np.linalg.norm(outlet[:2] - rim[:2]))
    allowed = cup_shape.radius_m - CUP_WALL_M - OPENING_MARGIN_M
    tilt = float(np.degrees(tilt_rad(T_cup)))
    above_floor = bool(outlet[2] > T_cup[2, 3] + CUP_WALL_M)
    pressed = travel >= PRESS_THRESHOLD_M
    under = offset <= allowed and above_floor and tilt <= MAX_CUP_TILT_DEG
    reason = (
        f"head pressed {travel * 1000:.1f} mm (need {PRESS_THRESHOLD_M * 1000:.0f}); outlet "
        f"{offset * 1000:.1f} mm from the cup's centre (allowed {allowed * 1000:.0f}), "
        f"{'above' if above_floor else 'below'} its floor, cup tilted {tilt:.0f} deg"
    )
    metrics = {"head_travel_m": travel, "outlet_offset_m": offset, "cup_tilt_deg": tilt}
    return Outcome(pressed and under, reason, metrics)


def judge(poses: Mapping[str, Array], placement: Placement) -> Outcome:
    """:func:`pressed_into_cup` on the true poses of the bottle, its head and the cup."""
    return pressed_into_cup(
        poses["pump"], poses["pump/head"], poses["cup"], PUMP.shape(placement), CUP.shape(placement)
    )


TOP_DOWN = np.column_stack([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
"""Tool pointing down (z = -z_world), fingers closing along world x, so they straddle the nozzle."""

CAP_APPROACH_TILT_RAD = np.deg2rad(50.0)
"""The right arm's cap grasp leans its approach from straight down towards the nozzle (+y): a
vertical tool over the bottle is only reachable from home through an elbow singularity."""
R_CAP = rot_x(CAP_APPROACH_TILT_RAD) @ TOP_DOWN

CUP_BACKOFF_M = 0.10
CUP_LIFT_M = 0.025
CUP_GRASP_FRACTION = 0.69  # of the cup height: a side grasp lower than ~4 cm puts the wrist on the table
CUP_HOLD_Z_M = 0.085  # TCP height under the nozzle: rim ~2 cm below the pressed nozzle
CAP_BACKOFF_M = 0.07  # pre-grasp distance back along the approach before closing around the cap
PRESS_DEPTH_M = 0.025  # to the 25 mm stop: the teacher presses the head all the way down


def pressing_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's pressing: grasp the cup and the cap, bring the cup under the nozzle, press."""
    T_pump, cup_xy = poses["pump"], poses["cup"][:2, 3]
    yaw = float(np.arctan2(T_pump[1, 0], T_pump[0, 0]))
    outlet_xy = (T_pump @ np.array([0.0, pumps.NOZZLE_REACH_M, 0.0, 1.0]))[:2]
    R_right = rot_z(yaw) @ R_CAP
    R_left = side_grasp_rotation(np.array([0.0, -1.0, 0.0]))
    cap_mid = (pumps.CAP_BOTTOM_M + pumps.CAP_HEIGHT_M / 2) * PUMPS.demo.height_scale
    grasp_r = np.array([*T_pump[:2, 3], cap_mid])
    grasp_l = np.array([*cup_xy, CUP_GRASP_FRACTION * CUPS.demo.height_m])
    T = make_transform
    return [
        *steps.approach_and_grasp(
            {
                "left": T(grasp_l + np.array([0.0, CUP_BACKOFF_M, 0.0]), R_left),
                "right": steps.backed_off(grasp_r, R_right, CAP_BACKOFF_M),
            },
            {"left": T(grasp_l, R_left), "right": T(grasp_r, R_right)},
        ),
        *steps.move_and_hold({"left": T(grasp_l + np.array([0.0, 0.0, CUP_LIFT_M]), R_left)}, 1.0),
        *steps.move_and_hold(
            {"left": T(np.array([*outlet_xy, CUP_HOLD_Z_M]), rot_z(yaw) @ R_left)}, 2.4, 0.5
        ),
        MoveTo({"right": T(grasp_r - np.array([0.0, 0.0, PRESS_DEPTH_M]), R_right)}, 1.2),
        Hold(1.5),
    ]


class PressingTask(DeclaredTask):
    """Pump bottle + cup; placements jittered ±8 cm, ±30°."""

    declaration = TaskDeclaration(
        "pressing",
        (PUMP, CUP),
        judge,
        pressing_demo_script,
        time_limit_s=40.0,
        settle_s=1.5,
        judged=("pump", "pump/head", "cup"),
    )


TASK = PressingTask
