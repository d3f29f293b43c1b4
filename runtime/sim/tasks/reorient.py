"""Reorient (platform P2): a capped bottle lying on its side is set upright, standing on its base.

The bottle (:func:`~vlbc.runtime.sim.props.rest_states.capped_bottle`, the long narrow cap of
:data:`~vlbc.runtime.sim.props.threaded.LONG_CAP_BOTTLES` as one rigid part of its body, so that
Alg. 1 tells its cap end from its base) lies with its axis horizontal, the cap pointing along
the placement's yaw: in the demo 75 deg inwards of forward (towards the table's centre line),
at (-0.10, -0.18), on the right arm's side: where P2's right arm plans the runtime's paths
without a flip for 25 of 27 jittered placements of a grid (planned offline), and where the
arm's upper link, seen from the head camera, stays clear of the bottle (at y = -0.22 it hid
the jittered bottle as the arm set off: realistic seed 101 failed).
The right arm sets it upright (:mod:`vlbc.runtime.sim.tasks.set_upright`): it grasps it from
above (leaning 30 deg towards the cap, the hand above the base's side) at the middle of its
length, the fingers closing across it, lifts it, turns it 90 deg about the finger axis (the
cap up, the approach ending inwards, 30 deg upwards), sets it down and lets go. The spec
estimates its orientation by Alg. 1: the yaw turns the grasp with the bottle.

Trials jitter it +-8 cm and +-30 deg, then mirror half of them across y = 0 to the left arm's
side (the spec's ``arm: either``: the left arm does those with the demo mirrored); OOD trials
draw a novel bottle: fat / slim body (+-27 % radius), square section, big cap (+30 %), short /
tall (-25 % / +25 % height), a thin neck.

Success: :func:`~vlbc.runtime.sim.tasks.set_upright.stands_upright` (axis within 12 deg of up,
on its base on the table, at rest, released). Simplifications: those of the family; the cap
is part of the bottle's body (120 g, :data:`~vlbc.runtime.sim.props.threaded.CAP_MASS_KG`).
"""

from __future__ import annotations

import numpy as np

from vlbc.compiler.geometry import Array
from vlbc.runtime.sim.props import rest_states, threaded
from vlbc.runtime.sim.props.threaded import ThreadedBottleShape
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

BOTTLES = threaded.LONG_CAP_BOTTLES
BOTTLE = Prop(
    "bottle",
    rest_states.posed_builder(rest_states.capped_bottle, "lying"),
    BOTTLES,
    ("bottle",),
    ObjectPlacement((-0.1, -0.18), LYING_YAW_RAD),
    approached_by="right",
)


def bottle_grasp(shape: ThreadedBottleShape) -> Array:
    """From above, on the axis at the middle of the bottle's length (cap included)."""
    return lying_top_down_grasp(np.zeros(3), LEAN_RAD, 1.0)


SETUP = UprightSetup(
    "reorient", BOTTLE, "lying", "right", bottle_grasp, lift_m=0.09, pregrasp_m=HIGH_PREGRASP_M
)
ReorientTask = upright_task(SETUP, "A capped bottle lying on its side, set upright by the right arm.")
TASK = ReorientTask
