"""Procedural object library: hollow containers and particles built from primitives.

Objects are parameterised (radius, height, wall, handle) so that novel instances
are data, not code. Every object is a free body: it is moved only by contact.
"""

from __future__ import annotations

import numpy as np

from vlbc.runtime.sim.scene import BodySpec, GeomSpec
from vlbc.runtime.sim.tasks.library import ContainerShape

WATER_RGBA = (0.2, 0.45, 0.95, 1.0)


def container_geoms(
    radius_m: float,
    height_m: float,
    wall_m: float,
    mass_kg: float,
    rgba: tuple[float, float, float, float],
    sides: int = 16,
) -> tuple[GeomSpec, ...]:
    """An open-topped hollow cylinder: ``sides`` wall boxes on a disc bottom.

    Args:
        radius_m: outer radius.
        height_m: outer height (the bottom's underside is at z = 0).
        wall_m: wall and bottom thickness.
        mass_kg: total mass, spread evenly over the geoms.
        rgba: colour.
        sides: number of wall segments.
    """
    n = sides + 1
    half_width = radius_m * np.tan(np.pi / sides) + 0.0005
    walls = tuple(
        GeomSpec(
            "box",
            (wall_m / 2, half_width, height_m / 2),
            pos=(
                (radius_m - wall_m / 2) * np.cos(phi),
                (radius_m - wall_m / 2) * np.sin(phi),
                height_m / 2,
            ),
            yaw_rad=float(phi),
            mass_kg=mass_kg / n,
            rgba=rgba,
        )
        for phi in np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    )
    bottom = GeomSpec(
        "cylinder", (radius_m, wall_m / 2), pos=(0.0, 0.0, wall_m / 2), mass_kg=mass_kg / n, rgba=rgba
    )
    return (bottom, *walls)


def bottle(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """A hollow, open-mouthed bottle standing upright."""
    geoms = container_geoms(shape.radius_m, shape.height_m, 0.004, 0.08, (0.85, 0.9, 0.95, 1.0), shape.sides)
    return BodySpec(name, geoms, (xy_m[0], xy_m[1], 0.0005), yaw_rad)


def mug(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """A hollow mug; its handle (if any) points along the body's +x."""
    red = (0.85, 0.25, 0.2, 1.0)
    geoms = container_geoms(shape.radius_m, shape.height_m, 0.005, 0.15, red, shape.sides)
    if shape.handle:
        handle = GeomSpec(
            "box",
            (0.016, 0.007, 0.028),
            pos=(shape.radius_m + 0.014, 0.0, shape.height_m * 0.55),
            mass_kg=0.02,
            rgba=red,
        )
        geoms = (*geoms, handle)
    return BodySpec(name, geoms, (xy_m[0], xy_m[1], 0.0005), yaw_rad)


def particle_positions(count: int, inner_radius_m: float, floor_z_m: float, radius_m: float) -> np.ndarray:
    """Packed start positions (count, 3) of spheres inside a container, in its frame."""
    spacing = 2 * radius_m + 0.001
    rings = [(0.0, 1)]
    r = spacing
    while r + radius_m < inner_radius_m - 0.002:
        rings.append((r, int(2 * np.pi * r / spacing)))
        r += spacing
    layer = [
        (rr * np.cos(a), rr * np.sin(a))
        for rr, k in rings
        for a in np.linspace(0, 2 * np.pi, k, endpoint=False)
    ]
    points = [
        (x, y, floor_z_m + radius_m + 0.0005 + level * spacing)
        for level in range(count // len(layer) + 1)
        for x, y in layer
    ]
    return np.array(points[:count])


def particles(
    prefix: str,
    centers_m: np.ndarray,
    radius_m: float,
    mass_kg: float,
    damping: float = 0.002,
    solref_s: float = 0.02,
) -> tuple[BodySpec, ...]:
    """Free spheres of "water" at the given world positions (n, 3)."""
    geom = GeomSpec(
        "sphere",
        (radius_m,),
        mass_kg=mass_kg,
        rgba=WATER_RGBA,
        friction=0.0,
        condim=1,
        priority=1,
        solref_s=solref_s,
    )
    return tuple(
        BodySpec(f"{prefix}{i}", (geom,), tuple(c), damping=damping) for i, c in enumerate(centers_m)
    )
