"""Particles: free spheres of "water" (or beads) packed inside a container."""

from __future__ import annotations

import numpy as np

from vlbc.runtime.sim.scene import BodySpec, GeomSpec

WATER_RGBA = (0.2, 0.45, 0.95, 1.0)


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


def particle_names(prefix: str, count: int) -> tuple[str, ...]:
    """The body names :func:`particles` gives ``count`` particles."""
    return tuple(f"{prefix}{i}" for i in range(count))
