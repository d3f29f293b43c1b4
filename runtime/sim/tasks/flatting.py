"""Flatting (platform P2): an upside-down bottle, standing on its mouth, is set the right way up.

The bottle (:func:`~vlbc.runtime.sim.props.containers.bottle`, open-mouthed) stands upside down
on its rim at (0.10, -0.15), on the right arm's side. The right arm sets it upright
(:mod:`vlbc.runtime.sim.tasks.set_upright`): a side grasp at its middle, the approach
horizontal, forward and 80 deg inwards (the placement's yaw), the fingers closing
horizontally; it lifts it, rolls it 180 deg about the approach and sets it down on its base.
Round seen from above, it has no orientation estimate (the spec says none).

Trials jitter it +-8 cm (and turn it, which a round bottle does not show), then mirror half of
them across y = 0 to the left arm's side (the spec's ``arm: either``: the left arm does those
with the demo mirrored); OOD trials draw a taller (+27 %), a shorter (-27 %) or a wider (+27 %
radius) bottle.

Success: :func:`~vlbc.runtime.sim.tasks.set_upright.stands_upright` (axis within 12 deg of up,
on its base on the table, at rest, released). Simplifications: those of the family.
"""

from __future__ import annotations

from vlbc.runtime.sim.props import containers, rest_states
from vlbc.runtime.sim.props.containers import ContainerShape
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.tasks.base import ObjectPlacement
from vlbc.runtime.sim.tasks.declaration import Prop
from vlbc.runtime.sim.tasks.set_upright import INWARD_YAW_RAD, UprightSetup, middle_side_grasp, upright_task

_DEMO = containers.BOTTLES.demo
BOTTLES: Variants[ContainerShape] = Variants(
    _DEMO,
    tall=containers.BOTTLES.novel["tall"],
    short=containers.BOTTLES.novel["short"],
    wide=Novel(ContainerShape(0.042, _DEMO.height_m), "radius_m", "+27 % radius"),
)
"""Round bottles (the containers' square one is not round from above)."""

BOTTLE = Prop(
    "bottle",
    rest_states.posed_builder(containers.bottle, "upside_down"),
    BOTTLES,
    ("bottle",),
    ObjectPlacement((0.10, -0.15), INWARD_YAW_RAD),
    approached_by="right",
)


SETUP = UprightSetup("flatting", BOTTLE, "upside_down", "right", middle_side_grasp, lift_m=0.05)
FlattingTask = upright_task(SETUP, "An upside-down bottle, set upright by the right arm.")
TASK = FlattingTask
