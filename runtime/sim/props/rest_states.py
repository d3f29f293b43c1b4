"""Round props in a rest state other than upright: lying on their side, standing upside down.

A prop family's upright builder (``(name, xy_m, yaw_rad, shape) -> BodySpec``, the body's
origin at the middle of its base, its z axis from the base to the top) is posed in a rest
state by :func:`posed_builder`: the same geoms, in a body whose frame is the object's *centre
frame* (origin at the middle of its axis, half its height above the base; z from the base to
the top), turned and placed so that the object rests on the table. The centre frame keeps the
body's origin above the middle of its footprint in every rest state (what the interference
injector measures a footprint about). The shape needs ``radius_m`` and ``height_m``
(:class:`RoundShape`).

- ``lying``: the axis horizontal along ``yaw_rad`` (the top towards it), the body's +x up
  (a mug's handle points up), the middle of the axis above ``xy_m``;
- ``upside_down``: the axis pointing down, standing on its top (a mug's rim, a bottle's
  mouth), the body's +x along ``yaw_rad``.

:func:`capped_bottle` is a closed bottle whose cap is part of its body (one rigid body: the
cap never comes off), from :mod:`vlbc.runtime.sim.props.threaded`'s body and cap geoms.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Literal, Protocol, TypeVar

import numpy as np

from vlbc.compiler.geometry import Array, make_transform, rot_x, rot_y, rot_z
from vlbc.runtime.sim.props import threaded
from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, quat_of

RestState = Literal["lying", "upside_down"]
REST_STATES: tuple[RestState, ...] = ("lying", "upside_down")


class RoundShape(Protocol):
    """A round prop's size: radius and total height (m)."""

    @property
    def radius_m(self) -> float: ...

    @property
    def height_m(self) -> float: ...


S = TypeVar("S", bound=RoundShape)
UprightBuilder = Callable[[str, tuple[float, float], float, S], BodySpec]


def rest_rotation(state: RestState, yaw_rad: float) -> Array:
    """Orientation (3, 3) of an object's frame (z from base to top) in a rest state.

    Args:
        state: ``lying`` (z horizontal along ``yaw_rad``, x up) or ``upside_down`` (z down,
            x along ``yaw_rad``).
        yaw_rad: the turn about the vertical.
    """
    if state == "lying":
        return rot_z(yaw_rad) @ rot_y(np.pi / 2) @ rot_z(np.pi)
    if state == "upside_down":
        return rot_z(yaw_rad) @ rot_x(np.pi)
    raise ValueError(f"unknown rest state {state!r}; valid: {', '.join(REST_STATES)}")


def rest_pose(state: RestState, xy_m: tuple[float, float], yaw_rad: float, shape: RoundShape) -> Array:
    """World pose (4, 4) of the centre frame of a round object resting in ``state`` above ``xy_m``.

    Lying, the axis rests ``radius_m`` above the table; upside down, its top stands on the
    table (the centre half its height up).
    """
    R = rest_rotation(state, yaw_rad)
    up_m = shape.radius_m if state == "lying" else 0.5 * shape.height_m
    return make_transform(np.array([xy_m[0], xy_m[1], up_m + SETTLE_GAP_M]), R)


def base_point_m(T_world_centre: Array, height_m: float) -> Array:
    """The middle of the base (3,) of an object whose centre frame is at ``T_world_centre`` (4, 4)."""
    point: Array = T_world_centre[:3, 3] - 0.5 * height_m * T_world_centre[:3, 2]
    return point


def posed_builder(upright: UprightBuilder[S], state: RestState) -> UprightBuilder[S]:
    """A builder of the same prop in the rest state ``state`` (see :func:`rest_pose`)."""

    def build(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: S) -> BodySpec:
        body = upright(name, xy_m, 0.0, shape)
        if body.children:
            raise ValueError(f"{name}: only a one-body prop can be posed; it has {len(body.children)} parts")
        geoms = tuple(_raised(g, -0.5 * shape.height_m) for g in body.geoms)  # into the centre frame
        T = rest_pose(state, xy_m, yaw_rad, shape)
        pos = (float(T[0, 3]), float(T[1, 3]), float(T[2, 3]))
        return replace(body, geoms=geoms, pos=pos, yaw_rad=0.0, quat=quat_of(T[:3, :3]))

    build.__name__ = f"{state}_{getattr(upright, '__name__', 'prop')}"
    build.__doc__ = f"{upright.__doc__ or 'The prop'} Posed {state.replace('_', ' ')}."
    return build


def _raised(geom: GeomSpec, dz_m: float) -> GeomSpec:
    x, y, z = geom.pos
    return replace(geom, pos=(x, y, z + dz_m))


def capped_bottle(
    name: str, xy_m: tuple[float, float], yaw_rad: float, shape: threaded.ThreadedBottleShape
) -> BodySpec:
    """A closed bottle standing upright, its cap one rigid part of its body (no thread).

    The geoms are :func:`~vlbc.runtime.sim.props.threaded.closed_body_geoms` and the cap's
    :func:`~vlbc.runtime.sim.props.threaded.cap_geoms` screwed home (raised to the cap's seat).
    """
    cap = tuple(_raised(g, shape.cap_bottom_m) for g in threaded.cap_geoms(shape))
    body = (*threaded.closed_body_geoms(shape), *cap)
    return BodySpec(name, body, (xy_m[0], xy_m[1], SETTLE_GAP_M), yaw_rad)
