"""Spoons, shovels and forks lying flat on the table: a head and a straight box handle along body +x."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec

HEAD_OVERLAP_M = 0.005
SPOON_RGBA = (0.9, 0.75, 0.2, 1.0)
FORK_RGBA = (0.55, 0.6, 0.7, 1.0)
FORK_TINES = 4
FORK_PALM_FRACTION = 0.5  # the palm's share of a fork head's length (the tines have the rest)


@dataclass(frozen=True)
class SpoonShape:
    """A spoon-like tool lying flat: a head and a straight box handle along the body's +x.

    The head spans body x in ``[-head_length_m, 0]`` (plus a 5 mm overlap with the handle),
    the handle ``[0, handle_length_m]``; the body origin sits on the table plane.

    Attributes:
        head: ``"round"`` (a flat disc of diameter ``head_width_m``), ``"flat"`` (a box) or
            ``"fork"`` (a palm box and :data:`FORK_TINES` tines, :func:`fork_head_boxes`).
        head_length_m: head size along the handle axis (= the width for a round head).
        head_width_m: head size across the handle axis.
        head_height_m: head thickness.
        handle_length_m / handle_width_m / handle_height_m: handle box size.
        head_mass_kg / handle_mass_kg: masses.
    """

    head: str
    head_length_m: float
    head_width_m: float
    head_height_m: float
    handle_length_m: float
    handle_width_m: float
    handle_height_m: float
    head_mass_kg: float = 0.03
    handle_mass_kg: float = 0.04


SPOONS: Variants[SpoonShape] = Variants(
    SpoonShape("round", 0.045, 0.045, 0.012, 0.16, 0.018, 0.022),
    long_handle=Novel(
        SpoonShape("round", 0.045, 0.045, 0.012, 0.22, 0.018, 0.022, handle_mass_kg=0.055),
        "handle_length_m",
        "+38 % handle length",
    ),
    short_handle=Novel(
        SpoonShape("round", 0.045, 0.045, 0.012, 0.12, 0.018, 0.022, handle_mass_kg=0.03),
        "handle_length_m",
        "-25 % handle length",
    ),
    shovel=Novel(
        SpoonShape("flat", 0.05, 0.065, 0.008, 0.16, 0.018, 0.022, head_mass_kg=0.04),
        "head",
        "flat wide head",
    ),
    thick_handle=Novel(
        SpoonShape("round", 0.045, 0.045, 0.012, 0.16, 0.026, 0.027, handle_mass_kg=0.06),
        "handle_width_m",
        "+44 % handle width",
    ),
)


def fork_head_boxes(shape: SpoonShape) -> tuple[tuple[float, float, float, float], ...]:
    """A fork head's boxes seen from above: ``(centre_x, centre_y, half_x, half_y)`` in the body frame.

    The palm (:data:`FORK_PALM_FRACTION` of the head's length) meets the handle; the
    :data:`FORK_TINES` tines, each half a pitch wide, run from it to the head's tip.
    """
    length, width = shape.head_length_m, shape.head_width_m
    palm = FORK_PALM_FRACTION * length
    palm_box = (-palm / 2 + HEAD_OVERLAP_M, 0.0, palm / 2, width / 2)
    pitch = width / FORK_TINES
    tine_len = length - palm + 0.002  # 2 mm into the palm
    x_tine = -length + HEAD_OVERLAP_M + tine_len / 2
    tines = tuple(
        (x_tine, (i - (FORK_TINES - 1) / 2) * pitch, tine_len / 2, pitch / 4) for i in range(FORK_TINES)
    )
    return (palm_box, *tines)


def spoon_geoms(shape: SpoonShape) -> tuple[GeomSpec, ...]:
    """The head and handle geoms of a spoon (or fork) in its body frame (bottom on z = 0)."""
    centre = (-shape.head_length_m / 2 + HEAD_OVERLAP_M, 0.0, shape.head_height_m / 2)
    rgba = FORK_RGBA if shape.head == "fork" else SPOON_RGBA
    heads: tuple[GeomSpec, ...]
    if shape.head == "round":
        heads = (
            GeomSpec(
                "cylinder",
                (shape.head_width_m / 2, shape.head_height_m / 2),
                pos=centre,
                mass_kg=shape.head_mass_kg,
                rgba=rgba,
            ),
        )
    elif shape.head == "fork":
        boxes = fork_head_boxes(shape)
        heads = tuple(
            GeomSpec(
                "box",
                (hx, hy, shape.head_height_m / 2),
                pos=(cx, cy, shape.head_height_m / 2),
                mass_kg=shape.head_mass_kg / len(boxes),
                rgba=rgba,
            )
            for cx, cy, hx, hy in boxes
        )
    else:
        half = (shape.head_length_m / 2, shape.head_width_m / 2, shape.head_height_m / 2)
        heads = (GeomSpec("box", half, pos=centre, mass_kg=shape.head_mass_kg, rgba=rgba),)
    handle = GeomSpec(
        "box",
        (shape.handle_length_m / 2, shape.handle_width_m / 2, shape.handle_height_m / 2),
        pos=(shape.handle_length_m / 2, 0.0, shape.handle_height_m / 2),
        mass_kg=shape.handle_mass_kg,
        rgba=rgba,
    )
    return (*heads, handle)


def spoon(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: SpoonShape) -> BodySpec:
    """A spoon lying flat on the table, its handle along the body's +x."""
    return BodySpec(name, spoon_geoms(shape), (xy_m[0], xy_m[1], SETTLE_GAP_M), yaw_rad)


@cache
def footprint_centre_x(shape: SpoonShape, resolution_m: float = 0.0005) -> float:
    """Body-frame x of the centroid of the spoon's (or fork's) top-down footprint (head and handle united)."""
    x = np.arange(-shape.head_length_m - 0.01, shape.handle_length_m + 0.01, resolution_m)
    y = np.arange(-shape.head_width_m, shape.head_width_m, resolution_m)
    X, Y = np.meshgrid(x, y)
    cx = -shape.head_length_m / 2 + HEAD_OVERLAP_M
    if shape.head == "round":
        head = (X - cx) ** 2 + Y**2 <= (shape.head_width_m / 2) ** 2
    elif shape.head == "fork":
        head = np.zeros_like(X, dtype=bool)
        for bx, by, hx, hy in fork_head_boxes(shape):
            head |= (np.abs(X - bx) <= hx) & (np.abs(Y - by) <= hy)
    else:
        head = (np.abs(X - cx) <= shape.head_length_m / 2) & (np.abs(Y) <= shape.head_width_m / 2)
    half = shape.handle_length_m / 2
    handle = (np.abs(X - half) <= half) & (np.abs(Y) <= shape.handle_width_m / 2)
    return float(X[head | handle].mean())


FORKS: Variants[SpoonShape] = Variants(
    SpoonShape("fork", 0.055, 0.034, 0.008, 0.15, 0.016, 0.02),
    long_handle=Novel(
        SpoonShape("fork", 0.055, 0.034, 0.008, 0.20, 0.016, 0.02, handle_mass_kg=0.053),
        "handle_length_m",
        "+33 % handle length",
    ),
    short_handle=Novel(
        SpoonShape("fork", 0.055, 0.034, 0.008, 0.11, 0.016, 0.02, handle_mass_kg=0.03),
        "handle_length_m",
        "-27 % handle length",
    ),
    wide_head=Novel(
        SpoonShape("fork", 0.055, 0.046, 0.008, 0.15, 0.016, 0.02),
        "head_width_m",
        "+35 % head width",
    ),
    thick_handle=Novel(
        SpoonShape("fork", 0.055, 0.034, 0.008, 0.15, 0.024, 0.024, handle_mass_kg=0.06),
        "handle_width_m",
        "+50 % handle width",
    ),
)
"""Forks (grey): a palm and four tines on a box handle; novel ones with another handle or head."""


def fork(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: SpoonShape) -> BodySpec:
    """A fork lying flat on the table, its handle along the body's +x (:func:`spoon`'s geometry)."""
    return spoon(name, xy_m, yaw_rad, shape)
