"""Open containers standing upright: bottles, mugs (with or without a handle), cups.

An instance is a :class:`ContainerShape` (outer radius, height, section, handle); a
family's material is a :class:`ContainerLook` (wall, mass, colour). Novel instances
differ from the demo's by at least 25 % in a main dimension or in shape (round vs
square bottle, mug with and without a handle).
"""

from __future__ import annotations

from dataclasses import dataclass

from vlbc.runtime.sim.props.shells import RGBA, open_cylinder
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec

SETTLE_GAP_M = 0.0005
"""Objects start this far above the table and settle onto it."""


@dataclass(frozen=True)
class ContainerShape:
    """An open container: outer radius (or half-width when square), height, wall sides, handle."""

    radius_m: float
    height_m: float
    sides: int = 16
    handle: bool = False


@dataclass(frozen=True)
class ContainerLook:
    """A container family's material: wall (and bottom) thickness, total mass, colour."""

    wall_m: float
    mass_kg: float
    rgba: RGBA

    def inner_radius_m(self, shape: ContainerShape) -> float:
        """The radius inside the wall."""
        return shape.radius_m - self.wall_m


def container(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape, look: ContainerLook
) -> BodySpec:
    """An open hollow container standing upright (its bottom's underside at body z = 0).

    A handle, if the shape has one, sticks out along the body's +x.
    """
    geoms = open_cylinder(shape.radius_m, shape.height_m, look.wall_m, look.mass_kg, look.rgba, shape.sides)
    if shape.handle:
        handle = GeomSpec(
            "box",
            (0.016, 0.007, 0.028),
            pos=(shape.radius_m + 0.014, 0.0, shape.height_m * 0.55),
            mass_kg=0.02,
            rgba=look.rgba,
        )
        geoms = (*geoms, handle)
    return BodySpec(name, geoms, (xy_m[0], xy_m[1], SETTLE_GAP_M), yaw_rad)


BOTTLE_LOOK = ContainerLook(0.004, 0.08, (0.85, 0.9, 0.95, 1.0))
MUG_LOOK = ContainerLook(0.005, 0.15, (0.85, 0.25, 0.2, 1.0))
CUP_LOOK = ContainerLook(0.004, 0.15, (0.95, 0.75, 0.15, 1.0))
GLASS_LOOK = ContainerLook(0.004, 0.1, (0.25, 0.4, 0.85, 1.0))


def bottle(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """A hollow, open-mouthed bottle standing upright."""
    return container(name, xy_m, yaw_rad, shape, BOTTLE_LOOK)


def mug(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """A hollow mug; its handle (if any) points along the body's +x."""
    return container(name, xy_m, yaw_rad, shape, MUG_LOOK)


def cup(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """A yellow cup (a pen holder) standing upright."""
    return container(name, xy_m, yaw_rad, shape, CUP_LOOK)


def glass(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ContainerShape) -> BodySpec:
    """A light blue drinking glass standing upright."""
    return container(name, xy_m, yaw_rad, shape, GLASS_LOOK)


BOTTLES: Variants[ContainerShape] = Variants(
    ContainerShape(0.033, 0.15),
    tall=Novel(ContainerShape(0.033, 0.19), "height_m", "+27 % height"),
    short=Novel(ContainerShape(0.033, 0.11), "height_m", "-27 % height"),
    square=Novel(ContainerShape(0.030, 0.15, sides=4), "sides", "square section"),
)

MUGS: Variants[ContainerShape] = Variants(
    ContainerShape(0.042, 0.095, handle=True),
    no_handle=Novel(ContainerShape(0.042, 0.095, handle=False), "handle", "no handle"),
    tall=Novel(ContainerShape(0.042, 0.12, handle=True), "height_m", "+26 % height"),
    short=Novel(ContainerShape(0.042, 0.07, handle=True), "height_m", "-26 % height"),
)

CUPS: Variants[ContainerShape] = Variants(
    ContainerShape(0.039, 0.09),
    short=Novel(ContainerShape(0.039, 0.065), "height_m", "-28 % height"),
    tall=Novel(ContainerShape(0.039, 0.115), "height_m", "+28 % height"),
    wide=Novel(ContainerShape(0.049, 0.09), "radius_m", "+26 % radius"),
)
"""Pen holders (inserting)."""

GLASSES: Variants[ContainerShape] = Variants(
    ContainerShape(0.032, 0.08),
    tall=Novel(ContainerShape(0.032, 0.10), "height_m", "+25 % height"),
    short=Novel(ContainerShape(0.032, 0.06), "height_m", "-25 % height"),
    wide=Novel(ContainerShape(0.042, 0.08), "radius_m", "+31 % radius"),
)
"""Drinking glasses held under a pump's nozzle (pressing)."""
