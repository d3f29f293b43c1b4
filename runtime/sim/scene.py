"""The scene around the robot as data: free bodies made of primitive geoms, equalities.

Scene elements render themselves as MJCF text; :mod:`vlbc.runtime.sim.mjcf` puts them
into the world beside the robot.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Protocol

from vlbc.compiler.geometry import Array, matrix_to_quat, rot_z

WORLD_CONTACT = 'contype="1" conaffinity="3"'
"""Collision class of everything but the robot's links (they never touch each other)."""


def _vec(values: Iterable[float]) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _quat_attr(R: Array) -> str:
    return _vec(matrix_to_quat(R))


@dataclass(frozen=True)
class GeomSpec:
    """One primitive geom of an object, in the object's body frame."""

    type: str  # box | cylinder | sphere | capsule
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0
    mass_kg: float = 0.01
    rgba: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    friction: float = 1.0
    condim: int = 4
    priority: int = 0
    solref_s: float = 0.005

    def xml(self, name: str) -> str:
        """The ``<geom>`` element."""
        return (
            f'<geom name="{name}" type="{self.type}" size="{_vec(self.size)}" pos="{_vec(self.pos)}" '
            f'quat="{_quat_attr(rot_z(self.yaw_rad))}" mass="{self.mass_kg:.6g}" rgba="{_vec(self.rgba)}" '
            f'friction="{self.friction:.3g} 0.01 0.001" condim="{self.condim}" priority="{self.priority}" solref="{self.solref_s:.4g} 1" '
            f"{WORLD_CONTACT}/>"
        )


@dataclass(frozen=True)
class BodySpec:
    """A free rigid body placed in the scene (an object, a particle)."""

    name: str
    geoms: tuple[GeomSpec, ...]
    pos: tuple[float, float, float]
    yaw_rad: float = 0.0
    damping: float = 0.0

    def xml(self) -> str:
        """The ``<body>`` element with a free joint."""
        geoms = "\n".join(g.xml(f"{self.name}/g{i}") for i, g in enumerate(self.geoms))
        return (
            f'<body name="{self.name}" pos="{_vec(self.pos)}" quat="{_quat_attr(rot_z(self.yaw_rad))}">\n'
            f'<joint type="free" name="{self.name}/free" damping="{self.damping:.4g}"/>\n{geoms}\n</body>'
        )


class SceneElement(Protocol):
    """Anything that renders itself as a ``<body>`` of the world (free object, articulated object)."""

    name: str

    def xml(self) -> str:
        """The element's MJCF text."""
        ...


@dataclass(frozen=True)
class SceneSpec:
    """What stands on the table besides the robot.

    Attributes:
        bodies: world bodies (objects, particles), each with a free joint named ``<name>/free``.
        equalities: extra ``<equality>`` children, e.g. a ``<joint>`` coupling of a thread
            (never ``weld``/``connect``: nothing may attach a held object to a gripper).
        timestep_s: physics timestep.
    """

    bodies: tuple[SceneElement, ...] = field(default_factory=tuple)
    equalities: tuple[str, ...] = ()
    timestep_s: float = 0.002
