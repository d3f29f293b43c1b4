"""Flipping (platform P2): an upside-down mug, its opening down, is set upright.

The mug (:func:`~vlbc.runtime.sim.props.containers.mug`) stands upside down on its rim at
(0.10, -0.15), on the right arm's side, its handle pointing along the placement's yaw (in the
demo forward, 80 deg inwards). The right arm sets it upright
(:mod:`vlbc.runtime.sim.tasks.set_upright`): a side grasp across its body at its middle, the
approach along the demo's yaw, so that the handle is on the far side, it lifts it, rolls it 180 deg about
the approach and sets it down, its opening up. Round seen from above, it has no orientation
estimate (the handle only turns about the approach axis with the roll).

Trials jitter it +-8 cm and +-30 deg (the handle up to 30 deg off the approach axis), then
mirror half of them across y = 0 to the left arm's side (the spec's ``arm: either``: the left
arm does those with the demo mirrored); OOD trials draw a mug without a handle, a taller
(+26 %) or a shorter (-26 %) one.

Success: :func:`~vlbc.runtime.sim.tasks.set_upright.stands_upright` (axis within 12 deg of up,
on its base on the table, at rest, released). Simplifications: those of the family.
"""

from __future__ import annotations

from vlbc.runtime.sim.props import containers, rest_states
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.declaration import Prop
from vlbc.runtime.sim.tasks.set_upright import INWARD_YAW_RAD, UprightSetup, middle_side_grasp, upright_task

MUGS = containers.MUGS
MUG = Prop(
    "mug",
    rest_states.posed_builder(containers.mug, "upside_down"),
    MUGS,
    ("mug", "cup"),
    ObjectPlacement((0.10, -0.15), INWARD_YAW_RAD),
    approached_by="right",
)

SETUP = UprightSetup("flipping", MUG, "upside_down", "right", middle_side_grasp, lift_m=0.05)
FlippingTask = upright_task(SETUP, "An upside-down mug, set upright by the right arm.")
TASK = FlippingTask
