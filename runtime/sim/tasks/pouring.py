"""Pouring: the right arm pours "water" (free spheres) from a bottle into a mug the left arm holds.

Success: at least :data:`SUCCESS_FRACTION` of the particles lie inside the mug
(within its inner radius, between its floor and its rim, in the mug's frame) at
the end of the episode.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import ClassVar

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, rot_y
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.scene import SceneSpec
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
from vlbc.runtime.sim.tasks.library import BOTTLES, MUGS

SUCCESS_FRACTION = 0.5
N_PARTICLES = 50
PARTICLE_RADIUS_M = 0.0055
MUG_WALL_M = 0.005
BOTTLE_WALL_M = 0.004


class PouringTask(Task):
    """Bottle of particles + mug with a handle; placements jittered ±8 cm, ±30°.

    OOD episodes draw a novel bottle (tall, short, square) and a novel mug (no handle,
    tall, short) from :mod:`vlbc.runtime.sim.tasks.library`.
    """

    name = "pouring"
    time_limit_s = 40.0
    settle_s = 2.0
    instances: ClassVar[Mapping[str, Mapping[str, object]]] = {"bottle": BOTTLES, "mug": MUGS}

    def demo_placement(self) -> Placement:
        return {
            "bottle": ObjectPlacement((0.06, -0.15), 0.0),
            "mug": ObjectPlacement((0.06, 0.15), -np.pi / 2),
        }

    def build_scene(self, placement: Placement) -> SceneSpec:
        b, m = placement["bottle"], placement["mug"]
        bottle_shape = BOTTLES[b.variant]
        inner_r = bottle_shape.radius_m - BOTTLE_WALL_M
        local = objects.particle_positions(N_PARTICLES, inner_r, BOTTLE_WALL_M, PARTICLE_RADIUS_M)
        centers = local + np.array([b.xy_m[0], b.xy_m[1], 0.0])
        return SceneSpec(
            bodies=(
                objects.bottle("bottle", b.xy_m, b.yaw_rad, bottle_shape),
                objects.mug("mug", m.xy_m, m.yaw_rad, MUGS[m.variant]),
                *objects.particles("water", centers, PARTICLE_RADIUS_M, 0.004),
            )
        )

    @property
    def particle_names(self) -> tuple[str, ...]:
        """Body names of the water particles."""
        return tuple(f"water{i}" for i in range(N_PARTICLES))

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            T_mug_world = invert_transform(sim.object_pose("mug"))
            points = sim.body_positions(self.particle_names)
        local = (T_mug_world[:3, :3] @ points.T).T + T_mug_world[:3, 3]  # (n, 3)
        radial = np.linalg.norm(local[:, :2], axis=1)
        shape = MUGS[placement["mug"].variant]
        inside = (radial < shape.radius_m - MUG_WALL_M) & (local[:, 2] > 0.0) & (local[:, 2] < shape.height_m)
        fraction = float(inside.mean())
        ok = fraction >= SUCCESS_FRACTION
        reason = (
            f"{inside.sum()}/{len(inside)} particles in the mug ({fraction:.0%}, need {SUCCESS_FRACTION:.0%})"
        )
        return Outcome(ok, reason, {"fraction_in_mug": fraction})

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (GroundingLabel("bottle", ("bottle",)), GroundingLabel("mug", ("mug", "cup")))

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return pouring_demo_script(poses)

    @property
    def interference(self) -> InterferenceSpec:
        return InterferenceSpec(body="bottle", carried=self.particle_names, arm="right")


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
    bottle_xy = poses["bottle"][:2, 3]
    mug_xy = poses["mug"][:2, 3]
    grasp_r = np.array([*bottle_xy, GRASP_HEIGHT_BOTTLE_M])
    grasp_l = np.array([*mug_xy, GRASP_HEIGHT_MUG_M])
    back = np.array([0.0, PREGRASP_BACKOFF_M, 0.0])
    up = np.array([0.0, 0.0, LIFT_M])
    mouth_offset = (BOTTLES["demo"].height_m - GRASP_HEIGHT_BOTTLE_M) * np.array(
        [np.sin(POUR_ANGLE_RAD), 0.0, np.cos(POUR_ANGLE_RAD)]
    )
    mouth_target = MUG_MEET_M + np.array([0.0, 0.0, MUGS["demo"].height_m - GRASP_HEIGHT_MUG_M + 0.03])
    bottle_pour = mouth_target - mouth_offset
    bottle_meet = bottle_pour + MEET_CLEARANCE_M
    T = make_transform
    return [
        Hold(0.5),
        MoveTo({"right": T(grasp_r - back, R_right), "left": T(grasp_l + back, R_left)}, 2.2),
        Hold(0.4),
        MoveTo({"right": T(grasp_r, R_right), "left": T(grasp_l, R_left)}, 1.4),
        Hold(0.3),
        Grip({"right": True, "left": True}, 0.8),
        MoveTo({"right": T(grasp_r + up, R_right), "left": T(grasp_l + up, R_left)}, 1.4),
        Hold(0.4),
        MoveTo({"right": T(bottle_meet, R_right), "left": T(MUG_MEET_M, R_left)}, 2.4),
        Hold(0.4),
        MoveTo({"right": T(bottle_pour, rot_y(POUR_ANGLE_RAD) @ R_right)}, 2.6),
        Hold(2.0),
    ]


TASK = PouringTask
