"""Pump bottles: a heavy free bottle with a spring-loaded head (cap + horizontal nozzle).

The head is a child body on a slide joint ``<name>/head`` along the bottle's axis (travel
:data:`HEAD_TRAVEL_M`, stiffness :data:`HEAD_STIFFNESS_N_M`, preloaded against its upper
stop, so it returns when released and about 10 N press it down fully). The nozzle points
along the bottle's +y; its footprint makes the bottle elongated, so Alg. 1 estimates its
yaw (the narrow nozzle end is the front).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array
from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, JointSpec

HEAD_TRAVEL_M = 0.025
HEAD_STIFFNESS_N_M = 400.0
HEAD_PRELOAD_M = 0.004  # spring reference above the upper stop: ~1.6 N hold the head up
HEAD_DAMPING_N_S_M = 4.0

BODY_HEIGHT_M = 0.105
NECK_TOP_M = 0.14
NECK_RADIUS_M = 0.011
CAP_BOTTOM_M = 0.15
CAP_HEIGHT_M = 0.02
CAP_RADIUS_M = 0.016
NOZZLE_Z_M = 0.008  # nozzle centre above the cap bottom (demo scale)
NOZZLE_HALF_M = 0.005  # half of the nozzle's square section
NOZZLE_REACH_M = 0.092  # outlet distance from the axis: a wide cup clears a wide bottle
TIP_HALF_Z_M = 0.006
PUMP_MASS_KG = 0.45
WHITE = (0.92, 0.92, 0.88, 1.0)
GREEN = (0.2, 0.65, 0.35, 1.0)


@dataclass(frozen=True)
class PumpShape:
    """A pump bottle: body radius (half-width when square), vertical scale, section.

    The demo bottle's heights (body 0.105 m, neck to 0.14 m, cap 0.15-0.17 m, nozzle at
    0.158 m) are multiplied by ``height_scale``; the nozzle outlet lies
    :data:`NOZZLE_REACH_M` from the axis whatever the body.
    """

    radius_m: float
    height_scale: float = 1.0
    square: bool = False


PUMPS: Variants[PumpShape] = Variants(
    PumpShape(0.032),
    slim=Novel(PumpShape(0.024), "radius_m", "-25 % radius"),
    wide=Novel(PumpShape(0.040), "radius_m", "+25 % radius"),
    square=Novel(PumpShape(0.030, square=True), "square", "square section"),
    # Height: the head (cap top 0.17 m in the demo) and the nozzle move with the scale.
    short=Novel(
        PumpShape(0.032, height_scale=0.75),
        "height_scale",
        "x0.75 height: head top 0.128 m, outlet 4 cm lower",
    ),
    tall=Novel(
        PumpShape(0.032, height_scale=1.25),
        "height_scale",
        "x1.25 height: head top 0.213 m, outlet 4 cm higher",
    ),
)


def pump_height_m(shape: PumpShape) -> float:
    """Height of the head's top at rest."""
    return (CAP_BOTTOM_M + CAP_HEIGHT_M) * shape.height_scale


def head_rest_z_m(shape: PumpShape) -> float:
    """Height of the head's frame (the cap's bottom) above the bottle's base at rest."""
    return CAP_BOTTOM_M * shape.height_scale


def outlet_local_m(shape: PumpShape) -> Array:
    """The nozzle outlet (3,) in the head's frame (origin at the cap's bottom)."""
    s = shape.height_scale
    return np.array([0.0, NOZZLE_REACH_M, NOZZLE_Z_M * s - NOZZLE_HALF_M - 2 * TIP_HALF_Z_M])


def body_geoms(shape: PumpShape) -> tuple[GeomSpec, ...]:
    """Bottle and neck, in the bottle's frame (base at z = 0)."""
    s, r = shape.height_scale, shape.radius_m
    h = BODY_HEIGHT_M * s
    mass = PUMP_MASS_KG - 0.03
    if shape.square:
        body = GeomSpec("box", (r, r, h / 2), pos=(0.0, 0.0, h / 2), mass_kg=mass, rgba=WHITE)
    else:
        body = GeomSpec("cylinder", (r, h / 2), pos=(0.0, 0.0, h / 2), mass_kg=mass, rgba=WHITE)
    neck_half = (NECK_TOP_M * s - h) / 2
    neck = GeomSpec(
        "cylinder", (NECK_RADIUS_M, neck_half), pos=(0.0, 0.0, h + neck_half), mass_kg=0.03, rgba=WHITE
    )
    return body, neck


def head_geoms(shape: PumpShape) -> tuple[GeomSpec, ...]:
    """Stem, cap, nozzle and outlet tip, in the head's frame (origin at the cap's bottom)."""
    s = shape.height_scale
    cap_half = CAP_HEIGHT_M * s / 2
    stem_len = (CAP_BOTTOM_M - NECK_TOP_M) * s + 0.02
    nozzle_len = NOZZLE_REACH_M - CAP_RADIUS_M + NOZZLE_HALF_M
    z_n = NOZZLE_Z_M * s
    return (
        GeomSpec("cylinder", (0.006, stem_len / 2), pos=(0.0, 0.0, -stem_len / 2), mass_kg=0.004, rgba=WHITE),
        GeomSpec("cylinder", (CAP_RADIUS_M, cap_half), pos=(0.0, 0.0, cap_half), mass_kg=0.015, rgba=GREEN),
        GeomSpec(
            "box",
            (NOZZLE_HALF_M, nozzle_len / 2, NOZZLE_HALF_M),
            pos=(0.0, CAP_RADIUS_M - NOZZLE_HALF_M + nozzle_len / 2, z_n),
            mass_kg=0.006,
            rgba=GREEN,
        ),
        GeomSpec(
            "box",
            (NOZZLE_HALF_M, NOZZLE_HALF_M, TIP_HALF_Z_M),
            pos=(0.0, NOZZLE_REACH_M, z_n - NOZZLE_HALF_M - TIP_HALF_Z_M),
            mass_kg=0.002,
            rgba=GREEN,
        ),
    )


def pump_bottle(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: PumpShape) -> BodySpec:
    """The free bottle (joint ``<name>/free``) with its head ``<name>/head`` on a sprung slide joint."""
    spring = JointSpec(
        f"{name}/head",
        "slide",
        axis=(0.0, 0.0, 1.0),
        range=(-HEAD_TRAVEL_M, 0.0),
        stiffness_n_m=HEAD_STIFFNESS_N_M,
        springref=HEAD_PRELOAD_M,
        damping=HEAD_DAMPING_N_S_M,
        armature=0.002,
    )
    head = BodySpec(f"{name}/head", head_geoms(shape), (0.0, 0.0, head_rest_z_m(shape)), joints=(spring,))
    return BodySpec(
        name,
        body_geoms(shape),
        (xy_m[0], xy_m[1], SETTLE_GAP_M),
        yaw_rad,
        joints=(JointSpec(f"{name}/free"),),
        children=(head,),
    )
