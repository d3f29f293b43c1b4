"""Handover: the right arm picks up a spoon, hands it to the left arm, which places it on its side.

The spoon (or shovel) lies flat on the table near the right arm, its handle pointing
towards the right arm. The right gripper grasps the handle from above near its end (the
approach pitched 45 deg down along the handle, fingers closing across it: a purely
vertical approach is out of the arms' reach over the table centre), lifts it and brings
it over the table centre; the left gripper grasps the handle near the head the same way
from its side, closes, the right opens and retreats, and the left puts the spoon down on
the target spot on the left side and releases it.

Success (judged from the final sim state): the spoon

- rests flat on the table: its bottom within :data:`REST_HEIGHT_M` of the table top and
  its up axis within :data:`MAX_TILT_DEG` of vertical;
- lies in the target zone: its footprint centre within :data:`TARGET_RADIUS_M` of
  :data:`TARGET_XY_M`, its head-to-handle axis within :data:`MAX_YAW_ERROR_DEG` of the
  demonstrated one (handle towards the right arm, world -y);
- is released: no geom of either arm (fingers, pads, links) touches it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from typing import ClassVar

import mujoco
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

# --------------------------------------------------------------------------- objects


@dataclass(frozen=True)
class SpoonShape:
    """A spoon-like tool lying flat: a head and a straight box handle along the body's +x.

    The head spans body x in ``[-head_length_m, 0]`` (plus a 5 mm overlap with the handle),
    the handle ``[0, handle_length_m]``; the body origin sits on the table plane.

    Attributes:
        head: ``"round"`` (a flat disc of diameter ``head_width_m``) or ``"flat"`` (a box).
        head_length_m: head size along the handle axis (= the width for a round head).
        head_width_m: head size across the handle axis.
        head_height_m: head thickness.
        handle_length_m / handle_width_m / handle_height_m: handle box size.
        head_mass_kg / handle_mass_kg: masses.
    """

    head: str
    head_length_m: float
    head_width_m: float
    head_height_m: float
    handle_length_m: float
    handle_width_m: float
    handle_height_m: float
    head_mass_kg: float = 0.03
    handle_mass_kg: float = 0.04


SPOONS: dict[str, SpoonShape] = {
    "demo": SpoonShape("round", 0.045, 0.045, 0.012, 0.16, 0.018, 0.022),
    # OOD instances: each differs by >= 25 % in a main dimension or in shape.
    "long_handle": SpoonShape("round", 0.045, 0.045, 0.012, 0.22, 0.018, 0.022, handle_mass_kg=0.055),
    "short_handle": SpoonShape("round", 0.045, 0.045, 0.012, 0.12, 0.018, 0.022, handle_mass_kg=0.03),
    "shovel": SpoonShape("flat", 0.05, 0.065, 0.008, 0.16, 0.018, 0.022, head_mass_kg=0.04),
    "thick_handle": SpoonShape("round", 0.045, 0.045, 0.012, 0.16, 0.026, 0.027, handle_mass_kg=0.06),
}

HEAD_OVERLAP_M = 0.005
SPOON_RGBA = (0.9, 0.75, 0.2, 1.0)


def spoon_geoms(shape: SpoonShape) -> tuple[GeomSpec, ...]:
    """The head and handle geoms of a spoon in its body frame (bottom on z = 0)."""
    centre_x = -shape.head_length_m / 2 + HEAD_OVERLAP_M
    if shape.head == "round":
        head = GeomSpec(
            "cylinder",
            (shape.head_width_m / 2, shape.head_height_m / 2),
            pos=(centre_x, 0.0, shape.head_height_m / 2),
            mass_kg=shape.head_mass_kg,
            rgba=SPOON_RGBA,
        )
    else:
        head = GeomSpec(
            "box",
            (shape.head_length_m / 2, shape.head_width_m / 2, shape.head_height_m / 2),
            pos=(centre_x, 0.0, shape.head_height_m / 2),
            mass_kg=shape.head_mass_kg,
            rgba=SPOON_RGBA,
        )
    handle = GeomSpec(
        "box",
        (shape.handle_length_m / 2, shape.handle_width_m / 2, shape.handle_height_m / 2),
        pos=(shape.handle_length_m / 2, 0.0, shape.handle_height_m / 2),
        mass_kg=shape.handle_mass_kg,
        rgba=SPOON_RGBA,
    )
    return (head, handle)


def spoon(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: SpoonShape) -> BodySpec:
    """A spoon lying flat on the table, its handle along the body's +x."""
    return BodySpec(name, spoon_geoms(shape), (xy_m[0], xy_m[1], 0.0005), yaw_rad)


@cache
def footprint_centre_x(shape: SpoonShape, resolution_m: float = 0.0005) -> float:
    """Body-frame x of the centroid of the spoon's top-down footprint (head and handle united)."""
    x = np.arange(-shape.head_length_m - 0.01, shape.handle_length_m + 0.01, resolution_m)
    y = np.arange(-shape.head_width_m, shape.head_width_m, resolution_m)
    X, Y = np.meshgrid(x, y)
    cx = -shape.head_length_m / 2 + HEAD_OVERLAP_M
    if shape.head == "round":
        head = (X - cx) ** 2 + Y**2 <= (shape.head_width_m / 2) ** 2
    else:
        head = (np.abs(X - cx) <= shape.head_length_m / 2) & (np.abs(Y) <= shape.head_width_m / 2)
    half = shape.handle_length_m / 2
    handle = (np.abs(X - half) <= half) & (np.abs(Y) <= shape.handle_width_m / 2)
    return float(X[head | handle].mean())


# --------------------------------------------------------------------------- the task

TARGET_XY_M = np.array([0.06, 0.17])
TARGET_AXIS_YAW_RAD = -np.pi / 2  # the handle points towards the right arm (world -y)
TARGET_RADIUS_M = 0.02
MAX_YAW_ERROR_DEG = 20.0
REST_HEIGHT_M = 0.01
MAX_TILT_DEG = 10.0
ARM_PREFIXES = ("left/", "right/")


class HandoverTask(Task):
    """A spoon handed from the right gripper to the left; placement jittered ±8 cm, ±30°.

    OOD episodes draw a novel instance from :data:`SPOONS` (long or short handle, a shovel
    with a flat wide head, a thicker handle).
    """

    name = "handover"
    time_limit_s = 50.0
    settle_s = 1.0
    instances: ClassVar[Mapping[str, Mapping[str, object]]] = {"spoon": SPOONS}

    def demo_placement(self) -> Placement:
        return {"spoon": ObjectPlacement((0.06, -0.15), -np.pi / 2)}

    def build_scene(self, placement: Placement) -> SceneSpec:
        s = placement["spoon"]
        return SceneSpec(bodies=(spoon("spoon", s.xy_m, s.yaw_rad, SPOONS[s.variant]),))

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (GroundingLabel("spoon", ("spoon", "shovel", "scoop")),)

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        shape = SPOONS[placement["spoon"].variant]
        with sim.privileged("evaluator"):
            T = sim.object_pose("spoon")
            touching = arms_touching(sim, "spoon")
        centre = (T @ np.array([footprint_centre_x(shape), 0.0, 0.0, 1.0]))[:2]
        distance = float(np.linalg.norm(centre - TARGET_XY_M))
        yaw = float(np.arctan2(T[1, 0], T[0, 0]))
        yaw_error = float(np.rad2deg(abs(np.angle(np.exp(1j * (yaw - TARGET_AXIS_YAW_RAD))))))
        tilt = float(np.degrees(tilt_rad(T)))
        height = float(T[2, 3])
        checks = {
            f"centre {distance * 100:.1f} cm from the target (max {TARGET_RADIUS_M * 100:.0f} cm)": distance
            <= TARGET_RADIUS_M,
            f"axis {yaw_error:.0f} deg off (max {MAX_YAW_ERROR_DEG:.0f})": yaw_error <= MAX_YAW_ERROR_DEG,
            f"resting at {height * 100:.1f} cm, tilt {tilt:.0f} deg": height <= REST_HEIGHT_M
            and tilt <= MAX_TILT_DEG,
            "released" if not touching else f"still touched by {', '.join(touching)}": not touching,
        }
        ok = all(checks.values())
        failed = [k for k, v in checks.items() if not v]
        reason = "; ".join(checks) if ok else "; ".join(failed)
        metrics = {
            "distance_m": distance,
            "yaw_error_deg": yaw_error,
            "tilt_deg": tilt,
            "height_m": height,
            "touching_arms": float(len(touching)),
        }
        return Outcome(ok, ("spoon placed: " if ok else "spoon not placed: ") + reason, metrics)

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return handover_demo_script(poses)

    @property
    def interference(self) -> InterferenceSpec:
        return InterferenceSpec(body="spoon", carried=(), arm="right")


def arms_touching(sim: Simulation, body: str) -> tuple[str, ...]:
    """Which arms (``left``/``right``) have a geom in contact with ``body``.

    Reads the simulator's contacts: call it only inside ``sim.privileged("evaluator")``.
    """
    model, data = sim.model, sim.data
    target = model.body(body).id
    arms: set[str] = set()
    for i in range(data.ncon):
        contact = data.contact[i]
        b1, b2 = model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]
        if target not in (b1, b2):
            continue
        other = b2 if b1 == target else b1
        root = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.body_rootid[other]) or ""
        arms.update(p.rstrip("/") for p in ARM_PREFIXES if root.startswith(p))
    return tuple(sorted(arms))


# --------------------------------------------------------------------------- the teacher

GRASP_Z_M = 0.029  # TCP height of a handle grasp: the tilted pads end 3 mm above the table
GRASP_TILT_RAD = np.deg2rad(45.0)  # approach pitched 45 deg down from the horizontal, along the handle
RIGHT_GRASP_OFFSET_M = 0.075  # right grasp: this far from the footprint centre towards the handle end
LEFT_GRASP_OFFSET_M = 0.005  # left grasp: this far from the footprint centre, near the head
PREGRASP_BACKOFF_M = 0.08
LIFT_M = 0.12
MEET_RIGHT_M = np.array([0.06, -0.04, 0.15])  # right TCP over the table centre during the handover
RETREAT_M = 0.08
PLACE_RELEASE_GAP_M = 0.003
HOVER_M = 0.08
WITHDRAW_M = 0.10


def grasp_rotation(axis_xy: Array) -> Array:
    """Tool orientation (3, 3) of a handle grasp reaching over the end ``axis_xy`` points at.

    The approach (tool z) runs horizontally along ``-axis_xy`` and 45 deg down; the fingers
    close across the handle (tool y, chosen along +world x, the arms' natural wrist branch).
    """
    a = np.array([axis_xy[0], axis_xy[1], 0.0])
    a /= np.linalg.norm(a)
    z = -np.sin(GRASP_TILT_RAD) * a + np.array([0.0, 0.0, -np.cos(GRASP_TILT_RAD)])
    y = np.array([-a[1], a[0], 0.0])
    y = y if y[0] >= 0 else -y
    return np.column_stack([np.cross(y, z), y, z])


def handover_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's handover from the spoon's true pose (4, 4)."""
    T_spoon = poses["spoon"]
    axis = T_spoon[:2, 0] / np.linalg.norm(T_spoon[:2, 0])  # head -> handle end
    centre = (T_spoon @ np.array([footprint_centre_x(SPOONS["demo"]), 0.0, 0.0, 1.0]))[:2]
    up = np.array([0.0, 0.0, 1.0])
    demo_axis = np.array([np.cos(TARGET_AXIS_YAW_RAD), np.sin(TARGET_AXIS_YAW_RAD)])
    a3 = np.array([*demo_axis, 0.0])
    R_right = grasp_rotation(axis)  # reaches over the handle end (towards the right arm)
    R_meet_right = grasp_rotation(demo_axis)
    R_left = grasp_rotation(-demo_axis)  # reaches over the head (from the left arm's side)
    back_r, back_l = -R_right[:, 2], -R_left[:, 2]
    grasp_r = np.array([*(centre + RIGHT_GRASP_OFFSET_M * axis), GRASP_Z_M])
    grasp_l = MEET_RIGHT_M - (RIGHT_GRASP_OFFSET_M - LEFT_GRASP_OFFSET_M) * a3
    place_l = np.array([*(TARGET_XY_M + LEFT_GRASP_OFFSET_M * demo_axis), GRASP_Z_M + PLACE_RELEASE_GAP_M])
    T = make_transform
    return [
        Hold(0.5),
        MoveTo({"right": T(grasp_r + PREGRASP_BACKOFF_M * back_r, R_right)}, 2.0),  # approach_spoon
        Hold(0.4),
        MoveTo({"right": T(grasp_r, R_right)}, 1.2),  # grasp_spoon
        Hold(0.3),
        Grip({"right": True}, 0.8),
        MoveTo({"right": T(grasp_r + LIFT_M * up, R_right)}, 1.2),  # lift_spoon
        Hold(0.4),
        MoveTo(  # bring_together
            {
                "right": T(MEET_RIGHT_M, R_meet_right),
                "left": T(grasp_l + PREGRASP_BACKOFF_M * back_l, R_left),
            },
            2.4,
        ),
        Hold(0.4),
        MoveTo({"left": T(grasp_l, R_left)}, 1.2),  # handover: the left closes, then the right opens
        Hold(0.3),
        Grip({"left": True}, 0.8),
        Grip({"right": False}, 0.8),
        MoveTo({"right": T(MEET_RIGHT_M + RETREAT_M * -R_meet_right[:, 2], R_meet_right)}, 1.2),  # retreat
        Hold(0.4),
        MoveTo({"left": T(place_l + HOVER_M * up, R_left)}, 2.2),  # carry_spoon
        Hold(0.3),
        MoveTo({"left": T(place_l, R_left)}, 1.2),  # place_spoon
        Hold(0.3),
        Grip({"left": False}, 0.8),
        MoveTo({"left": T(place_l + WITHDRAW_M * back_l, R_left)}, 1.0),  # withdraw_left
        Hold(0.5),
    ]


TASK = HandoverTask
