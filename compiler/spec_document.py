"""The located documents a spec is read into, shared by both syntaxes and the loader.

:class:`SpecDocument` is what the YAML reader (:mod:`vlbc.compiler.spec_loader`) and
the DSL parser (:mod:`vlbc.compiler.dsl`) produce; :class:`LoadedSpec` is what
validation returns. Neither knows how it was parsed, so the parsers, the include
expansion (:mod:`vlbc.compiler.spec_include`) and the loader depend on this module
and not on each other.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .errors import SourceLocation
from .spec import TaskSpec

Loc = tuple[str | int, ...]
"""A path into the spec document: mapping keys and list indices."""


@dataclass(frozen=True)
class SpecDocument:
    """A spec file's plain data and where each part was written, before validation.

    Both syntaxes (YAML and the DSL) parse into this, so validation and its error
    messages are shared.

    Attributes:
        path: the spec file (``<string>`` for text not read from a file).
        root: the document as plain data (dicts, lists, strings, numbers, booleans, None).
        starts: start of every value, keyed by its path in the document; ``()`` is the root.
        keys: start of every mapping key (DSL: the keyword or token naming the field),
            keyed by the path of its value.
        ends: end (line, column) of every mapping, keyed by its path; a missing field
            sorts there.
    """

    path: str
    root: object
    starts: Mapping[Loc, SourceLocation]
    keys: Mapping[Loc, SourceLocation]
    ends: Mapping[Loc, tuple[int, int]]

    def locate(self, loc: Loc) -> SourceLocation:
        """Where ``loc`` was written, or its nearest written ancestor."""
        return nearest_location(self.starts, loc, self.path)


@dataclass(frozen=True)
class LoadedSpec:
    """A validated task spec and where each of its parts was written.

    Attributes:
        spec: the validated spec.
        path: the spec file (``<string>`` for text not read from a file).
        locations: start of every value, keyed by its path in the document
            (e.g. ``("skills", 2, "object")``); ``()`` is the whole document.
        key_locations: start of every mapping key, keyed by the path of its value.
    """

    spec: TaskSpec
    path: Path
    locations: Mapping[Loc, SourceLocation]
    key_locations: Mapping[Loc, SourceLocation] = field(default_factory=dict)

    @property
    def demo_path(self) -> Path:
        """The demo file, resolved relative to the spec file's directory."""
        return self.path.parent / self.spec.demo

    def locate(self, loc: Sequence[str | int]) -> SourceLocation:
        """Where ``loc`` was written, or its nearest written ancestor.

        Args:
            loc: a path into the document, such as ``("skills", 0, "segment", "end_s")``.

        Returns:
            The location of that value, falling back to the closest enclosing value
            (a defaulted field is located at the mapping that omits it).
        """
        return nearest_location(self.locations, tuple(loc), str(self.path))


def nearest_location(locations: Mapping[Loc, SourceLocation], loc: Loc, path: str) -> SourceLocation:
    """The location of ``loc`` or of its closest located ancestor (else the file's start)."""
    for n in range(len(loc), -1, -1):
        found = locations.get(loc[:n])
        if found is not None:
            return found
    return SourceLocation(path, 1, 1)
