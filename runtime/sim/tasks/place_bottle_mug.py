"""Place bottle_mug (platform P2): a bottle and a mug are placed side by side on a mat, both
upright.

A round open bottle (:func:`~vlbc.runtime.sim.props.containers.bottle`) stands upright at
(0.13, -0.16), on the right arm's side, a mug with a handle
(:func:`~vlbc.runtime.sim.props.containers.mug`) at (0.13, 0.16), on the left arm's side, its
handle pointing 80 deg to the right of forward (towards the table's centre line); the target,
a green placemat (:data:`~vlbc.runtime.sim.props.mats.MATS`, a 24 cm disc), lies between them
and nearer the robot, at the table's centre. Both arms act at once
(:mod:`vlbc.runtime.sim.tasks.place_pair`): the right arm grasps the bottle from the side at
half its height (the approach horizontal, 80 deg inwards of forward, as in
:mod:`~vlbc.runtime.sim.tasks.flatting`), the left arm grasps the mug from the side at half
its height, approaching along the handle's direction and 25 deg downwards (the handle on the
far side of the mug, out of the fingers' way; the downward lean keeps the left wrist off the
table on mats nearer the robot); both lift theirs 8 cm, carry them to the mat and set them
down, the bottle 7 cm right of the mat's centre and the mug 7 cm left of it, the mug's handle
pointing as demonstrated (80 deg right of forward: towards the bottle, as a person who puts a
mug down beside a bottle with the right hand leaves it), and back off. The spec estimates the
mug's yaw by Alg. 1 (its handle is the narrow end of its footprint): the grasp turns with the
mug, so the handle ends where the demo's ended wherever it pointed; the bottle is round (no
orientation).

Trials jitter every object (the mat too) +-8 cm and +-30 deg, no object starting within 3 cm
of the mat; OOD trials draw a novel bottle (taller +27 %, shorter -27 %, wider +27 % radius),
a novel mug (taller +26 %, shorter -26 %, narrower -25 % radius) and a novel mat (larger +25
%, square, 3x as thick).

Success (:func:`~vlbc.runtime.sim.tasks.place_pair.judge_pair`), what a person would accept as
"placed side by side on the mat, oriented": both stand on the mat (the middle of each base
over the mat, the base at most 1 cm above the mat's top, the axis within 12 deg of vertical,
at rest, released); their axes 7-21 cm apart (the demo's 14 cm +-7: next to each other; a
bottle and a mug cannot stand closer than 7.5 cm), the bottle on the mug's right (within 45
deg of the demo's line); the mug's handle within :data:`MAX_HANDLE_ERROR_DEG` = 30 deg of the
demonstrated direction.

Interference (``--interference K``) moves the bottle during the right arm's approach to it, the
mug during the left arm's, and the mat as the right arm comes nearer to it (with the bottle).

Simplifications: those of the family (each object released 1 cm above the mat; a soft mat).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vlbc.compiler.geometry import Array, make_transform
from vlbc.runtime.sim.props import containers, mats
from vlbc.runtime.sim.props.containers import ContainerShape
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.tasks import flatting
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Placement
from vlbc.runtime.sim.tasks.declaration import Prop
from vlbc.runtime.sim.tasks.place_pair import FootprintOf, PairSetup, Role, pair_task, yaw_error_deg

INWARD_YAW_RAD = float(np.deg2rad(80.0))  # the right arm's approach, inwards of forward (flatting's)
MUG_YAW_RAD = -INWARD_YAW_RAD  # the mug's handle: 80 deg to the right of forward
GOAL_OFFSET_M = 0.07  # each object's axis this far from the mat's centre, across the table
MUG_PITCH_RAD = float(np.deg2rad(25.0))  # the mug's approach leans down (horizontal, the left wrist met
# the table on mats nearer the robot: the arm stalled 5 cm short of the set-down, oracle seed 102)
MAX_HANDLE_ERROR_DEG = 30.0
MAX_TILT_DEG = 12.0
HANDLE_REACH_M = 0.030  # the handle sticks out this far from the mug's wall (containers.container)

BOTTLES = flatting.BOTTLES
MUGS: Variants[ContainerShape] = Variants(
    containers.MUGS.demo,
    tall=containers.MUGS.novel["tall"],
    short=containers.MUGS.novel["short"],
    narrow=Novel(
        ContainerShape(0.0315, containers.MUGS.demo.height_m, handle=True), "radius_m", "-25 % radius"
    ),
)
"""Mugs with a handle (the handle's direction is judged)."""

BOTTLE = Prop(
    "bottle",
    containers.bottle,
    BOTTLES,
    ("bottle",),
    ObjectPlacement((0.13, -0.16), 0.0),
    approached_by="right",
)
MUG = Prop(
    "mug",
    containers.mug,
    MUGS,
    ("mug", "cup"),
    ObjectPlacement((0.13, 0.16), MUG_YAW_RAD),
    approached_by="left",
)
MAT = Prop(
    "mat", mats.mat, mats.MATS, ("mat", "placemat"), ObjectPlacement((0.0, 0.0), 0.0), approached_by="right"
)


def side_grasp(
    T_world_object: Array, height_m: float, approach_yaw_rad: float, pitch_rad: float, tool_x_up: bool
) -> Array:
    """A side grasp (4, 4) on an upright object's axis at half its height, the fingers closing horizontally.

    Tool z points along ``approach_yaw_rad``, ``pitch_rad`` below the horizontal; tool y (the
    fingers' closing) is horizontal across the approach; tool x points upwards (``tool_x_up``)
    or downwards.
    """
    c, s = np.cos(pitch_rad), np.sin(pitch_rad)
    z = np.array([c * np.cos(approach_yaw_rad), c * np.sin(approach_yaw_rad), -s])
    y = np.array([np.sin(approach_yaw_rad), -np.cos(approach_yaw_rad), 0.0])  # horizontal, across
    x = np.cross(y, z)
    if (x[2] > 0) != tool_x_up:
        x, y = -x, -y
    centre = T_world_object[:3, 3] + np.array([0.0, 0.0, 0.5 * height_m])
    return make_transform(centre, np.column_stack([x, y, z]))


def bottle_grasp(T_world_bottle: Array, shape: ContainerShape) -> Array:
    """From the side, 80 deg inwards of forward (a round bottle: the world's direction)."""
    return side_grasp(T_world_bottle, shape.height_m, INWARD_YAW_RAD, 0.0, tool_x_up=True)


def mug_grasp(T_world_mug: Array, shape: ContainerShape) -> Array:
    """From the side, along the handle's direction (the handle beyond the mug), 25 deg downwards."""
    yaw = float(np.arctan2(T_world_mug[1, 0], T_world_mug[0, 0]))
    return side_grasp(T_world_mug, shape.height_m, yaw, MUG_PITCH_RAD, tool_x_up=False)


def base_point(T_world_object: Array, shape: Any) -> Array:
    """The middle of an upright container's base (its body origin)."""
    point: Array = T_world_object[:3, 3].copy()
    return point


def round_footprint(reach_m: float) -> FootprintOf:
    """An upright container's footprint: a disc about its axis, ``reach_m`` wider than its radius."""

    def footprint(T_world_object: Array, shape: Any) -> tuple[Array, Array, float]:
        centre = T_world_object[:2, 3].copy()
        return centre, centre, float(shape.radius_m) + reach_m

    return footprint


def handle_checks(
    T_right: Array, T_left: Array, placement: Placement
) -> tuple[dict[str, bool], dict[str, float]]:
    """The mug's handle within :data:`MAX_HANDLE_ERROR_DEG` of the demonstrated direction."""
    error = yaw_error_deg(T_left, MUG_YAW_RAD)
    return (
        {
            f"handle {error:.0f} deg off the demonstrated direction (max {MAX_HANDLE_ERROR_DEG:.0f})": error
            <= MAX_HANDLE_ERROR_DEG
        },
        {"handle_error_deg": error},
    )


SETUP = PairSetup(
    "place_bottle_mug",
    right=Role(
        BOTTLE,
        "right",
        bottle_grasp,
        base_point,
        round_footprint(0.0),
        (0.0, -GOAL_OFFSET_M),
        0.0,
        MAX_TILT_DEG,
    ),
    left=Role(
        MUG,
        "left",
        mug_grasp,
        base_point,
        round_footprint(HANDLE_REACH_M),
        (0.0, GOAL_OFFSET_M),
        MUG_YAW_RAD,
        MAX_TILT_DEG,
    ),
    mat=MAT,
    spacing_m=(0.07, 0.21),
    yaw_checks=handle_checks,
)
PlaceBottleMugTask = pair_task(
    SETUP, "A bottle and a mug placed side by side on a mat, the mug's handle as demonstrated."
)
TASK = PlaceBottleMugTask
