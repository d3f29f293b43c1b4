"""Reusing skills across specs: ``include:`` and ``use:`` (long-horizon tasks).

A spec may include other specs under an alias and reuse their object and skill
declarations by reference instead of copying them::

    include:
      pouring: pouring.yaml          # relative to this spec
    objects:
      - use: pouring.bottle
    skills:
      - use: pouring.grasp_bottle
      - {use: pouring.pour, segment: {start_s: 20.0, end_s: 23.5}}   # fields override

A reused skill keeps its name, arm, type and object; its demo segment is found in
*this* spec's demo (``segment: auto`` unless overridden), since a long-horizon
task has one demo of its own. An included spec may be YAML or the ``.vlb`` DSL
(``include pouring "pouring.yaml"`` and ``object pouring.bottle`` in the DSL).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Any

from .errors import SourceLocation, SpecError
from .spec_document import LoadedSpec
from .spec_limits import MAX_INCLUDE_DEPTH, include_depth_error

Locate = Callable[[tuple[str | int, ...]], SourceLocation]
_LOADING: ContextVar[tuple[Path, ...]] = ContextVar("vlbc_spec_loading", default=())


@contextmanager
def loading(path: Path) -> Iterator[None]:
    """Mark ``path`` as being loaded (detects include cycles)."""
    token = _LOADING.set((*_LOADING.get(), path.resolve()))
    try:
        yield
    finally:
        _LOADING.reset(token)


def expand(
    root: dict[str, Any], spec_path: Path, locate: Locate, load: Callable[[Path], LoadedSpec]
) -> dict[str, Any]:
    """``root`` with every ``use:`` entry replaced by the declaration it names.

    Raises:
        SpecError: at the offending value, for a bad include or an unknown reference.
    """
    includes = root.get("include")
    if includes is None:
        return root
    if not isinstance(includes, Mapping):
        raise SpecError(locate(("include",)), "include must be a mapping", "alias: path/to/spec.yaml")
    loaded = {alias: _load(alias, target, spec_path, locate, load) for alias, target in includes.items()}
    out = dict(root)
    for section in ("objects", "skills"):
        entries = root.get(section)
        if isinstance(entries, list):
            out[section] = [_resolve(section, i, e, loaded, locate) for i, e in enumerate(entries)]
    return out


def _load(
    alias: str, target: object, spec_path: Path, locate: Locate, load: Callable[[Path], LoadedSpec]
) -> LoadedSpec:
    where = locate(("include", alias))
    if not isinstance(target, str):
        raise SpecError(where, f"include '{alias}' must name a spec file", "a path relative to this spec")
    path = (spec_path.parent / target).resolve()
    chain = _LOADING.get()
    if path in chain:
        raise SpecError(where, f"include cycle: {target} includes this spec again")
    if len(chain) >= MAX_INCLUDE_DEPTH:
        raise include_depth_error(where, alias, [p.name for p in chain])
    return load(path)


def _resolve(
    section: str, index: int, entry: object, loaded: Mapping[str, LoadedSpec], locate: Locate
) -> object:
    if not isinstance(entry, Mapping) or "use" not in entry:
        return entry
    ref = entry["use"]
    where = locate((section, index, "use"))
    alias, _, name = str(ref).partition(".")
    if alias not in loaded:
        raise SpecError(where, f"unknown include '{alias}' in '{ref}'", "alias.name", sorted(loaded))
    source = loaded[alias].spec
    declared = source.objects if section == "objects" else source.skills
    names = [d.name for d in declared]
    if name not in names:
        what = "object" if section == "objects" else "skill"
        raise SpecError(
            where,
            f"{loaded[alias].path.name} declares no {what} '{name}'",
            f"{alias}.<{what}>",
            [f"{alias}.{n}" for n in names],
        )
    base = declared[names.index(name)].model_dump(mode="json")
    base.pop("segment", None)  # the segment belongs to the demo of the spec that declares it
    overrides = {k: v for k, v in entry.items() if k != "use"}
    return {**base, **overrides}
