"""Tool-use funnel: the right arm puts a funnel onto an open bottle, the left arm pours through it.

A long-horizon task in three stages. The funnel stands in a heavy holder near the right
arm, its spout down; the open, empty bottle (heavy, 0.4 kg) stands near the middle of the
table; the mug with :data:`N_PARTICLES` particles of "water" stands near the left arm.
The right arm side-grasps the funnel at its cylindrical collar, lifts it out of the
holder, carries it above the bottle (a state-conditioned skill referencing the bottle),
lowers the spout into the bottle's mouth and lets go: the funnel's cone rests on the
rim by gravity and contact. While the right arm retreats, the left arm (which grasped
and lifted the mug meanwhile) brings the mug above the funnel and tilts it to pour.

Success (judged from simulator state after the episode and a settling time), all of:

* the funnel sits on the bottle mouth: its spout tip, expressed in the bottle's frame,
  lies within the bottle's inner radius (inscribed, for a square bottle) and between its
  floor and its rim, and the funnel's axis is within :data:`MAX_FUNNEL_TILT_RAD` (20°)
  of the bottle's axis;
* the bottle still stands: its axis within :data:`MAX_BOTTLE_TILT_RAD` (15°) of vertical;
* at least :data:`SUCCESS_FRACTION` (50 %) of the particles lie inside the bottle
  (within its inner radius, between its floor and its rim, in the bottle's frame).

Objects are data (:class:`FunnelShape`, :class:`~vlbc.runtime.sim.tasks.library.ContainerShape`):
:data:`FUNNELS`, :data:`BOTTLES` and :data:`MUGS` hold the demo instance and novel (OOD)
instances that differ from it by at least 25 % in a main dimension or in shape.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from vlbc.compiler.geometry import (
    Array,
    invert_transform,
    make_transform,
    matrix_to_quat,
    rot_y,
    rot_z,
    tilt_rad,
)
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, SceneSpec
from vlbc.runtime.sim.tasks import library, objects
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
from vlbc.runtime.sim.tasks.library import ContainerShape

SUCCESS_FRACTION = 0.5
MAX_FUNNEL_TILT_RAD = np.deg2rad(20.0)
MAX_BOTTLE_TILT_RAD = np.deg2rad(15.0)
N_PARTICLES = 40
PARTICLE_RADIUS_M = 0.0055
PARTICLE_MASS_KG = 0.002
MUG_WALL_M = 0.005
BOTTLE_WALL_M = 0.004
BOTTLE_MASS_KG = 0.4
BOTTLE_FLOOR_M = 0.02
FUNNEL_WALL_M = 0.003
FUNNEL_SIDES = 16
HOLDER = ContainerShape(0.026, 0.085)
HOLDER_WALL_M = 0.004
HOLDER_MASS_KG = 0.6
MIN_GAP_M = 0.14  # smallest centre distance between the bottle and the funnel or the mug
FUNNEL_RGBA = (0.2, 0.75, 0.35, 1.0)
BOTTLE_RGBA = (0.85, 0.9, 0.95, 1.0)
HOLDER_RGBA = (0.35, 0.35, 0.4, 1.0)


@dataclass(frozen=True)
class FunnelShape:
    """A funnel: a tubular spout, a cone widening upwards, a cylindrical collar on top.

    The body frame sits at the spout's lower end on the funnel's axis; +z points up
    through the funnel. Radii are outer radii (half-widths for a square funnel).
    """

    spout_radius_m: float
    spout_length_m: float
    top_radius_m: float
    cone_height_m: float = 0.035
    collar_height_m: float = 0.025
    sides: int = FUNNEL_SIDES
    mass_kg: float = 0.15

    @property
    def height_m(self) -> float:
        """Overall height."""
        return self.spout_length_m + self.cone_height_m + self.collar_height_m

    @property
    def grasp_z_m(self) -> float:
        """Height of the collar's middle above the spout tip (where the fingers hold it)."""
        return self.spout_length_m + self.cone_height_m + 0.5 * self.collar_height_m

    def cone_z_at(self, radius_m: float) -> float:
        """Height above the spout tip where the cone's outer surface has ``radius_m``."""
        s = (radius_m - self.spout_radius_m) / (self.top_radius_m - self.spout_radius_m)
        return self.spout_length_m + float(np.clip(s, 0.0, 1.0)) * self.cone_height_m


FUNNELS: dict[str, FunnelShape] = {
    "demo": FunnelShape(0.017, 0.045, 0.042),
    "narrow": FunnelShape(0.0125, 0.045, 0.042),  # -26 % spout radius
    "long": FunnelShape(0.017, 0.060, 0.042, mass_kg=0.17),  # +33 % spout length
    "short": FunnelShape(0.017, 0.033, 0.042, mass_kg=0.14),  # -27 % spout length
}

BOTTLES: dict[str, ContainerShape] = {
    "demo": library.BOTTLES["demo"],
    "wide": ContainerShape(0.0415, 0.15),  # +26 % radius
    "square": library.BOTTLES["square"],  # square section
    "slim": ContainerShape(0.0245, 0.15),  # -26 % radius
}

MUGS: dict[str, ContainerShape] = dict(library.MUGS)


@dataclass(frozen=True)
class TiltedGeom(GeomSpec):
    """A geom turned about its own y by ``pitch_rad`` after the yaw (GeomSpec only yaws)."""

    pitch_rad: float = 0.0

    def xml(self, name: str) -> str:
        """The ``<geom>`` element, with the full rotation."""
        yawed = replace(self, pitch_rad=0.0)
        quat_yaw = " ".join(f"{v:.6g}" for v in matrix_to_quat(rot_z(self.yaw_rad)))
        quat = " ".join(f"{v:.6g}" for v in matrix_to_quat(rot_z(self.yaw_rad) @ rot_y(self.pitch_rad)))
        return GeomSpec.xml(yawed, name).replace(f'quat="{quat_yaw}"', f'quat="{quat}"', 1)


def _ring(radius_m: float, z0: float, z1: float, sides: int, mass: float) -> list[GeomSpec]:
    """Vertical wall boxes of a tube (outer radius ``radius_m``) from z0 to z1."""
    half_width = radius_m * np.tan(np.pi / sides) + 0.0005
    return [
        GeomSpec(
            "box",
            (FUNNEL_WALL_M / 2, half_width, (z1 - z0) / 2),
            pos=(
                (radius_m - FUNNEL_WALL_M / 2) * np.cos(phi),
                (radius_m - FUNNEL_WALL_M / 2) * np.sin(phi),
                (z0 + z1) / 2,
            ),
            yaw_rad=float(phi),
            mass_kg=mass,
            rgba=FUNNEL_RGBA,
        )
        for phi in np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    ]


def funnel_geoms(shape: FunnelShape) -> tuple[GeomSpec, ...]:
    """The funnel's geoms in its body frame (spout tip at z = 0): spout, cone, collar."""
    n = shape.sides
    mass = shape.mass_kg / (3 * n)
    z_cone0 = shape.spout_length_m
    z_cone1 = z_cone0 + shape.cone_height_m
    spout = _ring(shape.spout_radius_m, 0.0, z_cone0, n, mass)
    collar = _ring(shape.top_radius_m, z_cone1, z_cone1 + shape.collar_height_m, n, mass)
    dr = shape.top_radius_m - shape.spout_radius_m
    tilt = float(np.arctan2(dr, shape.cone_height_m))
    slant = float(np.hypot(dr, shape.cone_height_m))
    r_mid = 0.5 * (shape.spout_radius_m + shape.top_radius_m) - 0.5 * FUNNEL_WALL_M * np.cos(tilt)
    z_mid = 0.5 * (z_cone0 + z_cone1) + 0.5 * FUNNEL_WALL_M * np.sin(tilt)
    half_width = shape.top_radius_m * np.tan(np.pi / n) + 0.0005
    cone = [
        TiltedGeom(
            "box",
            (FUNNEL_WALL_M / 2, half_width, slant / 2 + 0.001),
            pos=(r_mid * np.cos(phi), r_mid * np.sin(phi), z_mid),
            yaw_rad=float(phi),
            mass_kg=mass,
            rgba=FUNNEL_RGBA,
            pitch_rad=tilt,
        )
        for phi in np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ]
    return (*spout, *cone, *collar)


def rim_contact_radius(shape: ContainerShape, wall_m: float) -> float:
    """Radius where a funnel's cone meets a container's rim (the middle of its wall)."""
    return shape.radius_m - 0.5 * wall_m


def funnel_rest_z(funnel: FunnelShape, container: ContainerShape, wall_m: float) -> float:
    """Height of the funnel's spout tip above the container's base when resting on its rim."""
    return container.height_m - funnel.cone_z_at(rim_contact_radius(container, wall_m))


def funnel(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: FunnelShape, base_z_m: float
) -> BodySpec:
    """A funnel whose spout tip is at ``base_z_m``."""
    return BodySpec(name, funnel_geoms(shape), (xy_m[0], xy_m[1], base_z_m), yaw_rad)


def heavy_bottle(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """An open, empty bottle heavy enough not to tip when a funnel lands on it."""
    geoms = objects.container_geoms(
        shape.radius_m, shape.height_m, BOTTLE_WALL_M, 0.25 * BOTTLE_MASS_KG, BOTTLE_RGBA, shape.sides
    )
    # A thick floor inside: particles falling through the spout would push through a thin one.
    inner = shape.radius_m - BOTTLE_WALL_M
    floor = GeomSpec(
        "box" if shape.sides == 4 else "cylinder",
        (inner, inner, BOTTLE_FLOOR_M / 2) if shape.sides == 4 else (inner, BOTTLE_FLOOR_M / 2),
        pos=(0.0, 0.0, BOTTLE_FLOOR_M / 2),
        mass_kg=0.75 * BOTTLE_MASS_KG,  # most of the mass low: the bottle does not tip
        rgba=BOTTLE_RGBA,
    )
    return BodySpec(name, (*geoms, floor), (xy_m[0], xy_m[1], 0.0005), yaw_rad)


def holder(name: str, xy_m: tuple[float, float]) -> BodySpec:
    """The funnel's heavy stand: a tube the spout hangs in."""
    geoms = objects.container_geoms(
        HOLDER.radius_m, HOLDER.height_m, HOLDER_WALL_M, HOLDER_MASS_KG, HOLDER_RGBA, HOLDER.sides
    )
    return BodySpec(name, geoms, (xy_m[0], xy_m[1], 0.0005), 0.0)


def judge(
    T_funnel: Array,
    T_bottle: Array,
    particles_world: Array,
    funnel_shape: FunnelShape,
    bottle_shape: ContainerShape,
) -> Outcome:
    """The success predicate from true poses and particle positions (see the module docstring)."""
    T_bottle_world = invert_transform(T_bottle)
    inner_r = bottle_shape.radius_m - BOTTLE_WALL_M
    tip = T_bottle_world[:3, :3] @ T_funnel[:3, 3] + T_bottle_world[:3, 3]  # (3,)
    tip_radial = float(np.linalg.norm(tip[:2]))
    axis_angle = float(np.arccos(np.clip(float(T_bottle[:3, 2] @ T_funnel[:3, 2]), -1.0, 1.0)))
    bottle_tilt = tilt_rad(T_bottle)
    on_bottle = bool(
        tip_radial < inner_r
        and 0.0 < float(tip[2]) < bottle_shape.height_m
        and axis_angle < float(MAX_FUNNEL_TILT_RAD)
    )
    upright = bottle_tilt < float(MAX_BOTTLE_TILT_RAD)
    local = (T_bottle_world[:3, :3] @ particles_world.T).T + T_bottle_world[:3, 3]  # (n, 3)
    radial = np.linalg.norm(local[:, :2], axis=1)
    inside = (radial < inner_r) & (local[:, 2] > 0.0) & (local[:, 2] < bottle_shape.height_m)
    fraction = float(inside.mean())
    ok = bool(on_bottle and upright and fraction >= SUCCESS_FRACTION)
    reason = (
        f"{int(inside.sum())}/{len(inside)} particles in the bottle ({fraction:.0%}, need "
        f"{SUCCESS_FRACTION:.0%}); funnel {'on' if on_bottle else 'NOT on'} the bottle (spout tip "
        f"{tip_radial * 1000:.0f} mm off axis, {tip[2] * 1000:.0f} mm above the floor, axes "
        f"{np.rad2deg(axis_angle):.0f} deg apart); bottle tilted {np.rad2deg(bottle_tilt):.0f} deg"
    )
    metrics = {
        "fraction_in_bottle": fraction,
        "spout_radial_m": tip_radial,
        "spout_height_m": float(tip[2]),
        "funnel_axis_angle_rad": axis_angle,
        "bottle_tilt_rad": bottle_tilt,
        "funnel_on_bottle": float(on_bottle),
    }
    return Outcome(ok, reason, metrics)


class FunnelTask(Task):
    """Funnel (in its holder) + bottle + mug with particles; placements jittered ±8 cm, ±30°.

    Placements whose bottle stands closer than :data:`MIN_GAP_M` to the funnel or the mug
    are drawn again. OOD episodes draw a novel funnel (narrow spout, long spout, short spout), bottle
    (wide, square, slim) and mug (no handle, tall, short).
    """

    name = "tool-use-funnel"
    time_limit_s = 60.0
    settle_s = 2.0
    jitter_m = 0.08
    jitter_yaw_rad = np.deg2rad(30.0)

    def demo_placement(self) -> Placement:
        return {
            "funnel": ObjectPlacement((0.06, -0.17), 0.0),
            "bottle": ObjectPlacement((0.08, 0.0), 0.0),
            "mug": ObjectPlacement((0.06, 0.16), -np.pi / 2),
        }

    def sample_placement(self, rng: np.random.Generator, setting: str) -> Placement:
        demo = self.demo_placement()
        variants: dict[str, Mapping[str, object]] = {"funnel": FUNNELS, "bottle": BOTTLES, "mug": MUGS}
        names = {k: pick_variant(rng, setting, variants[k]) for k in demo}
        while True:
            out = {
                k: replace(jitter_placement(rng, v, self.jitter_m, self.jitter_yaw_rad), variant=names[k])
                for k, v in demo.items()
            }
            b = np.array(out["bottle"].xy_m)
            if all(np.linalg.norm(np.array(out[k].xy_m) - b) >= MIN_GAP_M for k in ("funnel", "mug")):
                return out

    def build_scene(self, placement: Placement) -> SceneSpec:
        f, b, m = placement["funnel"], placement["bottle"], placement["mug"]
        funnel_shape, mug_shape = FUNNELS[f.variant], MUGS[m.variant]
        inner_r = mug_shape.radius_m - MUG_WALL_M
        local = objects.particle_positions(N_PARTICLES, inner_r, MUG_WALL_M, PARTICLE_RADIUS_M)
        centers = local + np.array([m.xy_m[0], m.xy_m[1], 0.0])
        tip_z = funnel_rest_z(funnel_shape, HOLDER, HOLDER_WALL_M) + 0.002
        return SceneSpec(
            bodies=(
                holder("funnel_holder", f.xy_m),
                funnel("funnel", f.xy_m, f.yaw_rad, funnel_shape, tip_z),
                heavy_bottle("bottle", b.xy_m, b.yaw_rad, BOTTLES[b.variant]),
                objects.mug("mug", m.xy_m, m.yaw_rad, mug_shape),
                *objects.particles("water", centers, PARTICLE_RADIUS_M, PARTICLE_MASS_KG),
            )
        )

    @property
    def particle_names(self) -> tuple[str, ...]:
        """Body names of the water particles."""
        return tuple(f"water{i}" for i in range(N_PARTICLES))

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            T_funnel = sim.object_pose("funnel")
            T_bottle = sim.object_pose("bottle")
            points = sim.body_positions(self.particle_names)
        return judge(
            T_funnel,
            T_bottle,
            points,
            FUNNELS[placement["funnel"].variant],
            BOTTLES[placement["bottle"].variant],
        )

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (
            GroundingLabel("funnel", ("funnel",)),
            GroundingLabel("bottle", ("bottle",)),
            GroundingLabel("mug", ("mug", "cup")),
        )

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return funnel_demo_script(poses)


PREGRASP_BACKOFF_M = 0.10
FUNNEL_LIFT_M = 0.13  # the spout (up to 7 cm below the rim contact) clears the holder
GRASP_HEIGHT_MUG_M = 0.05
MUG_LIFT_M = 0.15
ABOVE_RIM_M = 0.03  # spout tip above the rim before lowering
RELEASE_DROP_M = 0.01  # the funnel is let go this high above its resting height
RETREAT_M = np.array([0.0, -0.12, 0.10])
POUR_ANGLE_RAD = np.deg2rad(-115.0)
LIP_ABOVE_FUNNEL_M = 0.035  # the mug's lowest lip point above the funnel's top when pouring
LIP_TOWARD_MUG_M = 0.012  # and this far from the funnel's axis towards the mug
PREPOUR_M = np.array([0.04, 0.0, 0.05])  # the mug's TCP before the tilt, relative to the tilted pose


def funnel_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher: grasp funnel and mug, put the funnel on the bottle, retreat, pour through it."""
    T = make_transform
    R_right = side_grasp_rotation(np.array([0.0, 1.0, 0.0]))
    R_left = side_grasp_rotation(np.array([0.0, -1.0, 0.0]))
    fshape, bshape, mshape = FUNNELS["demo"], BOTTLES["demo"], MUGS["demo"]
    funnel_p = poses["funnel"][:3, 3]
    bottle_p = poses["bottle"][:3, 3]
    mug_xy = poses["mug"][:2, 3]

    grasp_r = np.array([*funnel_p[:2], funnel_p[2] + fshape.grasp_z_m])
    grasp_l = np.array([*mug_xy, GRASP_HEIGHT_MUG_M])
    back_r = np.array([0.0, -PREGRASP_BACKOFF_M, 0.0])
    back_l = np.array([0.0, PREGRASP_BACKOFF_M, 0.0])
    lift_r = grasp_r + np.array([0.0, 0.0, FUNNEL_LIFT_M])
    lift_l = grasp_l + np.array([0.0, 0.0, MUG_LIFT_M])

    rest_tip_z = bottle_p[2] + funnel_rest_z(fshape, bshape, BOTTLE_WALL_M)
    place = np.array([*bottle_p[:2], rest_tip_z + RELEASE_DROP_M + fshape.grasp_z_m])
    rim_z = bottle_p[2] + bshape.height_m
    above = np.array([*place[:2], rim_z + ABOVE_RIM_M + fshape.grasp_z_m])
    retreat = place + RETREAT_M

    # The tilted mug: its lowest lip point above the funnel's axis.
    funnel_top_z = rest_tip_z + fshape.height_m
    a = POUR_ANGLE_RAD
    axis = np.array([np.sin(a), 0.0, np.cos(a)])  # the mug's axis after the tilt
    down = np.array([np.cos(a), 0.0, -np.sin(a)])  # across the mouth, towards the lower lip
    if down[2] > 0:
        down = -down
    lip_in_tcp = (mshape.height_m - GRASP_HEIGHT_MUG_M) * axis + mshape.radius_m * down
    lip_target = np.array(
        [bottle_p[0] - np.sign(axis[0]) * LIP_TOWARD_MUG_M, bottle_p[1], funnel_top_z + LIP_ABOVE_FUNNEL_M]
    )
    pour = lip_target - lip_in_tcp
    R_pour = rot_y(a) @ R_left
    prepour = pour + np.array([-np.sign(axis[0]) * PREPOUR_M[0], 0.0, PREPOUR_M[2]])
    return [
        Hold(0.5),
        MoveTo({"right": T(grasp_r + back_r, R_right), "left": T(grasp_l + back_l, R_left)}, 2.2),
        Hold(0.4),
        MoveTo({"right": T(grasp_r, R_right), "left": T(grasp_l, R_left)}, 1.4),
        Hold(0.3),
        Grip({"right": True, "left": True}, 0.8),
        MoveTo({"right": T(lift_r, R_right), "left": T(lift_l, R_left)}, 1.4),
        Hold(0.4),
        MoveTo({"right": T(above, R_right)}, 2.4),
        Hold(0.4),
        MoveTo({"right": T(place, R_right)}, 1.2),
        Hold(0.4),
        Grip({"right": False}, 0.8),
        MoveTo({"right": T(retreat, R_right), "left": T(prepour, R_left)}, 2.4),
        Hold(0.4),
        MoveTo({"left": T(pour, R_pour)}, 3.5),
        Hold(2.0),
    ]


TASK = FunnelTask
