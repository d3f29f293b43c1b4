"""Unscrew: the left arm holds an upright bottle, the right arm unscrews and lifts off its cap.

The bottle is a threaded-cap bottle (:mod:`vlbc.runtime.sim.props.threaded`): its cap turns
on a hinge and lifts on a slide, coupled by the ``bottle/thread`` equality until it has
turned ``THREAD_END_RAD`` (about 92 deg); :meth:`UnscrewTask.physics_hook` disengages it.

The demonstrator stood the bottle at the unscrew spot ``UNSCREW_XY`` (reachable by both
arms). Trials start it anywhere in a square of +-8 cm (yaw +-30 deg) around ``FETCH_XY``,
8 cm towards the left arm: the left arm grasps it there, lifts it and sets it down where
the demo had it (a state-invariant skill whose bridge carries the bottle), then the right
arm unscrews the cap. OOD: a novel bottle of ``SCREW_BOTTLES`` (fat, slim, square body,
big cap).

Success (judged from the simulator at the end of the episode): the cap has turned past
the thread's end (hinge >= ``THREAD_END_RAD``) and has been lifted at least
:data:`SUCCESS_LIFT_M` (2 cm) along its slide joint off the bottle's neck.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from vlbc.compiler.geometry import Array, tilt_rad
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import threaded
from vlbc.runtime.sim.props.threaded import AT_UNSCREW_SPOT, SCREW_BOTTLES, TO_FETCH
from vlbc.runtime.sim.tasks.base import Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import DemoStep

SUCCESS_LIFT_M = 0.02
BOTTLE = Prop(
    "bottle",
    threaded.standing_bottle,
    SCREW_BOTTLES,
    ("bottle",),
    AT_UNSCREW_SPOT,
    start=TO_FETCH,
    approached_by="left",
)


def unscrew_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher: left grasps, lifts and sets the bottle down; right grasps the cap, twists, lifts."""
    shape, xy = SCREW_BOTTLES.demo, poses["bottle"][:2, 3]
    return [*threaded.pick_and_present_steps(shape, xy), *threaded.cap_unscrew_steps(shape, xy)]


class UnscrewTask(threaded.CaptiveCapPhysics, DeclaredTask):
    """Capped bottle on the table; the left arm brings it to the demo spot and holds it."""

    declaration = TaskDeclaration(
        "unscrew", (BOTTLE,), teacher=unscrew_demo_script, time_limit_s=50.0, settle_s=1.0
    )

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        hinge, slide, T = threaded.read_bottle(sim)
        tilt = float(np.degrees(tilt_rad(T)))
        ok, reason = threaded.cap_unscrewed(hinge, slide, SUCCESS_LIFT_M)
        metrics = {"cap_turn_rad": hinge, "cap_lift_m": slide, "bottle_tilt_deg": tilt}
        return Outcome(ok, f"{reason}; bottle tilt {tilt:.0f} deg", metrics)


TASK = UnscrewTask
