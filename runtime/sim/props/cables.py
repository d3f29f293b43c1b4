"""Cables: thick, limp cables simulated as MuJoCo 1-D flexes (a chain of capsules).

A cable is a ``<flexcomp type="direct" dim="1">`` of :attr:`CableShape.count` vertices along
its centre line, each a body of its own with three slide joints (``dof="full"``), inside a
static body named after the cable that stands at the cable's placement (its middle, its x axis
from its first vertex, quantile 0, to its last, quantile 1). The edges keep their lengths by
MuJoCo's flex edge constraint (``<edge equality="true"/>``: an equality inside the flex, between
its own vertices; nothing attaches a vertex to a finger or to the world). MuJoCo 4's 1-D flex
has no bending elasticity (``elastic2d``/``elastic3d`` only), so the cable is limp, a rope: its
shape is kept by its friction on the table alone. A scene with a cable takes MuJoCo's
``discrete`` integrator, as one with a towel (:data:`CABLE_INTEGRATOR`).

The flex collides like every object (``contype 1 conaffinity 3``: with the table, the other
objects and the robot's links and pads) and with itself (``selfcollide auto``: a coil's end
lies across its start). A gripper holds it by the pads' friction alone. A trial may start it
curved (:class:`Bend`: its centre line's tangent turns along its length).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import WORLD_CONTACT, _quat_attr, _vec

CABLE_INTEGRATOR = "discrete"
"""The integrator of a scene with a cable (as a towel's: :mod:`~vlbc.runtime.sim.props.towels`)."""

CABLE_RGBA = (0.15, 0.35, 0.85, 1.0)
CABLE_FRICTION = 1.0
CABLE_SOLREF = (0.004, 1.0)
"""As a towel's contacts: the stiffest the 2 ms step integrates stably (twice the step)."""
CABLE_SOLIMP = (0.95, 0.99, 0.001)
"""As the pads' (a towel's: the squeezed flex neither sinks into the pads nor sticks to them)."""


@dataclass(frozen=True)
class CableShape:
    """A cable: a limp rope of round section.

    Attributes:
        length_m: its length along its centre line.
        radius_m: its radius (the flex's collision radius).
        count: vertices along it.
        mass_kg: its mass.
    """

    length_m: float
    radius_m: float = 0.007
    count: int = 22
    mass_kg: float = 0.05

    @property
    def spacing_m(self) -> float:
        """The distance between neighbouring vertices."""
        return self.length_m / (self.count - 1)


CABLES: Variants[CableShape] = Variants(
    CableShape(0.42),
    long=Novel(CableShape(0.53, count=27, mass_kg=0.063), "length_m", "+26 % length (53 cm)"),
    short=Novel(CableShape(0.31, count=17, mass_kg=0.037), "length_m", "-26 % length (31 cm)"),
    thick=Novel(CableShape(0.42, radius_m=0.009, mass_kg=0.08), "radius_m", "+29 % radius (9 mm)"),
    thin=Novel(CableShape(0.42, radius_m=0.005, mass_kg=0.03), "radius_m", "-29 % radius (5 mm)"),
)
"""Cables: a 42 cm one of 7 mm radius in the demo; novel ones longer, shorter, thicker, thinner."""


@dataclass(frozen=True)
class Bend:
    """How a cable starts curved: its tangent turns by ``curvature_rad_m * s`` plus a wave
    ``wave_rad * sin(2 pi s / L)`` at arc length ``s`` from its middle (its length kept).

    Attributes:
        curvature_rad_m: the constant part of the tangent's turning rate (1/m, signed).
        wave_rad: the amplitude of the tangent's wave (an S-bend).
    """

    curvature_rad_m: float
    wave_rad: float

    def tangent_rad(self, s_m: Array, length_m: float) -> Array:
        """The tangent's angle (rad) at arc lengths ``s_m`` (N,) from the middle."""
        return self.curvature_rad_m * s_m + self.wave_rad * np.sin(2.0 * np.pi * s_m / length_m)


def centre_line_m(shape: CableShape, bend: Bend | None = None) -> Array:
    """The cable's vertices (count, 3) in its frame, at z 0: along x, or curved by ``bend``;
    their mean at the origin, the chord from the first to the last along +x."""
    s = np.linspace(-shape.length_m / 2, shape.length_m / 2, shape.count)
    if bend is None:
        return np.column_stack([s, np.zeros_like(s), np.zeros_like(s)])
    mid = 0.5 * (s[1:] + s[:-1])
    angle = bend.tangent_rad(mid, shape.length_m)
    steps = shape.spacing_m * np.column_stack([np.cos(angle), np.sin(angle)])
    xy = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
    chord = xy[-1] - xy[0]
    c, si = chord / np.linalg.norm(chord)
    xy = (xy - xy.mean(axis=0)) @ np.array([[c, -si], [si, c]])  # the chord along +x
    return np.column_stack([xy, np.zeros(len(xy))])


def cable(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: CableShape, bend: Bend | None = None
) -> CableElement:
    """A cable on the table, its middle at ``xy_m``, its chord turned by ``yaw_rad``; straight,
    or curved by ``bend``."""
    return CableElement(name, xy_m, yaw_rad, shape, bend)


@dataclass(frozen=True)
class CableElement:
    """The scene element of a cable (its static frame body and its flexcomp)."""

    name: str
    xy_m: tuple[float, float]
    yaw_rad: float
    shape: CableShape
    bend: Bend | None = None

    def xml(self) -> str:
        """The ``<body>`` with the ``<flexcomp>``."""
        s = self.shape
        c, si = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        R = np.array([[c, -si, 0.0], [si, c, 0.0], [0.0, 0.0, 1.0]])
        points = " ".join(_vec(p) for p in centre_line_m(s, self.bend))
        elements = " ".join(f"{i} {i + 1}" for i in range(s.count - 1))
        return (
            f'<body name="{self.name}" pos="{_vec((*self.xy_m, s.radius_m + 0.0005))}" '
            f'quat="{_quat_attr(R)}">\n'
            f'<flexcomp name="{self.name}" type="direct" dim="1" dof="full" point="{points}" '
            f'element="{elements}" radius="{s.radius_m:.6g}" mass="{s.mass_kg:.6g}" '
            f'rgba="{_vec(CABLE_RGBA)}">\n'
            f'<contact condim="4" priority="1" solref="{_vec(CABLE_SOLREF)}" '
            f'solimp="{_vec(CABLE_SOLIMP)}" selfcollide="auto" '
            f'friction="{CABLE_FRICTION:.3g} 0.01 0.001" {WORLD_CONTACT}/>\n'
            '<edge equality="true"/>\n'
            "</flexcomp>\n</body>"
        )


def flat_vertices_m(xy_m: tuple[float, float], yaw_rad: float, shape: CableShape, bend: Bend | None) -> Array:
    """Where a cable's vertices (count, 3) lie when it rests at ``xy_m`` turned by ``yaw_rad``."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    local = centre_line_m(shape, bend)
    world = local[:, :2] @ np.array([[c, s], [-s, c]]) + np.asarray(xy_m)
    return np.column_stack([world, np.full(len(local), shape.radius_m)])
