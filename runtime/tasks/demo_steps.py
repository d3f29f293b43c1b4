"""The steps a scripted teacher performs when recording a demo."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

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
