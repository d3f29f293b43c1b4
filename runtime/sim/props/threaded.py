"""Threaded-cap bottles: a cap screwed on a thread about the bottle's axis, free once unscrewed.

The cap is its own free body (``<name>_cap``, a root body: the grounder sees it as an object of
its own). The thread is an invisible, non-colliding *nut* inside the bottle's neck
(``<name>/nut``, a child of the bottle) on a hinge (turn, ``<name>/cap_hinge``) and a slide
(lift, ``<name>/cap_slide``) about the bottle's axis; a joint-coupling equality ``<name>/thread``
ties the lift to the turn (``slide = THREAD_PITCH_M_PER_RAD * hinge``), the hinge cannot turn
below 0 (screwed home) and its friction gives the thread resistance. While the thread is
engaged, a ``weld`` equality ``<name>/engaged`` holds the cap on the nut: that is the thread's
grip on the cap, never a grasp (nothing ever attaches the cap to a gripper). Once the cap has
turned :data:`THREAD_END_RAD` (one full turn), :func:`engage_thread` (the tasks' physics hook)
switches the weld and the coupling off for good, and the cap is a free body: it rests on the
neck where it is let go, and it leaves the neck only when something carries it -- a gripper, by
finger friction. One twist of the wrist turns the cap about 115 deg, so the teacher regrasps:
twist, open, rise turning the wrist back, come down, close, twist again (:func:`cap_unscrew_steps`).

The builders share the cap and the thread (:class:`ThreadedBottle`, the bottle and its cap):

- :func:`standing_bottle` and :func:`lying_bottle` (on its side): a closed body with a solid
  neck;
- :func:`water_bottle`: a drainable body (a smooth conical shoulder narrowing to a hollow neck,
  a thick inner floor).

:class:`ThreadedCapTask` is the task base of a scene with one such bottle ``bottle``: the
thread's equalities, the hook, and the cap's grounding label (:data:`CAP_WORDS`).

The module also holds the teacher's handling, shared by the tasks that unscrew: the left
arm fetching a standing bottle to the unscrew spot (:func:`pick_and_present_steps`) and the
right arm's cap twists (:func:`cap_unscrew_steps`).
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
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, JointSpec, quat_of
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import GroundingLabel, ObjectPlacement, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask
from vlbc.runtime.sim.tasks.demo_steps import (
    DemoStep,
    Grip,
    Hold,
    MoveTo,
    side_grasp_rotation,
    top_down_rotation,
)

THREAD_PITCH_M_PER_RAD = 0.001
THREAD_END_RAD = 2.0 * np.pi  # one full turn of the cap before the thread lets it go
SLIDE_RANGE_M = 0.02  # the nut's travel (the thread rises ~6 mm over its turn)
HINGE_FRICTION_NM = 0.08
HINGE_DAMPING = 0.02
HINGE_ARMATURE = 0.001
SLIDE_DAMPING = 2.0
SLIDE_ARMATURE_KG = 0.5  # gives the soft thread coupling a stiffness that holds a pull of a few N
NUT_MASS_KG = 0.002
NECK_GAP_M = 0.013  # visible neck between the body's shoulder and the cap
NECK_RADIUS_M = 0.014
NECK_ABOVE_CAP_BOTTOM_M = 0.008  # the neck's top stands this far above the screwed-home cap's underside
CAP_RING_WALL_M = 0.005  # the knurled ring's wall, thinner where the neck leaves less room
CAP_NECK_CLEARANCE_M = 0.0015  # between the ring's inside and the neck
BODY_WALL_M = 0.004
CAP_RGBA = (0.1, 0.55, 0.25, 1.0)
BODY_RGBA = (0.85, 0.9, 0.95, 1.0)
CAP_WORDS = ("cap", "lid")
"""The grounder's words for a bottle's cap (the bottle's own words must not be among them)."""

# the drainable bottle
WATER_NECK_WIDER_M = 0.002  # a drainable bottle's neck is this much wider than the closed one's
NECK_WALL_M = 0.003
TOP_PLATE_M = 0.004
SHOULDER_HEIGHT_M = 0.045  # a cone of >= 60 deg: the lower side of a fat bottle tilted 135 deg slopes down
FLOOR_M = 0.010  # a thick inner floor: stacked soft particles sink through a 4 mm one
WELD_SOLREF_S = 0.005
WELD_SOLIMP = "0.9 0.95 0.001"
ENGAGED_CAP_ARMATURE = 0.01  # conditions the welded cap's DOFs (a tiny armature makes the solver diverge)
FREE_CAP_ARMATURE = 0.0001
CAP_MASS_KG = (
    0.12  # heavy for a cap: a lighter one, welded on the thread between stiff finger contacts, diverges
)


@dataclass(frozen=True)
class ThreadedBottleShape:
    """A capped bottle: body radius (half-width when square), body height, wall sides, cap and neck size."""

    radius_m: float
    body_height_m: float
    cap_radius_m: float = 0.02
    cap_height_m: float = 0.022
    sides: int = 16
    mass_kg: float = 0.35
    neck_radius_m: float = NECK_RADIUS_M

    @property
    def cap_bottom_m(self) -> float:
        """Height of the cap's underside above the bottle's bottom (screwed home)."""
        return self.body_height_m + NECK_GAP_M

    @property
    def height_m(self) -> float:
        """Total height, cap included."""
        return self.cap_bottom_m + self.cap_height_m

    @property
    def neck_top_m(self) -> float:
        """Height of the neck's top above the bottle's bottom."""
        return self.cap_bottom_m + NECK_ABOVE_CAP_BOTTOM_M

    @property
    def cap_wall_m(self) -> float:
        """The cap ring's wall: :data:`CAP_RING_WALL_M`, or what the neck leaves of it."""
        return min(CAP_RING_WALL_M, self.cap_radius_m - self.neck_radius_m - CAP_NECK_CLEARANCE_M)


_DEMO = ThreadedBottleShape(0.033, 0.095)
SCREW_BOTTLES: Variants[ThreadedBottleShape] = Variants(
    _DEMO,
    fat=Novel(ThreadedBottleShape(0.042, 0.095, mass_kg=0.45), "radius_m", "+27 % body radius"),
    slim=Novel(
        ThreadedBottleShape(0.024, 0.095, cap_radius_m=0.017, mass_kg=0.3, neck_radius_m=0.012),
        "radius_m",
        "-27 % body radius (cap -15 %, neck -14 %)",
    ),
    square=Novel(ThreadedBottleShape(0.030, 0.095, sides=4), "sides", "square section"),
    big_cap=Novel(ThreadedBottleShape(0.038, 0.095, cap_radius_m=0.026), "cap_radius_m", "+30 % cap radius"),
    short=Novel(
        ThreadedBottleShape(0.033, 0.0625, mass_kg=0.26),
        "body_height_m",
        "-25 % total height (the cap 3.3 cm lower)",
    ),
    tall=Novel(
        ThreadedBottleShape(0.033, 0.1275, mass_kg=0.44),
        "body_height_m",
        "+25 % total height (the cap 3.3 cm higher)",
    ),
    thin_neck=Novel(
        ThreadedBottleShape(0.033, 0.095, cap_radius_m=0.015, neck_radius_m=0.010),
        "cap_radius_m",
        "-25 % cap radius on a -29 % neck",
    ),
)
"""The demo bottle and novel ones that differ in body radius (+-27 %), section, height (+-25 %,
so the cap stands 3.3 cm lower or higher) or cap radius (+30 %; -25 % on a thinner neck)."""

LONG_CAP_RADIUS_M = 0.016  # narrower than 0.02: with the neck under a quarter of the length
LONG_CAP_HEIGHT_M = 0.045  # taller than 0.022: cap + neck reach past the end zone Alg. 1 measures
MIN_CAP_RADIUS_M = 0.0145
LONG_CAP_NECK_ROOM_M = 0.004  # a long cap's neck is at least this much narrower than the cap
_CAP_SCALE = LONG_CAP_RADIUS_M / _DEMO.cap_radius_m


def _long_cap(shape: ThreadedBottleShape) -> ThreadedBottleShape:
    cap_radius_m = max(MIN_CAP_RADIUS_M, _CAP_SCALE * shape.cap_radius_m)
    return replace(
        shape,
        cap_radius_m=cap_radius_m,
        cap_height_m=LONG_CAP_HEIGHT_M,
        neck_radius_m=min(shape.neck_radius_m, cap_radius_m - LONG_CAP_NECK_ROOM_M),
    )


def _water(shape: ThreadedBottleShape) -> ThreadedBottleShape:
    return replace(
        shape, mass_kg=round(0.7 * shape.mass_kg, 3), neck_radius_m=shape.neck_radius_m + WATER_NECK_WIDER_M
    )


def remade(
    variants: Variants[ThreadedBottleShape], change: Callable[[ThreadedBottleShape], ThreadedBottleShape]
) -> Variants[ThreadedBottleShape]:
    """The same catalogue with every instance changed alike.

    A novel instance whose declared dimension the change clamps (a long cap is never narrower
    than :data:`MIN_CAP_RADIUS_M`) says how much it differs here: ``"(here -9 %)"``.
    """
    demo = change(variants.demo)
    novel = {k: _remade_novel(v, change(v.shape), variants.demo, demo) for k, v in variants.novel.items()}
    return Variants(demo, **novel)


def _remade_novel(
    novel: Novel[ThreadedBottleShape],
    shape: ThreadedBottleShape,
    old_demo: ThreadedBottleShape,
    demo: ThreadedBottleShape,
) -> Novel[ThreadedBottleShape]:
    before, after = getattr(old_demo, novel.dimension), getattr(novel.shape, novel.dimension)
    now_before, now_after = getattr(demo, novel.dimension), getattr(shape, novel.dimension)
    if not isinstance(before, float) or before == 0.0 or now_before == 0.0:
        return Novel(shape, novel.dimension, novel.differs)
    was, now = after / before - 1.0, now_after / now_before - 1.0
    differs = novel.differs if abs(now - was) < 0.01 else f"{novel.differs} (here {now * 100:+.0f} %)"
    return Novel(shape, novel.dimension, differs)


LONG_CAP_BOTTLES = remade(SCREW_BOTTLES, _long_cap)
"""The screw bottles with a long, narrow cap (the novel ones keep their body and relative cap
size, the cap no narrower than :data:`MIN_CAP_RADIUS_M` and the neck
:data:`LONG_CAP_NECK_ROOM_M` narrower than the cap), for a bottle lying on its side.

Alg. 1 compares the footprint's width within a quarter of its length of each end. With the
screw bottles' cap (40 mm wide, 22 mm tall) both ends measure about that quarter (the cap's
width, or the body's corner), so the front flips at random; this cap (32 mm, 45 mm) is the
only thing within that zone at its end, and narrower than it.
"""

WATER_BOTTLES = remade(SCREW_BOTTLES, _water)
"""The screw bottles 30 % lighter and with a neck 2 mm wider (a hollow one, for the water), for
:func:`water_bottle`: they carry ~0.12 kg of water."""


# --------------------------------------------------------------------------- geometry


def _plate(shape: ThreadedBottleShape, z_m: float, half_thickness_m: float, mass_kg: float) -> GeomSpec:
    """A plate filling the body's section, centred at ``z_m``."""
    return plate(shape.radius_m - 0.002, half_thickness_m, z_m, mass_kg, BODY_RGBA, shape.sides)


def _walls(shape: ThreadedBottleShape) -> tuple[GeomSpec, ...]:
    return open_cylinder(
        shape.radius_m, shape.body_height_m, BODY_WALL_M, 0.8 * shape.mass_kg, BODY_RGBA, shape.sides
    )


def _neck_half_m() -> float:
    """Half height of the neck, from 2 mm inside the body's top to its top."""
    return (NECK_GAP_M + NECK_ABOVE_CAP_BOTTOM_M + 0.002) / 2


def closed_body_geoms(shape: ThreadedBottleShape) -> tuple[GeomSpec, ...]:
    """A closed bottle body (bottle frame, bottom at z = 0): walls, top plate, a solid neck."""
    top = _plate(shape, shape.body_height_m - 0.002, 0.002, 0.1 * shape.mass_kg)
    neck = GeomSpec(
        "cylinder",
        (shape.neck_radius_m, _neck_half_m()),
        pos=(0.0, 0.0, shape.neck_top_m - _neck_half_m()),
        mass_kg=0.1 * shape.mass_kg,
        rgba=BODY_RGBA,
    )
    return (*_walls(shape), top, neck)


def _shoulder(
    inner_m: float, bore_m: float, top_m: float, sides: int, mass_kg: float
) -> tuple[GeomSpec, ...]:
    """The shoulder: slabs (thickness TOP_PLATE_M) whose undersides form a cone (a pyramid when
    square) rising :data:`SHOULDER_HEIGHT_M` from the body's inner wall to the neck's bore
    (radius ``bore_m``) at ``top_m``. Smooth, so that the water of the tilted bottle slides along
    it into the neck (steps of a staircase, each about a particle radius high, trap the particles
    of a wide bottle)."""
    run = inner_m - bore_m
    slope = float(np.arctan2(SHOULDER_HEIGHT_M, run))
    half_len = 0.5 * float(np.hypot(run, SHOULDER_HEIGHT_M))
    t = TOP_PLATE_M / 2
    n = 4 if sides == 4 else 16
    half_width = inner_m if sides == 4 else inner_m * np.tan(np.pi / n) + 0.0005
    # the slab's centre: the mid-point of the cone's line (from the wall up to the bore), moved by t
    # along the slab's outward normal (radial, z in the slab's azimuth plane)
    normal = np.array([np.sin(slope), 0.0, np.cos(slope)])
    c = np.array([bore_m + run / 2, 0.0, top_m - SHOULDER_HEIGHT_M / 2]) + t * normal
    return slab_ring(c[0], c[2], (half_len, half_width, t), n, slope, mass_kg / n, BODY_RGBA)


def neck_bore_m(shape: ThreadedBottleShape) -> float:
    """The inner radius of a drainable bottle's hollow neck."""
    return shape.neck_radius_m - NECK_WALL_M


def open_body_geoms(shape: ThreadedBottleShape) -> tuple[GeomSpec, ...]:
    """A drainable bottle body: walls, a thick floor, a conical shoulder, a hollow neck."""
    floor = _plate(shape, FLOOR_M / 2, FLOOR_M / 2, 0.05 * shape.mass_kg)
    inner_m = shape.radius_m - BODY_WALL_M
    top = _shoulder(inner_m, neck_bore_m(shape), shape.body_height_m, shape.sides, 0.1 * shape.mass_kg)
    neck = prism_walls(
        shape.neck_radius_m,
        NECK_WALL_M,
        16,
        shape.neck_top_m - _neck_half_m(),
        _neck_half_m(),
        0.1 * shape.mass_kg / 16,
        BODY_RGBA,
    )
    return (*_walls(shape), floor, *top, *neck)


def cap_geoms(shape: ThreadedBottleShape) -> tuple[GeomSpec, ...]:
    """The cap (cap frame, underside at z = 0): a knurled ring around the neck and a top disc."""
    h = shape.cap_height_m
    knurl = prism_walls(
        shape.cap_radius_m, shape.cap_wall_m, 16, h / 2, h / 2, 0.8 * CAP_MASS_KG / 16, CAP_RGBA, friction=1.5
    )
    top = GeomSpec(
        "cylinder",
        (shape.cap_radius_m - 0.002, 0.002),
        pos=(0.0, 0.0, shape.cap_height_m - 0.002),
        mass_kg=0.2 * CAP_MASS_KG,
        rgba=CAP_RGBA,
        friction=1.5,
    )
    return (*knurl, top)


# --------------------------------------------------------------------------- scene elements


def cap_name(name: str) -> str:
    """The body name of bottle ``name``'s cap."""
    return f"{name}_cap"


def _thread_joints(name: str) -> str:
    hinge = JointSpec(
        f"{name}/cap_hinge",
        "hinge",
        axis=(0.0, 0.0, 1.0),
        range=(0.0, THREAD_END_RAD + 1.0),
        damping=HINGE_DAMPING,
        frictionloss=HINGE_FRICTION_NM,
        armature=HINGE_ARMATURE,
    )
    slide = JointSpec(
        f"{name}/cap_slide",
        "slide",
        axis=(0.0, 0.0, 1.0),
        range=(0.0, SLIDE_RANGE_M),
        damping=SLIDE_DAMPING,
        armature=SLIDE_ARMATURE_KG,
    )
    return f"{hinge.xml()}\n{slide.xml()}"


def _nut_xml(name: str, shape: ThreadedBottleShape) -> str:
    """The thread's nut: a bottle child on the axis at the cap's seat, with no geom (it touches nothing)."""
    i = 1e-7
    return (
        f'<body name="{name}/nut" pos="0 0 {shape.cap_bottom_m:.6g}">\n{_thread_joints(name)}\n'
        f'<inertial pos="0 0 0" mass="{NUT_MASS_KG:.6g}" diaginertia="{i:g} {i:g} {i:g}"/>\n</body>'
    )


@dataclass(frozen=True)
class ThreadedBottle:
    """A scene element: a bottle (free joint ``<name>/free``, its nut inside) and its free cap.

    Attributes:
        name: the bottle's body name.
        shape: its instance.
        body: the bottle's geoms (bottle frame, bottom at z = 0).
        T_world_bottle: the bottle's pose (4, 4); the cap starts screwed home on it.
    """

    name: str
    shape: ThreadedBottleShape
    body: tuple[GeomSpec, ...]
    T_world_bottle: Array

    def xml(self) -> str:
        """The bottle's ``<body>`` (the nut inside) and the cap's ``<body>``."""
        T = self.T_world_bottle
        bottle = BodySpec(
            self.name, self.body, _pos(T), quat=quat_of(T[:3, :3]), joints=(JointSpec(f"{self.name}/free"),)
        ).xml()
        head, tail = bottle.rsplit("</body>", 1)
        T_cap = T @ make_transform(np.array([0.0, 0.0, self.shape.cap_bottom_m]), np.eye(3))
        cap = BodySpec(cap_name(self.name), cap_geoms(self.shape), _pos(T_cap), quat=quat_of(T_cap[:3, :3]))
        return f"{head}{_nut_xml(self.name, self.shape)}\n</body>{tail}\n{cap.xml()}"


def _pos(T: Array) -> tuple[float, float, float]:
    return (float(T[0, 3]), float(T[1, 3]), float(T[2, 3]))


def _standing_pose(xy_m: tuple[float, float], yaw_rad: float) -> Array:
    return make_transform(np.array([xy_m[0], xy_m[1], SETTLE_GAP_M]), rot_z(yaw_rad))


def standing_bottle(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ThreadedBottleShape
) -> ThreadedBottle:
    """A closed threaded bottle standing upright on the table, its cap screwed home."""
    return ThreadedBottle(name, shape, closed_body_geoms(shape), _standing_pose(xy_m, yaw_rad))


def lying_pose(xy_m: tuple[float, float], cap_yaw_rad: float, shape: ThreadedBottleShape) -> Array:
    """World pose (4, 4) of a bottle lying on its side: its frame (origin at the bottom's centre, z
    along the axis) such that the axis point :data:`GRASP_Z_M` from the bottom is above ``xy_m``
    and the cap end points along ``cap_yaw_rad``."""
    R = rot_z(cap_yaw_rad) @ rot_y(np.pi / 2)  # body z (the axis) horizontal along the yaw, body +x down
    centre = np.array([xy_m[0], xy_m[1], shape.radius_m + SETTLE_GAP_M])
    return make_transform(centre - GRASP_Z_M * R[:, 2], R)


def lying_bottle(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ThreadedBottleShape
) -> ThreadedBottle:
    """A closed threaded bottle lying on its side (see :func:`lying_pose`), resting on a wall face."""
    return ThreadedBottle(name, shape, closed_body_geoms(shape), lying_pose(xy_m, yaw_rad, shape))


def water_bottle(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ThreadedBottleShape
) -> ThreadedBottle:
    """A drainable bottle standing on the table, its cap screwed home."""
    return ThreadedBottle(name, shape, open_body_geoms(shape), _standing_pose(xy_m, yaw_rad))


def thread_equalities(name: str = "bottle") -> tuple[str, str]:
    """The engaged thread: the nut's coupling (slide = pitch * hinge) and the cap's weld on the nut."""
    coupling = (
        f'<joint name="{name}/thread" joint1="{name}/cap_slide" joint2="{name}/cap_hinge" '
        f'polycoef="0 {THREAD_PITCH_M_PER_RAD} 0 0 0" solref="0.005 1" solimp="0.999 0.9999 0.0005"/>'
    )
    weld = (
        f'<weld name="{name}/engaged" body1="{name}/nut" body2="{cap_name(name)}" relpose="0 0 0 1 0 0 0" '
        f'solref="{WELD_SOLREF_S} 1" solimp="{WELD_SOLIMP}"/>'
    )
    return coupling, weld


# --------------------------------------------------------------------------- world physics


def cap_turn_rad(sim: Simulation, name: str = "bottle") -> float:
    """How far the cap has turned on the thread (the nut's hinge): world physics."""
    return float(sim.data.qpos[sim.model.joint(f"{name}/cap_hinge").qposadr[0]])


def thread_engaged(sim: Simulation, name: str = "bottle") -> bool:
    """Whether the thread still holds the cap (its weld is active): world physics."""
    return bool(sim.data.eq_active[sim.model.equality(f"{name}/engaged").id])


def engage_thread(sim: Simulation, name: str = "bottle") -> None:
    """The thread (world physics, every control period): once the cap has turned THREAD_END_RAD the
    weld and the coupling go off for good (never on again), and the cap is a free body (its
    conditioning armature cleared)."""
    if thread_engaged(sim, name) and cap_turn_rad(sim, name) >= THREAD_END_RAD:
        sim.data.eq_active[sim.model.equality(f"{name}/engaged").id] = False
        sim.data.eq_active[sim.model.equality(f"{name}/thread").id] = False
        dof = sim.model.joint(f"{cap_name(name)}/free").dofadr[0]
        sim.model.dof_armature[dof : dof + 6] = FREE_CAP_ARMATURE


@dataclass(frozen=True)
class CapState:
    """Where a bottle's cap is, as the evaluator reads it.

    Attributes:
        turn_rad: how far it turned on the thread.
        engaged: whether the thread still holds it.
        above_neck_m: its centre's height above the neck's top, along the bottle's axis.
        off_axis_m: its centre's distance from the bottle's axis.
        touches_bottle: whether it touches the bottle (rests on the neck, say).
        T_world_bottle: the bottle's pose (4, 4).
    """

    turn_rad: float
    engaged: bool
    above_neck_m: float
    off_axis_m: float
    touches_bottle: bool
    T_world_bottle: Array


CAP_CLEAR_ABOVE_M = 0.03
"""A cap counts as off when its centre is this far above the neck's top (along the bottle's axis) ..."""
CAP_CLEAR_ASIDE_M = 0.01
"""... or this far beyond touching the neck sideways (cap radius + neck radius + this), and it
touches the bottle nowhere."""


def read_cap(sim: Simulation, shape: ThreadedBottleShape, name: str = "bottle") -> CapState:
    """As the evaluator: where the cap of bottle ``name`` (instance ``shape``) is."""
    with sim.privileged("evaluator"):
        T = sim.object_pose(name)
        cap_centre = sim.object_pose(cap_name(name)) @ np.array([0.0, 0.0, shape.cap_height_m / 2, 1.0])
        touches = sim.touching(cap_name(name), name)
    local = T[:3, :3].T @ (cap_centre[:3] - T[:3, 3])
    return CapState(
        cap_turn_rad(sim, name),
        thread_engaged(sim, name),
        float(local[2] - shape.neck_top_m),
        float(np.hypot(local[0], local[1])),
        touches,
        T,
    )


def cap_off(cap: CapState, shape: ThreadedBottleShape) -> tuple[bool, str]:
    """Whether the cap is off the bottle, in words: the thread let it go, its centre is
    :data:`CAP_CLEAR_ABOVE_M` above the neck's top or :data:`CAP_CLEAR_ASIDE_M` clear of the neck
    sideways, and it does not touch the bottle."""
    aside_m = shape.cap_radius_m + shape.neck_radius_m + CAP_CLEAR_ASIDE_M
    clear = cap.above_neck_m >= CAP_CLEAR_ABOVE_M or cap.off_axis_m >= aside_m
    ok = bool(not cap.engaged and clear and not cap.touches_bottle)
    reason = (
        f"cap turned {np.degrees(cap.turn_rad):.0f} deg (thread ends at {np.degrees(THREAD_END_RAD):.0f}, "
        f"{'still engaged' if cap.engaged else 'let go'}), its centre {cap.above_neck_m * 1000:.0f} mm above "
        f"the neck (need {CAP_CLEAR_ABOVE_M * 1000:.0f}) and {cap.off_axis_m * 1000:.0f} mm off its axis "
        f"(or {aside_m * 1000:.0f}){', touching the bottle' if cap.touches_bottle else ''}"
    )
    return ok, reason


class ThreadedCapTask(DeclaredTask):
    """Task base of a scene with one threaded bottle ``bottle``: the thread's equalities, its hook and
    the cap's grounding label."""

    def equalities(self, placement: Placement) -> tuple[str, ...]:
        """The engaged thread."""
        return thread_equalities()

    def physics_hook(self, sim: Simulation) -> None:
        """The thread lets the cap go after THREAD_END_RAD."""
        engage_thread(sim)

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        """The props' labels and the cap's."""
        return (*super().labels, GroundingLabel(cap_name("bottle"), CAP_WORDS))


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
TWIST_RAD = np.deg2rad(115.0)  # one turn of the wrist, as a person's
N_TWISTS = 4  # 4 x 115 deg = 460 deg: past the thread's end (360 deg) with room for slip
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


def cap_grasp_pose(shape: ThreadedBottleShape, xy_m: Array, turned_rad: float, psi_rad: float) -> Array:
    """The right TCP's pose (4, 4) on the cap of a bottle standing at ``xy_m`` (2,) once the cap has
    turned ``turned_rad`` (risen by the thread's pitch), fingers along ``psi_rad``."""
    grasp = cap_pregrasp(shape, xy_m) - np.array(
        [0.0, 0.0, CAP_PREGRASP_M - THREAD_PITCH_M_PER_RAD * turned_rad]
    )
    return make_transform(grasp, top_down_rotation(psi_rad))


def lifted_cap_pose(shape: ThreadedBottleShape, xy_m: Array) -> Array:
    """The right TCP's pose (4, 4) at the end of :func:`cap_unscrew_steps`: the cap unscrewed and lifted."""
    T = cap_grasp_pose(shape, xy_m, N_TWISTS * TWIST_RAD, CAP_PSI0_RAD + TWIST_RAD)
    T[2, 3] += CAP_LIFT_M
    return T


def cap_unscrew_steps(shape: ThreadedBottleShape, xy_m: Array) -> list[DemoStep]:
    """The right arm's cap skills on a standing bottle: approach, grasp, then :data:`N_TWISTS`
    twists of :data:`TWIST_RAD`, each but the last followed by a release (open, rise
    :data:`CAP_PREGRASP_M` off the cap turning the wrist back) and a regrasp (down onto the cap,
    close), then the lift-off. The open hand rises before it regrasps so that the cap is seen
    again unoccluded by the fingers around it (their shadow on its mask biases its centroid)."""
    T = make_transform
    psi0, psi1 = CAP_PSI0_RAD, CAP_PSI0_RAD + TWIST_RAD
    out: list[DemoStep] = [
        MoveTo({"right": T(cap_pregrasp(shape, xy_m), top_down_rotation(psi0))}, 1.4),  # approach_cap
        Hold(0.4),
        MoveTo({"right": cap_grasp_pose(shape, xy_m, 0.0, psi0)}, 1.2),  # grasp_cap
        Hold(0.3),
        Grip({"right": True}, 0.8),
    ]
    for k in range(N_TWISTS):
        turned = (k + 1) * TWIST_RAD
        out += [MoveTo({"right": cap_grasp_pose(shape, xy_m, turned, psi1)}, 1.8), Hold(0.3)]  # twist_cap
        if k < N_TWISTS - 1:
            back = cap_grasp_pose(shape, xy_m, turned, psi0)
            above = back.copy()
            above[2, 3] += CAP_PREGRASP_M
            out += [
                Grip({"right": False}, 0.6),
                MoveTo({"right": above}, 1.4),  # release_cap: up off the cap, the open wrist turned back
                Hold(0.4),
                MoveTo({"right": back}, 1.2),  # regrasp_cap: down onto the cap, seen again from above
                Hold(0.3),
                Grip({"right": True}, 0.8),
            ]
    return [*out, MoveTo({"right": lifted_cap_pose(shape, xy_m)}, 1.4), Hold(0.8)]  # lift_cap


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
