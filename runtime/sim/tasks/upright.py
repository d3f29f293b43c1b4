"""Upright (platform P2): a mug lying on its side is set upright, its opening up.

The mug (:func:`~vlbc.runtime.sim.props.containers.mug`) lies with its axis horizontal, the
opening pointing along the placement's yaw (in the demo 75 deg inwards of forward, towards the
table's centre line) and its handle up, at (-0.10, 0.26), on the left arm's side. The left arm
sets it upright (:mod:`vlbc.runtime.sim.tasks.set_upright`): it grasps the handle from above
(leaning 30 deg towards the opening), the fingers closing across it, lifts the mug, turns it
90 deg about the finger axis (the opening up, the handle outwards), sets it down and lets go.
The
spec estimates its orientation by Alg. 1 (the lying mug's footprint is longer than wide: the
demo mug is a tall one, 12 cm; its ends look alike from above, so the front stays undecided and
the yaw is known modulo 180 deg, which trials' +-30 deg never reach).

Trials jitter it +-8 cm and +-30 deg, then mirror half of them across y = 0 to the right arm's
side (the spec's ``arm: either``: the right arm does those with the demo mirrored); OOD trials
draw a shorter (-25 %), a taller (+25 %) or a wider (+25 % radius) mug. On the right side the
head camera's stereo depth (its right camera 12 cm to the right of the reference one) misplaces
the lying mug at the start, its centroid 4-9 cm inwards and 13-27 cm above the table (seeds
100-104), so the right arm's adapted approach goals are out of its reach: realistic seeds
100-104, ID and OOD, succeeded 0 of 5 on the right side (4 mirrored, 1 passed to the left arm)
and 5 of 5 on the left. With the oracle's depth the mirrored right arm does as the left arm
does on the mirrored-back placements (seed 101 OOD succeeds on both sides; 100 and 104 ID, as
far out as y = 0.28-0.29 m, fail on both).

Success: :func:`~vlbc.runtime.sim.tasks.set_upright.stands_upright` (axis within 12 deg of up,
on its base on the table, at rest, released). Simplifications: those of the family; the mug
is held by its handle alone (a 2.2 cm x 1.4 cm box), which the finger friction holds against
the turned mug's weight.
"""

from __future__ import annotations

import numpy as np

from vlbc.compiler.geometry import Array
from vlbc.runtime.sim.props import containers, rest_states
from vlbc.runtime.sim.props.containers import ContainerShape
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.declaration import Prop
from vlbc.runtime.sim.tasks.set_upright import (
    HIGH_PREGRASP_M,
    LEAN_RAD,
    LYING_YAW_RAD,
    UprightSetup,
    lying_top_down_grasp,
    upright_task,
)

HANDLE_GRASP_OUT_M = 0.022  # the TCP this far out from the body's wall along the handle (its tip at 0.030)
HANDLE_HEIGHT_FRACTION = 0.55  # the handle's centre along the axis (containers.container)

MUGS: Variants[ContainerShape] = Variants(
    ContainerShape(0.042, 0.12, handle=True),
    short=Novel(ContainerShape(0.042, 0.09, handle=True), "height_m", "-25 % height"),
    tall=Novel(ContainerShape(0.042, 0.15, handle=True), "height_m", "+25 % height"),
    wide=Novel(ContainerShape(0.0525, 0.12, handle=True), "radius_m", "+25 % radius"),
)
"""Mugs with a handle: a tall demo mug (so that the lying footprint has a clear long axis)."""

MUG = Prop(
    "mug",
    rest_states.posed_builder(containers.mug, "lying"),
    MUGS,
    ("mug", "cup"),
    ObjectPlacement((-0.1, 0.26), -LYING_YAW_RAD),
    approached_by="left",
)


def handle_grasp(shape: ContainerShape) -> Array:
    """From above, across the handle (which points up on the lying mug)."""
    along_m = (HANDLE_HEIGHT_FRACTION - 0.5) * shape.height_m  # the handle's centre from the mug's middle
    point = np.array([shape.radius_m + HANDLE_GRASP_OUT_M, 0.0, along_m])
    return lying_top_down_grasp(point, LEAN_RAD, -1.0)


SETUP = UprightSetup("upright", MUG, "lying", "left", handle_grasp, lift_m=0.09, pregrasp_m=HIGH_PREGRASP_M)
UprightMugTask = upright_task(SETUP, "A mug lying on its side, set upright by the left arm.")
TASK = UprightMugTask
