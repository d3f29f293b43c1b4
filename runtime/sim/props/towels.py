"""Towels: rectangular cloths simulated as MuJoCo flexes (``flexcomp``, a 2-D grid with bending).

A towel is a ``<flexcomp type="grid" dim="2">`` of :attr:`TowelShape.count` vertices, each a
body of its own with three slide joints (``dof="full"``), inside a static body named after the
towel that stands at the towel's placement (the middle of its underside, its x axis along the
towel's first side). Its elasticity is MuJoCo's 2-D continuum model (stretching and bending,
``elastic2d="both"``) with a Young's modulus and a thickness per towel; MuJoCo 4 integrates
flex elasticity only under the ``discrete`` (or Euler) integrator, so a scene with a towel
takes ``SceneSpec(integrator="discrete")`` (:data:`TOWEL_INTEGRATOR`).

The flex collides like every object (``contype 1 conaffinity 3``: with the table, the other
objects and the robot's links and pads) and with itself (``selfcollide auto``: a folded
towel's top layer lies on its bottom one). Nothing attaches it to anything: a gripper holds
it by the pads' friction alone. A trial may start it with a :class:`Ridge` across it, which
collapses into a wrinkle as the scene settles.

The vertices are numbered as MuJoCo's grid numbers them: index ``i * ny + j`` for column
``i`` along x and row ``j`` along y (:func:`corner_vertices`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import WORLD_CONTACT, _quat_attr, _vec

TOWEL_INTEGRATOR = "discrete"
"""The integrator of a scene with a towel (MuJoCo 4 integrates flex elasticity only so)."""

TOWEL_RGBA = (0.85, 0.3, 0.35, 1.0)
TOWEL_FRICTION = 1.0
TOWEL_SOLREF = (0.004, 1.0)
"""The towel's contacts: the stiffest the 2 ms timestep integrates stably (twice the step).
The towel's contact parameters win over the other geom's (``priority 1``): with the mixed
(softer) ones the pads pressed the cloth's vertices, 1 g each, through each other and the
corner was held inside the closed pads, not between them."""
TOWEL_SOLIMP = (0.95, 0.99, 0.001)
"""As the pads': with MuJoCo's default (0.9 0.95) the squeezed cloth sank into the pads and
stuck to them when they opened."""


@dataclass(frozen=True)
class TowelShape:
    """A rectangular towel.

    Attributes:
        size_m: its sides (x, y) in its own frame, flat (m).
        count: vertices along x and y.
        mass_kg: its mass.
        young_pa: Young's modulus of MuJoCo's 2-D elasticity (stretch and bend).
        thickness_m: the shell thickness of the elasticity (bending stiffness grows with its cube).
        radius_m: the collision radius of the flex (half the cloth's collision thickness).
        damping: the elasticity's damping (s).
    """

    size_m: tuple[float, float]
    count: tuple[int, int] = (9, 11)
    mass_kg: float = 0.08
    young_pa: float = 3.0e4
    thickness_m: float = 0.003
    radius_m: float = 0.003
    damping: float = 0.002

    @property
    def spacing_m(self) -> tuple[float, float]:
        """The grid's spacing along x and y."""
        return (self.size_m[0] / (self.count[0] - 1), self.size_m[1] / (self.count[1] - 1))

    @property
    def area_m2(self) -> float:
        """Its area, flat."""
        return self.size_m[0] * self.size_m[1]


TOWELS: Variants[TowelShape] = Variants(
    TowelShape((0.24, 0.32)),
    large=Novel(TowelShape((0.28, 0.38), count=(9, 11), mass_kg=0.11), "size_m", "+17 % sides (28 x 38 cm)"),
    small=Novel(TowelShape((0.20, 0.28), count=(8, 10), mass_kg=0.06), "size_m", "-15 % sides (20 x 28 cm)"),
    stiff=Novel(TowelShape((0.24, 0.32), young_pa=1.5e5), "young_pa", "5x Young's modulus (a stiffer cloth)"),
)
"""Towels: a 24 x 32 cm one in the demo; novel ones larger, smaller, stiffer."""


@dataclass(frozen=True)
class Ridge:
    """A bump across a towel's x side at its start (a Gaussian profile along x, straight along y).

    Attributes:
        x_fraction: where its crest lies, as a fraction of the towel's x side from its middle.
        height_m: the crest's height above the flat towel.
        width_m: the profile's standard deviation along x.
    """

    x_fraction: float
    height_m: float
    width_m: float

    def lift_m(self, x_m: float, size_x_m: float) -> float:
        """How far the vertex at ``x_m`` (towel frame) starts above the flat towel."""
        return float(self.height_m * np.exp(-0.5 * ((x_m - self.x_fraction * size_x_m) / self.width_m) ** 2))


def towel(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: TowelShape, ridge: Ridge | None = None
) -> TowelElement:
    """A towel on the table, its middle at ``xy_m``, its x side turned by ``yaw_rad``; flat, or
    raised by ``ridge`` (it falls as the scene settles)."""
    return TowelElement(name, xy_m, yaw_rad, shape, ridge)


@dataclass(frozen=True)
class TowelElement:
    """The scene element of a towel (its static frame body and its flexcomp)."""

    name: str
    xy_m: tuple[float, float]
    yaw_rad: float
    shape: TowelShape
    ridge: Ridge | None = None

    def xml(self) -> str:
        """The ``<body>`` with the ``<flexcomp>``."""
        s = self.shape
        c, si = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        R = np.array([[c, -si, 0.0], [si, c, 0.0], [0.0, 0.0, 1.0]])
        flat = grid_points_m(s)
        if self.ridge is not None:
            flat = [(x, y, z + self.ridge.lift_m(x, s.size_m[0])) for x, y, z in flat]
        points = " ".join(_vec(p) for p in flat)
        elements = " ".join(_vec(e) for e in grid_triangles(s))
        return (
            f'<body name="{self.name}" pos="{_vec((*self.xy_m, s.radius_m + 0.0005))}" '
            f'quat="{_quat_attr(R)}">\n'
            f'<flexcomp name="{self.name}" type="direct" dim="2" dof="full" point="{points}" '
            f'element="{elements}" radius="{s.radius_m:.6g}" mass="{s.mass_kg:.6g}" '
            f'rgba="{_vec(TOWEL_RGBA)}">\n'
            f'<contact condim="4" priority="1" solref="{_vec(TOWEL_SOLREF)}" '
            f'solimp="{_vec(TOWEL_SOLIMP)}" selfcollide="auto" '
            f'friction="{TOWEL_FRICTION:.3g} 0.01 0.001" {WORLD_CONTACT}/>\n'
            f'<elasticity young="{s.young_pa:.6g}" poisson="0.2" thickness="{s.thickness_m:.6g}" '
            f'damping="{s.damping:.6g}" elastic2d="both"/>\n'
            "</flexcomp>\n</body>"
        )


def grid_points_m(shape: TowelShape) -> list[tuple[float, float, float]]:
    """The flat towel's vertices (x, y, 0) in its frame, vertex ``i * ny + j`` at column ``i``, row ``j``."""
    (nx, ny), (sx, sy) = shape.count, shape.spacing_m
    x0, y0 = -shape.size_m[0] / 2, -shape.size_m[1] / 2
    return [(x0 + i * sx, y0 + j * sy, 0.0) for i in range(nx) for j in range(ny)]


def grid_triangles(shape: TowelShape) -> list[tuple[int, int, int]]:
    """The towel's triangles: each grid cell cut along the diagonal that leaves, in each quadrant
    of the towel, a triangle at the quadrant's corner (so that all four corners are alike: a
    corner's pinch squeezes the one triangle that holds it; MuJoCo's own grid cuts every cell
    the same way, leaving two corners with a triangle and two split by a diagonal)."""
    nx, ny = shape.count
    triangles = []
    for i in range(nx - 1):
        for j in range(ny - 1):
            a, b, c, d = i * ny + j, i * ny + j + 1, (i + 1) * ny + j, (i + 1) * ny + j + 1
            same_side = (2 * i + 1 < nx - 1) == (2 * j + 1 < ny - 1)  # the cell's quadrant: -x-y or +x+y
            if same_side:  # cut b-c: the corner a (or d) keeps a triangle of its own
                triangles += [(a, c, b), (b, c, d)]
            else:  # cut a-d
                triangles += [(a, c, d), (a, d, b)]
    return triangles


def corner_vertices(shape: TowelShape) -> dict[str, int]:
    """The vertex index of each corner, by the corner's signs in the towel's frame
    (``"-x-y"``, ``"-x+y"``, ``"+x-y"``, ``"+x+y"``)."""
    nx, ny = shape.count
    return {
        "-x-y": 0,
        "-x+y": ny - 1,
        "+x-y": (nx - 1) * ny,
        "+x+y": nx * ny - 1,
    }


def flat_corners_m(xy_m: tuple[float, float], yaw_rad: float, shape: TowelShape) -> dict[str, Array]:
    """Where a towel's corners (3,) lie when it lies flat at ``xy_m`` turned by ``yaw_rad``."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    hx, hy = shape.size_m[0] / 2, shape.size_m[1] / 2
    out = {}
    for key, (sx, sy) in {"-x-y": (-1, -1), "-x+y": (-1, 1), "+x-y": (1, -1), "+x+y": (1, 1)}.items():
        lx, ly = sx * hx, sy * hy
        out[key] = np.array([xy_m[0] + c * lx - s * ly, xy_m[1] + s * lx + c * ly, shape.radius_m])
    return out
