"""Tool-use scoop: the right arm scoops beads from one bowl with a spoon; the left arm holds the other.

The spoon lies flat near the right arm, its handle towards the arm (as in ``handover``); its
head is a concave cup built from boxes (a floor plate, side and front walls, the handle's end
as the back wall). The source bowl (white) holds :data:`N_PARTICLES` free beads, the target
bowl (green) stands on the left.

Teacher: the right gripper takes the handle with handover's tilted top-down grasp while the
left takes the green bowl with a horizontal side grasp; both lift. The right arm brings the
head over the white bowl pitched head-down, dips it into the beads, pushes it forward and
pitches it back while lifting; both arms then meet over the table centre and the right arm
turns the spoon about its handle (:data:`DUMP_ROLL_DEG`) over the green bowl.

Success (judged from the final sim state): at least :data:`SUCCESS_MIN_PARTICLES` beads lie
inside the target bowl (within its inner radius or half-width, between its floor and its rim,
in the bowl's frame). The untouched scene has none there.

Status: the scoop does not yet carry beads reliably (see the report of this work).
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
from vlbc.runtime.tasks.handover import GRASP_Z_M, PREGRASP_BACKOFF_M, grasp_rotation
from vlbc.runtime.tasks.pouring import _tool_rotation

# --------------------------------------------------------------------------- objects


@dataclass(frozen=True)
class ScoopSpoonShape:
    """A spoon lying flat: a concave head at body x in ``[-head_length_m, 0]``, a box handle along +x.

    The head is a floor plate with two side walls; the handle's end closes it at the back and
    the front (body -x) is open. The body origin sits on the table plane.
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
    "demo": ScoopSpoonShape(0.05, 0.05, 0.014, 0.16),
    # OOD instances: each differs by >= 25 % in a main dimension.
    "long_handle": ScoopSpoonShape(0.05, 0.05, 0.014, 0.20, handle_mass_kg=0.05),  # +25 % handle
    "short_handle": ScoopSpoonShape(0.05, 0.05, 0.014, 0.12, handle_mass_kg=0.03),  # -25 % handle
    "wide_head": ScoopSpoonShape(0.05, 0.065, 0.014, 0.16, head_mass_kg=0.04),  # +30 % head width
    "deep_head": ScoopSpoonShape(0.05, 0.05, 0.020, 0.16),  # +43 % wall height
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
    front = GeomSpec(
        "box",
        (t / 2, W / 2, shape.wall_height_m / 2),
        pos=(-L + t / 2, 0.0, shape.wall_height_m / 2),
        mass_kg=m,
        rgba=SPOON_RGBA,
    )
    return (plate, *walls, front, handle)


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
    "demo": BowlShape(0.050, 0.040),
    # OOD: the height stays within the geometry tolerance (it would scale the adapted heights).
    "wide": BowlShape(0.063, 0.040),  # +26 % radius
    "square": BowlShape(0.048, 0.040, sides=4),  # square
    "hexagonal": BowlShape(0.052, 0.040, sides=6),  # hexagonal
}

# The left gripper (11 cm opening) grasps the target bowl across its diameter.
TARGET_BOWLS: dict[str, BowlShape] = {
    "demo": BowlShape(0.045, 0.050, sides=16),
    "tall": BowlShape(0.045, 0.065, sides=16),  # +30 % height
    "short": BowlShape(0.045, 0.036, sides=16),  # -28 % height
    "square": BowlShape(0.042, 0.050, sides=4),  # square
}

SOURCE_RGBA = (0.92, 0.92, 0.9, 1.0)
TARGET_RGBA = (0.25, 0.7, 0.3, 1.0)


def bowl(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: BowlShape, rgba: tuple) -> BodySpec:
    """A hollow open bowl standing on the table."""
    geoms = objects.container_geoms(shape.radius_m, shape.height_m, shape.wall_m, 0.15, rgba, shape.sides)
    return BodySpec(name, geoms, (xy_m[0], xy_m[1], 0.0005), yaw_rad)


def inner_radius_m(shape: BowlShape) -> float:
    """Radius of the largest circle inside the bowl's walls (the walls stand at the apothem)."""
    return shape.radius_m - shape.wall_m


# --------------------------------------------------------------------------- the task

N_PARTICLES = 100
PARTICLE_RADIUS_M = 0.005
PARTICLE_MASS_KG = 0.003
SUCCESS_MIN_PARTICLES = 5
MIN_GAP_M = 0.04  # sampled placements keep the objects' footprints this far apart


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
            "source_bowl": ObjectPlacement((-0.02, -0.08), 0.0),
            "target_bowl": ObjectPlacement((0.06, 0.17), 0.0),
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
        """Whether the spoon's head and the two bowls keep :data:`MIN_GAP_M` apart."""
        s, src, tgt = placement["spoon"], placement["source_bowl"], placement["target_bowl"]
        r_src = SOURCE_BOWLS[src.variant].radius_m * np.sqrt(2)
        r_tgt = TARGET_BOWLS[tgt.variant].radius_m * np.sqrt(2)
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
            N_PARTICLES, inner_radius_m(src_shape), src_shape.wall_m, PARTICLE_RADIUS_M
        )
        centers = local + np.array([src.xy_m[0], src.xy_m[1], 0.0005])
        return SceneSpec(
            bodies=(
                BodySpec("spoon", spoon_geoms(SPOONS[s.variant]), (s.xy_m[0], s.xy_m[1], 0.0005), s.yaw_rad),
                bowl("source_bowl", src.xy_m, src.yaw_rad, src_shape, SOURCE_RGBA),
                bowl("target_bowl", tgt.xy_m, tgt.yaw_rad, TARGET_BOWLS[tgt.variant], TARGET_RGBA),
                *objects.particles("bead", centers, PARTICLE_RADIUS_M, PARTICLE_MASS_KG),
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

RIGHT_GRASP_OFFSET_M = 0.075  # grasp this far from the footprint centre towards the handle end
LIFT_M = 0.12
BOWL_GRASP_Z_M = 0.03  # the left arm's horizontal side grasp of the target bowl, across its diameter
BOWL_BACKOFF_M = 0.10
BOWL_LIFT_M = 0.15
BOWL_MEET_M = np.array([0.04, -0.03, 0.065])  # left TCP (the target bowl's axis) while receiving
DIP_PITCH_DEG = 30.0  # head-down pitch while dipping and pushing
DIP_FRONT_M = 0.015  # the open front touches the floor this far beyond the bowl centre (along the push)
PUSH_M = 0.02  # push stroke of the front edge along the floor
FLOOR_CLEARANCE_M = 0.002
HOVER_ABOVE_M = 0.05  # front edge above the rim before the dip
CARRY_PITCH_DEG = -12.0  # head tilted back (front up) while carrying
SCOOP_LIFT_M = 0.05  # front edge above the source rim after the scoop
CARRY_ABOVE_M = 0.04  # front edge above the target rim
CARRY_FRONT_M = 0.0  # front edge this far beyond the target bowl's axis (along the push) when carried
DUMP_ROLL_DEG = 110.0  # turn the head over about the handle: the beads fall over a side wall
DUMP_FRONT_M = -0.015


def _spoon_pose(
    yaw_rad: float, pitch_deg: float, front_m: Array, shape: ScoopSpoonShape, roll_deg: float = 0.0
) -> Array:
    """The spoon's body pose (4, 4) whose front edge (bottom, centre) sits at ``front_m``.

    ``pitch_deg`` > 0 lowers the head (the front) below the handle; ``roll_deg`` turns the
    spoon about its handle axis.
    """
    b, r = np.deg2rad(pitch_deg), np.deg2rad(roll_deg)
    # body x (head -> handle) tilts up by b: rotate about body y by -b
    R_pitch = np.array([[np.cos(b), 0.0, -np.sin(b)], [0.0, 1.0, 0.0], [np.sin(b), 0.0, np.cos(b)]])
    R_roll = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(r), -np.sin(r)], [0.0, np.sin(r), np.cos(r)]])
    R = rot_z(yaw_rad) @ R_pitch @ R_roll
    front_body = np.array([-shape.head_length_m, 0.0, 0.0])
    return make_transform(front_m - R @ front_body, R)


def scoop_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's scoop from the true poses (4, 4) of the spoon and the bowls."""
    shape = SPOONS["demo"]
    src_shape, tgt_shape = SOURCE_BOWLS["demo"], TARGET_BOWLS["demo"]
    T_spoon = poses["spoon"]
    axis = T_spoon[:2, 0] / np.linalg.norm(T_spoon[:2, 0])  # head -> handle end
    yaw = float(np.arctan2(axis[1], axis[0]))
    origin = T_spoon[:2, 3]
    R_grasp = grasp_rotation(axis)
    grasp = np.array([*(origin + (footprint_centre_x(shape) + RIGHT_GRASP_OFFSET_M) * axis), GRASP_Z_M])
    T_grasp = make_transform(grasp, R_grasp)
    T_tcp_spoon = invert_transform(T_grasp) @ T_spoon  # how the spoon sits in the hand

    def tcp_for(pitch_deg: float, front_m: Array, roll_deg: float = 0.0) -> Array:
        return _spoon_pose(yaw, pitch_deg, front_m, shape, roll_deg) @ invert_transform(T_tcp_spoon)

    R_left = _tool_rotation(np.array([0.0, -1.0, 0.0]))
    grasp_l = np.array([*poses["target_bowl"][:2, 3], BOWL_GRASP_Z_M])
    back_l = np.array([0.0, BOWL_BACKOFF_M, 0.0])
    forward = -np.array([*axis, 0.0])  # handle -> head, horizontal
    up = np.array([0.0, 0.0, 1.0])
    src = np.array([*poses["source_bowl"][:2, 3], 0.0])
    floor = src_shape.wall_m + FLOOR_CLEARANCE_M
    dip_front = src + DIP_FRONT_M * forward + floor * up
    hover_front = dip_front + (src_shape.height_m + HOVER_ABOVE_M - floor) * up
    pushed_front = dip_front + PUSH_M * forward
    scooped_front = pushed_front + (src_shape.height_m + SCOOP_LIFT_M - floor) * up
    rim = np.array([*BOWL_MEET_M[:2], BOWL_MEET_M[2] - BOWL_GRASP_Z_M + tgt_shape.height_m])
    carry_front = rim + CARRY_FRONT_M * forward + CARRY_ABOVE_M * up
    dump_front = rim + DUMP_FRONT_M * forward + 0.5 * CARRY_ABOVE_M * up
    T = make_transform
    back = -R_grasp[:, 2]
    return [
        Hold(0.5),
        MoveTo(  # approach_spoon, approach_bowl
            {
                "right": T(grasp + PREGRASP_BACKOFF_M * back, R_grasp),
                "left": T(grasp_l + back_l, R_left),
            },
            2.0,
        ),
        Hold(0.4),
        MoveTo({"right": T_grasp, "left": T(grasp_l, R_left)}, 1.2),  # grasp_spoon, grasp_bowl
        Hold(0.3),
        Grip({"right": True, "left": True}, 0.8),
        MoveTo(  # lift_spoon, lift_bowl
            {"right": T(grasp + LIFT_M * up, R_grasp), "left": T(grasp_l + BOWL_LIFT_M * up, R_left)}, 1.2
        ),
        Hold(0.4),
        MoveTo({"right": tcp_for(DIP_PITCH_DEG, hover_front)}, 2.4),  # reach_source
        Hold(0.4),
        MoveTo({"right": tcp_for(DIP_PITCH_DEG, dip_front)}, 1.4),  # dip
        Hold(0.4),
        MoveTo({"right": tcp_for(DIP_PITCH_DEG, pushed_front)}, 1.6),  # push
        Hold(0.4),
        MoveTo({"right": tcp_for(CARRY_PITCH_DEG, scooped_front)}, 1.8),  # scoop_up
        Hold(0.4),
        MoveTo(  # bring_together
            {"right": tcp_for(CARRY_PITCH_DEG, carry_front), "left": T(BOWL_MEET_M, R_left)}, 2.4
        ),
        Hold(0.4),
        MoveTo({"right": tcp_for(0.0, dump_front, DUMP_ROLL_DEG)}, 1.6),  # dump
        Hold(1.5),
    ]


TASK = ScoopTask
