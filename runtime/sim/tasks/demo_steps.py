"""The steps a scripted teacher performs when recording a demo."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array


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


def side_grasp_rotation(approach_world: Array) -> Array:
    """Tool orientation (3, 3) of a horizontal side grasp.

    z (approach) along ``approach_world`` (3,), y (finger closing) along world x.
    """
    z = approach_world / np.linalg.norm(approach_world)
    y = np.array([1.0, 0.0, 0.0])
    return np.column_stack([np.cross(y, z), y, z])
