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

Whether the pen is still held or released does not matter. OOD episodes draw a novel pen
(long, short, thick marker) and a novel cup (short, tall, wide) from
:data:`~vlbc.runtime.sim.props.pens.PENS` and :data:`~vlbc.runtime.sim.props.containers.CUPS`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, tilt_rad
from vlbc.runtime.sim.props.containers import CUP_LOOK, CUPS, ContainerShape, cup
from vlbc.runtime.sim.props.pens import PENS, PenShape, pen
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, side_grasp_rotation

PEN = Prop(
    "pen", pen, PENS, ("pen", "marker"), ObjectPlacement((0.06, -0.15), -np.pi / 2), approached_by="right"
)
CUP = Prop("cup", cup, CUPS, ("cup", "mug"), ObjectPlacement((0.06, 0.17), 0.0), approached_by="left")
MAX_CUP_TILT_RAD = np.deg2rad(35.0)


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
    inner_r = CUP_LOOK.inner_radius_m(cup_shape)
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
    metrics = {"tip_radial_m": radial, "tip_height_m": float(local[2]), "cup_tilt_rad": tilt}
    return Outcome(ok, ("pen in the cup: " if ok else "") + reason, metrics)


def judge(poses: Mapping[str, Array], placement: Placement) -> Outcome:
    """:func:`pen_in_cup` on the true poses of the pen and the cup."""
    return pen_in_cup(poses["pen"], poses["cup"], PEN.shape(placement), CUP.shape(placement))


def pen_vertical_rotation(tilt_rad: float) -> Array:
    """Tool orientation (3, 3) that stands a pen grasped by a :func:`leaning_grasp_rotation` tip-down.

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
    R_pen = steps.leaning_grasp_rotation(-T_pen[:2, 0], PEN_GRASP_TILT_RAD)  # leans towards the back end
    R_cup = side_grasp_rotation(np.array([0.0, -1.0, 0.0]))
    R_vertical = pen_vertical_rotation(PEN_GRASP_TILT_RAD)
    grasp_r = T(np.array([*T_pen[:2, 3], GRASP_Z_PEN_M]), R_pen)
    grasp_l = np.array([*T_cup[:2, 3], T_cup[2, 3] + GRASP_Z_CUP_M])

    # The pen in the hand (as grasped): its tip in the TCP frame; after the turn the tip hangs below.
    tip_in_tcp = (invert_transform(grasp_r) @ T_pen @ np.array([PENS.demo.length_m / 2, 0.0, 0.0, 1.0]))[:3]
    rim_z = CUP_MEET_M[2] - GRASP_Z_CUP_M + CUPS.demo.height_m

    def tcp_for_tip(tip_z: float) -> Array:
        return T(np.array([*CUP_MEET_M[:2], tip_z]) - R_vertical @ tip_in_tcp, R_vertical)

    inside = tcp_for_tip(rim_z - INTO_CUP_M)
    return [
        *steps.approach_and_grasp(
            {
                "right": T(grasp_r[:3, 3] + PEN_PREGRASP_M * steps.UP, R_pen),
                "left": T(grasp_l + np.array([0.0, CUP_BACKOFF_M, 0.0]), R_cup),
            },
            {"right": grasp_r, "left": T(grasp_l, R_cup)},
        ),
        *steps.move_and_hold(
            {
                "right": T(np.array([*grasp_r[:2, 3], LIFT_Z_M]), R_pen),
                "left": T(np.array([*grasp_l[:2], LIFT_Z_M]), R_cup),
            },
            1.4,
        ),
        *steps.move_and_hold({"right": tcp_for_tip(rim_z + ABOVE_RIM_M), "left": T(CUP_MEET_M, R_cup)}, 2.6),
        *steps.move_and_hold({"right": inside}, 1.6),
        *steps.release_and_retreat({"right": T(inside[:3, 3] + RETREAT_M * steps.UP, R_vertical)}),
    ]


class InsertingTask(DeclaredTask):
    """Pen + cup; placements jittered ±8 cm, ±30°."""

    declaration = TaskDeclaration(
        "inserting", (PEN, CUP), judge, inserting_demo_script, time_limit_s=40.0, settle_s=1.5
    )


TASK = InsertingTask
