"""Closed boxes with a carrying handle sticking out of each end (the tutorial's box lift).

The two handles differ in width on purpose: Alg. 1 (the principal-axis orientation of
the box's mask) tells the two ends of an elongated object apart by their width, so a box
with two equal handles would be seen turned by 180 deg half of the time, and each arm
would reach for the other arm's handle.
"""

from __future__ import annotations

from dataclasses import dataclass

from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.props.variants import Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec

BOX_RGBA = (0.72, 0.52, 0.30, 1.0)
HANDLE_RGBA = (0.35, 0.22, 0.12, 1.0)


@dataclass(frozen=True)
class BoxShape:
    """A closed box with a handle bar sticking out of each end along the body's x axis.

    The body frame sits at the centre of the box (without handles), x from the wide
    handle's end to the narrow handle's end, z up.

    Attributes:
        length_m: box size along x (between the handles).
        width_m: box size along y.
        height_m: box height.
        handle_length_m: how far each handle sticks out of its end face.
        narrow_handle_width_m: y size of the +x handle.
        wide_handle_width_m: y size of the -x handle.
        handle_thickness_m: z size of both handles.
        handle_z_m: height of the handles' centre above the box's bottom.
        mass_kg: mass of the box; each handle adds ``handle_mass_kg``.
    """

    length_m: float = 0.12
    width_m: float = 0.16
    height_m: float = 0.08
    handle_length_m: float = 0.07
    narrow_handle_width_m: float = 0.024
    wide_handle_width_m: float = 0.044
    handle_thickness_m: float = 0.03
    handle_z_m: float = 0.06
    mass_kg: float = 0.35
    handle_mass_kg: float = 0.05


HANDLED_BOXES: Variants[BoxShape] = Variants(BoxShape())
"""The tutorial's box (only the demo instance)."""


def box_geoms(shape: BoxShape) -> tuple[GeomSpec, ...]:
    """The box and its two handles, in the body frame (centre of the box at the origin)."""
    handle_x = shape.length_m / 2 + shape.handle_length_m / 2
    handle_z = shape.handle_z_m - shape.height_m / 2

    def handle(sign: float, width_m: float) -> GeomSpec:
        half = (shape.handle_length_m / 2, width_m / 2, shape.handle_thickness_m / 2)
        return GeomSpec(
            "box", half, pos=(sign * handle_x, 0.0, handle_z), mass_kg=shape.handle_mass_kg, rgba=HANDLE_RGBA
        )

    half = (shape.length_m / 2, shape.width_m / 2, shape.height_m / 2)
    body = GeomSpec("box", half, mass_kg=shape.mass_kg, rgba=BOX_RGBA)
    return (body, handle(+1.0, shape.narrow_handle_width_m), handle(-1.0, shape.wide_handle_width_m))


def handled_box(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: BoxShape) -> BodySpec:
    """The box standing on the table at ``xy_m``, its narrow handle along world yaw ``yaw_rad``."""
    return BodySpec(name, box_geoms(shape), (xy_m[0], xy_m[1], shape.height_m / 2 + SETTLE_GAP_M), yaw_rad)
