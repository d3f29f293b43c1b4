"""Reorient + unscrew (long horizon): a capped bottle lying on its side is set upright, then unscrewed.

The bottle is unscrew's articulated bottle (:class:`~vlbc.runtime.sim.tasks.unscrew.ScrewBottle`:
cap on a hinge + slide pair coupled by the ``bottle/thread`` equality that
:meth:`ReorientUnscrewTask.physics_hook` disengages after :data:`THREAD_END_RAD`), laid
on its side: its axis is horizontal, the cap end points along the placement's yaw (the
demo's points towards -y, the right arm), resting on a flat wall face.

The demonstrator: the left arm grasps the lying body from above (leaning
:data:`GRASP_TILT_RAD` towards the cap), fingers closing horizontally across the bottle;
it lifts it, turns it cap-up about the finger axis while carrying it to the unscrew spot
:data:`~vlbc.runtime.sim.tasks.unscrew.DEMO_XY` (where the right arm reaches the cap from
above), and sets it down still holding it. The turn ends in unscrew's side grasp
(pointing 5 deg upwards), so from there the right arm grasps, twists and lifts the cap as
in unscrew.

The bottles (:data:`BOTTLES`) are unscrew's with a taller, narrower cap (45 mm tall,
32 mm wide instead of 22 x 40 mm), so that Alg. 1's front/back test (the narrower end of
the footprint) tells the cap end from the bottom reliably.

Trials jitter the lying bottle +-8 cm and +-30 deg (yaw) about its demo placement; OOD
trials draw one of the novel bottles (fat/slim body +-27 %, square section, big cap
+30 %), all of which lie on their body (the cap is narrower than the body).

Success (judged from the simulator at the end of the episode): the bottle stands
upright (its axis within :data:`MAX_TILT_DEG` = 20 deg of vertical), and its cap has
turned past the thread's end (hinge >= :data:`THREAD_END_RAD`) and has been lifted at
least :data:`SUCCESS_LIFT_M` (2 cm) along its slide joint off the bottle's neck.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from vlbc.compiler.geometry import Array, make_transform, matrix_to_quat, rot_x, rot_y, rot_z, tilt_rad
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import SceneSpec
from vlbc.runtime.sim.tasks.base import GroundingLabel, ObjectPlacement, Outcome, Placement, Task
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo
from vlbc.runtime.sim.tasks.unscrew import (
    CAP_PSI0_RAD,
    DEMO_XY,
    LEFT_GRASP_Z_M,
    SCREW_BOTTLES,
    SUCCESS_LIFT_M,
    THREAD_END_RAD,
    TURN_DOWN_OFFSET_M,
    ScrewBottle,
    ScrewBottleShape,
    cap_pregrasp,
    cap_state,
    cap_unscrew_steps,
    engage_thread,
    top_rotation,
)

MAX_TILT_DEG = 20.0
LYING_XY = (0.06, 0.20)  # the demo bottle's grasp point (on its axis, LEFT_GRASP_Z_M from its bottom)
GRASP_TILT_RAD = np.deg2rad(5.0)  # the approach leans towards the cap: off the wrist singularity of a
# straight top-down grasp; more would leave the upright grasp pointing up with its wrist on the table
LYING_YAW_RAD = -np.pi / 2  # cap end towards -y (the right arm)
GRASP_BACK_M = 0.010  # the TCP stops this far short of the axis along the approach (pads off the table)
PREGRASP_M = 0.14
LIFT_M = 0.06
SET_DOWN_ABOVE_M = 0.03  # the upright bottle is carried to this height above its spot, then set down
CAP_RADIUS_M = 0.016  # narrower than unscrew's (0.02): with the neck it stays under a quarter of the length
CAP_HEIGHT_M = 0.045  # taller than unscrew's (0.022): cap + neck reach past the end zone Alg. 1 measures
MIN_CAP_RADIUS_M = 0.0145  # just wider than the neck (unscrew.NECK_RADIUS_M)
_CAP_SCALE = CAP_RADIUS_M / SCREW_BOTTLES["demo"].cap_radius_m
BOTTLES: dict[str, ScrewBottleShape] = {
    name: replace(
        shape,
        cap_radius_m=max(MIN_CAP_RADIUS_M, _CAP_SCALE * shape.cap_radius_m),
        cap_height_m=CAP_HEIGHT_M,
    )
    for name, shape in SCREW_BOTTLES.items()
}
"""Unscrew's bottles with a long, narrow cap (the novel ones keep their body and relative cap size,
the slim one's cap no narrower than its neck).

Alg. 1 compares the footprint's width within a quarter of its length of each end. With
unscrew's cap (40 mm wide, 22 mm tall) both ends measure about that quarter (the cap's
width, or the body's corner), so the front flips at random; this cap (32 mm, 45 mm) is the
only thing within that zone at its end, and narrower than it.
"""


@dataclass(frozen=True)
class LyingScrewBottle(ScrewBottle):
    """Unscrew's bottle lying on its side.

    ``xy_m`` is the point of the bottle's axis :data:`LEFT_GRASP_Z_M` from its bottom
    (where the demonstrator grasps it); ``yaw_rad`` is the direction its cap end points.
    """

    def lying_pose(self) -> Array:
        """World pose (4, 4) of the bottle's body frame (origin at the bottom's centre, z along the axis)."""
        R = rot_z(self.yaw_rad) @ rot_y(np.pi / 2)  # body z (the axis) horizontal along the yaw, body +x down
        axis = R[:, 2]
        centre = np.array([self.xy_m[0], self.xy_m[1], self.shape.radius_m + 0.0005])
        return make_transform(centre - LEFT_GRASP_Z_M * axis, R)

    def xml(self) -> str:
        T = self.lying_pose()
        q = " ".join(f"{v:.6g}" for v in matrix_to_quat(T[:3, :3]))
        p = " ".join(f"{v:.6g}" for v in T[:3, 3])
        _, rest = super().xml().split("\n", 1)
        return f'<body name="{self.name}" pos="{p}" quat="{q}">\n{rest}'


def upright_tilt_deg(T_world_bottle: Array) -> float:
    """Angle (deg) between the bottle's axis and the world vertical."""
    return float(np.degrees(tilt_rad(T_world_bottle)))


class ReorientUnscrewTask(Task):
    """A capped bottle lying on the table; it is set upright at the unscrew spot and uncapped."""

    name = "reorient+unscrew"
    time_limit_s = 60.0
    settle_s = 1.0
    instances: ClassVar[Mapping[str, Mapping[str, object]]] = {"bottle": BOTTLES}

    def demo_placement(self) -> Placement:
        return {"bottle": ObjectPlacement(LYING_XY, LYING_YAW_RAD)}

    def element(self, placement: Placement) -> LyingScrewBottle:
        b = placement["bottle"]
        shape: ScrewBottleShape = BOTTLES[b.variant]
        return LyingScrewBottle("bottle", b.xy_m, b.yaw_rad, shape)

    def build_scene(self, placement: Placement) -> SceneSpec:
        bottle = self.element(placement)
        return SceneSpec(bodies=(bottle,), equalities=(bottle.thread_xml(),))

    def physics_hook(self, sim: Simulation) -> None:
        engage_thread(sim)

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            hinge, slide = cap_state(sim)
            T = sim.object_pose("bottle")
        tilt = upright_tilt_deg(T)
        upright = bool(tilt <= MAX_TILT_DEG)
        turned, lifted = bool(hinge >= THREAD_END_RAD), bool(slide >= SUCCESS_LIFT_M)
        ok = bool(upright and turned and lifted)
        reason = (
            f"bottle tilt {tilt:.0f} deg (upright within {MAX_TILT_DEG:.0f}); "
            f"cap turned {np.degrees(hinge):.0f} deg (thread ends at {np.degrees(THREAD_END_RAD):.0f}), "
            f"lifted {slide * 1000:.0f} mm (need {SUCCESS_LIFT_M * 1000:.0f})"
        )
        metrics = {"cap_turn_rad": float(hinge), "cap_lift_m": float(slide), "bottle_tilt_deg": float(tilt)}
        return Outcome(ok, reason, metrics)

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (GroundingLabel("bottle", ("bottle",)),)

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return reorient_unscrew_demo_script(poses)


def side_rotation() -> Array:
    """Unscrew's left side grasp (3, 3): approach (tool z) along -y, fingers (tool y) along x, tool x down."""
    return np.column_stack([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def upright_grasp_rotation() -> Array:
    """The left grasp (3, 3) of the bottle stood up: unscrew's side grasp, pointing GRASP_TILT_RAD upwards."""
    return rot_x(-GRASP_TILT_RAD) @ side_rotation()


def lying_grasp_rotation(cap_yaw_rad: float) -> Array:
    """Tool orientation (3, 3) of the grasp across a lying bottle from above.

    The approach points down, leaning :data:`GRASP_TILT_RAD` towards the cap (a straight
    top-down grasp puts the left wrist in a singularity); the fingers close horizontally
    across the bottle (a closing direction with a vertical part lets the bottle's weight
    push the two force-controlled fingers to one side). Turning the tool 90 deg about the
    finger axis stands the bottle cap-up in :func:`upright_grasp_rotation`.
    """
    R_demo = rot_x(np.pi / 2) @ upright_grasp_rotation()  # the cap towards -y
    return rot_z(cap_yaw_rad - LYING_YAW_RAD) @ R_demo


def reorient_unscrew_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher: left grasps the lying bottle, stands it up at the spot; right unscrews the cap."""
    shape = BOTTLES["demo"]
    T = make_transform
    T_b = poses["bottle"]
    axis = T_b[:3, 2]
    grasp_point = T_b[:3, 3] + LEFT_GRASP_Z_M * axis  # on the axis
    R_lie = lying_grasp_rotation(float(np.arctan2(axis[1], axis[0])))
    grasp_l = grasp_point - GRASP_BACK_M * R_lie[:, 2]
    pre_l = grasp_l - PREGRASP_M * R_lie[:, 2]
    up_l = grasp_l + np.array([0.0, 0.0, LIFT_M])
    R_side = upright_grasp_rotation()
    set_l = np.array([DEMO_XY[0], DEMO_XY[1], LEFT_GRASP_Z_M]) - GRASP_BACK_M * R_side[:, 2]
    above_l = set_l + np.array([0.0, 0.0, SET_DOWN_ABOVE_M])
    pre_r = cap_pregrasp(shape, np.asarray(DEMO_XY))
    R0 = top_rotation(CAP_PSI0_RAD)
    return [
        Hold(0.5),
        MoveTo({"left": T(pre_l, R_lie)}, 2.0),  # approach_bottle
        Hold(0.4),
        MoveTo({"left": T(grasp_l, R_lie)}, 1.4),  # grasp_bottle
        Hold(0.3),
        Grip({"left": True}, 0.8),
        MoveTo({"left": T(up_l, R_lie)}, 1.2),  # lift_bottle
        Hold(0.4),
        MoveTo({"left": T(above_l, R_side)}, 3.0),  # reorient_bottle
        Hold(0.4),
        MoveTo({"left": T(set_l, R_side), "right": T(pre_r + TURN_DOWN_OFFSET_M, R0)}, 3.0),  # present_bottle
        Hold(0.4),
        *cap_unscrew_steps(shape, np.asarray(DEMO_XY)),
    ]


TASK = ReorientUnscrewTask
