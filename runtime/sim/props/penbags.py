"""Pen bags: a rigid-shelled pouch with a zipper slider on a slide joint along its top.

The bag is a free box (frame at the middle of its bottom, x along the zipper track from the
held end, -x, to the pulled end, +x, z up). Its slider (body ``<name>`` + :data:`PULL_SUFFIX`)
rides a slide joint ``<name>/zipper`` along the bag's x on its top face: a low block with a
pull tab standing on it (a vertical plate along the track, which the fingers pinch across its
thickness). The joint's range is the track, from its open end (:data:`TRACK_START_FROM_END_M`
from the held end, where every bag starts) to the stop :data:`TRACK_STOP_FROM_END_M` before
the pulled end; joint friction and damping keep the slider where it was left. A fabric loop
(body ``<name>`` + :data:`END_SUFFIX`, welded to the bag as a child without a joint) sticks
out of the pulled end: the zipper's end, the mark a person zips towards.

The slider and the end loop are bodies of their own so that the grounder can segment them as
parts of the bag (:attr:`~vlbc.runtime.sim.tasks.base.GroundingLabel` of a child body,
:meth:`~vlbc.runtime.sim.physics.Simulation.render_body_ids`).
"""

from __future__ import annotations

from dataclasses import dataclass

from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, JointSpec

PULL_SUFFIX = "_pull"
END_SUFFIX = "_end"
TRACK_START_FROM_END_M = 0.13  # the slider's centre at the open end, from the held (-x) end
TRACK_STOP_FROM_END_M = 0.015  # the slider's centre at the stop, from the pulled (+x) end
SLIDER_HALF_M = (0.013, 0.008, 0.004)  # the block on the bag's top
TAB_HALF_M = (0.015, 0.002, 0.012)  # the pull tab: a plate along the track, standing on the block
END_HALF_M = (0.016, 0.014, 0.009)  # the end loop out of the pulled end (2.4 x 2 cm: 9 stereo points once)
END_Z_M = 0.018  # the end loop's centre above the bag's bottom
ZIPPER_DAMPING_N_S_M = 3.0
ZIPPER_FRICTION_N = 0.6  # the slider stays where it was left (its weight, 30 g, is 0.3 N)
BAG_FRICTION = 1.2
BAG_RGBA = (0.16, 0.30, 0.62, 1.0)
SLIDER_RGBA = (0.85, 0.70, 0.15, 1.0)
END_RGBA = (0.78, 0.22, 0.18, 1.0)


@dataclass(frozen=True)
class PenBagShape:
    """A pen bag's box and mass; the track runs from :data:`TRACK_START_FROM_END_M` after its
    held end to :data:`TRACK_STOP_FROM_END_M` before its pulled end.

    Attributes:
        length_m: along the track (x).
        width_m: across it (y).
        height_m: the box's height (the track on its top); at most 3 cm, so that realistic
            perception takes its footprint from its mask carried onto a plane (a 4 cm bag's
            stereo footprint moved its centroid 1-3 cm between frames, and the left arm's
            grasp was rebuilt 184 times in one episode, seed 102).
        mass_kg: the bag with its pens (heavy enough that the pull does not drag it).
    """

    length_m: float = 0.30
    width_m: float = 0.06
    height_m: float = 0.028
    mass_kg: float = 1.2

    @property
    def track_m(self) -> float:
        """The slider's travel from the open end to the stop."""
        return self.length_m - TRACK_START_FROM_END_M - TRACK_STOP_FROM_END_M

    @property
    def track_start_x_m(self) -> float:
        """The open end (the slider's centre there) in the bag's frame."""
        return -self.length_m / 2 + TRACK_START_FROM_END_M


PEN_BAGS: Variants[PenBagShape] = Variants(
    PenBagShape(),
    short=Novel(
        PenBagShape(length_m=0.26), "track_m", "-26 % track: 11.5 cm (the demo 15.5), the bag 26 cm (-13 %)"
    ),
    long=Novel(PenBagShape(length_m=0.34), "track_m", "+26 % track: 19.5 cm, the bag 34 cm long (+13 %)"),
    wide=Novel(
        PenBagShape(length_m=0.32, width_m=0.075, mass_kg=1.4),
        "width_m",
        "32 x 7.5 cm (the demo's 30 x 6): a 17.5 cm track",
    ),
)


def pull_name(bag: str) -> str:
    """The slider's body (with its pull tab)."""
    return bag + PULL_SUFFIX


def end_name(bag: str) -> str:
    """The end loop's body."""
    return bag + END_SUFFIX


def zipper_joint(bag: str) -> str:
    """The slider's slide joint."""
    return f"{bag}/zipper"


def slider_body(bag: str, shape: PenBagShape) -> BodySpec:
    """The slider and its pull tab on the slide joint, at the open end of the track."""
    tab_z = SLIDER_HALF_M[2] * 2 + TAB_HALF_M[2]
    geoms = (
        GeomSpec("box", SLIDER_HALF_M, pos=(0.0, 0.0, SLIDER_HALF_M[2]), mass_kg=0.02, rgba=SLIDER_RGBA),
        GeomSpec("box", TAB_HALF_M, pos=(0.0, 0.0, tab_z), mass_kg=0.01, rgba=SLIDER_RGBA, friction=1.2),
    )
    joint = JointSpec(
        zipper_joint(bag),
        "slide",
        axis=(1.0, 0.0, 0.0),
        range=(0.0, shape.track_m),
        limited=True,
        damping=ZIPPER_DAMPING_N_S_M,
        frictionloss=ZIPPER_FRICTION_N,
        armature=0.01,
    )
    return BodySpec(
        pull_name(bag), geoms, (shape.track_start_x_m, 0.0, shape.height_m + 0.0005), joints=(joint,)
    )


def end_body(bag: str, shape: PenBagShape) -> BodySpec:
    """The end loop out of the pulled end (fixed to the bag)."""
    geom = GeomSpec("box", END_HALF_M, mass_kg=0.005, rgba=END_RGBA)
    return BodySpec(end_name(bag), (geom,), (shape.length_m / 2 + END_HALF_M[0], 0.0, END_Z_M), joints=())


def pen_bag(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: PenBagShape) -> BodySpec:
    """The free bag (joint ``<name>/free``) lying at ``xy_m``, its track along world yaw ``yaw_rad``."""
    half = (shape.length_m / 2, shape.width_m / 2, shape.height_m / 2)
    box = GeomSpec(
        "box",
        half,
        pos=(0.0, 0.0, shape.height_m / 2),
        mass_kg=shape.mass_kg,
        rgba=BAG_RGBA,
        friction=BAG_FRICTION,
    )
    return BodySpec(
        name,
        (box,),
        (xy_m[0], xy_m[1], SETTLE_GAP_M),
        yaw_rad,
        joints=(JointSpec(f"{name}/free"),),
        children=(slider_body(name, shape), end_body(name, shape)),
    )
