"""Box lift (the tutorial's task): both arms take a box by its two handles and lift it together.

A user's task file, loaded by vlbc as a plugin: ``export VLBC_TASKS=$PWD/box_lift.py``
(see docs/tutorial.md). It has the four parts of every simulated task:

1. **The object** (:class:`BoxShape`, :func:`box`): a closed cardboard box with a
   carrying handle sticking out of each end, all made of primitive box geoms of one
   free body. The box's long axis (body +x) runs from handle to handle and lies along
   the line between the arms. The two handles differ in width on purpose: Alg. 1
   (the principal-axis orientation of the box's mask) tells the two ends of an
   elongated object apart by their width, so a box with two equal handles would be
   seen turned by 180 deg half of the time, and each arm would reach for the other
   arm's handle. The narrow handle (+x, the "front") faces the left arm.
2. **Placements**: the demo scene puts the box at the table centre; every ID trial
   jitters it by the base class's ``Task.sample_placement`` (±8 cm, ±30 deg).
3. **The teacher** (:func:`box_lift_demo_script`): the scripted demonstrator that
   ``vlbc demo record box_lift`` runs once. It reads the box's true pose (the
   teacher is allowed to; the robot never is) and moves both grippers to a
   pre-grasp 12 cm above each handle, lowers them onto the handles (the approach leaning
   45 deg towards the box), closes both,
   lifts by :data:`LIFT_M` and holds still.
4. **Success** (:meth:`BoxLiftTask.evaluate`, judged from the simulator's true state
   after the episode and :attr:`BoxLiftTask.settle_s` of settling): the box's centre
   is at least :data:`MIN_RISE_M` (10 cm) above where it stood at the start, and its
   up axis is tilted less than :data:`MAX_TILT_DEG` (15 deg) from vertical. Height
   alone could be reached by a box dangling from one gripper; the tilt bound makes
   it a lift by both arms.

Physics are honest: the handles are held by the grippers' finger friction (15 N per
finger, pad friction 1.6) against gravity on a 0.45 kg box; nothing welds them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from vlbc.compiler.geometry import Array, make_transform, tilt_rad
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, SceneSpec
from vlbc.runtime.sim.tasks.base import (
    GroundingLabel,
    InterferenceSpec,
    ObjectPlacement,
    Outcome,
    Placement,
    Task,
)
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo

# --------------------------------------------------------------------------- the object

BOX_RGBA = (0.72, 0.52, 0.30, 1.0)
HANDLE_RGBA = (0.35, 0.22, 0.12, 1.0)
SETTLE_GAP_M = 0.0005  # the box starts this far above the table and settles onto it


@dataclass(frozen=True)
class BoxShape:
    """A closed box with a handle bar sticking out of each end along the body's x axis.

    The body frame sits at the centre of the box (without handles), x from the wide
    handle's end to the narrow handle's end, z up.

    Attributes:
        length_m: box size along x (between the handles).
        width_m: box size along y.
        height_m: box height.
        handle_length_m: how far each handle sticks out of its end face.
        narrow_handle_width_m: y size of the +x handle (the left arm's).
        wide_handle_width_m: y size of the -x handle (the right arm's).
        handle_thickness_m: z size of both handles.
        handle_z_m: height of the handles' centre above the box's bottom.
        mass_kg: mass of the box; each handle adds ``handle_mass_kg``.
    """

    length_m: float = 0.12
    width_m: float = 0.16
    height_m: float = 0.08
    handle_length_m: float = 0.07
    narrow_handle_width_m: float = 0.024
    wide_handle_width_m: float = 0.044
    handle_thickness_m: float = 0.03
    handle_z_m: float = 0.06
    mass_kg: float = 0.35
    handle_mass_kg: float = 0.05


BOXES: dict[str, BoxShape] = {"demo": BoxShape()}
"""The box instances by variant; ``demo`` is the one of the demo and of ID trials."""


def box_geoms(shape: BoxShape) -> tuple[GeomSpec, ...]:
    """The box and its two handles, in the body frame (centre of the box at the origin)."""
    handle_x = shape.length_m / 2 + shape.handle_length_m / 2
    handle_z = shape.handle_z_m - shape.height_m / 2

    def handle(sign: float, width_m: float) -> GeomSpec:
        return GeomSpec(
            "box",
            (shape.handle_length_m / 2, width_m / 2, shape.handle_thickness_m / 2),
            pos=(sign * handle_x, 0.0, handle_z),
            mass_kg=shape.handle_mass_kg,
            rgba=HANDLE_RGBA,
        )

    body = GeomSpec(
        "box",
        (shape.length_m / 2, shape.width_m / 2, shape.height_m / 2),
        mass_kg=shape.mass_kg,
        rgba=BOX_RGBA,
    )
    return (body, handle(+1.0, shape.narrow_handle_width_m), handle(-1.0, shape.wide_handle_width_m))


def box(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: BoxShape) -> BodySpec:
    """The box standing on the table at ``xy_m``, its narrow handle along world yaw ``yaw_rad``."""
    return BodySpec(name, box_geoms(shape), (xy_m[0], xy_m[1], shape.height_m / 2 + SETTLE_GAP_M), yaw_rad)


# --------------------------------------------------------------------------- success

MIN_RISE_M = 0.10
"""The box's centre must end at least this far above its start."""
MAX_TILT_DEG = 15.0
"""The box's up axis must end less than this far from vertical."""


def box_lifted(T_world_box: Array, start_z_m: float) -> Outcome:
    """The success predicate from the box's true final pose (4, 4) and its start height."""
    rise_m = float(T_world_box[2, 3] - start_z_m)
    tilt_deg = float(np.degrees(tilt_rad(T_world_box)))
    checks = {
        f"centre {rise_m * 100:.1f} cm above its start (min {MIN_RISE_M * 100:.0f})": rise_m >= MIN_RISE_M,
        f"tilted {tilt_deg:.1f} deg (max {MAX_TILT_DEG:.0f})": tilt_deg < MAX_TILT_DEG,
    }
    ok = all(checks.values())
    shown = list(checks) if ok else [k for k, v in checks.items() if not v]
    reason = ("box lifted: " if ok else "box not lifted: ") + "; ".join(shown)
    return Outcome(ok, reason, {"rise_m": rise_m, "tilt_deg": tilt_deg})


# --------------------------------------------------------------------------- the task


class BoxLiftTask(Task):
    """A box with two handles between the arms; placements jittered ±8 cm, ±30 deg."""

    name = "box_lift"
    time_limit_s = 30.0
    settle_s = 1.5
    instances: ClassVar[Mapping[str, Mapping[str, object]]] = {"box": BOXES}

    def demo_placement(self) -> Placement:
        # At the table centre, the narrow handle pointing at the left arm (world +y).
        return {"box": ObjectPlacement((0.06, 0.0), np.pi / 2)}

    def build_scene(self, placement: Placement) -> SceneSpec:
        b = placement["box"]
        return SceneSpec(bodies=(box("box", b.xy_m, b.yaw_rad, BOXES[b.variant]),))

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        # The simulated grounder finds the box for any prompt with one of these words.
        return (GroundingLabel("box", ("box", "crate", "carton")),)

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            T_world_box = sim.object_pose("box")
        shape = BOXES[placement["box"].variant]
        return box_lifted(T_world_box, start_z_m=shape.height_m / 2)

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return box_lift_demo_script(poses["box"])

    @property
    def interference(self) -> InterferenceSpec:
        # `--interference 1`: the box is pushed 4-8 cm while the right arm approaches it.
        return InterferenceSpec(body="box", carried=(), arm="right")


# --------------------------------------------------------------------------- the teacher

GRASP_IN_M = 0.04  # the TCP sits over the handle, this far out from the box's end face
GRASP_TILT_RAD = np.deg2rad(45.0)  # the approach leans from vertical towards the box
PREGRASP_M = 0.12  # the pre-grasp: this far straight above the grasp (the fingers hide no handle)
LIFT_M = 0.15


def handle_grasp_rotation(towards_box_xy: Array, tilt_rad: float = GRASP_TILT_RAD) -> Array:
    """Tool orientation (3, 3) of a grasp across a handle from above.

    The approach (tool z) points down, leaning by ``tilt_rad`` towards the box along the
    handle (horizontal direction ``towards_box_xy``), so that the wrist stays on the
    arm's side; the fingers close (tool y) horizontally across the handle, tool y chosen
    towards world +x (both arms' home wrist branch).
    """
    d = np.array([towards_box_xy[0], towards_box_xy[1], 0.0])
    d /= np.linalg.norm(d)
    up = np.array([0.0, 0.0, 1.0])
    c, s = np.cos(tilt_rad), np.sin(tilt_rad)
    z = s * d - c * up
    y = np.array([-d[1], d[0], 0.0])
    y = y if y[0] >= 0 else -y
    return np.column_stack([np.cross(y, z), y, z])


def box_lift_demo_script(T_world_box: Array, shape: BoxShape = BOXES["demo"]) -> Sequence[DemoStep]:
    """The teacher's lift from the box's true pose (4, 4)."""
    axis = T_world_box[:3, 0] * np.array([1.0, 1.0, 0.0])
    axis /= np.linalg.norm(axis)  # horizontal, towards the narrow handle (the left arm)
    centre = T_world_box[:3, 3]
    reach_m = shape.length_m / 2 + GRASP_IN_M
    height = np.array([0.0, 0.0, shape.handle_z_m - shape.height_m / 2])
    grasp = {"left": centre + reach_m * axis + height, "right": centre - reach_m * axis + height}
    R = {"left": handle_grasp_rotation(-axis[:2]), "right": handle_grasp_rotation(axis[:2])}
    T = make_transform

    def both(offset_m: Array) -> dict[str, Array]:
        return {arm: T(grasp[arm] + offset_m, R[arm]) for arm in ("left", "right")}

    up = np.array([0.0, 0.0, 1.0])
    return [
        Hold(0.5),
        MoveTo(both(PREGRASP_M * up), 2.2),  # approach_left, approach_right
        Hold(0.4),
        MoveTo(both(np.zeros(3)), 1.4),  # grasp_left, grasp_right
        Hold(0.3),
        Grip({"left": True, "right": True}, 0.8),
        MoveTo(both(LIFT_M * up), 1.6),  # lift
        Hold(1.0),
    ]


TASK = BoxLiftTask
