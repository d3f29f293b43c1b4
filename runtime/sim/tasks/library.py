"""The object library as data: demo instances and novel (OOD) instances per class.

Novel instances differ from the demo's by at least 25 % in a main dimension or in
shape (round vs square bottle, mug with and without a handle).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ContainerShape:
    """An open container: outer radius (or half-width when square), height, wall sides, handle."""

    radius_m: float
    height_m: float
    sides: int = 16
    handle: bool = False


BOTTLES: dict[str, ContainerShape] = {
    "demo": ContainerShape(0.033, 0.15),
    "tall": ContainerShape(0.033, 0.19),  # +27 % height
    "short": ContainerShape(0.033, 0.11),  # -27 % height
    "square": ContainerShape(0.030, 0.15, sides=4),  # square section
}

MUGS: dict[str, ContainerShape] = {
    "demo": ContainerShape(0.042, 0.095, handle=True),
    "no_handle": ContainerShape(0.042, 0.095, handle=False),  # shape: no handle
    "tall": ContainerShape(0.042, 0.12, handle=True),  # +26 % height
    "short": ContainerShape(0.042, 0.07, handle=True),  # -26 % height
}
