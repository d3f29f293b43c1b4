"""Tool-use scoop: the right arm scoops beads from one bowl with a spoon into another bowl.

The spoon lies flat near the right arm, its handle towards the arm (as in ``handover``); its
head is a dustpan built from boxes (a floor plate, side walls and a back wall, open at the
front). The shallow source bowl (white) holds :data:`N_PARTICLES` free beads with friction
(grains, condim 6: they heap instead of flowing); the target bowl (green) stands on the
table left of the table centre.

Teacher: the right gripper takes the handle with handover's tilted top-down grasp and lifts
it, brings the head over the white bowl pitched :data:`DIP_PITCH_DEG` head-down, dips the lip
to the floor, pushes it through the bed, tilts the head back (front up, turned about its back
edge), lifts it out, carries it over the green bowl and turns the spoon about its handle
(:data:`DUMP_ROLL_DEG`). The left arm is not used.

Success (judged from the final sim state): at least :data:`SUCCESS_MIN_PARTICLES` beads lie
inside the target bowl (within its inner radius or half-width, between its floor and its rim,
in the bowl's frame). The untouched scene has none there.

Status: unfinished. The teacher's scoop does not yet keep beads on the head through the
tilt-back and lift (0 beads in the target in the demo), so the episode test stays xfail.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, rot_z
from vlbc.runtime.mjcf import BodySpec, GeomSpec, SceneSpec
from vlbc.runtime.sim import Simulation
from vlbc.runtime.tasks import objects
from vlbc.runtime.tasks.base import (
    GroundingLabel,
    InterferenceSpec,
    ObjectPlacement,
    Outcome,
    Placement,
    Task,
    jitter_placement,
    pick_variant,
)
from vlbc.runtime.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo
from vlbc.runtime.tasks.handover import GRASP_Z_M, PREGRASP_BACKOFF_M, RIGHT_GRASP_OFFSET_M, grasp_rotation

# --------------------------------------------------------------------------- objects


@dataclass(frozen=True)
class ScoopSpoonShape:
    """A spoon lying flat: a concave head at body x in ``[-head_length_m, 0]``, a box handle along +x.

    The head is a dustpan: a floor plate with side and back walls (the handle starts at the
    back wall), open at the front (body -x). The body origin sits on the table plane.
    """

    head_length_m: float
    head_width_m: float
    wall_height_m: float
    handle_length_m: float
    handle_width_m: float = 0.018
    handle_height_m: float = 0.022
    plate_m: float = 0.004
    head_mass_kg: float = 0.03
    handle_mass_kg: float = 0.04


SPOONS: dict[str, ScoopSpoonShape] = {
    "demo": ScoopSpoonShape(0.05, 0.05, 0.016, 0.16),
    # OOD instances: each differs by >= 25 % in a main dimension.
    "long_handle": ScoopSpoonShape(0.05, 0.05, 0.016, 0.20, handle_mass_kg=0.05),  # +25 % handle
    "short_handle": ScoopSpoonShape(0.05, 0.05, 0.016, 0.12, handle_mass_kg=0.03),  # -25 % handle
    "wide_head": ScoopSpoonShape(0.05, 0.065, 0.016, 0.16, head_mass_kg=0.04),  # +30 % head width
    "deep_head": ScoopSpoonShape(0.05, 0.05, 0.022, 0.16),  # +37 % wall height
}

SPOON_RGBA = (0.9, 0.75, 0.2, 1.0)


def spoon_geoms(shape: ScoopSpoonShape) -> tuple[GeomSpec, ...]:
    """Head plate, side walls and handle of the spoon in its body frame (bottom on z = 0)."""
    L, W, t = shape.head_length_m, shape.head_width_m, shape.plate_m
    m = shape.head_mass_kg / 3
    plate = GeomSpec("box", (L / 2, W / 2, t / 2), pos=(-L / 2, 0.0, t / 2), mass_kg=m, rgba=SPOON_RGBA)
    walls = tuple(
        GeomSpec(
            "box",
            (L / 2, t / 2, shape.wall_height_m / 2),
            pos=(-L / 2, side * (W / 2 - t / 2), shape.wall_height_m / 2),
            mass_kg=m,
            rgba=SPOON_RGBA,
        )
        for side in (1.0, -1.0)
    )
    handle = GeomSpec(
        "box",
        (shape.handle_length_m / 2, shape.handle_width_m / 2, shape.handle_height_m / 2),
        pos=(shape.handle_length_m / 2, 0.0, shape.handle_height_m / 2),
        mass_kg=shape.handle_mass_kg,
        rgba=SPOON_RGBA,
    )
    back = GeomSpec(  # the front (body -x) stays open: a lip that slides under the beads
        "box",
        (t / 2, W / 2, shape.wall_height_m / 2),
        pos=(-t / 2, 0.0, shape.wall_height_m / 2),
        mass_kg=m,
        rgba=SPOON_RGBA,
    )
    return (plate, *walls, back, handle)


def footprint_centre_x(shape: ScoopSpoonShape) -> float:
    """Body-frame x of the centroid of the spoon's top-down footprint (head and handle)."""
    a_head = shape.head_length_m * shape.head_width_m
    a_handle = shape.handle_length_m * shape.handle_width_m
    return (a_head * -shape.head_length_m / 2 + a_handle * shape.handle_length_m / 2) / (a_head + a_handle)


@dataclass(frozen=True)
class BowlShape:
    """An open bowl: outer radius (half-width when square), height, wall sides, wall thickness."""

    radius_m: float
    height_m: float
    sides: int = 20
    wall_m: float = 0.005


SOURCE_BOWLS: dict[str, BowlShape] = {
    # Shallow and wide: the beads form a thick bed the spoon is pushed through.
    "demo": BowlShape(0.055, 0.030),
    # OOD: the height stays within the geometry tolerance (it would scale the adapted heights).
    "wide": BowlShape(0.069, 0.030),  # +25 % radius
    "square": BowlShape(0.052, 0.030, sides=4),  # square
    "hexagonal": BowlShape(0.057, 0.030, sides=6),  # hexagonal
}

TARGET_BOWLS: dict[str, BowlShape] = {
    "demo": BowlShape(0.060, 0.045, sides=16),
    "tall": BowlShape(0.060, 0.058, sides=16),  # +29 % height
    "wide": BowlShape(0.075, 0.045, sides=16),  # +25 % radius
    "square": BowlShape(0.058, 0.045, sides=4),  # square
}

SOURCE_RGBA = (0.92, 0.92, 0.9, 1.0)
TARGET_RGBA = (0.25, 0.7, 0.3, 1.0)
BEAD_RGBA = (0.2, 0.45, 0.95, 1.0)


def bowl(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: BowlShape, rgba: tuple) -> BodySpec:
    """A hollow open bowl standing on the table."""
    geoms = objects.container_geoms(
        shape.radius_m, shape.height_m, shape.wall_m, BOWL_MASS_KG, rgba, shape.sides
    )
    return BodySpec(name, geoms, (xy_m[0], xy_m[1], 0.0005), yaw_rad)


def inner_radius_m(shape: BowlShape) -> float:
    """Radius of the largest circle inside the bowl's walls (the walls stand at the apothem)."""
    return shape.radius_m - shape.wall_m


def beads(centers_m: Array) -> tuple[BodySpec, ...]:
    """Free grains at the given world positions (n, 3): spheres with friction (they heap, not flow)."""
    geom = GeomSpec(
        "sphere",
        (PARTICLE_RADIUS_M,),
        mass_kg=PARTICLE_MASS_KG,
        rgba=BEAD_RGBA,
        friction=BEAD_FRICTION,
        condim=BEAD_CONDIM,
        priority=1,  # the beads' friction governs their contacts with the spoon and the bowls
        solref_s=0.02,
    )
    return tuple(
        BodySpec(f"bead{i}", (geom,), tuple(c), damping=BEAD_DAMPING) for i, c in enumerate(centers_m)
    )


# --------------------------------------------------------------------------- the task

N_PARTICLES = 80
PARTICLE_RADIUS_M = 0.005
PARTICLE_MASS_KG = 0.003
BEAD_FRICTION = 0.8
BEAD_CONDIM = 6  # sliding, torsional and rolling friction: grains that do not roll away
BEAD_DAMPING = 0.002
BOWL_MASS_KG = 0.3
SUCCESS_MIN_PARTICLES = 5
MIN_GAP_M = 0.03  # sampled placements keep the objects' footprints this far apart


class ScoopTask(Task):
    """Spoon, a bowl of beads and an empty bowl; placements jittered ±8 cm, ±30°.

    OOD episodes draw a novel spoon (longer or shorter handle, wider or deeper head) and
    novel bowls (wider, square, hexagonal source; wider, taller, square target).
    """

    name = "tool-use-scoop"
    time_limit_s = 70.0
    settle_s = 1.5
    jitter_m = 0.08
    jitter_yaw_rad = np.deg2rad(30.0)

    def demo_placement(self) -> Placement:
        return {
            "spoon": ObjectPlacement((0.16, -0.18), -np.pi / 2),
            "source_bowl": ObjectPlacement((-0.03, -0.08), 0.0),
            "target_bowl": ObjectPlacement((0.08, 0.06), 0.0),
        }

    def sample_placement(self, rng: np.random.Generator, setting: str) -> Placement:
        demo = self.demo_placement()
        variants = {"spoon": SPOONS, "source_bowl": SOURCE_BOWLS, "target_bowl": TARGET_BOWLS}
        chosen = {k: pick_variant(rng, setting, v) for k, v in variants.items()}
        for _ in range(200):
            placement = {
                k: replace(jitter_placement(rng, v, self.jitter_m, self.jitter_yaw_rad), variant=chosen[k])
                for k, v in demo.items()
            }
            if self._separated(placement):
                return placement
        return {k: replace(v, variant=chosen[k]) for k, v in demo.items()}

    def _separated(self, placement: Placement) -> bool:
        """Whether the spoon and the two bowls keep :data:`MIN_GAP_M` apart (bowls as circumcircles)."""
        s, src, tgt = placement["spoon"], placement["source_bowl"], placement["target_bowl"]
        r_src = _circumradius(SOURCE_BOWLS[src.variant])
        r_tgt = _circumradius(TARGET_BOWLS[tgt.variant])
        shape = SPOONS[s.variant]
        axis = np.array([np.cos(s.yaw_rad), np.sin(s.yaw_rad)])
        xs = np.linspace(-shape.head_length_m, shape.handle_length_m, 12)
        spoon_pts = np.array(s.xy_m) + xs[:, None] * axis  # (12, 2)
        half_w = shape.head_width_m / 2
        d_bowls = np.linalg.norm(np.subtract(src.xy_m, tgt.xy_m))
        d_src = np.min(np.linalg.norm(spoon_pts - np.array(src.xy_m), axis=1))
        d_tgt = np.min(np.linalg.norm(spoon_pts - np.array(tgt.xy_m), axis=1))
        return bool(
            d_bowls > r_src + r_tgt + MIN_GAP_M
            and d_src > r_src + half_w + MIN_GAP_M
            and d_tgt > r_tgt + half_w + MIN_GAP_M
        )

    def build_scene(self, placement: Placement) -> SceneSpec:
        s, src, tgt = placement["spoon"], placement["source_bowl"], placement["target_bowl"]
        src_shape = SOURCE_BOWLS[src.variant]
        local = objects.particle_positions(
            N_PARTICLES, inner_radius_m(src_shape) - 0.002, src_shape.wall_m, PARTICLE_RADIUS_M
        )
        centers = local + np.array([src.xy_m[0], src.xy_m[1], 0.0005])
        return SceneSpec(
            bodies=(
                BodySpec("spoon", spoon_geoms(SPOONS[s.variant]), (s.xy_m[0], s.xy_m[1], 0.0005), s.yaw_rad),
                bowl("source_bowl", src.xy_m, src.yaw_rad, src_shape, SOURCE_RGBA),
                bowl("target_bowl", tgt.xy_m, tgt.yaw_rad, TARGET_BOWLS[tgt.variant], TARGET_RGBA),
                *beads(centers),
            )
        )

    @property
    def particle_names(self) -> tuple[str, ...]:
        """Body names of the beads."""
        return tuple(f"bead{i}" for i in range(N_PARTICLES))

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (
            GroundingLabel("spoon", ("spoon", "scoop", "shovel")),
            GroundingLabel("source_bowl", ("white", "source")),
            GroundingLabel("target_bowl", ("green", "target")),
        )

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            T_target = sim.object_pose("target_bowl")
            T_source = sim.object_pose("source_bowl")
            points = sim.body_positions(self.particle_names)
        in_target = particles_inside(points, T_target, TARGET_BOWLS[placement["target_bowl"].variant])
        in_source = particles_inside(points, T_source, SOURCE_BOWLS[placement["source_bowl"].variant])
        n_target, n_source = int(in_target.sum()), int(in_source.sum())
        ok = n_target >= SUCCESS_MIN_PARTICLES
        reason = (
            f"{n_target}/{N_PARTICLES} beads in the target bowl (need {SUCCESS_MIN_PARTICLES}), "
            f"{n_source} left in the source bowl"
        )
        metrics = {
            "particles_in_target": float(n_target),
            "particles_in_source": float(n_source),
            "fraction_in_target": float(n_target / N_PARTICLES),
        }
        return Outcome(bool(ok), reason, metrics)

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return scoop_demo_script(poses)

    @property
    def interference(self) -> InterferenceSpec:
        return InterferenceSpec(body="spoon", carried=(), arm="right")


def _circumradius(shape: BowlShape) -> float:
    return float(shape.radius_m / np.cos(np.pi / shape.sides))


def particles_inside(points_m: Array, T_world_bowl: Array, shape: BowlShape) -> np.ndarray:
    """Which particle centres (n, 3) lie inside the bowl: within its walls, between floor and rim."""
    T_bowl_world = invert_transform(T_world_bowl)
    local = (T_bowl_world[:3, :3] @ points_m.T).T + T_bowl_world[:3, 3]  # (n, 3)
    half_inner = inner_radius_m(shape)
    if shape.sides == 4:
        # container_geoms puts the square's walls at phi = 0, 90, ...: an axis-aligned square
        within = np.max(np.abs(local[:, :2]), axis=1) < half_inner
    else:
        within = np.linalg.norm(local[:, :2], axis=1) < half_inner
    result: np.ndarray = within & (local[:, 2] > 0.0) & (local[:, 2] < shape.height_m)
    return result


# --------------------------------------------------------------------------- the teacher

LIFT_M = 0.12
DIP_PITCH_DEG = 25.0  # head-down pitch while dipping and pushing
DIP_FRONT_M = -0.005  # the front edge reaches the floor this far beyond the source centre (along the push)
PUSH_M = 0.04  # push stroke of the front edge through the bed
PUSH_RISE_M = 0.004  # the front edge rises this much during the push
FLOOR_CLEARANCE_M = 0.003
HOVER_ABOVE_M = 0.04  # front edge above the rim before the dip
CARRY_PITCH_DEG = -15.0  # the head tilted back (front up): the beads rest against the back wall
TILT_RISE_M = 0.008  # the back edge rises this much while the lip sweeps up through the bed
SCOOP_LIFT_M = 0.05  # head centre above the source rim after the scoop
CARRY_ABOVE_M = 0.04  # head centre above the target rim while carried
DUMP_ROLL_DEG = 110.0  # turn the head over about the handle: the beads fall over a side wall
DUMP_ABOVE_M = 0.03


def _spoon_pose(
    yaw_rad: float,
    pitch_deg: float,
    point_m: Array,
    point_body: Array,
    roll_deg: float = 0.0,
) -> Array:
    """The spoon's body pose (4, 4) that puts the body point ``point_body`` at ``point_m``.

    ``pitch_deg`` > 0 lowers the head (the front) below the handle; ``roll_deg`` turns the
    spoon about its handle axis.
    """
    b, r = np.deg2rad(pitch_deg), np.deg2rad(roll_deg)
    # body x (head -> handle) tilts up by b: rotate about body y by -b
    R_pitch = np.array([[np.cos(b), 0.0, -np.sin(b)], [0.0, 1.0, 0.0], [np.sin(b), 0.0, np.cos(b)]])
    R_roll = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(r), -np.sin(r)], [0.0, np.sin(r), np.cos(r)]])
    R = rot_z(yaw_rad) @ R_pitch @ R_roll
    return make_transform(point_m - R @ point_body, R)


def scoop_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's scoop from the true poses (4, 4) of the spoon and the bowls."""
    shape = SPOONS["demo"]
    src_shape, tgt_shape = SOURCE_BOWLS["demo"], TARGET_BOWLS["demo"]
    T_spoon = poses["spoon"]
    axis = T_spoon[:2, 0] / np.linalg.norm(T_spoon[:2, 0])  # head -> handle end
    origin = T_spoon[:2, 3]
    R_grasp = grasp_rotation(axis)
    grasp = np.array([*(origin + (footprint_centre_x(shape) + RIGHT_GRASP_OFFSET_M) * axis), GRASP_Z_M])
    T_grasp = make_transform(grasp, R_grasp)
    T_tcp_spoon = invert_transform(T_grasp) @ T_spoon  # how the spoon sits in the hand
    # After the scoop the spoon keeps the demonstrated heading: the head points away from the arm.
    yaw = float(np.arctan2(axis[1], axis[0]))
    front_body = np.array([-shape.head_length_m, 0.0, 0.0])
    centre_body = np.array([-shape.head_length_m / 2, 0.0, shape.plate_m])
    back_body = np.array([0.0, 0.0, 0.0])

    def tcp_for(pitch_deg: float, point_m: Array, point_body: Array, roll_deg: float = 0.0) -> Array:
        T_s = _spoon_pose(yaw, pitch_deg, point_m, point_body, roll_deg)
        return T_s @ invert_transform(T_tcp_spoon)

    forward = -np.array([*axis, 0.0])  # handle -> head, horizontal
    up = np.array([0.0, 0.0, 1.0])
    src = np.array([*poses["source_bowl"][:2, 3], 0.0])
    tgt = np.array([*poses["target_bowl"][:2, 3], 0.0])
    floor = src_shape.wall_m + FLOOR_CLEARANCE_M
    dip_front = src + DIP_FRONT_M * forward + floor * up
    hover_front = dip_front + (src_shape.height_m + HOVER_ABOVE_M - floor) * up
    pushed_front = dip_front + PUSH_M * forward + PUSH_RISE_M * up
    T_pushed = _spoon_pose(yaw, DIP_PITCH_DEG, pushed_front, front_body)
    pushed_back = (T_pushed @ np.array([*back_body, 1.0]))[:3]
    tilted_back = pushed_back + TILT_RISE_M * up
    T_tilted = _spoon_pose(yaw, CARRY_PITCH_DEG, tilted_back, back_body)
    tilted_centre = (T_tilted @ np.array([*centre_body, 1.0]))[:3]
    scooped_centre = np.array([*tilted_centre[:2], src_shape.height_m + SCOOP_LIFT_M])
    carry_centre = tgt + (tgt_shape.height_m + CARRY_ABOVE_M) * up
    dump_centre = tgt + (tgt_shape.height_m + DUMP_ABOVE_M) * up
    T = make_transform
    return [
        Hold(0.5),
        MoveTo({"right": T(grasp + PREGRASP_BACKOFF_M * -R_grasp[:, 2], R_grasp)}, 2.0),  # approach_spoon
        Hold(0.4),
        MoveTo({"right": T_grasp}, 1.2),  # grasp_spoon
        Hold(0.3),
        Grip({"right": True}, 0.8),
        MoveTo({"right": T(grasp + LIFT_M * up, R_grasp)}, 1.2),  # lift_spoon
        Hold(0.4),
        MoveTo({"right": tcp_for(DIP_PITCH_DEG, hover_front, front_body)}, 2.4),  # reach_source
        Hold(0.4),
        MoveTo({"right": tcp_for(DIP_PITCH_DEG, dip_front, front_body)}, 1.4),  # dip
        Hold(0.4),
        MoveTo({"right": tcp_for(DIP_PITCH_DEG, pushed_front, front_body)}, 1.6),  # push
        Hold(0.4),
        MoveTo({"right": tcp_for(CARRY_PITCH_DEG, tilted_back, back_body)}, 1.6),  # tilt_back
        Hold(0.4),
        MoveTo({"right": tcp_for(CARRY_PITCH_DEG, scooped_centre, centre_body)}, 1.6),  # scoop_up
        Hold(0.4),
        MoveTo({"right": tcp_for(CARRY_PITCH_DEG, carry_centre, centre_body)}, 2.4),  # carry
        Hold(0.4),
        MoveTo({"right": tcp_for(0.0, dump_centre, centre_body, DUMP_ROLL_DEG)}, 1.6),  # dump
        Hold(1.5),
    ]


TASK = ScoopTask
