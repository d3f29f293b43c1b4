"""Instance catalogues: a prop family's demo instance and its novel (OOD) instances, as data.

A :class:`Variants` maps variant names to shapes (``catalogue["tall"]`` is a shape), so
placements name an instance by its key. Each novel instance records the functional
dimension in which it differs from the demo's (a shape attribute or property, e.g.
``height_m`` or ``sides``) and one line of what differs.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Generic, TypeVar

S = TypeVar("S")

DEMO = "demo"
"""The variant name of the demo's instance (also the one of ID trials)."""


@dataclass(frozen=True)
class Novel(Generic[S]):
    """A novel (OOD) instance.

    Attributes:
        shape: the instance's parameters.
        dimension: the shape attribute (or property) in which it differs from the demo's.
        differs: one line saying what differs, e.g. ``"+27 % height"``.
    """

    shape: S
    dimension: str
    differs: str


class Variants(Mapping[str, S]):
    """A prop family's instances by name: ``demo`` and the novel ones in declaration order.

    Args:
        demo: the demo's instance.
        **novel: the novel instances by name.
    """

    def __init__(self, demo: S, **novel: Novel[S]) -> None:
        self._shapes: dict[str, S] = {DEMO: demo, **{k: v.shape for k, v in novel.items()}}
        self.novel: Mapping[str, Novel[S]] = dict(novel)
        """The novel instances by name, with what differs."""

    def __getitem__(self, name: str) -> S:
        return self._shapes[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._shapes)

    def __len__(self) -> int:
        return len(self._shapes)

    @property
    def demo(self) -> S:
        """The demo's instance."""
        return self._shapes[DEMO]

    def __repr__(self) -> str:
        return f"Variants({self._shapes!r})"
