"""Flat mats lying on the table: the target where a rearrangement puts objects down.

A mat is a thin slab (a disc or a square) a few millimetres thick, a free body lying on the
table. Its contacts are soft (:data:`MAT_SOLREF_S`, a rubber placemat): with the objects' stiff
0.005 s the stack table-mat-object kept a bottle and a mug set down on it trembling at 1-3
cm/s (0.03 s: below 4 mm/s, the mat sinking 0.3 mm into the table). Its body origin sits at
the middle of its underside; :func:`on_mat` tells whether a point of the table lies over it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform
from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec

MAT_RGBA = (0.2, 0.6, 0.3, 1.0)
MAT_MASS_KG = 0.4
MAT_SOLREF_S = 0.03
MAT_FRICTION = 1.5


@dataclass(frozen=True)
class MatShape:
    """A flat mat: its radius (the half-width of a square one), thickness and outline.

    Attributes:
        radius_m: a round mat's radius, a square one's half side.
        thickness_m: its height above the table.
        sides: 0 for a disc, 4 for a square (its sides along the body's x and y).
    """

    radius_m: float
    thickness_m: float = 0.004
    sides: int = 0


MATS: Variants[MatShape] = Variants(
    MatShape(0.12),
    large=Novel(MatShape(0.15), "radius_m", "+25 % radius"),
    square=Novel(MatShape(0.11, sides=4), "sides", "square outline (22 cm side)"),
    thick=Novel(MatShape(0.12, thickness_m=0.012), "thickness_m", "3x as thick (1.2 cm, a cork board)"),
)
"""Green placemats: a 24 cm disc, 4 mm thick, in the demo; novel ones larger, square, thicker.

(A mat 25 % smaller, 18 cm across, holds no bottle and mug side by side: their axes 14 cm
apart leave 2 cm for the whole placement error.)"""


def mat(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: MatShape) -> BodySpec:
    """A mat lying on the table (its underside's middle at the body origin)."""
    half_h = shape.thickness_m / 2
    size: tuple[float, ...]
    if shape.sides == 0:
        kind, size = "cylinder", (shape.radius_m, half_h)
    else:
        kind, size = "box", (shape.radius_m, shape.radius_m, half_h)
    geom = GeomSpec(
        kind,
        size,
        pos=(0.0, 0.0, half_h),
        mass_kg=MAT_MASS_KG,
        rgba=MAT_RGBA,
        friction=MAT_FRICTION,
        solref_s=MAT_SOLREF_S,
    )
    return BodySpec(name, (geom,), (xy_m[0], xy_m[1], SETTLE_GAP_M), yaw_rad)


def inset_m(T_world_mat: Array, shape: MatShape, point_m: Array) -> float:
    """How far inside the mat's outline a point lies, seen from above (negative: outside).

    Args:
        T_world_mat: the mat's pose (4, 4).
        shape: the mat.
        point_m: a point (2,) or (3,) in the world; its height is ignored.
    """
    p = np.array([point_m[0], point_m[1], float(T_world_mat[2, 3]), 1.0])
    local = (invert_transform(T_world_mat) @ p)[:2]
    if shape.sides == 0:
        return float(shape.radius_m - np.linalg.norm(local))
    return float(shape.radius_m - np.max(np.abs(local)))


def on_mat(T_world_mat: Array, shape: MatShape, point_m: Array) -> bool:
    """Whether a point (its xy) lies over the mat (:func:`inset_m` not negative)."""
    return inset_m(T_world_mat, shape, point_m) >= 0.0
