"""Pressing: the right arm presses a pump bottle's head while the left arm holds a cup under its nozzle.

The pump bottle is articulated: a heavy free body (bottle + neck) with a child head
(cap + horizontal nozzle) on a spring-loaded slide joint (``pump/head``, travel
:data:`HEAD_TRAVEL_M`, stiffness :data:`HEAD_STIFFNESS_N_M`, preloaded against its upper
stop, so it returns when released and about 10 N press it down fully). The nozzle
points along the bottle's +y; its footprint makes the bottle elongated, so its yaw is
estimated (Alg. 1, the narrow nozzle end is the front).

The demo: the left arm side-grasps the cup, lifts it slightly and carries it under the
nozzle outlet; the right arm comes from above, grips the head's cap with its pads and,
once the cup is in place, pushes the head down and keeps it down.

Success, judged from sim state at episode end (privileged, :meth:`PressingTask.evaluate`):

- the head is pressed at least :data:`PRESS_THRESHOLD_M` (12 mm of its 25 mm travel)
  below its rest position, measured in the bottle's frame;
- the cup's opening lies under the nozzle outlet: the outlet's xy is within the cup's
  inner radius less :data:`OPENING_MARGIN_M` (5 mm) of the rim centre, the outlet is
  above the cup's floor, and the cup stands upright (tilt below :data:`MAX_CUP_TILT_DEG`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from vlbc.compiler.geometry import (
    Array,
    invert_transform,
    make_transform,
    matrix_to_quat,
    rot_x,
    rot_z,
    tilt_rad,
)
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, SceneSpec
from vlbc.runtime.sim.tasks import objects
from vlbc.runtime.sim.tasks.base import (
    GroundingLabel,
    InterferenceSpec,
    ObjectPlacement,
    Outcome,
    Placement,
    Task,
)
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo, side_grasp_rotation

# --- success thresholds -----------------------------------------------------------------------
PRESS_THRESHOLD_M = 0.012
OPENING_MARGIN_M = 0.005
MAX_CUP_TILT_DEG = 25.0

# --- the pump's mechanism ---------------------------------------------------------------------
HEAD_TRAVEL_M = 0.025
HEAD_STIFFNESS_N_M = 400.0
HEAD_PRELOAD_M = 0.004  # spring reference above the upper stop: ~1.6 N hold the head up
HEAD_DAMPING_N_S_M = 4.0
CUP_WALL_M = 0.004


# --- object records ---------------------------------------------------------------------------
@dataclass(frozen=True)
class PumpShape:
    """A pump bottle: body radius (half-width when square), vertical scale, section.

    The demo bottle's heights (body 0.105 m, neck to 0.14 m, cap 0.15-0.17 m, nozzle at
    0.158 m) are multiplied by ``height_scale``; the nozzle outlet lies
    :data:`NOZZLE_REACH_M` from the axis whatever the body.
    """

    radius_m: float
    height_scale: float = 1.0
    square: bool = False


@dataclass(frozen=True)
class CupShape:
    """An open cup: outer radius and height."""

    radius_m: float
    height_m: float


PUMPS: dict[str, PumpShape] = {
    "demo": PumpShape(0.032),
    "slim": PumpShape(0.024),  # -25 % radius
    "wide": PumpShape(0.040),  # +25 % radius
    "square": PumpShape(0.030, square=True),  # square section
}

CUPS: dict[str, CupShape] = {
    "demo": CupShape(0.032, 0.08),
    "tall": CupShape(0.032, 0.10),  # +25 % height
    "short": CupShape(0.032, 0.06),  # -25 % height
    "wide": CupShape(0.042, 0.08),  # +31 % radius
}

BODY_HEIGHT_M = 0.105
NECK_TOP_M = 0.14
NECK_RADIUS_M = 0.011
CAP_BOTTOM_M = 0.15
CAP_HEIGHT_M = 0.02
CAP_RADIUS_M = 0.016
NOZZLE_Z_M = 0.008  # nozzle centre above the cap bottom (demo scale)
NOZZLE_HALF_M = 0.005  # half of the nozzle's square section
NOZZLE_REACH_M = 0.092  # outlet distance from the axis: a wide cup clears a wide bottle
TIP_HALF_Z_M = 0.006
PUMP_MASS_KG = 0.45
WHITE = (0.92, 0.92, 0.88, 1.0)
GREEN = (0.2, 0.65, 0.35, 1.0)
CUP_RGBA = (0.25, 0.4, 0.85, 1.0)


def _vec(values: Sequence[float]) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def pump_height_m(shape: PumpShape) -> float:
    """Height of the head's top at rest."""
    return (CAP_BOTTOM_M + CAP_HEIGHT_M) * shape.height_scale


def outlet_local_m(shape: PumpShape) -> Array:
    """The nozzle outlet (3,) in the head's frame (origin at the cap's bottom)."""
    s = shape.height_scale
    return np.array([0.0, NOZZLE_REACH_M, NOZZLE_Z_M * s - NOZZLE_HALF_M - 2 * TIP_HALF_Z_M])


@dataclass(frozen=True)
class PumpBottle:
    """A scene element: the bottle (free joint ``<name>/free``) with its sprung head ``<name>/head``."""

    name: str
    shape: PumpShape
    xy_m: tuple[float, float]
    yaw_rad: float

    def body_geoms(self) -> tuple[GeomSpec, ...]:
        """Bottle and neck, in the bottle's frame (base at z = 0)."""
        s, r = self.shape.height_scale, self.shape.radius_m
        h = BODY_HEIGHT_M * s
        mass = PUMP_MASS_KG - 0.03
        if self.shape.square:
            body = GeomSpec("box", (r, r, h / 2), pos=(0.0, 0.0, h / 2), mass_kg=mass, rgba=WHITE)
        else:
            body = GeomSpec("cylinder", (r, h / 2), pos=(0.0, 0.0, h / 2), mass_kg=mass, rgba=WHITE)
        neck_half = (NECK_TOP_M * s - h) / 2
        neck = GeomSpec(
            "cylinder", (NECK_RADIUS_M, neck_half), pos=(0.0, 0.0, h + neck_half), mass_kg=0.03, rgba=WHITE
        )
        return body, neck

    def head_geoms(self) -> tuple[GeomSpec, ...]:
        """Stem, cap, nozzle and outlet tip, in the head's frame (origin at the cap's bottom)."""
        s = self.shape.height_scale
        cap_half = CAP_HEIGHT_M * s / 2
        stem_len = (CAP_BOTTOM_M - NECK_TOP_M) * s + 0.02
        nozzle_len = NOZZLE_REACH_M - CAP_RADIUS_M + NOZZLE_HALF_M
        z_n = NOZZLE_Z_M * s
        return (
            GeomSpec(
                "cylinder", (0.006, stem_len / 2), pos=(0.0, 0.0, -stem_len / 2), mass_kg=0.004, rgba=WHITE
            ),
            GeomSpec(
                "cylinder", (CAP_RADIUS_M, cap_half), pos=(0.0, 0.0, cap_half), mass_kg=0.015, rgba=GREEN
            ),
            GeomSpec(
                "box",
                (NOZZLE_HALF_M, nozzle_len / 2, NOZZLE_HALF_M),
                pos=(0.0, CAP_RADIUS_M - NOZZLE_HALF_M + nozzle_len / 2, z_n),
                mass_kg=0.006,
                rgba=GREEN,
            ),
            GeomSpec(
                "box",
                (NOZZLE_HALF_M, NOZZLE_HALF_M, TIP_HALF_Z_M),
                pos=(0.0, NOZZLE_REACH_M, z_n - NOZZLE_HALF_M - TIP_HALF_Z_M),
                mass_kg=0.002,
                rgba=GREEN,
            ),
        )

    def xml(self) -> str:
        """The ``<body>``: free bottle, child head on a sprung slide joint along the bottle's +z."""
        n = self.name
        body = "\n".join(g.xml(f"{n}/g{i}") for i, g in enumerate(self.body_geoms()))
        head = "\n".join(g.xml(f"{n}/head/g{i}") for i, g in enumerate(self.head_geoms()))
        cap_z = CAP_BOTTOM_M * self.shape.height_scale
        quat = _vec(matrix_to_quat(rot_z(self.yaw_rad)))
        return (
            f'<body name="{n}" pos="{_vec((*self.xy_m, 0.0005))}" quat="{quat}">\n'
            f'<joint type="free" name="{n}/free"/>\n{body}\n'
            f'<body name="{n}/head" pos="0 0 {cap_z:.6g}">\n'
            f'<joint name="{n}/head" type="slide" axis="0 0 1" range="{-HEAD_TRAVEL_M:.4g} 0" '
            f'stiffness="{HEAD_STIFFNESS_N_M:.4g}" springref="{HEAD_PRELOAD_M:.4g}" '
            f'damping="{HEAD_DAMPING_N_S_M:.4g}" armature="0.002"/>\n{head}\n</body>\n</body>'
        )


def cup(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: CupShape) -> BodySpec:
    """An open, hollow cup standing upright."""
    geoms = objects.container_geoms(shape.radius_m, shape.height_m, CUP_WALL_M, 0.1, CUP_RGBA)
    return BodySpec(name, geoms, (xy_m[0], xy_m[1], 0.0005), yaw_rad)


# --- the task -----------------------------------------------------------------------------------
class PressingTask(Task):
    """Pump bottle + cup; placements jittered ±8 cm, ±30°.

    OOD episodes draw a novel pump bottle (slim, wide, square) and a novel cup (tall,
    short, wide) from :data:`PUMPS` and :data:`CUPS`.
    """

    name = "pressing"
    time_limit_s = 40.0
    settle_s = 1.5
    instances: ClassVar[Mapping[str, Mapping[str, object]]] = {"pump": PUMPS, "cup": CUPS}

    def demo_placement(self) -> Placement:
        return {
            "pump": ObjectPlacement((0.06, -0.12), 0.0),
            "cup": ObjectPlacement((0.06, 0.18), 0.0),
        }

    def build_scene(self, placement: Placement) -> SceneSpec:
        p, c = placement["pump"], placement["cup"]
        return SceneSpec(
            bodies=(
                PumpBottle("pump", PUMPS[p.variant], p.xy_m, p.yaw_rad),
                cup("cup", c.xy_m, c.yaw_rad, CUPS[c.variant]),
            )
        )

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        pump_shape, cup_shape = PUMPS[placement["pump"].variant], CUPS[placement["cup"].variant]
        with sim.privileged("evaluator"):
            T_pump = sim.object_pose("pump")
            T_head = sim.object_pose("pump/head")
            T_cup = sim.object_pose("cup")
        rest_z = CAP_BOTTOM_M * pump_shape.height_scale
        travel = float(rest_z - (invert_transform(T_pump) @ T_head)[2, 3])
        outlet = (T_head @ np.array([*outlet_local_m(pump_shape), 1.0]))[:3]
        rim = (T_cup @ np.array([0.0, 0.0, cup_shape.height_m, 1.0]))[:3]
        offset = float(np.linalg.norm(outlet[:2] - rim[:2]))
        allowed = cup_shape.radius_m - CUP_WALL_M - OPENING_MARGIN_M
        tilt = float(np.degrees(tilt_rad(T_cup)))
        above_floor = bool(outlet[2] > T_cup[2, 3] + CUP_WALL_M)
        pressed = travel >= PRESS_THRESHOLD_M
        under = offset <= allowed and above_floor and tilt <= MAX_CUP_TILT_DEG
        reason = (
            f"head pressed {travel * 1000:.1f} mm (need {PRESS_THRESHOLD_M * 1000:.0f}); outlet "
            f"{offset * 1000:.1f} mm from the cup's centre (allowed {allowed * 1000:.0f}), "
            f"{'above' if above_floor else 'below'} its floor, cup tilted {tilt:.0f} deg"
        )
        metrics = {"head_travel_m": travel, "outlet_offset_m": offset, "cup_tilt_deg": tilt}
        return Outcome(pressed and under, reason, metrics)

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (
            GroundingLabel("pump", ("pump", "dispenser", "soap")),
            GroundingLabel("cup", ("cup", "glass")),
        )

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return pressing_demo_script(poses)

    @property
    def interference(self) -> InterferenceSpec:
        return InterferenceSpec(body="cup", carried=(), arm="left")


# --- the teacher ----------------------------------------------------------------------------------

TOP_DOWN = np.column_stack([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
"""Tool pointing down (z = -z_world), fingers closing along world x, so they straddle the nozzle."""

CAP_APPROACH_TILT_RAD = np.deg2rad(50.0)
"""The right arm's cap grasp leans its approach from straight down towards the nozzle (+y): a
vertical tool over the bottle is only reachable from home through an elbow singularity."""
R_CAP = rot_x(CAP_APPROACH_TILT_RAD) @ TOP_DOWN

CUP_BACKOFF_M = 0.10
CUP_LIFT_M = 0.025
CUP_GRASP_FRACTION = 0.69  # of the cup height: a side grasp lower than ~4 cm puts the wrist on the table
CUP_HOLD_Z_M = 0.085  # TCP height under the nozzle: rim ~2 cm below the pressed nozzle
CAP_BACKOFF_M = 0.07  # pre-grasp distance back along the approach before closing around the cap
PRESS_DEPTH_M = 0.022


def pressing_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's pressing: grasp the cup and the cap, bring the cup under the nozzle, press."""
    shape, cup_shape = PUMPS["demo"], CUPS["demo"]
    T_pump, cup_xy = poses["pump"], poses["cup"][:2, 3]
    R_pump = T_pump[:3, :3]
    yaw = float(np.arctan2(R_pump[1, 0], R_pump[0, 0]))
    head_xy = T_pump[:2, 3]
    outlet_xy = (T_pump @ np.array([0.0, NOZZLE_REACH_M, 0.0, 1.0]))[:2]
    R_right = rot_z(yaw) @ R_CAP
    R_left = side_grasp_rotation(np.array([0.0, -1.0, 0.0]))
    cap_mid = (CAP_BOTTOM_M + CAP_HEIGHT_M / 2) * shape.height_scale
    grasp_r = np.array([*head_xy, cap_mid])
    hover_r = grasp_r - CAP_BACKOFF_M * R_right[:, 2]
    press_r = grasp_r - np.array([0.0, 0.0, PRESS_DEPTH_M])
    grasp_l = np.array([*cup_xy, CUP_GRASP_FRACTION * cup_shape.height_m])
    pre_l = grasp_l + np.array([0.0, CUP_BACKOFF_M, 0.0])
    lift_l = grasp_l + np.array([0.0, 0.0, CUP_LIFT_M])
    hold_l = np.array([*outlet_xy, CUP_HOLD_Z_M])
    T = make_transform
    return [
        Hold(0.5),
        MoveTo({"left": T(pre_l, R_left), "right": T(hover_r, R_right)}, 2.2),
        Hold(0.4),
        MoveTo({"left": T(grasp_l, R_left), "right": T(grasp_r, R_right)}, 1.4),
        Hold(0.3),
        Grip({"left": True, "right": True}, 0.8),
        MoveTo({"left": T(lift_l, R_left)}, 1.0),
        Hold(0.4),
        MoveTo({"left": T(hold_l, rot_z(yaw) @ R_left)}, 2.4),
        Hold(0.5),
        MoveTo({"right": T(press_r, R_right)}, 1.2),
        Hold(1.5),
    ]


TASK = PressingTask
