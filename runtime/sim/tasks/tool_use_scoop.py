"""Tool-use scoop: the right arm scoops beads from one bowl with a spoon into another bowl.

The spoon is cranked (like a cake server): a dustpan head built from boxes (a thin floor
plate, side walls and a back wall, open at the front), a post at the back wall that raises
the handle :attr:`ScoopSpoonShape.crank_height_m` above the head, and a foot under the handle
end, so it lies steady on the table, handle towards the right arm (as in ``handover``). The
white source bowl holds :data:`N_PARTICLES` free beads (sliding friction
:data:`BEAD_FRICTION`, no rolling friction); the green target bowl stands between the spoon and
the source bowl, nearer the right arm. Sampled placements keep the spoon on the table and the
target bowl off the trail of the handle while the head scoops (its foot hangs down there).

Teacher (all right arm; the left arm is not used): the gripper takes the handle with
handover's tilted top-down grasp (:func:`~vlbc.runtime.sim.tasks.handover.grasp_rotation`),
:data:`GRASP_X_M` behind the crank, and lifts it; brings the head over the white bowl pitched
:data:`DIP_PITCH_DEG` head-down (``reach_source``), dips the lip to the floor at the near wall
(``dip``), pushes the lip :data:`PUSH_M` along the floor while levelling the head (``push``:
the beads ride over the lip onto the plate), lifts the head straight up, tilted back
:data:`CARRY_PITCH_DEG` so the beads rest against the back wall (``scoop_up``), carries it over
the green bowl (``carry``) and turns it about the head's centre, pitched head-down and rolled
over a side wall, in two straight motions (``tip``, ``dump``). Every motion is one straight
Cartesian segment, as the runtime re-plans each state-conditioned skill (start to goal).

Why this shape (findings): handover's 45-degree grasp leaves the head little pitch
(:data:`DUMP_PITCH_DEG` is about the most the arm reaches near the target bowl, and less the
farther from the arm), so the head must be level for scooping: with a straight handle a level
head put the pads and the handle into the bowl's rim; the crank keeps the gripper above the
rims while the head floor is level and low. A dip straight down cannot get beads onto a plate
(it pushes them aside); the lip must enter first and slide along the floor. A deeper bed
(90 or 110 beads) or grippier beads (friction 0.8, rolling friction) block the dip more often:
the lip then rests on the bed and turns the spoon in the pads. Pitching alone does not empty the
head (frictional beads jam), and rolling about the handle axis is out of the wrist's reach, so
the dump turns the head about its centre. The grasp sits far back on the handle so that the
gripper does not hide the bowls from the camera (the skills re-ground the bowls while the spoon
is over them).

Success (judged from the final sim state): at least :data:`SUCCESS_MIN_PARTICLES` beads lie
inside the target bowl (within its inner radius or half-width, between its floor and its rim,
in the bowl's frame). The untouched scene has none there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, rot_z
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
    jitter_placement,
    pick_variant,
)
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo
from vlbc.runtime.sim.tasks.handover import GRASP_Z_M, PREGRASP_BACKOFF_M, grasp_rotation

# --------------------------------------------------------------------------- objects


@dataclass(frozen=True)
class ScoopSpoonShape:
    """A cranked spoon lying on the table: a dustpan head low, the handle raised on a crank.

    Body frame: x from the head (front, ``-head_length_m``) to the handle end, z up, origin on
    the table plane below the back edge of the head. The head is a floor plate with side walls
    and a back wall, open at the front (body -x). A post (the crank) at the back wall raises
    the handle to ``crank_height_m``; a foot under the handle end carries it, so the spoon
    lies steady on head and foot, its head floor level whenever the handle is level.
    """

    head_length_m: float
    head_width_m: float
    wall_height_m: float
    handle_length_m: float
    crank_height_m: float = 0.05
    handle_width_m: float = 0.018
    handle_height_m: float = 0.018
    plate_m: float = 0.002
    post_m: float = 0.008
    head_mass_kg: float = 0.03
    handle_mass_kg: float = 0.04


SPOONS: dict[str, ScoopSpoonShape] = {
    "demo": ScoopSpoonShape(0.035, 0.05, 0.016, 0.16),
    # OOD instances: each differs by >= 25 % in a main dimension. The handle keeps its length:
    # the grasp is adapted to the footprint centroid, which a longer handle would move away
    # from the head (the head would then miss the bowl by the difference).
    "wide_head": ScoopSpoonShape(0.035, 0.065, 0.016, 0.16, head_mass_kg=0.04),  # +30 % head width
    "deep_head": ScoopSpoonShape(0.035, 0.05, 0.022, 0.16),  # +37 % wall height
    "thick_handle": ScoopSpoonShape(  # +33 % handle width
        0.035, 0.05, 0.016, 0.16, handle_width_m=0.024, handle_mass_kg=0.05
    ),
}

SPOON_RGBA = (0.9, 0.75, 0.2, 1.0)


def spoon_geoms(shape: ScoopSpoonShape) -> tuple[GeomSpec, ...]:
    """Head (plate, side walls, back wall), crank post, handle and foot in the body frame."""
    L, W, t, h = shape.head_length_m, shape.head_width_m, shape.plate_m, shape.wall_height_m
    m = shape.head_mass_kg / 4
    rgba = SPOON_RGBA
    plate = GeomSpec("box", (L / 2, W / 2, t / 2), pos=(-L / 2, 0.0, t / 2), mass_kg=m, rgba=rgba)
    walls = tuple(
        GeomSpec("box", (L / 2, t / 2, h / 2), pos=(-L / 2, y, h / 2), mass_kg=m, rgba=rgba)
        for y in (W / 2 - t / 2, -(W / 2 - t / 2))
    )
    back = GeomSpec("box", (t / 2, W / 2, h / 2), pos=(-t / 2, 0.0, h / 2), mass_kg=m, rgba=rgba)
    H, hw, hh, p = shape.crank_height_m, shape.handle_width_m / 2, shape.handle_height_m / 2, shape.post_m / 2
    post_mass = 0.2 * shape.handle_mass_kg
    crank = GeomSpec("box", (p, hw, H / 2), pos=(p, 0.0, H / 2), mass_kg=post_mass / 2, rgba=rgba)
    handle = GeomSpec(
        "box",
        (shape.handle_length_m / 2, hw, hh),
        pos=(shape.handle_length_m / 2, 0.0, H + hh),
        mass_kg=shape.handle_mass_kg - post_mass,
        rgba=rgba,
    )
    foot = GeomSpec(
        "box", (p, hw, H / 2), pos=(shape.handle_length_m - p, 0.0, H / 2), mass_kg=post_mass / 2, rgba=rgba
    )
    return (plate, *walls, back, crank, handle, foot)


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
    # OOD: novel shapes of the same height and at least the demo's inner radius (the head
    # fits), keeping the bead bed as deep (a wider bowl spreads the beads thinner).
    "square": BowlShape(0.055, 0.030, sides=4),  # square
    "hexagonal": BowlShape(0.058, 0.030, sides=6),  # hexagonal
}

TARGET_BOWLS: dict[str, BowlShape] = {
    "demo": BowlShape(0.068, 0.045, sides=16),
    "tall": BowlShape(0.068, 0.058, sides=16),  # +29 % height
    "wide": BowlShape(0.085, 0.045, sides=16),  # +25 % radius
    "square": BowlShape(0.064, 0.045, sides=4),  # square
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
BEAD_FRICTION = 0.4
BEAD_CONDIM = 4  # sliding and torsional friction: grains that slide stiffly but roll freely
BEAD_DAMPING = 0.002
BOWL_MASS_KG = 0.3
SUCCESS_MIN_PARTICLES = 5
MIN_GAP_M = 0.03  # sampled placements keep the objects' footprints this far apart
TABLE_HALF_SIZE_M = (0.5, 0.45)  # the table top spans x in [-0.5, 0.5], y in [-0.45, 0.45]
TABLE_MARGIN_M = 0.02  # the whole spoon lies at least this far inside the table's edges


class ScoopTask(Task):
    """Spoon, a bowl of beads and an empty bowl; placements jittered ±8 cm, ±30°.

    OOD episodes draw a novel spoon (wider or deeper head, thicker handle) and novel bowls
    (square or hexagonal source; wider, taller or square target).
    """

    name = "tool-use-scoop"
    time_limit_s = 70.0
    settle_s = 1.5
    jitter_m = 0.08
    jitter_yaw_rad = np.deg2rad(30.0)

    def demo_placement(self) -> Placement:
        return {
            "spoon": ObjectPlacement((0.21, -0.20), -np.pi / 2),
            "source_bowl": ObjectPlacement((-0.06, -0.06), 0.0),
            "target_bowl": ObjectPlacement((0.08, -0.14), 0.0),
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
            if self.separated(placement):
                return placement
        return {k: replace(v, variant=chosen[k]) for k, v in demo.items()}

    def separated(self, placement: Placement) -> bool:
        """Whether the spoon lies on the table and it and the two bowls keep :data:`MIN_GAP_M` apart.

        Bowls count as their circumcircles, the spoon as points along its axis.
        """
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
        on_table = np.all(np.abs(spoon_pts) < np.array(TABLE_HALF_SIZE_M) - TABLE_MARGIN_M)
        return bool(
            on_table
            and d_bowls > r_src + r_tgt + MIN_GAP_M
            and d_src > r_src + half_w + MIN_GAP_M
            and d_tgt > r_tgt + half_w + MIN_GAP_M
            and _scoop_trail_distance_m(np.array(src.xy_m), np.array(tgt.xy_m)) > r_tgt + MIN_GAP_M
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
            T_spoon = sim.object_pose("spoon")
        on_spoon = beads_on_head(points, T_spoon, SPOONS[placement["spoon"].variant])
        in_target = particles_inside(points, T_target, TARGET_BOWLS[placement["target_bowl"].variant])
        in_source = particles_inside(points, T_source, SOURCE_BOWLS[placement["source_bowl"].variant])
        n_target, n_source = int(in_target.sum()), int(in_source.sum())
        ok = n_target >= SUCCESS_MIN_PARTICLES
        reason = (
            f"{n_target}/{N_PARTICLES} beads in the target bowl (need {SUCCESS_MIN_PARTICLES}), "
            f"{n_source} left in the source bowl, {int(on_spoon.sum())} on the spoon"
        )
        metrics = {
            "particles_in_target": float(n_target),
            "particles_in_source": float(n_source),
            "fraction_in_target": float(n_target / N_PARTICLES),
            "particles_on_spoon": float(on_spoon.sum()),
        }
        return Outcome(bool(ok), reason, metrics)

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return scoop_demo_script(poses)

    @property
    def interference(self) -> InterferenceSpec:
        return InterferenceSpec(body="spoon", carried=(), arm="right")


def _scoop_trail_distance_m(source_xy_m: Array, target_xy_m: Array) -> float:
    """Distance of the target bowl's centre from the handle's trail while the head scoops.

    The spoon keeps the demo's heading (head away from the right arm, +y) while it scoops, so
    its handle and foot (which hangs down to the head's level) reach back towards -y from the
    source bowl's near wall; a target bowl standing there would block the dip.
    """
    shape = SPOONS["demo"]
    near_m = inner_radius_m(SOURCE_BOWLS["demo"])
    start = source_xy_m - np.array([0.0, near_m])
    end = start - np.array([0.0, shape.handle_length_m + shape.post_m])
    seg = end - start
    s = float(np.clip(np.dot(target_xy_m - start, seg) / np.dot(seg, seg), 0.0, 1.0))
    return float(np.linalg.norm(target_xy_m - (start + s * seg)))


def _circumradius(shape: BowlShape) -> float:
    return float(shape.radius_m / np.cos(np.pi / shape.sides))


def beads_on_head(points_m: Array, T_world_spoon: Array, shape: ScoopSpoonShape) -> np.ndarray:
    """Which particle centres (n, 3) lie on the spoon's head: over its plate, below its walls' tops."""
    T_spoon_world = invert_transform(T_world_spoon)
    local = (T_spoon_world[:3, :3] @ points_m.T).T + T_spoon_world[:3, 3]  # (n, 3)
    margin = PARTICLE_RADIUS_M
    result: np.ndarray = (
        (local[:, 0] > -shape.head_length_m - margin)
        & (local[:, 0] < margin)
        & (np.abs(local[:, 1]) < shape.head_width_m / 2)
        & (local[:, 2] > 0.0)
        & (local[:, 2] < shape.wall_height_m + 2 * PARTICLE_RADIUS_M)
    )
    return result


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
GRASP_X_M = 0.08  # the handle is held this far behind the crank: the gripper stays clear of the bowls' view
BACK_MARGIN_M = 0.006  # the crank keeps this far from the source bowl's wall
DIP_PITCH_DEG = 15.0  # head-down pitch of the dip: the lip enters the bed first
LIP_DIP_M = 0.002  # lip above the source bowl's inner floor at the end of the dip
LIP_PUSH_M = 0.001  # head bottom above the floor at the end of the push (level)
PUSH_M = 0.035  # push of the lip through the bead bed
HOVER_ABOVE_M = 0.03  # lip above the source rim before the dip
SCOOP_LIFT_M = 0.05  # head bottom above the source rim after the scoop
CARRY_ABOVE_M = 0.012  # head bottom above the target rim while carried
CARRY_PITCH_DEG = -6.0  # the head tilted back (front up) from the lift on: the beads rest on the back wall
DUMP_PITCH_DEG = 20.0  # head-down pitch of the dump: the beads roll towards the open front ...
DUMP_ROLL_DEG = -108.0  # ... and over the side wall away from the gripper
TIP_FRACTION = 0.5  # the turn is done in two straight motions (tip, dump): the head stays over the bowl


def _spoon_pose(
    yaw_rad: float, pitch_deg: float, point_m: Array, point_body: Array, roll_deg: float = 0.0
) -> Array:
    """The spoon's body pose (4, 4) that puts the body point ``point_body`` at ``point_m``.

    ``pitch_deg`` > 0 lowers the head (the front) below the handle; ``roll_deg`` then turns
    the spoon about its own head-to-handle axis.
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
    R_grasp = grasp_rotation(axis)
    grasp_body = np.array([GRASP_X_M, 0.0, shape.crank_height_m + GRASP_Z_M])
    grasp = (T_spoon @ np.array([*grasp_body, 1.0]))[:3]
    T_grasp = make_transform(grasp, R_grasp)
    T_tcp_spoon = invert_transform(T_grasp) @ T_spoon  # how the spoon sits in the hand
    yaw = float(np.arctan2(axis[1], axis[0]))  # the spoon keeps its heading: head away from the arm
    lip_body = np.array([-shape.head_length_m, 0.0, 0.0])  # bottom of the open front edge
    centre_body = np.array([-shape.head_length_m / 2, 0.0, shape.wall_height_m / 2])  # the head's centre

    def tcp_for(pitch_deg: float, point_m: Array, point_body: Array, roll_deg: float = 0.0) -> Array:
        T_spoon_goal = _spoon_pose(yaw, pitch_deg, point_m, point_body, roll_deg)
        return T_spoon_goal @ invert_transform(T_tcp_spoon)

    forward = -np.array([*axis, 0.0])  # handle -> head, horizontal
    up = np.array([0.0, 0.0, 1.0])
    src = np.array([*poses["source_bowl"][:2, 3], 0.0])
    tgt = np.array([*poses["target_bowl"][:2, 3], 0.0])
    floor = src_shape.wall_m + 0.0005
    back_offset = inner_radius_m(src_shape) - shape.post_m - BACK_MARGIN_M
    lip_offset = shape.head_length_m * np.cos(np.deg2rad(DIP_PITCH_DEG)) - back_offset
    dip_lip = src + lip_offset * forward + (floor + LIP_DIP_M) * up
    hover_lip = np.array([*dip_lip[:2], src_shape.height_m + HOVER_ABOVE_M])
    pushed_lip = np.array([*(dip_lip + PUSH_M * forward)[:2], floor + LIP_PUSH_M])
    scooped_xy = (pushed_lip - shape.head_length_m / 2 * forward)[:2]
    scooped_centre = np.array([*scooped_xy, src_shape.height_m + SCOOP_LIFT_M])
    carry_centre = tgt + (tgt_shape.height_m + CARRY_ABOVE_M + shape.wall_height_m / 2) * up
    tip = (CARRY_PITCH_DEG + TIP_FRACTION * (DUMP_PITCH_DEG - CARRY_PITCH_DEG),)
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
        MoveTo({"right": tcp_for(DIP_PITCH_DEG, hover_lip, lip_body)}, 2.4),  # reach_source
        Hold(0.4),
        MoveTo({"right": tcp_for(DIP_PITCH_DEG, dip_lip, lip_body)}, 1.4),  # dip
        Hold(0.4),
        MoveTo({"right": tcp_for(0.0, pushed_lip, lip_body)}, 1.6),  # push
        Hold(0.4),
        MoveTo({"right": tcp_for(CARRY_PITCH_DEG, scooped_centre, centre_body)}, 1.6),  # scoop_up
        Hold(0.4),
        MoveTo({"right": tcp_for(CARRY_PITCH_DEG, carry_centre, centre_body)}, 2.4),  # carry
        Hold(0.4),
        MoveTo({"right": tcp_for(*tip, carry_centre, centre_body, DUMP_ROLL_DEG * TIP_FRACTION)}, 1.2),  # tip
        Hold(0.4),
        MoveTo({"right": tcp_for(DUMP_PITCH_DEG, carry_centre, centre_body, DUMP_ROLL_DEG)}, 1.2),  # dump
        Hold(1.5),
    ]


TASK = ScoopTask
