"""Unscrew + pouring (long horizon): unscrew the cap of a bottle of "water", then pour it into a mug.

The left arm grasps the capped bottle where it stands, lifts it and presents it at the
unscrew spot :data:`~vlbc.runtime.sim.tasks.unscrew.DEMO_XY` (as in ``unscrew``); the right
arm unscrews the cap, lifts it off, carries it aside and drops it (opens its gripper);
the left arm, still holding the bottle, carries it above the mug standing on the table
and tilts it about its tool z axis (world y) by 150 deg until the water runs out of the
open neck. The mug stands on the camera's side (+x) of the bottle: behind it (-x) the left
arm, which holds the bottle at the unscrew spot until the carry, hides it from the camera.

The bottle: the threaded cap of :class:`~vlbc.runtime.sim.tasks.unscrew.ScrewBottle` (hinge +
slide coupled by the ``bottle/thread`` joint equality while the thread is engaged), but
the body's top is a smooth conical shoulder (slabs, :func:`_shoulder`) narrowing to a neck
that is a hollow tube of inner radius :data:`NECK_INNER_M`, so the particles (radius
:data:`PARTICLE_RADIUS_M`) that start packed on the bottle's floor, under the closed cap,
run out once the cap is off. The cap of the unscrew bottle can only slide 6 cm up its
axis; here it is removable: it also has x/y slides and two tilt hinges (relative to the
bottle body), locked by joint equalities (``bottle/lock_*``) until the thread has ended
and the cap has been lifted :data:`RELEASE_LIFT_M` off its seat. Then
:meth:`UnscrewPouringTask.physics_hook` releases the locks for good (latched in
``eq_active``) and clears the thread's damping/armature/friction, so the cap is a free
body that falls where it is dropped.

Success (judged from the simulator at the end of the episode, privileged): the cap is
off -- it turned past the thread's end (hinge >= ``THREAD_END_RAD``) and its body is at
least :data:`CAP_OFF_M` (5 cm) away from its screwed-home seat on the bottle's neck --
AND at least :data:`SUCCESS_FRACTION` (50 %) of the :data:`N_PARTICLES` particles lie
inside the mug (within its inner radius, between its floor and its rim, mug frame).

OOD: a novel bottle (fat, slim, square body, big cap: the unscrew instances) and a
novel mug (no handle, tall, short: the pouring library's instances).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, matrix_to_quat, rot_y, rot_z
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
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo
from vlbc.runtime.sim.tasks.library import MUGS
from vlbc.runtime.sim.tasks.pouring import MUG_WALL_M, SUCCESS_FRACTION
from vlbc.runtime.sim.tasks.unscrew import (
    BODY_RGBA,
    BODY_WALL_M,
    DEMO_XY,
    HINGE_ARMATURE,
    HINGE_DAMPING,
    HINGE_FRICTION_NM,
    LEFT_GRASP_BACK_M,
    LEFT_GRASP_Z_M,
    NECK_GAP_M,
    SCREW_BOTTLES,
    SLIDE_ARMATURE_KG,
    SLIDE_DAMPING,
    START_XY,
    THREAD_END_RAD,
    ScrewBottle,
    ScrewBottleShape,
    _ring,
    _side_rotation,
    cap_state,
    unscrew_demo_script,
)

N_PARTICLES = 40
PARTICLE_RADIUS_M = 0.0045
PARTICLE_MASS_KG = 0.003
NECK_OUTER_M = 0.016
NECK_INNER_M = 0.013
TOP_PLATE_M = 0.004
SHOULDER_HEIGHT_M = 0.045  # a cone of >= 60 deg: the lower side of a fat bottle tilted 135 deg slopes down
FLOOR_M = 0.010  # a thick inner floor: stacked soft particles sink through a 4 mm one
PARTICLE_SOLREF_S = 0.01
RELEASE_LIFT_M = 0.02
CAP_OFF_M = 0.05
LOCKS = ("cap_x", "cap_y", "cap_tx", "cap_ty")
LOCKED_ARMATURE = 0.01  # conditions the locked cap DOFs (a tiny armature makes the solver diverge)
FREE_ARMATURE = 0.0001
LOCK_SOLREF_S = 0.02

# The thread's bottles, 30 % lighter than unscrew's: they carry ~0.12 kg of water.
WATER_BOTTLES: dict[str, ScrewBottleShape] = {
    k: replace(s, mass_kg=round(0.7 * s.mass_kg, 3)) for k, s in SCREW_BOTTLES.items()
}

# The mug stands on the camera's side (+x) of the bottle: the left arm, which holds the bottle at the
# unscrew spot until the carry, hangs on the far side of its hand (elbow up, wrist link towards -x) and
# would hide a mug standing behind it (at -x) from the camera when carry_bottle grounds it.
MUG_XY = (0.22, 0.07)
MUG_YAW_RAD = np.pi  # handle towards -x, under the tilted bottle's mouth side, away from the camera
MUG_JITTER_M = 0.06
# The left hand grasps the bottle from +y with its fingers open along x and its wrist ~0.25 m towards
# +y: a placement is kept only if the mug stands clear of the open fingers, beside the bottle in +x.
MIN_MUG_GAP_X_M = 0.13


@dataclass(frozen=True)
class TiltedGeom(GeomSpec):
    """A geom turned by ``tilt_rad`` about its own y axis (after its yaw): a slab of a cone or pyramid."""

    tilt_rad: float = 0.0

    def xml(self, name: str) -> str:
        q = " ".join(f"{v:.6g}" for v in matrix_to_quat(rot_z(self.yaw_rad) @ rot_y(self.tilt_rad)))
        plain, yaw_only = super().xml(name), f'quat="{_quat_of_yaw(self.yaw_rad)}"'
        if yaw_only not in plain:
            raise ValueError(f"geom {name}: no {yaw_only} to replace in {plain}")
        return plain.replace(yaw_only, f'quat="{q}"', 1)


def _quat_of_yaw(yaw_rad: float) -> str:
    return " ".join(f"{v:.6g}" for v in matrix_to_quat(rot_z(yaw_rad)))


def _shoulder(inner_m: float, top_m: float, sides: int, mass_kg: float) -> tuple[GeomSpec, ...]:
    """The shoulder: slabs (thickness TOP_PLATE_M) whose undersides form a cone (a pyramid when
    square) rising :data:`SHOULDER_HEIGHT_M` from the body's inner wall to the neck's bore at
    ``top_m``. Smooth, so that the water of the tilted bottle slides along it into the neck (steps
    of a staircase, each about a particle radius high, trap the particles of a wide bottle)."""
    run = inner_m - NECK_INNER_M
    slope = float(np.arctan2(SHOULDER_HEIGHT_M, run))
    half_len = 0.5 * float(np.hypot(run, SHOULDER_HEIGHT_M))
    t = TOP_PLATE_M / 2
    n = 4 if sides == 4 else 16
    half_width = inner_m if sides == 4 else inner_m * np.tan(np.pi / n) + 0.0005
    # the slab's centre: the mid-point of the cone's line (from the wall up to the bore), moved by t
    # along the slab's outward normal (radial, z in the slab's azimuth plane)
    normal = np.array([np.sin(slope), 0.0, np.cos(slope)])
    c = np.array([NECK_INNER_M + run / 2, 0.0, top_m - SHOULDER_HEIGHT_M / 2]) + t * normal
    return tuple(
        TiltedGeom(
            "box",
            (half_len, half_width, t),
            pos=(c[0] * np.cos(phi), c[0] * np.sin(phi), c[2]),
            yaw_rad=float(phi),
            tilt_rad=slope,
            mass_kg=mass_kg / n,
            rgba=BODY_RGBA,
        )
        for phi in np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    )


@dataclass(frozen=True)
class WaterBottle(ScrewBottle):
    """The unscrew bottle with an open (hollow) neck and a removable cap."""

    def body_geoms(self) -> tuple[GeomSpec, ...]:
        s = self.shape
        walls = objects.container_geoms(
            s.radius_m, s.body_height_m, BODY_WALL_M, 0.8 * s.mass_kg, BODY_RGBA, s.sides
        )
        top = _shoulder(s.radius_m - BODY_WALL_M, s.body_height_m, s.sides, 0.1 * s.mass_kg)
        neck_h = NECK_GAP_M + 0.01
        neck = _ring(
            NECK_OUTER_M,
            neck_h,
            s.body_height_m - 0.002,
            NECK_OUTER_M - NECK_INNER_M,
            16,
            0.1 * s.mass_kg,
            BODY_RGBA,
        )
        floor = GeomSpec(
            "box" if s.sides == 4 else "cylinder",
            (s.radius_m - 0.002, s.radius_m - 0.002, FLOOR_M / 2)
            if s.sides == 4
            else (s.radius_m - 0.002, FLOOR_M / 2),
            pos=(0.0, 0.0, FLOOR_M / 2),
            mass_kg=0.05 * s.mass_kg,
            rgba=BODY_RGBA,
        )
        return (*walls, floor, *top, *neck)

    def xml(self) -> str:
        s = self.shape
        q = " ".join(f"{v:.6g}" for v in matrix_to_quat(rot_z(self.yaw_rad)))
        body = "\n".join(g.xml(f"{self.name}/g{i}") for i, g in enumerate(self.body_geoms()))
        cap = "\n".join(g.xml(f"{self.name}/cap_g{i}") for i, g in enumerate(self.cap_geoms()))
        n = self.name
        free = f'armature="{LOCKED_ARMATURE}" damping="0.0001" limited="false"'
        return (
            f'<body name="{n}" pos="{self.xy_m[0]:.6g} {self.xy_m[1]:.6g} 0.0005" quat="{q}">\n'
            f'<joint type="free" name="{n}/free"/>\n{body}\n'
            f'<body name="{n}/cap" pos="0 0 {s.cap_bottom_m:.6g}">\n'
            f'<joint name="{n}/cap_x" type="slide" axis="1 0 0" {free}/>\n'
            f'<joint name="{n}/cap_y" type="slide" axis="0 1 0" {free}/>\n'
            f'<joint name="{self.slide}" type="slide" axis="0 0 1" limited="false" '
            f'damping="{SLIDE_DAMPING}" armature="{SLIDE_ARMATURE_KG}"/>\n'
            f'<joint name="{self.hinge}" type="hinge" axis="0 0 1" range="0 1000" damping="{HINGE_DAMPING}" '
            f'frictionloss="{HINGE_FRICTION_NM}" armature="{HINGE_ARMATURE}"/>\n'
            f'<joint name="{n}/cap_tx" type="hinge" axis="1 0 0" {free}/>\n'
            f'<joint name="{n}/cap_ty" type="hinge" axis="0 1 0" {free}/>\n'
            f"{cap}\n</body>\n</body>"
        )

    def lock_xml(self) -> tuple[str, ...]:
        """Equalities that hold the cap on the neck's axis (released once it is off the thread)."""
        return tuple(
            f'<joint name="{self.name}/lock_{j}" joint1="{self.name}/{j}" polycoef="0 0 0 0 0" '
            f'solref="{LOCK_SOLREF_S} 1" solimp="0.99 0.999 0.001"/>'
            for j in LOCKS
        )


class UnscrewPouringTask(Task):
    """Capped bottle of water (started as in unscrew) and a mug on the table."""

    name = "unscrew+pouring"
    time_limit_s = 75.0
    settle_s = 2.0
    instances: ClassVar[Mapping[str, Mapping[str, object]]] = {"bottle": WATER_BOTTLES, "mug": MUGS}

    def demo_placement(self) -> Placement:
        return {"bottle": ObjectPlacement(DEMO_XY, 0.0), "mug": ObjectPlacement(MUG_XY, MUG_YAW_RAD)}

    def sample_placement(self, rng: np.random.Generator, setting: str) -> Placement:
        """Bottle jittered +-8 cm / +-30 deg around unscrew's start, mug +-6 cm / +-30 deg around its demo
        spot (on the camera's side), kept clear of the left hand."""
        while True:
            b = jitter_placement(rng, ObjectPlacement(START_XY, 0.0), self.jitter_m, self.jitter_yaw_rad)
            m = jitter_placement(rng, self.demo_placement()["mug"], MUG_JITTER_M, self.jitter_yaw_rad)
            if m.xy_m[0] - b.xy_m[0] >= MIN_MUG_GAP_X_M:
                break
        return {
            "bottle": replace(b, variant=pick_variant(rng, setting, WATER_BOTTLES)),
            "mug": replace(m, variant=pick_variant(rng, setting, MUGS)),
        }

    def element(self, placement: Placement) -> WaterBottle:
        b = placement["bottle"]
        return WaterBottle("bottle", b.xy_m, b.yaw_rad, WATER_BOTTLES[b.variant])

    def build_scene(self, placement: Placement) -> SceneSpec:
        bottle, m = self.element(placement), placement["mug"]
        s = bottle.shape
        inner_r = s.radius_m - BODY_WALL_M
        local = objects.particle_positions(N_PARTICLES, inner_r, FLOOR_M, PARTICLE_RADIUS_M)
        centers = (rot_z(bottle.yaw_rad) @ local.T).T + np.array([*bottle.xy_m, 0.0005])
        return SceneSpec(
            bodies=(
                bottle,
                objects.mug("mug", m.xy_m, m.yaw_rad, MUGS[m.variant]),
                *objects.particles(
                    "water", centers, PARTICLE_RADIUS_M, PARTICLE_MASS_KG, solref_s=PARTICLE_SOLREF_S
                ),
            ),
            equalities=(bottle.thread_xml(), *bottle.lock_xml()),
        )

    @property
    def particle_names(self) -> tuple[str, ...]:
        """Body names of the water particles."""
        return tuple(f"water{i}" for i in range(N_PARTICLES))

    def physics_hook(self, sim: Simulation) -> None:
        """The thread (engaged below THREAD_END_RAD) and the cap's release once it is off the neck."""
        hinge, slide = cap_state(sim)
        lock_ids = [sim.model.equality(f"bottle/lock_{j}").id for j in LOCKS]
        locked = bool(sim.data.eq_active[lock_ids[0]])
        if locked and hinge >= THREAD_END_RAD and slide >= RELEASE_LIFT_M:
            locked = False
            for name in ("cap_slide", "cap_hinge", *LOCKS):
                j = sim.model.joint(f"bottle/{name}")
                dof = j.dofadr[0]
                sim.model.dof_damping[dof] = 0.0001
                sim.model.dof_armature[dof] = FREE_ARMATURE
                sim.model.dof_frictionloss[dof] = 0.0
                sim.model.jnt_limited[j.id] = 0
        for i in lock_ids:
            sim.data.eq_active[i] = locked
        sim.data.eq_active[sim.model.equality("bottle/thread").id] = locked and hinge < THREAD_END_RAD

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        with sim.privileged("evaluator"):
            hinge, _ = cap_state(sim)
            T_bottle = sim.object_pose("bottle")
            cap_world = sim.data.body("bottle/cap").xpos.copy()
            T_mug_world = invert_transform(sim.object_pose("mug"))
            points = sim.body_positions(self.particle_names)
        seat = T_bottle[:3, :3] @ np.array(
            [0.0, 0.0, WATER_BOTTLES[placement["bottle"].variant].cap_bottom_m]
        )
        cap_dist = float(np.linalg.norm(cap_world - (T_bottle[:3, 3] + seat)))
        cap_off = bool(hinge >= THREAD_END_RAD and cap_dist >= CAP_OFF_M)
        local = (T_mug_world[:3, :3] @ points.T).T + T_mug_world[:3, 3]
        radial = np.linalg.norm(local[:, :2], axis=1)
        mug = MUGS[placement["mug"].variant]
        inside = (radial < mug.radius_m - MUG_WALL_M) & (local[:, 2] > 0.0) & (local[:, 2] < mug.height_m)
        fraction = float(inside.mean())
        ok = bool(cap_off and fraction >= SUCCESS_FRACTION)
        reason = (
            f"cap {'off' if cap_off else 'on'} (turned {np.degrees(hinge):.0f} deg, {cap_dist * 1000:.0f} mm "
            f"from its seat, need {CAP_OFF_M * 1000:.0f}); {int(inside.sum())}/{len(inside)} particles in "
            f"the mug ({fraction:.0%}, need {SUCCESS_FRACTION:.0%})"
        )
        metrics = {"cap_turn_rad": float(hinge), "cap_off_m": cap_dist, "fraction_in_mug": fraction}
        return Outcome(ok, reason, metrics)

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return (GroundingLabel("bottle", ("bottle",)), GroundingLabel("mug", ("mug", "cup")))

    def demo_script(self, poses: Mapping[str, Array]) -> Sequence[DemoStep]:
        return unscrew_pouring_demo_script(poses)


POUR_ANGLE_RAD = np.deg2rad(-150.0)  # the bottle axis 60 deg below horizontal: a wide bottle drains in ~2 s
MOUTH_ABOVE_RIM_M = 0.04
CARRY_Z_M = 0.26  # the bottle's bottom passes ~5 cm above a tall mug's rim on the way
CAP_ASIDE_M = np.array([0.0, -0.12, -0.03])
RAISE_M = 0.03


def unscrew_pouring_demo_script(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher: unscrew's steps, then drop the cap aside, carry the bottle over the mug, tilt it."""
    shape = WATER_BOTTLES["demo"]
    T = make_transform
    steps = list(unscrew_demo_script(poses))
    assert isinstance(steps[-1], Hold) and isinstance(steps[-2], MoveTo)
    cap_lifted = steps[-2].goals["right"]
    presented = next(st.goals["left"] for st in steps if isinstance(st, MoveTo) and len(st.goals) == 2)
    raised = T(presented[:3, 3] + np.array([0.0, 0.0, RAISE_M]), presented[:3, :3])
    steps[-1] = Hold(0.4)
    R_left = _side_rotation(np.array([0.0, -1.0, 0.0]))
    R_pour = rot_y(POUR_ANGLE_RAD) @ R_left
    mug_xy = poses["mug"][:2, 3]
    axis = rot_y(POUR_ANGLE_RAD)[:, 2]  # the bottle's axis once tilted
    mouth_along_axis = shape.cap_bottom_m + 0.008 - LEFT_GRASP_Z_M
    mouth = np.array([*mug_xy, MUGS["demo"].height_m + MOUTH_ABOVE_RIM_M])
    grasp_axis = mouth - mouth_along_axis * axis
    tcp_pour = grasp_axis + np.array([0.0, LEFT_GRASP_BACK_M, 0.0])
    tcp_carry = np.array([tcp_pour[0], tcp_pour[1], CARRY_Z_M])
    aside = cap_lifted[:3, 3] + CAP_ASIDE_M
    return [
        *steps,
        # drop_cap (both arms: the left raises the bottle off the table meanwhile, and the left arm
        # does not leave before the right arm has let go of the cap)
        MoveTo({"right": T(aside, cap_lifted[:3, :3]), "left": raised}, 1.6),
        Hold(0.3),
        Grip({"right": False}, 0.8),
        MoveTo({"left": T(tcp_carry, R_left)}, 3.0),  # carry_bottle
        Hold(0.4),
        MoveTo({"left": T(tcp_pour, R_pour)}, 2.6),  # pour_water
        Hold(2.5),
    ]


TASK = UnscrewPouringTask
