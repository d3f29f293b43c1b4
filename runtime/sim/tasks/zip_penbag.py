"""Zip the pen bag (VLBiMan++ articulated objects, platform P2): one arm holds the bag, the other zips it.

A pen bag (:mod:`vlbc.runtime.sim.props.penbags`: a rigid-shelled box, free on the table, 1.2 kg)
lies across the table in front of the robot, its zipper track along its top from its left end
(the held end) to its right end. Its slider, with a pull tab standing on it, rides a slide joint
(range: the track; joint friction and damping keep it where it was left) and starts at the track's
open end; a red fabric loop sticks out of the right end, the zipper's end. The demo: the left arm
grasps the bag's left end across its width, the right arm pinches the pull tab across its
thickness and pulls it along the track to the stop, lets go and backs off; then the left arm
lifts the held end 12 mm, lets go (the end drops back) and backs off: the lift is a motion of
its own so that the decomposition gives the left's release a skill after the zip (a gripper
transition belongs to the skill before it; a press down did not move the hand). The pinches lean
:data:`HOLD_TILT_RAD` and :data:`PULL_TILT_RAD` from vertical along the track, the wrists
outside (the left beyond the held end, the right towards the pulled end). Nothing attaches a
finger to the bag or the slider: the pull is finger friction only (the scene has no equality).

Body-part association: the slider (``pen_bag_pull``) and the end loop (``pen_bag_end``) are
child bodies of the bag, and the grounder segments them as objects of their own ("the zipper
pull", "the red end loop of the zipper": a label naming a child body,
:meth:`~vlbc.runtime.sim.physics.Simulation.render_body_ids`). The spec declares both
``part_of: pen_bag`` with ``orientation: true``: their yaw is Alg. 1's on the bag's mask (the
track runs along the bag's long side; the tab's own outline is 3 x 1.6 cm), their positions
their own masks' centroids. The grasp of the tab adapts to the pull's anchor; the zip stroke to
the end loop's (Eq. 7: the goal moves and turns with the track's end), so a longer or shorter
bag gets a longer or shorter stroke, and a turned bag a turned one.

Trials jitter the bag +-5 cm and +-25 deg about :data:`TRIAL_CENTRE_XY_M`, 8 cm from the demo's
spot towards the held end: the replayed pinch then misses the tab, whose pads catch it within
about 2.7 cm along the track (the fingers open 11 cm across it). Measured on seeds 100-104, the
replay zipped ID 5/5 with trials jittered +-4 cm, +-20 deg about the demo spot, and ID 2/5, OOD
3/5 (every short bag: the demo's stroke overshoots its track) about a spot 5 cm off; OOD trials draw a shorter
(26 cm, an 11.5 cm track), a longer (34 cm, a 19.5 cm track) or a wider and longer bag (32 x
7.5 cm, a 17.5 cm track) instead of the demo's 30 x 6 cm bag with its 15.5 cm track.
Interference (``--interference K``) moves the bag (its slider and loop with it) during the left
arm's approach.

Success (:func:`judge_zip`, from sim state after the settle time): the slider travelled at
least :data:`MIN_TRAVEL_FRACTION` (90 %) of its track (the slide joint's position in the bag's
frame, read by the evaluator), and no arm touches the bag, its slider or its loop (both grippers
released).

Measured (2-core machine shared with other jobs, one worker, realistic perception), seeds
100-104: ``vlbc eval specs/zip_penbag.yaml --trials 5 --seed 100 --setting id,ood``: ID 5/5,
OOD 5/5 (91-100 % of the track; 11-21 s wall, 7.6-9.1 s simulated, 0-3 repairs);
``--method replay``: ID 0/5, OOD 1/5 (a short bag: the demo's stroke overshoots its track);
seeds 105-114 (``--trials 10 --seed 105``): ID 10/10, OOD 8/10 (the left gripper closed on
nothing at the long and the wide bag's end). With the earlier 2.4 x 2 cm end loop (1b3524d):
``--interference 1`` ID 5/5, OOD 4/5 (6 of 10 strikes skipped: no free spot for the 30 cm bag
within the trial region; OOD seed 102, the long bag, stopped at 24 %). The teacher's demo:
14.2 s simulated, 100 % of the track.

Simplifications: the bag is a rigid box, not a soft pouch, and the zipper a slide joint with
constant friction (no teeth, no closing of a mouth); the pen-inside part of the task is left out
(the bag starts with its pens inside, as its mass); the end loop is welded to the bag (one body
with it, drawn as its own).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import penbags
from vlbc.runtime.sim.props.penbags import PEN_BAGS, PenBagShape
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import GroundingLabel, ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo
from vlbc.runtime.sim.tasks.predicates import arms_touching

MIN_TRAVEL_FRACTION = 0.90
SETTLE_S = 0.5
TIME_LIMIT_S = 45.0
DEMO_XY_M = (0.03, 0.0)
DEMO_YAW_RAD = -np.pi / 2  # the track runs from the left (+y) end to the right one
TRIAL_CENTRE_XY_M = (0.03, 0.08)  # trials jitter about this spot, 8 cm towards the held end

HOLD_TILT_RAD = float(np.deg2rad(45.0))  # the left pinch leans this far from vertical along the track
# (at 30 deg a bag turned -25 deg put the left's straight grasp line through a joint flip)
PULL_TILT_RAD = float(np.deg2rad(55.0))  # the right's: at 45-50 deg a bag turned +20 deg put the
# right arm's straight path from home to its pregrasp through a joint flip (IK stalled on it)
HOLD_FROM_END_M = 0.035  # the left pinch's middle, from the held end
PAD_CLEARANCE_M = 0.008  # the left pads' lowest corner above the table
TAB_CLEARANCE_M = 0.003  # the right pads' lowest corner above the slider's block
PULL_BEYOND_M = 0.004  # the stroke ends this far past the stop (the tab trails the pinch)
LIFT_END_M = 0.012  # the left hand lifts the held end before letting go (see the module's docstring)
BACKOFF_M = 0.08
PULL_S = 2.5

BAG = Prop(
    "pen_bag",
    penbags.pen_bag,
    PEN_BAGS,
    ("bag", "pouch", "case"),
    ObjectPlacement(DEMO_XY_M, DEMO_YAW_RAD),
    start=ObjectPlacement(TRIAL_CENTRE_XY_M, DEMO_YAW_RAD),
    approached_by="left",
    carries=(penbags.pull_name("pen_bag"), penbags.end_name("pen_bag")),  # its parts move with it
)
PULL_LABEL = GroundingLabel(penbags.pull_name(BAG.name), ("pull", "slider", "tab"))
END_LABEL = GroundingLabel(penbags.end_name(BAG.name), ("loop", "end"))


# --------------------------------------------------------------------------- the success predicate


@dataclass(frozen=True)
class ZipState:
    """What the evaluator reads at the end: the slider's travel along the track and who touches the bag."""

    travel_m: float
    touching: tuple[str, ...]


def slider_travel_m(T_world_bag: Array, T_world_pull: Array, shape: PenBagShape) -> float:
    """How far the slider (its pose (4, 4)) has moved from the track's open end, in the bag's frame."""
    return float((invert_transform(T_world_bag) @ T_world_pull)[0, 3] - shape.track_start_x_m)


def judge_zip(state: ZipState, shape: PenBagShape) -> Outcome:
    """The success predicate (see the module's docstring)."""
    fraction = state.travel_m / shape.track_m
    zipped = fraction >= MIN_TRAVEL_FRACTION
    released = not state.touching
    reason = (
        f"slider moved {state.travel_m * 100:.1f} cm of its {shape.track_m * 100:.1f} cm track "
        f"({fraction * 100:.0f} %, need {MIN_TRAVEL_FRACTION * 100:.0f}); "
        + ("released" if released else f"held by the {' and '.join(state.touching)} arm")
    )
    metrics = {"travel_m": state.travel_m, "travel_fraction": fraction, "track_m": shape.track_m}
    return Outcome(
        zipped and released, ("zipped: " if zipped and released else "not zipped: ") + reason, metrics
    )


# --------------------------------------------------------------------------- the teacher


def zip_plan(T_world_bag: Array, shape: PenBagShape, pad_half_m: Array) -> dict[str, dict[str, Array]]:
    """The teacher's TCP poses (4, 4) per arm for the bag at ``T_world_bag``: ``pregrasp``,
    ``grasp``, ``zip`` (the right's stroke end, the left's lifted end), ``retreat``."""
    ex = T_world_bag[:3, 0]
    up = np.array([0.0, 0.0, 1.0])

    def at(x_m: float, z_m: float) -> Array:
        return (T_world_bag @ np.array([x_m, 0.0, z_m, 1.0]))[:3]

    R_left = steps.leaning_grasp_rotation(ex[:2], HOLD_TILT_RAD)  # wrist beyond the held end
    R_right = steps.leaning_grasp_rotation(-ex[:2], PULL_TILT_RAD)  # wrist towards the pulled end
    hold = at(-shape.length_m / 2 + HOLD_FROM_END_M, 0.0)
    hold[2] = PAD_CLEARANCE_M + steps.pad_depth_m(R_left, pad_half_m)
    block_top_m = shape.height_m + 2 * penbags.SLIDER_HALF_M[2]
    tab = at(shape.track_start_x_m, 0.0)
    tab[2] = block_top_m + TAB_CLEARANCE_M + steps.pad_depth_m(R_right, pad_half_m)
    grasp = {"left": make_transform(hold, R_left), "right": make_transform(tab, R_right)}
    stroke = make_transform(tab + (shape.track_m + PULL_BEYOND_M) * ex, R_right)
    lifted = make_transform(hold + LIFT_END_M * up, R_left)
    ends = {"left": lifted, "right": stroke}
    return {
        "pregrasp": {a: steps.backed_off(T[:3, 3], T[:3, :3], BACKOFF_M) for a, T in grasp.items()},
        "grasp": grasp,
        "zip": ends,
        "retreat": {a: steps.backed_off(T[:3, 3], T[:3, :3], BACKOFF_M) for a, T in ends.items()},
    }


def zip_demo_script(T_world_bag: Array, shape: PenBagShape, pad_half_m: Array) -> list[DemoStep]:
    """The teacher's steps: both arms grasp; the right zips, lets go and backs off; the left
    lifts the held end, lets go and backs off."""
    plan = zip_plan(T_world_bag, shape, pad_half_m)
    return [
        *steps.approach_and_grasp(plan["pregrasp"], plan["grasp"], 2.2, 1.4),
        MoveTo({"right": plan["zip"]["right"]}, PULL_S),
        Hold(0.4),
        Grip({"right": False}),
        *steps.move_and_hold({"right": plan["retreat"]["right"]}, 1.0, 0.3),
        *steps.move_and_hold({"left": plan["zip"]["left"]}, 0.5, 0.3),
        Grip({"left": False}),
        *steps.move_and_hold({"left": plan["retreat"]["left"]}, 1.0, 1.0),
    ]


def _teacher(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's script for the demo's bag at its true pose (read by the demo recorder)."""
    from vlbc.robots.description import load_robot

    pad = np.asarray(load_robot("p2").gripper.pad.half_m, float)
    return zip_demo_script(poses[BAG.name], BAG.variants.demo, pad)


# --------------------------------------------------------------------------- the task


class ZipPenBagTask(DeclaredTask):
    """Hold the pen bag and zip it (see the module's docstring)."""

    declaration = TaskDeclaration(
        "zip_penbag",
        (BAG,),
        None,
        _teacher,
        time_limit_s=TIME_LIMIT_S,
        settle_s=SETTLE_S,
        jitter_m=0.05,
        jitter_yaw_rad=float(np.deg2rad(25.0)),
    )

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        """The bag's, and its slider's and end loop's: parts the grounder segments on their own."""
        return (*super().labels, PULL_LABEL, END_LABEL)

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        """:func:`judge_zip` on the bag's and slider's true poses and the arms' contacts."""
        bodies = (BAG.name, PULL_LABEL.body, END_LABEL.body)
        with sim.privileged("evaluator"):
            travel = slider_travel_m(
                sim.object_pose(BAG.name), sim.object_pose(PULL_LABEL.body), BAG.shape(placement)
            )
            touching = tuple(sorted({arm for body in bodies for arm in arms_touching(sim, body)}))
        return judge_zip(ZipState(travel, touching), BAG.shape(placement))


TASK = ZipPenBagTask
