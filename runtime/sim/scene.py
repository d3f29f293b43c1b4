"""The scene around the robot as data: rigid bodies made of primitive geoms, their joints, equalities.

Scene elements render themselves as MJCF text; :mod:`vlbc.runtime.sim.mjcf` puts them
into the world beside the robot. Every element is a frozen dataclass:

- :class:`GeomSpec`: a primitive geom in its body's frame, turned by a yaw or by any
  rotation (``quat``, from :func:`quat_of`);
- :class:`JointSpec`: a joint of a body (free, hinge, slide);
- :class:`BodySpec`: a body at a full 3-D pose (``pos`` and a yaw or a ``quat``) with its
  geoms, its joints (a free joint ``<name>/free`` unless given) and nested child bodies.

A tilted or lying object is a :class:`BodySpec` (or a :class:`GeomSpec`) with ``quat``;
an articulated one (a pump's sprung head, a bottle's threaded cap) nests a child
:class:`BodySpec` with its own joints. Numbers render with six significant digits
(``%.6g``), as the scenes of the published results were built.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Protocol

from vlbc.compiler.geometry import Array, matrix_to_quat, rot_z

WORLD_CONTACT = 'contype="1" conaffinity="3"'
"""Collision class of everything but the robot's links (they never touch each other)."""

Quat = tuple[float, float, float, float]
"""A unit quaternion ``(w, x, y, z)``."""


def _vec(values: Iterable[float]) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _quat_attr(R: Array) -> str:
    return _vec(matrix_to_quat(R))


def quat_of(R: Array) -> Quat:
    """The quaternion ``(w, x, y, z)`` of a rotation matrix (3, 3), for a ``quat`` field."""
    w, x, y, z = (float(v) for v in matrix_to_quat(R))
    return (w, x, y, z)


def _orientation_attr(yaw_rad: float, quat: Quat | None) -> str:
    return _vec(quat) if quat is not None else _quat_attr(rot_z(yaw_rad))


@dataclass(frozen=True)
class GeomSpec:
    """One primitive geom of an object, in the object's body frame.

    Attributes:
        type: ``box``, ``cylinder``, ``sphere`` or ``capsule``.
        size: MuJoCo's size parameters (half sizes, radius, half length).
        pos: centre in the body frame (m).
        yaw_rad: turn about the body's z (ignored when ``quat`` is given).
        quat: full orientation in the body frame (see :func:`quat_of`).
        mass_kg / rgba / friction / condim / priority / solref_s: physics and look.
    """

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
    quat: Quat | None = None

    def xml(self, name: str) -> str:
        """The ``<geom>`` element."""
        return (
            f'<geom name="{name}" type="{self.type}" size="{_vec(self.size)}" pos="{_vec(self.pos)}" '
            f'quat="{_orientation_attr(self.yaw_rad, self.quat)}" mass="{self.mass_kg:.6g}" rgba="{_vec(self.rgba)}" '
            f'friction="{self.friction:.3g} 0.01 0.001" condim="{self.condim}" priority="{self.priority}" solref="{self.solref_s:.4g} 1" '
            f"{WORLD_CONTACT}/>"
        )


@dataclass(frozen=True)
class JointSpec:
    """A joint of a body; attributes left ``None`` keep MuJoCo's defaults.

    Attributes:
        name: the joint's MJCF name (scene-unique, e.g. ``pump/head``).
        type: ``free``, ``hinge`` or ``slide``.
        axis: hinge/slide axis in the body frame.
        range: joint limits (rad or m); ``limited`` is MuJoCo's switch for them.
        stiffness_n_m / springref: spring stiffness and its reference position.
        damping / frictionloss / armature: joint dynamics.
    """

    name: str
    type: str = "free"
    axis: tuple[float, float, float] | None = None
    range: tuple[float, float] | None = None
    limited: bool | None = None
    stiffness_n_m: float | None = None
    springref: float | None = None
    damping: float | None = None
    frictionloss: float | None = None
    armature: float | None = None

    def xml(self) -> str:
        """The ``<joint>`` element."""
        attrs = [f'name="{self.name}"', f'type="{self.type}"']
        if self.axis is not None:
            attrs.append(f'axis="{_vec(self.axis)}"')
        if self.limited is not None:
            attrs.append(f'limited="{str(self.limited).lower()}"')
        if self.range is not None:
            attrs.append(f'range="{_vec(self.range)}"')
        for key, value in (
            ("stiffness", self.stiffness_n_m),
            ("springref", self.springref),
            ("damping", self.damping),
            ("frictionloss", self.frictionloss),
            ("armature", self.armature),
        ):
            if value is not None:
                attrs.append(f'{key}="{value:.6g}"')
        return f"<joint {' '.join(attrs)}/>"


@dataclass(frozen=True)
class BodySpec:
    """A rigid body of the scene (an object, a particle, an object's moving part).

    Attributes:
        name: the body's name; its geoms are ``<geom_prefix><i>`` (default ``<name>/g<i>``).
        geoms: its geoms, in its frame.
        pos: its origin in the parent's frame (the world for a top-level body).
        yaw_rad: turn about the parent's z (ignored when ``quat`` is given).
        damping: the default free joint's damping.
        quat: full orientation in the parent's frame (see :func:`quat_of`).
        joints: its joints; ``None`` is one free joint ``<name>/free`` with ``damping``.
        children: nested bodies (in this body's frame).
        geom_prefix: the geoms' name prefix, if not ``<name>/g``.
    """

    name: str
    geoms: tuple[GeomSpec, ...]
    pos: tuple[float, float, float]
    yaw_rad: float = 0.0
    damping: float = 0.0
    quat: Quat | None = None
    joints: tuple[JointSpec, ...] | None = None
    children: tuple[BodySpec, ...] = ()
    geom_prefix: str | None = None

    def xml(self) -> str:
        """The ``<body>`` element with its joints, geoms and children."""
        prefix = self.geom_prefix if self.geom_prefix is not None else f"{self.name}/g"
        if self.joints is None:
            joints = [f'<joint type="free" name="{self.name}/free" damping="{self.damping:.4g}"/>']
        else:
            joints = [j.xml() for j in self.joints]
        lines = [
            f'<body name="{self.name}" pos="{_vec(self.pos)}" quat="{_orientation_attr(self.yaw_rad, self.quat)}">',
            *joints,
            *(g.xml(f"{prefix}{i}") for i, g in enumerate(self.geoms)),
            *(c.xml() for c in self.children),
            "</body>",
        ]
        return "\n".join(lines)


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
            (a ``weld``/``connect`` only between two parts of one prop, e.g. a thread's nut and its
            cap, never involving a gripper or robot body: nothing may attach a held object to a gripper).
        timestep_s: physics timestep.
        integrator: MuJoCo's integrator (``implicitfast``; a scene with an elastic flex, whose
            elasticity MuJoCo 4 no longer integrates implicitly there, takes ``discrete``).
    """

    bodies: tuple[SceneElement, ...] = field(default_factory=tuple)
    equalities: tuple[str, ...] = ()
    timestep_s: float = 0.002
    integrator: str = "implicitfast"
