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

The props are :mod:`vlbc.runtime.sim.props.funnel`'s (funnel in its holder, heavy bottle)
and the containers' mug; placements whose bottle stands closer than :data:`MIN_GAP_M` to
the funnel or the mug are drawn again. OOD: a novel funnel (narrow, long or short spout),
bottle (wide, square, slim) and mug (no handle, tall, short).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, rot_y, tilt_rad
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import containers, particles
from vlbc.runtime.sim.props.containers import ContainerShape
from vlbc.runtime.sim.props.contents import inside_container
from vlbc.runtime.sim.props.funnel import (
    FUNNELS,
    HEAVY_BOTTLE_WALL_M,
    HEAVY_BOTTLES,
    FunnelShape,
    funnel_in_holder,
    funnel_rest_z,
    heavy_bottle,
)
from vlbc.runtime.sim.scene import SceneElement
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo, side_grasp_rotation
from vlbc.runtime.sim.tasks.rejection_sampling import sample_accepted

SUCCESS_FRACTION = 0.5
MAX_FUNNEL_TILT_RAD = np.deg2rad(20.0)
MAX_BOTTLE_TILT_RAD = np.deg2rad(15.0)
N_PARTICLES = 40
PARTICLE_RADIUS_M = 0.0055
PARTICLE_MASS_KG = 0.002
PARTICLES = particles.particle_names("water", N_PARTICLES)
MIN_GAP_M = 0.14  # smallest centre distance between the bottle and the funnel or the mug
BOTTLES = HEAVY_BOTTLES
BOTTLE_WALL_M = HEAVY_BOTTLE_WALL_M
MUGS = containers.MUGS
MUG_WALL_M = containers.MUG_LOOK.wall_m

FUNNEL = Prop(
    "funnel",
    funnel_in_holder,
    FUNNELS,
    ("funnel",),
    ObjectPlacement((0.06, -0.17), 0.0),
    approached_by="right",
    carries=("funnel_holder",),
)
BOTTLE = Prop(
    "bottle", heavy_bottle, BOTTLES, ("bottle",), ObjectPlacement((0.08, 0.0), 0.0), approached_by="right"
)
MUG = Prop(
    "mug",
    containers.mug,
    MUGS,
    ("mug", "cup"),
    ObjectPlacement((0.06, 0.16), -np.pi / 2),
    approached_by="left",
    carries=PARTICLES,
)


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
    inside = inside_container(particles_world, T_bottle, inner_r, bottle_shape.height_m)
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


def bottle_clear(placement: Placement) -> bool:
    """Whether the bottle stands at least :data:`MIN_GAP_M` from the funnel and from the mug."""
    b = np.array(placement["bottle"].xy_m)
    return all(np.linalg.norm(np.array(placement[k].xy_m) - b) >= MIN_GAP_M for k in ("funnel", "mug"))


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
    fshape, bshape, mshape = FUNNELS.demo, BOTTLES.demo, MUGS.demo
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
    prepour = pour + np.array([-np.sign(axis[0]) * PREPOUR_M[0], 0.0, PREPOUR_M[2]])
    return [
        *steps.approach_and_grasp(
            {"right": T(grasp_r + back_r, R_right), "left": T(grasp_l + back_l, R_left)},
            {"right": T(grasp_r, R_right), "left": T(grasp_l, R_left)},
        ),
        *steps.move_and_hold({"right": T(lift_r, R_right), "left": T(lift_l, R_left)}, 1.4),
        *steps.move_and_hold({"right": T(above, R_right)}, 2.4),
        *steps.move_and_hold({"right": T(place, R_right)}, 1.2),
        Grip({"right": False}, 0.8),
        *steps.move_and_hold({"right": T(place + RETREAT_M, R_right), "left": T(prepour, R_left)}, 2.4),
        MoveTo({"left": T(pour, rot_y(a) @ R_left)}, 3.5),
        Hold(2.0),
    ]


class FunnelTask(DeclaredTask):
    """Funnel (in its holder) + bottle + mug with particles; placements jittered ±8 cm, ±30°."""

    declaration = TaskDeclaration(
        "tool-use-funnel", (FUNNEL, BOTTLE, MUG), teacher=funnel_demo_script, time_limit_s=60.0, settle_s=2.0
    )
    particle_names = PARTICLES

    def sample_placement(self, rng: np.random.Generator, setting: str) -> Placement:
        return sample_accepted(self, rng, setting, bottle_clear)

    def extra_bodies(self, placement: Placement) -> tuple[SceneElement, ...]:
        m, mug = placement["mug"], MUG.shape(placement)
        local = particles.particle_positions(
            N_PARTICLES, mug.radius_m - MUG_WALL_M, MUG_WALL_M, PARTICLE_RADIUS_M
        )
        centers = local + np.array([m.xy_m[0], m.xy_m[1], 0.0])
        return particles.particles("water", centers, PARTICLE_RADIUS_M, PARTICLE_MASS_KG)

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            T_funnel = sim.object_pose("funnel")
            T_bottle = sim.object_pose("bottle")
            points = sim.body_positions(PARTICLES)
        return judge(T_funnel, T_bottle, points, FUNNEL.shape(placement), BOTTLE.shape(placement))


TASK = FunnelTask
