"""Bowls: low, open containers of round, polygonal or square section that hold loose beads.

A bowl is an open container (:func:`~vlbc.runtime.sim.props.containers.container`) of a
bowl's material: 5 mm walls standing at the apothem (so a square bowl's walls are
axis-aligned in its frame), 0.3 kg. The tool-use scoop's white source bowls and green
target bowls are catalogues here, with what differs in each novel instance.
"""

from __future__ import annotations

import numpy as np

from vlbc.compiler.geometry import Array
from vlbc.runtime.sim.props.containers import ContainerLook, ContainerShape, container
from vlbc.runtime.sim.props.contents import inside_container
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec

BOWL_WALL_M = 0.005
BOWL_MASS_KG = 0.3
SOURCE_LOOK = ContainerLook(BOWL_WALL_M, BOWL_MASS_KG, (0.92, 0.92, 0.9, 1.0))
TARGET_LOOK = ContainerLook(BOWL_WALL_M, BOWL_MASS_KG, (0.25, 0.7, 0.3, 1.0))

SOURCE_BOWLS: Variants[ContainerShape] = Variants(
    # Shallow and wide: the beads form a thick bed the spoon is pushed through.
    ContainerShape(0.055, 0.030, sides=20),
    # OOD: novel sections of the same height and at least the demo's inner radius ...
    square=Novel(ContainerShape(0.055, 0.030, sides=4), "sides", "square section"),
    hexagonal=Novel(ContainerShape(0.058, 0.030, sides=6), "sides", "hexagonal section"),
    # ... and novel proportions: the rim's height and radius change (the bead bed with them).
    wide_shallow=Novel(
        ContainerShape(0.07, 0.022, sides=20),
        "radius_m",
        "radius 0.07 m: +27 %, rim 22 mm high: -27 % (a thinner bead bed)",
    ),
    narrow_deep=Novel(
        ContainerShape(0.045, 0.038, sides=20),
        "height_m",
        "rim 38 mm high: +27 %, radius 0.045 m: -18 % (a deeper bead bed)",
    ),
)
"""White bowls the beads start in."""

TARGET_BOWLS: Variants[ContainerShape] = Variants(
    ContainerShape(0.068, 0.045, sides=16),
    tall=Novel(ContainerShape(0.068, 0.058, sides=16), "height_m", "+29 % height"),
    wide=Novel(ContainerShape(0.085, 0.045, sides=16), "radius_m", "+25 % radius"),
    square=Novel(ContainerShape(0.064, 0.045, sides=4), "sides", "square section"),
)
"""Green bowls the beads are scooped into."""


def source_bowl(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """A white bowl standing on the table."""
    return container(name, xy_m, yaw_rad, shape, SOURCE_LOOK)


def target_bowl(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """A green bowl standing on the table."""
    return container(name, xy_m, yaw_rad, shape, TARGET_LOOK)


def inner_radius_m(shape: ContainerShape) -> float:
    """Radius of the largest circle inside the bowl's walls (the walls stand at the apothem)."""
    return shape.radius_m - BOWL_WALL_M


def circumradius_m(shape: ContainerShape) -> float:
    """Radius of the circle through the outer corners of the bowl's walls."""
    return float(shape.radius_m / np.cos(np.pi / shape.sides))


def particles_inside(points_m: Array, T_world_bowl: Array, shape: ContainerShape) -> np.ndarray:
    """Which particle centres (n, 3) lie inside the bowl: within its walls, between floor and rim."""
    return inside_container(
        points_m, T_world_bowl, inner_radius_m(shape), shape.height_m, square=shape.sides == 4
    )
