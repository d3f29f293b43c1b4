"""Unscrew: the left arm holds an upright bottle, the right arm unscrews and lifts off its cap.

The bottle is articulated: its cap is a child body on a hinge (turn) and a slide (lift)
joint about the bottle's axis. While the thread is engaged, a joint-coupling equality
``bottle/thread`` ties the lift to the turn (``slide = THREAD_PITCH_M_PER_RAD * hinge``),
the hinge cannot turn below 0 (the cap is screwed home) and its friction gives the
thread resistance, so the cap cannot be pulled off before it is turned. Once the cap
has turned :data:`THREAD_END_RAD` (about 92 deg) the thread ends:
:meth:`UnscrewTask.physics_hook` switches the coupling off and the slide is free (up to
:data:`SLIDE_RANGE_M`).

Reach: the right arm reaches a top-down cap grasp only for y <= -0.17..-0.20 m and the
left arm's side grasp only y >= -0.23 m, so the demonstrator stood the bottle at
:data:`DEMO_XY` (reachable by both). Trials start the bottle anywhere in a square of
+-8 cm (yaw +-30 deg) around :data:`START_XY`, 8 cm towards the left arm: the left arm
grasps it there, lifts it and sets it down where the demo had it (a state-invariant
skill whose bridge carries the bottle), then the right arm unscrews the cap.

Novel (OOD) bottles differ in body radius (+-27 %), section (square) or cap radius
(+30 %), not in height: Eq. 7 as implemented (``adaptation.adapt_pose``) moves a goal by
the centroid's height change *and* scales its height by the size ratio, which puts a cap
grasp of a 27 %-taller bottle ~2 cm too high (and of a shorter one onto its shoulder).

Success (judged from the simulator at the end of the episode): the cap has turned past
the thread's end (hinge >= :data:`THREAD_END_RAD`) and has been lifted at least
:data:`SUCCESS_LIFT_M` (2 cm) along its slide joint off the bottle's neck.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from vlbc.compiler.geometry import Array, make_transform, matrix_to_quat, rot_z, tilt_rad
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import GeomSpec, SceneSpec
from vlbc.runtime.sim.tasks import objects
from vlbc.runtime.sim.tasks.base import (
    GroundingLabel,
    ObjectPlacement,
    Outcome,
    Placement,
    Task,
    jitter_placement,
    pick_variant,
)
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo, side_grasp_rotation

THREAD_PITCH_M_PER_RAD = 0.001
THREAD_END_RAD = 1.6
SLIDE_RANGE_M = 0.06
SUCCESS_LIFT_M = 0.02
HINGE_FRICTION_NM = 0.08
HINGE_DAMPING = 0.02
HINGE_ARMATURE = 0.001
SLIDE_DAMPING = 2.0
SLIDE_ARMATURE_KG = 0.5  # gives the soft thread coupling a stiffness that holds a pull of a few N
NECK_GAP_M = 0.013  # visible neck between the body's shoulder and the cap
NECK_RADIUS_M = 0.014
BODY_WALL_M = 0.004
CAP_RGBA = (0.1, 0.55, 0.25, 1.0)
BODY_RGBA = (0.85, 0.9, 0.95, 1.0)

DEMO_XY = (0.06, -0.215)
START_XY = (0.06, -0.135)


@dataclass(frozen=True)
class ScrewBottleShape:
    """A capped bottle: body radius (half-width when square), body height, wall sides, cap size."""

    radius_m: float
    body_height_m: float
    cap_radius_m: float = 0.02
    cap_height_m: float = 0.022
    sides: int = 16
    mass_kg: float = 0.35

    @property
    def cap_bottom_m(self) -> float:
        """Height of the cap's underside above the table (screwed home)."""
        return self.body_height_m + NECK_GAP_M

    @property
    def height_m(self) -> float:
        """Total height, cap included."""
        return self.cap_bottom_m + self.cap_height_m


SCREW_BOTTLES: dict[str, ScrewBottleShape] = {
    "demo": ScrewBottleShape(0.033, 0.095),
    "fat": ScrewBottleShape(0.042, 0.095, mass_kg=0.45),  # body radius +27 %
    "slim": ScrewBottleShape(0.024, 0.095, cap_radius_m=0.017, mass_kg=0.3),  # body radius -27 %
    "square": ScrewBottleShape(0.030, 0.095, sides=4),  # square section
    "big_cap": ScrewBottleShape(0.038, 0.095, cap_radius_m=0.026),  # cap radius +30 %
}


def _ring(
    radius_m: float,
    height_m: float,
    z0_m: float,
    wall_m: float,
    sides: int,
    mass_kg: float,
    rgba: tuple[float, float, float, float],
    friction: float = 1.0,
) -> tuple[GeomSpec, ...]:
    """``sides`` wall boxes of a prism of outer ``radius_m`` between z0 and z0 + height."""
    half_width = radius_m * np.tan(np.pi / sides) + 0.0005
    return tuple(
        GeomSpec(
            "box",
            (wall_m / 2, half_width, height_m / 2),
            pos=(
                (radius_m - wall_m / 2) * np.cos(phi),
                (radius_m - wall_m / 2) * np.sin(phi),
                z0_m + height_m / 2,
            ),
            yaw_rad=float(phi),
            mass_kg=mass_kg / sides,
            rgba=rgba,
            friction=friction,
        )
        for phi in np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    )


@dataclass(frozen=True)
class ScrewBottle:
    """Scene element: a free bottle body with a cap on hinge + slide joints (the thread)."""

    name: str
    xy_m: tuple[float, float]
    yaw_rad: float
    shape: ScrewBottleShape

    @property
    def hinge(self) -> str:
        return f"{self.name}/cap_hinge"

    @property
    def slide(self) -> str:
        return f"{self.name}/cap_slide"

    @property
    def thread(self) -> str:
        return f"{self.name}/thread"

    def body_geoms(self) -> tuple[GeomSpec, ...]:
        s = self.shape
        walls = objects.container_geoms(
            s.radius_m, s.body_height_m, BODY_WALL_M, 0.8 * s.mass_kg, BODY_RGBA, s.sides
        )
        top_size = (
            (s.radius_m - 0.002, s.radius_m - 0.002, 0.002) if s.sides == 4 else (s.radius_m - 0.002, 0.002)
        )
        top = GeomSpec(
            "box" if s.sides == 4 else "cylinder",
            top_size,
            pos=(0.0, 0.0, s.body_height_m - 0.002),
            mass_kg=0.1 * s.mass_kg,
            rgba=BODY_RGBA,
        )
        neck = GeomSpec(
            "cylinder",
            (NECK_RADIUS_M, (NECK_GAP_M + 0.01) / 2),
            pos=(0.0, 0.0, s.body_height_m + (NECK_GAP_M + 0.01) / 2 - 0.002),
            mass_kg=0.1 * s.mass_kg,
            rgba=BODY_RGBA,
        )
        return (*walls, top, neck)

    def cap_geoms(self) -> tuple[GeomSpec, ...]:
        s = self.shape
        knurl = _ring(s.cap_radius_m, s.cap_height_m, 0.0, 0.005, 16, 0.02, CAP_RGBA, friction=1.5)
        top = GeomSpec(
            "cylinder",
            (s.cap_radius_m - 0.002, 0.002),
            pos=(0.0, 0.0, s.cap_height_m - 0.002),
            mass_kg=0.01,
            rgba=CAP_RGBA,
            friction=1.5,
        )
        return (*knurl, top)

    def xml(self) -> str:
        s = self.shape
        q = " ".join(f"{v:.6g}" for v in matrix_to_quat(rot_z(self.yaw_rad)))
        body = "\n".join(g.xml(f"{self.name}/g{i}") for i, g in enumerate(self.body_geoms()))
        cap = "\n".join(g.xml(f"{self.name}/cap_g{i}") for i, g in enumerate(self.cap_geoms()))
        return (
            f'<body name="{self.name}" pos="{self.xy_m[0]:.6g} {self.xy_m[1]:.6g} 0.0005" quat="{q}">\n'
            f'<joint type="free" name="{self.name}/free"/>\n{body}\n'
            f'<body name="{self.name}/cap" pos="0 0 {s.cap_bottom_m:.6g}">\n'
            f'<joint name="{self.hinge}" type="hinge" axis="0 0 1" range="0 6.3" damping="{HINGE_DAMPING}" '
            f'frictionloss="{HINGE_FRICTION_NM}" armature="{HINGE_ARMATURE}"/>\n'
            f'<joint name="{self.slide}" type="slide" axis="0 0 1" range="0 {SLIDE_RANGE_M}" '
            f'damping="{SLIDE_DAMPING}" armature="{SLIDE_ARMATURE_KG}"/>\n{cap}\n</body>\n</body>'
        )

    def thread_xml(self) -> str:
        """The joint coupling of the engaged thread: slide = pitch * hinge."""
        return (
            f'<joint name="{self.thread}" joint1="{self.slide}" joint2="{self.hinge}" '
            f'polycoef="0 {THREAD_PITCH_M_PER_RAD} 0 0 0" solref="0.005 1" solimp="0.999 0.9999 0.0005"/>'
        )


def cap_state(sim: Simulation, name: str = "bottle") -> tuple[float, float]:
    """(hinge angle, slide travel) of the cap: world physics, for the hook and the evaluator."""
    hinge = float(sim.data.qpos[sim.model.joint(f"{name}/cap_hinge").qposadr[0]])
    slide = float(sim.data.qpos[sim.model.joint(f"{name}/cap_slide").qposadr[0]])
    return hinge, slide


def engage_thread(sim: Simulation, name: str = "bottle") -> None:
    """The thread: engaged while the cap has turned less than THREAD_END_RAD (world physics)."""
    hinge, _ = cap_state(sim, name)
    sim.data.eq_active[sim.model.equality(f"{name}/thread").id] = hinge < THREAD_END_RAD


class UnscrewTask(Task):
    """Capped bottle on the table; the left arm brings it to the demo spot and holds it.

    OOD episodes draw a novel bottle (fat, slim, square body, big cap) from
    :data:`SCREW_BOTTLES`.
    """

    name = "unscrew"
    time_limit_s = 50.0
    settle_s = 1.0
    jitter_m = 0.08
    jitter_yaw_rad = np.deg2rad(30.0)

    def demo_placement(self) -> Placement:
        return {"bottle": ObjectPlacement(DEMO_XY, 0.0)}

    def sample_placement(self, rng: np.random.Generator, setting: str) -> Placement:
        start = ObjectPlacement(START_XY, 0.0)
        p = jitter_placement(rng, start, self.jitter_m, self.jitter_yaw_rad)
        return {"bottle": replace(p, variant=pick_variant(rng, setting, SCREW_BOTTLES))}

    def element(self, placement: Placement) -> ScrewBottle:
        b = placement["bottle"]
        return ScrewBottle("bottle", b.xy_m, b.yaw_rad, SCREW_BOTTLES[b.variant])

    def build_scene(self, placement: Placement) -> SceneSpec:
        bottle = self.element(placement)
        return SceneSpec(bodies=(bottle,), equalities=(bottle.thread_xml(),))

    def physics_hook(self, sim: Simulation) -> None:
        engage_thread(sim)

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            hinge, slide = cap_state(sim)
            T = sim.object_pose("bottle")
        tilt = float(np.degrees(tilt_rad(T)))
        turned, lifted = hinge >= THREAD_END_RAD, slide >= SUCCESS_LIFT_M
        ok = turned and lifted
        reason = (
            f"cap turned {np.degrees(hinge):.0f} deg (thread ends at {np.degrees(THREAD_END_RAD):.0f}), "
            f"lifted {slide * 1000:.0f} mm (need {SUCCESS_LIFT_M * 1000:.0f}); bottle tilt {tilt:.0f} deg"
        )
        return Outcome(ok, reason, {"cap_turn_rad": hinge, "cap_lift_m": slide, "bottle_tilt_deg": tilt})

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (GroundingLabel("bottle", ("bottle",)),)

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return unscrew_demo_script(poses)


_side_rotation = side_grasp_rotation


def top_rotation(psi_rad: float) -> Array:
    """Tool orientation (3, 3) pointing down (z = -z world), fingers closing along yaw ``psi``."""
    z = np.array([0.0, 0.0, -1.0])
    y = np.array([np.cos(psi_rad), np.sin(psi_rad), 0.0])
    return np.column_stack([np.cross(y, z), y, z])


LEFT_GRASP_Z_M = 0.06
LEFT_GRASP_BACK_M = 0.008  # the TCP stops this short of the axis (reach); the pads still straddle it
LEFT_PREGRASP_M = 0.10
BOTTLE_LIFT_M = 0.03
CAP_GRASP_ABOVE_CENTER_M = 0.006
CAP_PREGRASP_M = 0.06
CAP_PSI0_RAD = np.deg2rad(-74.0)  # fingers across the camera's line of sight: the cap stays visible
TWIST_RAD = 2.3
CAP_LIFT_M = 0.045
TURN_DOWN_OFFSET_M = np.array([-0.04, -0.04, 0.03])


def cap_pregrasp(shape: ScrewBottleShape, xy_m: Array) -> Array:
    """TCP position (3,) above the cap of a bottle standing at ``xy_m`` (2,) where the right arm
    starts its downward approach."""
    cap_z = shape.cap_bottom_m + shape.cap_height_m / 2 + CAP_GRASP_ABOVE_CENTER_M
    return np.array([xy_m[0], xy_m[1], cap_z + CAP_PREGRASP_M])


def cap_unscrew_steps(shape: ScrewBottleShape, xy_m: Array) -> list[DemoStep]:
    """The right arm's cap skills on a standing bottle: approach, grasp, twist, lift."""
    T = make_transform
    pre_r = cap_pregrasp(shape, xy_m)
    grasp_r = pre_r - np.array([0.0, 0.0, CAP_PREGRASP_M])
    R0 = top_rotation(CAP_PSI0_RAD)
    R1 = top_rotation(CAP_PSI0_RAD + TWIST_RAD)
    twisted = grasp_r + np.array([0.0, 0.0, THREAD_PITCH_M_PER_RAD * TWIST_RAD])
    return [
        MoveTo({"right": T(pre_r, R0)}, 1.4),  # approach_cap
        Hold(0.4),
        MoveTo({"right": T(grasp_r, R0)}, 1.2),  # grasp_cap
        Hold(0.3),
        Grip({"right": True}, 0.8),
        MoveTo({"right": T(twisted, R1)}, 2.6),  # twist_cap
        Hold(0.4),
        MoveTo({"right": T(twisted + np.array([0.0, 0.0, CAP_LIFT_M]), R1)}, 1.4),  # lift_cap
        Hold(0.8),
    ]


def unscrew_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher: left grasps, lifts and sets the bottle down; right grasps the cap, twists, lifts."""
    shape = SCREW_BOTTLES["demo"]
    T = make_transform
    R_left = _side_rotation(np.array([0.0, -1.0, 0.0]))
    xy = poses["bottle"][:2, 3]
    grasp_l = np.array([xy[0], xy[1] + LEFT_GRASP_BACK_M, LEFT_GRASP_Z_M])
    pre_l = grasp_l + np.array([0.0, 0.0, LEFT_PREGRASP_M])  # from above: no sweep across the table
    up_l = grasp_l + np.array([0.0, 0.0, BOTTLE_LIFT_M])
    pre_r = cap_pregrasp(shape, xy)
    R0 = top_rotation(CAP_PSI0_RAD)
    return [
        Hold(0.5),
        MoveTo({"left": T(pre_l, R_left)}, 2.0),  # approach_bottle
        Hold(0.4),
        MoveTo({"left": T(grasp_l, R_left)}, 1.4),  # grasp_bottle
        Hold(0.3),
        Grip({"left": True}, 0.8),
        MoveTo({"left": T(up_l, R_left)}, 1.2),  # lift_bottle
        Hold(0.4),
        MoveTo(
            {"left": T(grasp_l, R_left), "right": T(pre_r + TURN_DOWN_OFFSET_M, R0)}, 3.0
        ),  # present_bottle
        Hold(0.4),
        *cap_unscrew_steps(shape, xy),
    ]


TASK = UnscrewTask
