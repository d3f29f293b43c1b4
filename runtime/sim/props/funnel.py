"""Funnels (a tubular spout, a cone widening upwards, a cylindrical collar on top), the heavy
holder a funnel stands in and the heavy open bottle it is set on.

A funnel's body frame sits at the spout's lower end on its axis; +z points up through the
funnel. Walls are rings of boxes; the cone's boxes are tilted outwards. Instances are data
(:class:`FunnelShape`, :class:`~vlbc.runtime.sim.props.containers.ContainerShape`), with
what differs in each novel one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlbc.runtime.sim.props.containers import BOTTLES, SETTLE_GAP_M, ContainerLook, ContainerShape, container
from vlbc.runtime.sim.props.shells import RGBA, open_cylinder, plate, prism_walls, slab_ring
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec

FUNNEL_WALL_M = 0.003
FUNNEL_SIDES = 16
FUNNEL_RGBA = (0.2, 0.75, 0.35, 1.0)
HOLDER = ContainerShape(0.026, 0.085)
HOLDER_LOOK = ContainerLook(0.004, 0.6, (0.35, 0.35, 0.4, 1.0))
HOLDER_CLEARANCE_M = 0.002  # the funnel starts this high above its rest on the holder's rim


@dataclass(frozen=True)
class FunnelShape:
    """A funnel: spout (outer radius, length), cone (height) up to the collar (outer radius, height).

    Radii are outer radii (half-widths for a square funnel).
    """

    spout_radius_m: float
    spout_length_m: float
    top_radius_m: float
    cone_height_m: float = 0.035
    collar_height_m: float = 0.025
    sides: int = FUNNEL_SIDES
    mass_kg: float = 0.15

    @property
    def height_m(self) -> float:
        """Overall height."""
        return self.spout_length_m + self.cone_height_m + self.collar_height_m

    @property
    def grasp_z_m(self) -> float:
        """Height of the collar's middle above the spout tip (where the fingers hold it)."""
        return self.spout_length_m + self.cone_height_m + 0.5 * self.collar_height_m

    def cone_z_at(self, radius_m: float) -> float:
        """Height above the spout tip where the cone's outer surface has ``radius_m``."""
        s = (radius_m - self.spout_radius_m) / (self.top_radius_m - self.spout_radius_m)
        return self.spout_length_m + float(np.clip(s, 0.0, 1.0)) * self.cone_height_m


FUNNELS: Variants[FunnelShape] = Variants(
    FunnelShape(0.017, 0.045, 0.042),
    narrow=Novel(FunnelShape(0.0125, 0.045, 0.042), "spout_radius_m", "-26 % spout radius"),
    long=Novel(FunnelShape(0.017, 0.060, 0.042, mass_kg=0.17), "spout_length_m", "+33 % spout length"),
    short=Novel(FunnelShape(0.017, 0.033, 0.042, mass_kg=0.14), "spout_length_m", "-27 % spout length"),
)
"""The demo funnel and novel ones that differ in the spout (the part that enters the bottle)."""


def _tube(radius_m: float, z0_m: float, z1_m: float, sides: int, mass_each_kg: float) -> tuple[GeomSpec, ...]:
    """Vertical wall boxes of a tube (outer radius ``radius_m``) from z0 to z1."""
    return prism_walls(
        radius_m, FUNNEL_WALL_M, sides, (z0_m + z1_m) / 2, (z1_m - z0_m) / 2, mass_each_kg, FUNNEL_RGBA
    )


def funnel_geoms(shape: FunnelShape) -> tuple[GeomSpec, ...]:
    """The funnel's geoms in its body frame (spout tip at z = 0): spout, cone, collar."""
    n = shape.sides
    mass = shape.mass_kg / (3 * n)
    z_cone0 = shape.spout_length_m
    z_cone1 = z_cone0 + shape.cone_height_m
    spout = _tube(shape.spout_radius_m, 0.0, z_cone0, n, mass)
    collar = _tube(shape.top_radius_m, z_cone1, z_cone1 + shape.collar_height_m, n, mass)
    dr = shape.top_radius_m - shape.spout_radius_m
    tilt = float(np.arctan2(dr, shape.cone_height_m))
    slant = float(np.hypot(dr, shape.cone_height_m))
    r_mid = 0.5 * (shape.spout_radius_m + shape.top_radius_m) - 0.5 * FUNNEL_WALL_M * np.cos(tilt)
    z_mid = 0.5 * (z_cone0 + z_cone1) + 0.5 * FUNNEL_WALL_M * np.sin(tilt)
    half_width = shape.top_radius_m * np.tan(np.pi / n) + 0.0005
    half_size = (FUNNEL_WALL_M / 2, half_width, slant / 2 + 0.001)
    cone = slab_ring(r_mid, z_mid, half_size, n, tilt, mass, FUNNEL_RGBA)
    return (*spout, *cone, *collar)


def rim_contact_radius(shape: ContainerShape, wall_m: float) -> float:
    """Radius where a funnel's cone meets a container's rim (the middle of its wall)."""
    return shape.radius_m - 0.5 * wall_m


def funnel_rest_z(funnel: FunnelShape, container: ContainerShape, wall_m: float) -> float:
    """Height of the funnel's spout tip above the container's base when resting on its rim."""
    return container.height_m - funnel.cone_z_at(rim_contact_radius(container, wall_m))


def funnel(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: FunnelShape, base_z_m: float
) -> BodySpec:
    """A funnel whose spout tip is at ``base_z_m``."""
    return BodySpec(name, funnel_geoms(shape), (xy_m[0], xy_m[1], base_z_m), yaw_rad)


@dataclass(frozen=True)
class FunnelInHolder:
    """Scene element: the holder ``<name>_holder`` and the funnel ``<name>`` standing in it, spout down."""

    name: str
    holder: BodySpec
    funnel: BodySpec

    def xml(self) -> str:
        """The two ``<body>`` elements, holder first."""
        return f"{self.holder.xml()}\n{self.funnel.xml()}"


def funnel_in_holder(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: FunnelShape
) -> FunnelInHolder:
    """The funnel standing in its heavy holder (a tube the spout hangs in), resting on its rim."""
    tip_z = funnel_rest_z(shape, HOLDER, HOLDER_LOOK.wall_m) + HOLDER_CLEARANCE_M
    holder = container(f"{name}_holder", xy_m, 0.0, HOLDER, HOLDER_LOOK)
    return FunnelInHolder(name, holder, funnel(name, xy_m, yaw_rad, shape, tip_z))


# --------------------------------------------------------------------------- the bottle it goes on

HEAVY_BOTTLE_WALL_M = 0.004
HEAVY_BOTTLE_MASS_KG = 0.4
HEAVY_BOTTLE_FLOOR_M = 0.02
HEAVY_BOTTLE_RGBA: RGBA = (0.85, 0.9, 0.95, 1.0)

HEAVY_BOTTLES: Variants[ContainerShape] = Variants(
    BOTTLES.demo,
    wide=Novel(ContainerShape(0.0415, 0.15), "radius_m", "+26 % radius"),
    square=BOTTLES.novel["square"],
    slim=Novel(ContainerShape(0.0245, 0.15), "radius_m", "-26 % radius"),
)
"""Open bottles a funnel is set on: the pouring bottles' demo and square ones, a wide and a slim one."""


def heavy_bottle(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """An open, empty bottle heavy enough not to tip when a funnel lands on it.

    Most of its mass is a thick floor inside: particles falling through a spout would push
    through a thin one.
    """
    m, wall = HEAVY_BOTTLE_MASS_KG, HEAVY_BOTTLE_WALL_M
    geoms = open_cylinder(shape.radius_m, shape.height_m, wall, 0.25 * m, HEAVY_BOTTLE_RGBA, shape.sides)
    floor_m = HEAVY_BOTTLE_FLOOR_M
    floor = plate(shape.radius_m - wall, floor_m / 2, floor_m / 2, 0.75 * m, HEAVY_BOTTLE_RGBA, shape.sides)
    return BodySpec(name, (*geoms, floor), (xy_m[0], xy_m[1], SETTLE_GAP_M), yaw_rad)
