"""Threaded-cap bottles: a cap that turns on a thread about the bottle's axis and lifts off.

The cap is a child body of the bottle on a hinge (turn, ``<name>/cap_hinge``) and a
slide (lift, ``<name>/cap_slide``) about the bottle's axis. While the thread is engaged, a
joint-coupling equality ``<name>/thread`` ties the lift to the turn (``slide =
THREAD_PITCH_M_PER_RAD * hinge``), the hinge cannot turn below 0 (the cap is screwed home)
and its friction gives the thread resistance, so the cap cannot be pulled off before it is
turned. Once the cap has turned :data:`THREAD_END_RAD` (about 92 deg) the thread ends:
:func:`engage_thread` (a task's physics hook) switches the coupling off.

The builders share the cap and the thread:

- :func:`standing_bottle` and :func:`lying_bottle` (on its side): a closed body; the cap
  slides up to :data:`SLIDE_RANGE_M` off the neck and stays captive (:class:`CaptiveCapPhysics`).
- :func:`water_bottle`: a drainable body (a smooth conical shoulder narrowing to a hollow
  neck of inner radius :data:`NECK_INNER_M`, a thick inner floor) and a removable cap, which
  also has x/y slides and two tilt hinges held by ``<name>/lock_*`` equalities until
  :func:`release_cap` lets it go (:class:`RemovableCapPhysics`).

The module also holds the teacher's handling, shared by the tasks that unscrew: the left
arm fetching a standing bottle to the unscrew spot (:func:`pick_and_present_steps`) and the
right arm's cap twist (:func:`cap_unscrew_steps`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from vlbc.compiler.geometry import Array, make_transform, rot_y, rot_z
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.props.shells import open_cylinder, plate, prism_walls, slab_ring
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, JointSpec, Quat, quat_of
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Placement
from vlbc.runtime.sim.tasks.demo_steps import (
    DemoStep,
    Grip,
    Hold,
    MoveTo,
    side_grasp_rotation,
    top_down_rotation,
)

THREAD_PITCH_M_PER_RAD = 0.001
THREAD_END_RAD = 1.6
SLIDE_RANGE_M = 0.06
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

# the drainable bottle
NECK_OUTER_M = 0.016
NECK_INNER_M = 0.013
TOP_PLATE_M = 0.004
SHOULDER_HEIGHT_M = 0.045  # a cone of >= 60 deg: the lower side of a fat bottle tilted 135 deg slopes down
FLOOR_M = 0.010  # a thick inner floor: stacked soft particles sink through a 4 mm one
RELEASE_LIFT_M = 0.02
LOCKS = ("cap_x", "cap_y", "cap_tx", "cap_ty")
LOCKED_ARMATURE = 0.01  # conditions the locked cap DOFs (a tiny armature makes the solver diverge)
FREE_ARMATURE = 0.0001
LOCK_SOLREF_S = 0.02


@dataclass(frozen=True)
class ThreadedBottleShape:
    """A capped bottle: body radius (half-width when square), body height, wall sides, cap size."""

    radius_m: float
    body_height_m: float
    cap_radius_m: float = 0.02
    cap_height_m: float = 0.022
    sides: int = 16
    mass_kg: float = 0.35

    @property
    def cap_bottom_m(self) -> float:
        """Height of the cap's underside above the bottle's bottom (screwed home)."""
        return self.body_height_m + NECK_GAP_M

    @property
    def height_m(self) -> float:
        """Total height, cap included."""
        return self.cap_bottom_m + self.cap_height_m


SCREW_BOTTLES: Variants[ThreadedBottleShape] = Variants(
    ThreadedBottleShape(0.033, 0.095),
    fat=Novel(ThreadedBottleShape(0.042, 0.095, mass_kg=0.45), "radius_m", "+27 % body radius"),
    slim=Novel(
        ThreadedBottleShape(0.024, 0.095, cap_radius_m=0.017, mass_kg=0.3), "radius_m", "-27 % body radius"
    ),
    square=Novel(ThreadedBottleShape(0.030, 0.095, sides=4), "sides", "square section"),
    big_cap=Novel(ThreadedBottleShape(0.038, 0.095, cap_radius_m=0.026), "cap_radius_m", "+30 % cap radius"),
)
"""The demo bottle and novel ones that differ in body radius (+-27 %), section or cap radius (+30 %).

Not in height: Eq. 7 as implemented (``adaptation.adapt_pose``) moves a goal by the
centroid's height change *and* scales its height by the size ratio, which puts a cap grasp
of a 27 %-taller bottle ~2 cm too high (and of a shorter one onto its shoulder).
"""

LONG_CAP_RADIUS_M = 0.016  # narrower than 0.02: with the neck under a quarter of the length
LONG_CAP_HEIGHT_M = 0.045  # taller than 0.022: cap + neck reach past the end zone Alg. 1 measures
MIN_CAP_RADIUS_M = 0.0145  # just wider than the neck (NECK_RADIUS_M)
_CAP_SCALE = LONG_CAP_RADIUS_M / SCREW_BOTTLES["demo"].cap_radius_m


def _long_cap(shape: ThreadedBottleShape) -> ThreadedBottleShape:
    return replace(
        shape,
        cap_radius_m=max(MIN_CAP_RADIUS_M, _CAP_SCALE * shape.cap_radius_m),
        cap_height_m=LONG_CAP_HEIGHT_M,
    )


def _lighter(shape: ThreadedBottleShape) -> ThreadedBottleShape:
    return replace(shape, mass_kg=round(0.7 * shape.mass_kg, 3))


def remade(
    variants: Variants[ThreadedBottleShape], change: Callable[[ThreadedBottleShape], ThreadedBottleShape]
) -> Variants[ThreadedBottleShape]:
    """The same catalogue with every instance changed alike (the novel ones still differ as they did)."""
    novel = {k: Novel(change(v.shape), v.dimension, v.differs) for k, v in variants.novel.items()}
    return Variants(change(variants.demo), **novel)


LONG_CAP_BOTTLES = remade(SCREW_BOTTLES, _long_cap)
"""The screw bottles with a long, narrow cap (the novel ones keep their body and relative cap
size, the slim one's cap no narrower than its neck), for a bottle lying on its side.

Alg. 1 compares the footprint's width within a quarter of its length of each end. With the
screw bottles' cap (40 mm wide, 22 mm tall) both ends measure about that quarter (the cap's
width, or the body's corner), so the front flips at random; this cap (32 mm, 45 mm) is the
only thing within that zone at its end, and narrower than it.
"""

WATER_BOTTLES = remade(SCREW_BOTTLES, _lighter)
"""The screw bottles 30 % lighter, for :func:`water_bottle`: they carry ~0.12 kg of water."""


# --------------------------------------------------------------------------- geometry


def _plate(shape: ThreadedBottleShape, z_m: float, half_thickness_m: float, mass_kg: float) -> GeomSpec:
    """A plate filling the body's section, centred at ``z_m``."""
    return plate(shape.radius_m - 0.002, half_thickness_m, z_m, mass_kg, BODY_RGBA, shape.sides)


def _walls(shape: ThreadedBottleShape) -> tuple[GeomSpec, ...]:
    return open_cylinder(
        shape.radius_m, shape.body_height_m, BODY_WALL_M, 0.8 * shape.mass_kg, BODY_RGBA, shape.sides
    )


def closed_body_geoms(shape: ThreadedBottleShape) -> tuple[GeomSpec, ...]:
    """A closed bottle body (bottle frame, bottom at z = 0): walls, top plate, a solid neck."""
    top = _plate(shape, shape.body_height_m - 0.002, 0.002, 0.1 * shape.mass_kg)
    neck = GeomSpec(
        "cylinder",
        (NECK_RADIUS_M, (NECK_GAP_M + 0.01) / 2),
        pos=(0.0, 0.0, shape.body_height_m + (NECK_GAP_M + 0.01) / 2 - 0.002),
        mass_kg=0.1 * shape.mass_kg,
        rgba=BODY_RGBA,
    )
    return (*_walls(shape), top, neck)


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
    return slab_ring(c[0], c[2], (half_len, half_width, t), n, slope, mass_kg / n, BODY_RGBA)


def open_body_geoms(shape: ThreadedBottleShape) -> tuple[GeomSpec, ...]:
    """A drainable bottle body: walls, a thick floor, a conical shoulder, a hollow neck."""
    floor = _plate(shape, FLOOR_M / 2, FLOOR_M / 2, 0.05 * shape.mass_kg)
    top = _shoulder(shape.radius_m - BODY_WALL_M, shape.body_height_m, shape.sides, 0.1 * shape.mass_kg)
    neck_h = NECK_GAP_M + 0.01
    z0 = shape.body_height_m - 0.002
    neck = prism_walls(
        NECK_OUTER_M,
        NECK_OUTER_M - NECK_INNER_M,
        16,
        z0 + neck_h / 2,
        neck_h / 2,
        0.1 * shape.mass_kg / 16,
        BODY_RGBA,
    )
    return (*_walls(shape), floor, *top, *neck)


def cap_geoms(shape: ThreadedBottleShape) -> tuple[GeomSpec, ...]:
    """The cap (cap frame, underside at z = 0): a knurled ring and a top disc."""
    h = shape.cap_height_m
    knurl = prism_walls(shape.cap_radius_m, 0.005, 16, 0.0 + h / 2, h / 2, 0.02 / 16, CAP_RGBA, friction=1.5)
    top = GeomSpec(
        "cylinder",
        (shape.cap_radius_m - 0.002, 0.002),
        pos=(0.0, 0.0, shape.cap_height_m - 0.002),
        mass_kg=0.01,
        rgba=CAP_RGBA,
        friction=1.5,
    )
    return (*knurl, top)


# --------------------------------------------------------------------------- scene elements


def _hinge(name: str, upper_rad: float) -> JointSpec:
    return JointSpec(
        f"{name}/cap_hinge",
        "hinge",
        axis=(0.0, 0.0, 1.0),
        range=(0.0, upper_rad),
        damping=HINGE_DAMPING,
        frictionloss=HINGE_FRICTION_NM,
        armature=HINGE_ARMATURE,
    )


def _slide(name: str, upper_m: float | None) -> JointSpec:
    return JointSpec(
        f"{name}/cap_slide",
        "slide",
        axis=(0.0, 0.0, 1.0),
        range=None if upper_m is None else (0.0, upper_m),
        limited=False if upper_m is None else None,
        damping=SLIDE_DAMPING,
        armature=SLIDE_ARMATURE_KG,
    )


def _locked(name: str, type: str, axis: tuple[float, float, float]) -> JointSpec:
    """A removable cap's DOF that a ``lock_*`` equality holds until :func:`release_cap`."""
    return JointSpec(name, type, axis=axis, limited=False, damping=0.0001, armature=LOCKED_ARMATURE)


def _bottle(
    name: str,
    shape: ThreadedBottleShape,
    body: tuple[GeomSpec, ...],
    cap_joints: tuple[JointSpec, ...],
    pos: tuple[float, float, float],
    yaw_rad: float,
    quat: Quat | None,
) -> BodySpec:
    cap = BodySpec(
        f"{name}/cap",
        cap_geoms(shape),
        (0.0, 0.0, shape.cap_bottom_m),
        joints=cap_joints,
        geom_prefix=f"{name}/cap_g",
    )
    return BodySpec(name, body, pos, yaw_rad, quat=quat, joints=(JointSpec(f"{name}/free"),), children=(cap,))


def _captive(name: str) -> tuple[JointSpec, ...]:
    return (_hinge(name, 6.3), _slide(name, SLIDE_RANGE_M))


def standing_bottle(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ThreadedBottleShape
) -> BodySpec:
    """A closed threaded bottle standing upright on the table, its captive cap screwed home."""
    pos = (xy_m[0], xy_m[1], SETTLE_GAP_M)
    return _bottle(name, shape, closed_body_geoms(shape), _captive(name), pos, yaw_rad, None)


def lying_pose(xy_m: tuple[float, float], cap_yaw_rad: float, shape: ThreadedBottleShape) -> Array:
    """World pose (4, 4) of a bottle lying on its side: its frame (origin at the bottom's centre, z
    along the axis) such that the axis point :data:`GRASP_Z_M` from the bottom is above ``xy_m``
    and the cap end points along ``cap_yaw_rad``."""
    R = rot_z(cap_yaw_rad) @ rot_y(np.pi / 2)  # body z (the axis) horizontal along the yaw, body +x down
    centre = np.array([xy_m[0], xy_m[1], shape.radius_m + SETTLE_GAP_M])
    return make_transform(centre - GRASP_Z_M * R[:, 2], R)


def lying_bottle(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ThreadedBottleShape
) -> BodySpec:
    """A closed threaded bottle lying on its side (see :func:`lying_pose`), resting on a wall face."""
    T = lying_pose(xy_m, yaw_rad, shape)
    pos = (float(T[0, 3]), float(T[1, 3]), float(T[2, 3]))
    return _bottle(name, shape, closed_body_geoms(shape), _captive(name), pos, 0.0, quat_of(T[:3, :3]))


def water_bottle(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ThreadedBottleShape
) -> BodySpec:
    """A drainable bottle standing on the table, its removable cap screwed home and locked on the neck."""
    joints = (
        _locked(f"{name}/cap_x", "slide", (1.0, 0.0, 0.0)),
        _locked(f"{name}/cap_y", "slide", (0.0, 1.0, 0.0)),
        _slide(name, None),
        _hinge(name, 1000.0),
        _locked(f"{name}/cap_tx", "hinge", (1.0, 0.0, 0.0)),
        _locked(f"{name}/cap_ty", "hinge", (0.0, 1.0, 0.0)),
    )
    pos = (xy_m[0], xy_m[1], SETTLE_GAP_M)
    return _bottle(name, shape, open_body_geoms(shape), joints, pos, yaw_rad, None)


def thread_equality(name: str = "bottle") -> str:
    """The joint coupling of the engaged thread: slide = pitch * hinge."""
    return (
        f'<joint name="{name}/thread" joint1="{name}/cap_slide" joint2="{name}/cap_hinge" '
        f'polycoef="0 {THREAD_PITCH_M_PER_RAD} 0 0 0" solref="0.005 1" solimp="0.999 0.9999 0.0005"/>'
    )


def lock_equalities(name: str = "bottle") -> tuple[str, ...]:
    """Equalities that hold a removable cap on the neck's axis (released by :func:`release_cap`)."""
    return tuple(
        f'<joint name="{name}/lock_{j}" joint1="{name}/{j}" polycoef="0 0 0 0 0" '
        f'solref="{LOCK_SOLREF_S} 1" solimp="0.99 0.999 0.001"/>'
        for j in LOCKS
    )


# --------------------------------------------------------------------------- world physics


def cap_state(sim: Simulation, name: str = "bottle") -> tuple[float, float]:
    """(hinge angle, slide travel) of the cap: world physics, for the hook and the evaluator."""
    hinge = float(sim.data.qpos[sim.model.joint(f"{name}/cap_hinge").qposadr[0]])
    slide = float(sim.data.qpos[sim.model.joint(f"{name}/cap_slide").qposadr[0]])
    return hinge, slide


def cap_unscrewed(hinge_rad: float, slide_m: float, lift_m: float) -> tuple[bool, str]:
    """Whether a cap turned past the thread's end and was lifted ``lift_m`` off the neck, in words."""
    ok = bool(hinge_rad >= THREAD_END_RAD and slide_m >= lift_m)
    reason = (
        f"cap turned {np.degrees(hinge_rad):.0f} deg (thread ends at {np.degrees(THREAD_END_RAD):.0f}), "
        f"lifted {slide_m * 1000:.0f} mm (need {lift_m * 1000:.0f})"
    )
    return ok, reason


def read_bottle(sim: Simulation, name: str = "bottle") -> tuple[float, float, Array]:
    """As the evaluator: the cap's (hinge angle, slide travel) and the bottle's world pose (4, 4)."""
    with sim.privileged("evaluator"):
        hinge, slide = cap_state(sim, name)
        return hinge, slide, sim.object_pose(name)


def engage_thread(sim: Simulation, name: str = "bottle") -> None:
    """The thread: engaged while the cap has turned less than THREAD_END_RAD (world physics)."""
    hinge, _ = cap_state(sim, name)
    sim.data.eq_active[sim.model.equality(f"{name}/thread").id] = hinge < THREAD_END_RAD


def release_cap(sim: Simulation, name: str = "bottle") -> None:
    """The removable cap's thread and locks (world physics, every control period).

    The thread is engaged below THREAD_END_RAD; once the cap has also been lifted
    :data:`RELEASE_LIFT_M` off its seat, the locks are released for good (latched in
    ``eq_active``) and the thread's damping/armature/friction cleared, so the cap is a free
    body that falls where it is dropped.
    """
    hinge, slide = cap_state(sim, name)
    lock_ids = [sim.model.equality(f"{name}/lock_{j}").id for j in LOCKS]
    locked = bool(sim.data.eq_active[lock_ids[0]])
    if locked and hinge >= THREAD_END_RAD and slide >= RELEASE_LIFT_M:
        locked = False
        for joint in ("cap_slide", "cap_hinge", *LOCKS):
            j = sim.model.joint(f"{name}/{joint}")
            dof = j.dofadr[0]
            sim.model.dof_damping[dof] = 0.0001
            sim.model.dof_armature[dof] = FREE_ARMATURE
            sim.model.dof_frictionloss[dof] = 0.0
            sim.model.jnt_limited[j.id] = 0
    for i in lock_ids:
        sim.data.eq_active[i] = locked
    sim.data.eq_active[sim.model.equality(f"{name}/thread").id] = locked and hinge < THREAD_END_RAD


class CaptiveCapPhysics:
    """Task mixin for a scene with one closed threaded bottle ``bottle``: its thread's equality and
    hook (list it before the task base class)."""

    def equalities(self, placement: Placement) -> tuple[str, ...]:
        """The thread's coupling."""
        return (thread_equality(),)

    def physics_hook(self, sim: Simulation) -> None:
        """The thread, engaged below THREAD_END_RAD."""
        engage_thread(sim)


class RemovableCapPhysics:
    """Task mixin for a scene with one drainable bottle ``bottle``: its thread and cap locks, and
    the hook that releases the cap (list it before the task base class)."""

    def equalities(self, placement: Placement) -> tuple[str, ...]:
        """The thread's coupling and the cap's locks."""
        return (thread_equality(), *lock_equalities())

    def physics_hook(self, sim: Simulation) -> None:
        """The thread (engaged below THREAD_END_RAD) and the cap's release once it is off the neck."""
        release_cap(sim)


# --------------------------------------------------------------------------- the teacher's handling

UNSCREW_XY = (0.06, -0.215)
"""Where the teacher stands a bottle to unscrew it: the right arm reaches a top-down cap grasp only
for y <= -0.17..-0.20 m, the left arm's side grasp only for y >= -0.23 m."""
FETCH_XY = (0.06, -0.135)
"""Where trials start a standing bottle, 8 cm towards the left arm: it fetches it to :data:`UNSCREW_XY`."""
AT_UNSCREW_SPOT = ObjectPlacement(UNSCREW_XY, 0.0)
"""A standing bottle's demo placement (the teacher unscrews it where it stands)."""
TO_FETCH = ObjectPlacement(FETCH_XY, 0.0)
"""A standing bottle's start in trials (it is fetched to the unscrew spot first)."""

GRASP_Z_M = 0.06  # the left side grasp's height above the bottle's bottom (on its axis)
GRASP_BACK_M = 0.008  # the TCP stops this short of the axis (reach); the pads still straddle it
PREGRASP_M = 0.10
BOTTLE_LIFT_M = 0.03
CAP_GRASP_ABOVE_CENTER_M = 0.006
CAP_PREGRASP_M = 0.06
CAP_PSI0_RAD = np.deg2rad(-74.0)  # fingers across the camera's line of sight: the cap stays visible
TWIST_RAD = 2.3
CAP_LIFT_M = 0.045
TURN_DOWN_OFFSET_M = np.array([-0.04, -0.04, 0.03])  # the right arm waits here, off the cap's pre-grasp


def left_side_rotation() -> Array:
    """The left arm's side grasp of a standing bottle (3, 3): approach along world -y."""
    return side_grasp_rotation(np.array([0.0, -1.0, 0.0]))


def cap_pregrasp(shape: ThreadedBottleShape, xy_m: Array) -> Array:
    """TCP position (3,) above the cap of a bottle standing at ``xy_m`` (2,) where the right arm
    starts its downward approach."""
    cap_z = shape.cap_bottom_m + shape.cap_height_m / 2 + CAP_GRASP_ABOVE_CENTER_M
    return np.array([xy_m[0], xy_m[1], cap_z + CAP_PREGRASP_M])


def cap_waiting_pose(shape: ThreadedBottleShape, xy_m: Array) -> Array:
    """The right TCP's pose (4, 4) while the bottle is brought to ``xy_m`` (2,): off the cap's pre-grasp."""
    return make_transform(cap_pregrasp(shape, xy_m) + TURN_DOWN_OFFSET_M, top_down_rotation(CAP_PSI0_RAD))


def _cap_frames(shape: ThreadedBottleShape, xy_m: Array) -> tuple[Array, Array, Array, Array]:
    """The right TCP's positions (3,) over a bottle standing at ``xy_m`` (2,): pre-grasp, grasp,
    twisted (risen by the thread's pitch) and lifted."""
    pre = cap_pregrasp(shape, xy_m)
    grasp = pre - np.array([0.0, 0.0, CAP_PREGRASP_M])
    twisted = grasp + np.array([0.0, 0.0, THREAD_PITCH_M_PER_RAD * TWIST_RAD])
    return pre, grasp, twisted, twisted + np.array([0.0, 0.0, CAP_LIFT_M])


def lifted_cap_pose(shape: ThreadedBottleShape, xy_m: Array) -> Array:
    """The right TCP's pose (4, 4) at the end of :func:`cap_unscrew_steps`: the cap twisted and lifted."""
    return make_transform(_cap_frames(shape, xy_m)[3], top_down_rotation(CAP_PSI0_RAD + TWIST_RAD))


def cap_unscrew_steps(shape: ThreadedBottleShape, xy_m: Array) -> list[DemoStep]:
    """The right arm's cap skills on a standing bottle: approach, grasp, twist, lift."""
    T = make_transform
    pre_r, grasp_r, twisted, _ = _cap_frames(shape, xy_m)
    R0 = top_down_rotation(CAP_PSI0_RAD)
    R1 = top_down_rotation(CAP_PSI0_RAD + TWIST_RAD)
    return [
        MoveTo({"right": T(pre_r, R0)}, 1.4),  # approach_cap
        Hold(0.4),
        MoveTo({"right": T(grasp_r, R0)}, 1.2),  # grasp_cap
        Hold(0.3),
        Grip({"right": True}, 0.8),
        MoveTo({"right": T(twisted, R1)}, 2.6),  # twist_cap
        Hold(0.4),
        MoveTo({"right": lifted_cap_pose(shape, xy_m)}, 1.4),  # lift_cap
        Hold(0.8),
    ]


def left_present_pose(xy_m: Array) -> Array:
    """The left TCP's side grasp (4, 4) of a bottle standing at ``xy_m`` (2,)."""
    return make_transform(np.array([xy_m[0], xy_m[1] + GRASP_BACK_M, GRASP_Z_M]), left_side_rotation())


def pick_and_present_steps(shape: ThreadedBottleShape, xy_m: Array) -> list[DemoStep]:
    """From the start: the left arm grasps a standing bottle at ``xy_m`` (2,) from above-beside,
    lifts it and sets it down again, while the right arm goes to wait beside the cap."""
    T = make_transform
    R_left = left_side_rotation()
    grasp_l = left_present_pose(xy_m)[:3, 3]
    pre_l = grasp_l + np.array([0.0, 0.0, PREGRASP_M])  # from above: no sweep across the table
    up_l = grasp_l + np.array([0.0, 0.0, BOTTLE_LIFT_M])
    return [
        *steps.approach_and_grasp({"left": T(pre_l, R_left)}, {"left": T(grasp_l, R_left)}, 2.0, 1.4),
        *steps.move_and_hold({"left": T(up_l, R_left)}, 1.2),  # lift_bottle
        *steps.move_and_hold(
            {"left": T(grasp_l, R_left), "right": cap_waiting_pose(shape, xy_m)}, 3.0
        ),  # present_bottle
    ]
