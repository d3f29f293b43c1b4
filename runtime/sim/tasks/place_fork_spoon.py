"""Place fork_spoon (platform P2): a fork and a spoon are placed side by side on a mat, parallel.

A fork (:data:`~vlbc.runtime.sim.props.spoons.FORKS`: a palm and four tines on a box handle)
lies flat at (0.18, -0.10), its handle pointing at the right arm (world -y); a spoon (handover's
:data:`~vlbc.runtime.sim.props.spoons.SPOONS`) at (0.15, 0.14), its handle pointing at the left
arm (world +y); the target, place_bottle_mug's green placemat
(:data:`~vlbc.runtime.sim.props.mats.MATS`), lies between them, nearer the robot, at
(-0.02, 0). Each arm (:mod:`vlbc.runtime.sim.tasks.place_pair`) grasps its tool by the handle
from above, as handover's right arm takes its spoon (the approach along the handle from its
end, pitched 45 deg down, the fingers closing across the handle, 3 cm from the footprint's
centre towards the handle's end); both lift theirs 8 cm at once; then the right arm lays the
fork on the mat, 5 cm before its centre (nearer the robot), and backs off, and the left arm
lays the spoon 5 cm beyond the centre: the two lie side by side across the table, 10 cm apart,
parallel, each handle still pointing at the arm that laid it (so the handles point opposite
ways). (The other way round, the spoon's straight carry passed over the fork already laid and
knocked a thick-handled fork onto its side: realistic OOD seed 103.) Before all this the right
arm rises 3 cm from its home, a motion adapted to the mat, so that the runtime first sees the
mat while both arms are at home (:func:`~vlbc.runtime.sim.tasks.place_pair.pair_demo_script`).

Why so (found on P2's inverse kinematics, planned from the arms' homes): a handle grasp that
reaches along the handle towards the table's centre line keeps every joint at least 0.2 rad
inside its limits over the trials' placements; reaching along a handle that points at the
robot (a place setting's way) took the wrist (joints 5 and 6) to its limits in 71 of 80
planned reaches (seeds 100-119, ID and OOD, both arms), and turning a tool half round in the
hand is out of the wrist's range here. The fork starts nearer the centre line than the spoon: at y = -0.18
the right arm's upper link hid it from the head's right camera, and stereo measured it 7.8 cm
tall (it is 2 cm), which sent the grasp 5.6 cm above it (realistic seed 103). The arms take
turns to lay their tools (the spoon's carry waits until the right arm has withdrawn: open, the
fingers reach 5.5 cm either side of a handle). The spec estimates each tool's yaw by Alg. 1 (a
lying tool's footprint is long; the narrow handle end is the front; the fork's head is 3.4 cm
wide, so that its tines do not make it read narrower than the handle): the grasps turn with
the tools, so both end with the demonstrated direction wherever they pointed, and so parallel.

Trials jitter every object (the mat too) +-8 cm and +-30 deg, no tool starting within 3 cm of
the mat; OOD trials draw a novel fork (longer / shorter handle, wider head, thicker handle), a
novel spoon (handover's: longer / shorter handle, a shovel, thicker handle) and a novel mat
(larger, square, thicker).

Success (:func:`~vlbc.runtime.sim.tasks.place_pair.judge_pair`), what a person would accept as
"placed side by side on the mat, parallel": both lie flat on the mat (the centre of each
footprint over the mat, the bottom at most 1 cm above the mat's top, the up axis within 10 deg
of vertical, at rest, released); their footprint centres 6-14 cm apart (the demo's 10 cm +-4)
and side by side (the line between them within 45 deg of the demo's, the fork the nearer to
the robot); their axes parallel within :data:`MAX_PARALLEL_DEG` = 15 deg (the handles pointing
opposite ways), each handle within :data:`MAX_YAW_ERROR_DEG` = 30 deg of the demonstrated
direction.

Interference (``--interference K``) moves the fork during the right arm's approach to it, the
spoon during the left arm's, and the mat as the right arm comes nearer to it (with the fork).

Simplifications: those of the family (each tool released 1 cm above the mat; a soft mat); the
fork's tines are 4 boxes, the handles are straight boxes; the handles point opposite ways (see
above).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from vlbc.compiler.geometry import Array, make_transform
from vlbc.runtime.sim.props import spoons
from vlbc.runtime.sim.props.spoons import FORKS, SpoonShape, footprint_centre_x
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks import handover, place_bottle_mug
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Placement
from vlbc.runtime.sim.tasks.declaration import Prop
from vlbc.runtime.sim.tasks.place_pair import GraspOf, PairSetup, Role, pair_task, yaw_error_deg

FORK_YAW_RAD = float(
    -np.pi / 2
)  # the fork's handle points at the right arm (world -y), at the start and placed
SPOON_YAW_RAD = float(np.pi / 2)  # the spoon's at the left arm (world +y)
GOAL_OFFSET_M = 0.05  # each footprint's centre this far from the mat's centre, along the table (x)
GRASP_ALONG_M = 0.03  # the grasp this far from the footprint's centre towards the handle's end
GRASP_Z_M = handover.GRASP_Z_M
GRASP_TILT_RAD = float(handover.GRASP_TILT_RAD)
MAX_TILT_DEG = 10.0
MAX_PARALLEL_DEG = 15.0
MAX_YAW_ERROR_DEG = 30.0

FORK = Prop(
    "fork",
    spoons.fork,
    FORKS,
    ("fork",),
    ObjectPlacement((0.18, -0.10), FORK_YAW_RAD),
    approached_by="right",
)
SPOON = replace(handover.SPOON, demo=ObjectPlacement((0.15, 0.14), SPOON_YAW_RAD), approached_by="left")
MAT = replace(place_bottle_mug.MAT, demo=ObjectPlacement((-0.02, 0.0), 0.0))


def footprint_centre(T_world_tool: Array, shape: SpoonShape) -> Array:
    """The centre (3,) of a lying tool's footprint, on the table plane under its body frame."""
    centre: Array = (T_world_tool @ np.array([footprint_centre_x(shape), 0.0, 0.0, 1.0]))[:3]
    return centre


def tool_footprint(T_world_tool: Array, shape: Any) -> tuple[Array, Array, float]:
    """A lying tool's footprint: its axis from the head's tip to the handle's end, half its width."""
    tip = (T_world_tool @ np.array([-shape.head_length_m, 0.0, 0.0, 1.0]))[:2]
    end = (T_world_tool @ np.array([shape.handle_length_m, 0.0, 0.0, 1.0]))[:2]
    return tip, end, 0.5 * max(shape.head_width_m, shape.handle_width_m)


def handle_grasp(fingers_sign: float) -> GraspOf:
    """From above, across the handle, reaching along it from its end (handover's grasp).

    ``fingers_sign`` turns the hand about the approach: +1 keeps handover's tool y (towards
    world +y when the approach points forward), -1 turns it half round: the sense in which
    each arm's wrist reaches the grasp from its home without a flip (-1 right, +1 left, found
    on P2's inverse kinematics).
    """

    def grasp(T_world_tool: Array, shape: SpoonShape) -> Array:
        axis = steps.horizontal_axis(T_world_tool)  # head -> handle end
        point = footprint_centre(T_world_tool, shape)[:2] + GRASP_ALONG_M * axis
        R = steps.leaning_grasp_rotation(-axis, GRASP_TILT_RAD) @ np.diag([fingers_sign, fingers_sign, 1.0])
        return make_transform(np.array([*point, GRASP_Z_M]), R)

    return grasp


def parallel_checks(
    T_right: Array, T_left: Array, placement: Placement
) -> tuple[dict[str, bool], dict[str, float]]:
    """The handles parallel within :data:`MAX_PARALLEL_DEG`, each within :data:`MAX_YAW_ERROR_DEG`
    of the demonstrated direction."""
    fork_error = yaw_error_deg(T_right, FORK_YAW_RAD)
    spoon_error = yaw_error_deg(T_left, SPOON_YAW_RAD)
    spoon_yaw = float(np.arctan2(T_left[1, 0], T_left[0, 0]))
    between = 180.0 - yaw_error_deg(T_right, spoon_yaw)  # the handles point opposite ways
    limit = MAX_YAW_ERROR_DEG
    checks = {
        f"handles {between:.0f} deg from parallel (max {MAX_PARALLEL_DEG:.0f})": between <= MAX_PARALLEL_DEG,
        f"fork {fork_error:.0f} deg off the demonstrated direction (max {limit:.0f})": fork_error <= limit,
        f"spoon {spoon_error:.0f} deg off the demonstrated direction (max {limit:.0f})": spoon_error <= limit,
    }
    return checks, {
        "parallel_deg": between,
        "fork_yaw_error_deg": fork_error,
        "spoon_yaw_error_deg": spoon_error,
    }


SETUP = PairSetup(
    "place_fork_spoon",
    right=Role(
        FORK,
        "right",
        handle_grasp(1.0),
        footprint_centre,
        tool_footprint,
        (-GOAL_OFFSET_M, 0.0),
        FORK_YAW_RAD,
        MAX_TILT_DEG,
    ),
    left=Role(
        SPOON,
        "left",
        handle_grasp(1.0),
        footprint_centre,
        tool_footprint,
        (GOAL_OFFSET_M, 0.0),
        SPOON_YAW_RAD,
        MAX_TILT_DEG,
    ),
    mat=MAT,
    spacing_m=(0.06, 0.14),
    yaw_checks=parallel_checks,
    sequential=True,
    ready_up_m=0.03,
)
PlaceForkSpoonTask = pair_task(SETUP, "A fork and a spoon placed side by side and parallel on a mat.")
TASK = PlaceForkSpoonTask
