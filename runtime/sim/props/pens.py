"""Pens and pen caps lying on the table, their axis along the body's +x.

A pen is a box body with a narrower square tip section at +x (Alg. 1 finds the
narrow end as the front); a cap is a square sleeve open at -x with an end wall and a
thin crown at +x. Both body frames sit on the centre line at the middle of the total
length, so the centre line lies ``half_height_m`` above the table.
"""

from __future__ import annotations

from dataclasses import dataclass

from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec

PEN_RGBA = (0.15, 0.35, 0.85, 1.0)
PEN_TIP_RGBA = (0.95, 0.95, 0.95, 1.0)
CAP_RGBA = (0.85, 0.2, 0.2, 1.0)


@dataclass(frozen=True)
class Surface:
    """Friction of an object's geoms and its contact priority (a priority of 1 makes it, not the
    table's or the pads', the friction that applies)."""

    friction: float = 1.0
    priority: int = 0


SLIDING = Surface(0.4, 1)
"""A nearly square section pushed sideways by the first pad to touch it would tip over (roll in
the grasp) when friction x push height exceeds its half width; at 0.4 it slides into the grasp."""


@dataclass(frozen=True)
class PenShape:
    """A pen lying on the table: a box body and a narrower square tip section along +x.

    Attributes:
        length_m: total length, tip included.
        half_width_m: the body's half size across the pen (horizontal).
        half_height_m: the body's half size vertically (the centre line's height when lying).
        tip_length_m: the tip section's length.
        tip_half_m: the tip section's half width and half height.
        mass_kg: total mass (15 % of it in the tip).
    """

    length_m: float
    half_width_m: float
    half_height_m: float
    tip_length_m: float
    tip_half_m: float
    mass_kg: float = 0.06

    @property
    def body_length_m(self) -> float:
        """Length of the body section."""
        return self.length_m - self.tip_length_m


def tapered_pen(length_m: float, half_width_m: float, mass_kg: float = 0.06) -> PenShape:
    """A square-section pen whose tip is the front 30 % of its length, 55 % of its width."""
    return PenShape(length_m, half_width_m, half_width_m, 0.3 * length_m, 0.55 * half_width_m, mass_kg)


def capped_pen(body_length_m: float, half_width_m: float, mass_kg: float = 0.06) -> PenShape:
    """A pen with a 45 mm tip of 8.8 mm square section (what a cap's bore takes), body 16 mm high."""
    tip_length_m = 0.045
    return PenShape(body_length_m + tip_length_m, half_width_m, 0.008, tip_length_m, 0.0044, mass_kg)


@dataclass(frozen=True)
class CapShape:
    """A pen cap lying on the table: a square sleeve open at -x, an end wall and a crown at +x.

    The sleeve's four walls surround a square bore of half width ``bore_half_m``; the end
    wall (``wall_m`` thick) closes it, and the crown (a thin square finial on the axis,
    ``crown_length_m`` long) makes the closed end narrower so that Alg. 1 finds it as the
    front. Alg. 1 measures each end's width within a quarter of the length of its extreme
    point, so the crown is narrower (6 mm) than a quarter of the shortest cap (11 mm) and
    longer than that quarter.
    """

    sleeve_length_m: float
    crown_length_m: float = 0.02
    crown_half_m: float = 0.003
    bore_half_m: float = 0.0065
    wall_m: float = 0.003  # top, bottom and end walls
    side_wall_m: float = 0.003
    mass_kg: float = 0.06

    @property
    def length_m(self) -> float:
        return self.sleeve_length_m + self.crown_length_m

    @property
    def half_height_m(self) -> float:
        return self.bore_half_m + self.wall_m

    @property
    def half_width_m(self) -> float:
        return self.bore_half_m + self.side_wall_m

    @property
    def bore_depth_m(self) -> float:
        return self.sleeve_length_m - self.wall_m


PENS: Variants[PenShape] = Variants(
    tapered_pen(0.14, 0.008),
    long=Novel(tapered_pen(0.18, 0.008, mass_kg=0.07), "length_m", "+29 % length"),
    short=Novel(tapered_pen(0.10, 0.008, mass_kg=0.055), "length_m", "-29 % length"),
    marker=Novel(tapered_pen(0.14, 0.011, mass_kg=0.08), "half_width_m", "+38 % thickness"),
)
"""Pens put into a cup (inserting)."""

CAPPED_PENS: Variants[PenShape] = Variants(
    capped_pen(0.095, 0.008),
    long=Novel(capped_pen(0.135, 0.008, mass_kg=0.075), "length_m", "length 0.18 m: +29 %"),
    short=Novel(capped_pen(0.055, 0.008, mass_kg=0.05), "length_m", "length 0.10 m: -29 %"),
    flat=Novel(capped_pen(0.095, 0.012, mass_kg=0.08), "half_width_m", "a highlighter: body width +50 %"),
    # The functional part itself: the tip (what goes into the bore) and the centre line's height.
    fine_tip=Novel(
        PenShape(0.14, 0.008, 0.008, 0.045, 0.0032), "tip_half_m", "tip section 6.4 mm square: -27 %"
    ),
    long_tip=Novel(PenShape(0.155, 0.008, 0.008, 0.06, 0.0044), "tip_length_m", "tip 60 mm long: +33 %"),
    marker=Novel(
        PenShape(0.14, 0.011, 0.011, 0.045, 0.0044, mass_kg=0.08),
        "half_height_m",
        "square marker: centre line (and tip) 11 mm above the table, 3 mm higher: +38 %",
    ),
)
"""Pens that take a cap (plugpen): every tip fits every cap's bore with 1.5-5 mm clearance on
each side; tips differ in length and width, centre lines (the tip's height) in height."""

CAPS: Variants[CapShape] = Variants(
    CapShape(0.04),
    long=Novel(CapShape(0.052, crown_length_m=0.024, mass_kg=0.07), "length_m", "length 0.076 m: +27 %"),
    short=Novel(CapShape(0.03, crown_length_m=0.015, mass_kg=0.05), "length_m", "length 0.045 m: -25 %"),
    wide=Novel(CapShape(0.04, side_wall_m=0.006, mass_kg=0.08), "half_width_m", "width 25 mm: +32 %"),
    # The functional part itself: the bore, and the height of its centre line above the table.
    wide_bore=Novel(
        CapShape(0.04, bore_half_m=0.0082, mass_kg=0.07),
        "bore_half_m",
        "bore 16.4 mm: +26 %; its centre line 11.2 mm above the table (1.7 mm higher)",
    ),
    thick=Novel(
        CapShape(0.04, wall_m=0.006, mass_kg=0.08),
        "half_height_m",
        "6 mm top and bottom walls: the bore's centre line 12.5 mm above the table, 3 mm higher: +32 %",
    ),
)


def pen_geoms(shape: PenShape, surface: Surface = Surface()) -> tuple[GeomSpec, ...]:
    """The pen's body and tip geoms in its body frame (centre line at z = 0)."""
    half = shape.length_m / 2
    tip_mass = 0.15 * shape.mass_kg
    body = GeomSpec(
        "box",
        (shape.body_length_m / 2, shape.half_width_m, shape.half_height_m),
        pos=(-half + shape.body_length_m / 2, 0.0, 0.0),
        mass_kg=shape.mass_kg - tip_mass,
        rgba=PEN_RGBA,
        friction=surface.friction,
        priority=surface.priority,
    )
    tip = GeomSpec(
        "box",
        (shape.tip_length_m / 2, shape.tip_half_m, shape.tip_half_m),
        pos=(half - shape.tip_length_m / 2, 0.0, 0.0),
        mass_kg=tip_mass,
        rgba=PEN_TIP_RGBA,
        friction=surface.friction,
        priority=surface.priority,
    )
    return (body, tip)


def cap_geoms(shape: CapShape, surface: Surface = SLIDING) -> tuple[GeomSpec, ...]:
    """The cap's walls, end wall and crown in its body frame (axis at y = z = 0)."""
    x0 = -shape.length_m / 2  # the open end
    b, w, sw = shape.bore_half_m, shape.wall_m, shape.side_wall_m
    sleeve_x = x0 + shape.sleeve_length_m / 2
    m = shape.mass_kg / 6

    def box(half: tuple[float, float, float], pos: tuple[float, float, float]) -> GeomSpec:
        return GeomSpec(
            "box",
            half,
            pos=pos,
            mass_kg=m,
            rgba=CAP_RGBA,
            friction=surface.friction,
            priority=surface.priority,
        )

    half_len = shape.sleeve_length_m / 2
    walls = (
        box((half_len, b + sw, w / 2), (sleeve_x, 0.0, b + w / 2)),  # top
        box((half_len, b + sw, w / 2), (sleeve_x, 0.0, -b - w / 2)),  # bottom
        box((half_len, sw / 2, b), (sleeve_x, b + sw / 2, 0.0)),  # sides
        box((half_len, sw / 2, b), (sleeve_x, -b - sw / 2, 0.0)),
    )
    end_wall = box((w / 2, b, b), (x0 + shape.sleeve_length_m - w / 2, 0.0, 0.0))
    c = shape.crown_half_m
    crown = box(
        (shape.crown_length_m / 2, c, c), (x0 + shape.sleeve_length_m + shape.crown_length_m / 2, 0.0, 0.0)
    )
    return (*walls, end_wall, crown)


def pen(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: PenShape) -> BodySpec:
    """A pen lying on the table, tip along the body's +x."""
    return BodySpec(name, pen_geoms(shape), (xy_m[0], xy_m[1], shape.half_height_m + SETTLE_GAP_M), yaw_rad)


def sliding_pen(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: PenShape) -> BodySpec:
    """A pen of :data:`SLIDING` surface (it slides into a grasp rather than rolling)."""
    geoms = pen_geoms(shape, SLIDING)
    return BodySpec(name, geoms, (xy_m[0], xy_m[1], shape.half_height_m + SETTLE_GAP_M), yaw_rad)


def cap(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: CapShape) -> BodySpec:
    """A cap lying on the table, its crown along the body's +x (open end at -x)."""
    return BodySpec(name, cap_geoms(shape), (xy_m[0], xy_m[1], shape.half_height_m + SETTLE_GAP_M), yaw_rad)


def cap_footprint_centre_x(shape: CapShape) -> float:
    """Body-frame x of the centroid of the cap's top-down footprint (what the centroid anchor sees)."""
    x0 = -shape.length_m / 2
    a_sleeve = shape.sleeve_length_m * 2 * shape.half_width_m
    a_crown = shape.crown_length_m * 2 * shape.crown_half_m
    x_sleeve = x0 + shape.sleeve_length_m / 2
    x_crown = x0 + shape.sleeve_length_m + shape.crown_length_m / 2
    return (a_sleeve * x_sleeve + a_crown * x_crown) / (a_sleeve + a_crown)
