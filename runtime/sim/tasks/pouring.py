"""Pouring: the right arm pours "water" (free spheres) from a bottle into a mug the left arm holds.

Success: at least :data:`SUCCESS_FRACTION` of the particles lie inside the mug
(within its inner radius, between its floor and its rim, in the mug's frame) at
the end of the episode. OOD episodes draw a novel bottle (tall, short, square) and a
novel mug (no handle, tall, short) from :mod:`vlbc.runtime.sim.props.containers`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, rot_y
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import containers, particles
from vlbc.runtime.sim.scene import SceneElement
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Hold, MoveTo, side_grasp_rotation

SUCCESS_FRACTION = 0.5
N_PARTICLES = 50
PARTICLE_RADIUS_M = 0.0055
MUG_WALL_M = containers.MUG_LOOK.wall_m
BOTTLE_WALL_M = containers.BOTTLE_LOOK.wall_m
PARTICLES = particles.particle_names("water", N_PARTICLES)

BOTTLE = Prop(
    "bottle",
    containers.bottle,
    containers.BOTTLES,
    ("bottle",),
    ObjectPlacement((0.06, -0.15), 0.0),
    approached_by="right",
    carries=PARTICLES,
)
MUG = Prop(
    "mug",
    containers.mug,
    containers.MUGS,
    ("mug", "cup"),
    ObjectPlacement((0.06, 0.15), -np.pi / 2),
    approached_by="left",
)


def water_in(bottle: containers.ContainerShape, xy_m: tuple[float, float]) -> tuple[SceneElement, ...]:
    """The :data:`N_PARTICLES` water particles packed in a bottle standing at ``xy_m``."""
    inner_m = bottle.radius_m - BOTTLE_WALL_M
    local = particles.particle_positions(N_PARTICLES, inner_m, BOTTLE_WALL_M, PARTICLE_RADIUS_M)
    return particles.particles("water", local + np.array([xy_m[0], xy_m[1], 0.0]), PARTICLE_RADIUS_M, 0.004)


def fraction_in_mug(points_m: Array, T_world_mug: Array, mug: containers.ContainerShape) -> Outcome:
    """The success predicate from the particles' positions (n, 3) and the mug's true pose (4, 4)."""
    T_mug_world = invert_transform(T_world_mug)
    local = (T_mug_world[:3, :3] @ points_m.T).T + T_mug_world[:3, 3]  # (n, 3)
    radial = np.linalg.norm(local[:, :2], axis=1)
    inside = (radial < mug.radius_m - MUG_WALL_M) & (local[:, 2] > 0.0) & (local[:, 2] < mug.height_m)
    fraction = float(inside.mean())
    reason = (
        f"{inside.sum()}/{len(inside)} particles in the mug ({fraction:.0%}, need {SUCCESS_FRACTION:.0%})"
    )
    return Outcome(fraction >= SUCCESS_FRACTION, reason, {"fraction_in_mug": fraction})


GRASP_HEIGHT_BOTTLE_M = 0.075
GRASP_HEIGHT_MUG_M = 0.05
PREGRASP_BACKOFF_M = 0.10
LIFT_M = 0.15
POUR_ANGLE_RAD = np.deg2rad(-118.0)
MUG_MEET_M = np.array([0.10, 0.0, 0.20])
MEET_CLEARANCE_M = np.array([0.05, 0.0, 0.05])


def pouring_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's pouring: grasp both, lift, meet above the table centre, tilt the bottle."""
    R_right = side_grasp_rotation(np.array([0.0, 1.0, 0.0]))
    R_left = side_grasp_rotation(np.array([0.0, -1.0, 0.0]))
    grasp_r = np.array([*poses["bottle"][:2, 3], GRASP_HEIGHT_BOTTLE_M])
    grasp_l = np.array([*poses["mug"][:2, 3], GRASP_HEIGHT_MUG_M])
    back = np.array([0.0, PREGRASP_BACKOFF_M, 0.0])
    up = np.array([0.0, 0.0, LIFT_M])
    mouth_offset = (BOTTLE.variants.demo.height_m - GRASP_HEIGHT_BOTTLE_M) * np.array(
        [np.sin(POUR_ANGLE_RAD), 0.0, np.cos(POUR_ANGLE_RAD)]
    )
    mouth_target = MUG_MEET_M + np.array([0.0, 0.0, MUG.variants.demo.height_m - GRASP_HEIGHT_MUG_M + 0.03])
    bottle_pour = mouth_target - mouth_offset
    T = make_transform
    return [
        *steps.approach_and_grasp(
            {"right": T(grasp_r - back, R_right), "left": T(grasp_l + back, R_left)},
            {"right": T(grasp_r, R_right), "left": T(grasp_l, R_left)},
        ),
        *steps.move_and_hold({"right": T(grasp_r + up, R_right), "left": T(grasp_l + up, R_left)}, 1.4),
        *steps.move_and_hold(
            {"right": T(bottle_pour + MEET_CLEARANCE_M, R_right), "left": T(MUG_MEET_M, R_left)}, 2.4
        ),
        MoveTo({"right": T(bottle_pour, rot_y(POUR_ANGLE_RAD) @ R_right)}, 2.6),
        Hold(2.0),
    ]


class PouringTask(DeclaredTask):
    """Bottle of particles + mug with a handle; placements jittered ±8 cm, ±30°."""

    declaration = TaskDeclaration(
        "pouring", (BOTTLE, MUG), None, pouring_demo_script, time_limit_s=40.0, settle_s=2.0
    )
    particle_names = PARTICLES

    def extra_bodies(self, placement: Placement) -> tuple[SceneElement, ...]:
        return water_in(BOTTLE.shape(placement), placement["bottle"].xy_m)

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            T_mug = sim.object_pose("mug")
            points = sim.body_positions(PARTICLES)
        return fraction_in_mug(points, T_mug, MUG.shape(placement))


TASK = PouringTask
