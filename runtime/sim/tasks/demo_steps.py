"""The scripted teacher's step library: the steps of a demo, grasp frames and step sequences.

A teacher's script is a list of steps (:class:`MoveTo`, :class:`Hold`, :class:`Grip`)
that the demo recorder plays on the simulated robot. The grasp frames give tool
orientations (3, 3) of the usual grasps (tool z = approach, tool y = finger closing
direction); the sequences build the usual runs of steps (approach and grasp, move and
hold, release and retreat) so a script reads as its skills.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array, make_transform


@dataclass(frozen=True)
class MoveTo:
    """Move the named arms' TCPs to world poses (4, 4) along min-jerk Cartesian paths."""

    goals: Mapping[str, Array]
    duration_s: float


@dataclass(frozen=True)
class Hold:
    """Stand still."""

    duration_s: float


@dataclass(frozen=True)
class Grip:
    """Close (True) or open (False) the named grippers, then wait for the fingers."""

    closed: Mapping[str, bool]
    duration_s: float = 0.8


DemoStep = MoveTo | Hold | Grip
DemoScript = Callable[[Mapping[str, Array]], Sequence[DemoStep]]
"""Builds the teacher's steps from the objects' true poses (4, 4) by body name."""

UP = np.array([0.0, 0.0, 1.0])
"""World up (3,)."""

# --------------------------------------------------------------------------- grasp frames


def side_grasp_rotation(approach_world: Array) -> Array:
    """Tool orientation (3, 3) of a horizontal side grasp.

    z (approach) along ``approach_world`` (3,), y (finger closing) along world x.
    """
    z = approach_world / np.linalg.norm(approach_world)
    y = np.array([1.0, 0.0, 0.0])
    return np.column_stack([np.cross(y, z), y, z])


def top_down_rotation(psi_rad: float) -> Array:
    """Tool orientation (3, 3) pointing straight down (z = -z world), fingers closing along ``psi_rad``."""
    z = np.array([0.0, 0.0, -1.0])
    y = np.array([np.cos(psi_rad), np.sin(psi_rad), 0.0])
    return np.column_stack([np.cross(y, z), y, z])


def leaning_grasp_rotation(lean_xy: Array, tilt_rad: float) -> Array:
    """Tool orientation (3, 3) of a grasp across a lying object (a handle, a pen) from above.

    The approach (tool z) points down, leaning by ``tilt_rad`` from the vertical towards the
    horizontal direction ``lean_xy`` (2,) (along the object's axis), so that the wrist stays
    on the far side; the fingers close (tool y) horizontally across the object, tool y
    chosen towards world +x (both arms' home wrist branch).
    """
    d = np.array([lean_xy[0], lean_xy[1], 0.0])
    d /= np.linalg.norm(d)
    z = np.sin(tilt_rad) * d - np.cos(tilt_rad) * UP
    y = np.array([-d[1], d[0], 0.0])
    y = y if y[0] >= 0 else -y
    return np.column_stack([np.cross(y, z), y, z])


def horizontal_axis(T_world_object: Array) -> Array:
    """The object's x axis projected on the table and normalised (2,)."""
    axis: Array = T_world_object[:2, 0] / np.linalg.norm(T_world_object[:2, 0])
    return axis


def pad_depth_m(R: Array, pad_half_m: Array) -> float:
    """How far below the TCP the pads' lowest corner lies for the tool orientation ``R`` (3, 3)
    (pads centred on the TCP, half sizes ``pad_half_m`` (3,) in the tool frame)."""
    corners = np.array([[sx, sy, 1.0] for sx in (-1, 1) for sy in (-1, 1)]) * pad_half_m
    return float(-min((R @ c)[2] for c in corners))


def backed_off(pos_m: Array, R: Array, distance_m: float) -> Array:
    """The pose (4, 4) ``distance_m`` back along the tool's approach (tool -z) from ``pos_m``."""
    return make_transform(pos_m - distance_m * R[:, 2], R)


# --------------------------------------------------------------------------- sequences


def approach_and_grasp(
    pregrasp: Mapping[str, Array],
    grasp: Mapping[str, Array],
    approach_s: float = 2.2,
    grasp_s: float = 1.4,
) -> list[DemoStep]:
    """From the start: stand, move to the pre-grasps, move in to the grasps, close those grippers.

    Args:
        pregrasp: per arm, the pre-grasp TCP pose (4, 4).
        grasp: per arm, the grasp TCP pose (4, 4); these arms' grippers close.
        approach_s / grasp_s: durations of the two moves.
    """
    return [
        Hold(0.5),
        MoveTo(pregrasp, approach_s),
        Hold(0.4),
        MoveTo(grasp, grasp_s),
        Hold(0.3),
        Grip({arm: True for arm in grasp}, 0.8),
    ]


def move_and_hold(goals: Mapping[str, Array], duration_s: float, hold_s: float = 0.4) -> list[DemoStep]:
    """Move the named arms to their poses (4, 4), then stand still for ``hold_s``."""
    return [MoveTo(goals, duration_s), Hold(hold_s)]


def release_and_retreat(
    retreat: Mapping[str, Array], retreat_s: float = 1.2, hold_s: float = 1.0
) -> list[DemoStep]:
    """Open the named arms' grippers, move them to their retreat poses (4, 4), stand still."""
    return [Grip({arm: False for arm in retreat}, 0.8), MoveTo(retreat, retreat_s), Hold(hold_s)]
