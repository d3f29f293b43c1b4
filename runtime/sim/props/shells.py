"""Hollow primitives: rings of wall boxes (prism walls, tubes) and rings of tilted slabs (cones).

Everything is a :class:`~vlbc.runtime.sim.scene.GeomSpec` in the owner's body frame,
the ring's axis along body z. A ring of ``sides`` boxes approximates a cylinder (16
sides) or is a square section (4 sides).
"""

from __future__ import annotations

import numpy as np

from vlbc.compiler.geometry import rot_y, rot_z
from vlbc.runtime.sim.scene import GeomSpec, quat_of

RGBA = tuple[float, float, float, float]


def prism_walls(
    radius_m: float,
    wall_m: float,
    sides: int,
    centre_z_m: float,
    half_height_m: float,
    mass_each_kg: float,
    rgba: RGBA,
    friction: float = 1.0,
) -> tuple[GeomSpec, ...]:
    """``sides`` vertical wall boxes of a prism of outer radius ``radius_m``.

    Args:
        radius_m: outer radius (half width for a square section).
        wall_m: wall thickness.
        sides: number of wall segments, the first one at body +x.
        centre_z_m / half_height_m: the walls' vertical centre and half height.
        mass_each_kg: mass of each segment.
        rgba / friction: look and surface.
    """
    half_width = radius_m * np.tan(np.pi / sides) + 0.0005
    return tuple(
        GeomSpec(
            "box",
            (wall_m / 2, half_width, half_height_m),
            pos=((radius_m - wall_m / 2) * np.cos(phi), (radius_m - wall_m / 2) * np.sin(phi), centre_z_m),
            yaw_rad=float(phi),
            mass_kg=mass_each_kg,
            rgba=rgba,
            friction=friction,
        )
        for phi in np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    )


def slab_ring(
    radial_m: float,
    centre_z_m: float,
    half_size: tuple[float, float, float],
    sides: int,
    tilt_rad: float,
    mass_each_kg: float,
    rgba: RGBA,
) -> tuple[GeomSpec, ...]:
    """``sides`` box slabs around the axis, each turned by ``tilt_rad`` about its own y after its yaw.

    The slabs' centres lie on a circle of radius ``radial_m`` at height ``centre_z_m``: a
    cone (or a pyramid with 4 sides) of slabs, e.g. a funnel's cone or a bottle's shoulder.
    """
    return tuple(
        GeomSpec(
            "box",
            half_size,
            pos=(radial_m * np.cos(phi), radial_m * np.sin(phi), centre_z_m),
            yaw_rad=float(phi),
            quat=quat_of(rot_z(float(phi)) @ rot_y(tilt_rad)),
            mass_kg=mass_each_kg,
            rgba=rgba,
        )
        for phi in np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    )


def plate(
    radius_m: float, half_thickness_m: float, centre_z_m: float, mass_kg: float, rgba: RGBA, sides: int = 16
) -> GeomSpec:
    """A floor or lid plate on the axis: a cylinder, or a square box (half width ``radius_m``) of 4 sides.

    ``centre_z_m`` is its vertical centre, ``half_thickness_m`` half its thickness.
    """
    size = (radius_m, radius_m, half_thickness_m) if sides == 4 else (radius_m, half_thickness_m)
    return GeomSpec(
        "box" if sides == 4 else "cylinder", size, pos=(0.0, 0.0, centre_z_m), mass_kg=mass_kg, rgba=rgba
    )


def open_cylinder(
    radius_m: float,
    height_m: float,
    wall_m: float,
    mass_kg: float,
    rgba: RGBA,
    sides: int = 16,
) -> tuple[GeomSpec, ...]:
    """An open-topped hollow cylinder: a disc bottom and ``sides`` wall boxes.

    Args:
        radius_m: outer radius.
        height_m: outer height (the bottom's underside is at z = 0).
        wall_m: wall and bottom thickness.
        mass_kg: total mass, spread evenly over the geoms.
        rgba: colour.
        sides: number of wall segments.
    """
    n = sides + 1
    walls = prism_walls(radius_m, wall_m, sides, height_m / 2, height_m / 2, mass_kg / n, rgba)
    bottom = GeomSpec(
        "cylinder", (radius_m, wall_m / 2), pos=(0.0, 0.0, wall_m / 2), mass_kg=mass_kg / n, rgba=rgba
    )
    return (bottom, *walls)
