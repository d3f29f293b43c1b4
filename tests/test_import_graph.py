"""The modules of each package import each other without a cycle, and the compiler imports no later stage.

Every ``import``/``from ... import`` in a module counts, at module level or inside a
function (a lazy import hides a cycle, it does not remove it).
"""

from __future__ import annotations

import ast
import graphlib
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGES = {
    "vlbc.compiler": REPO / "compiler",
    "vlbc.runtime": REPO / "runtime",
    "vlbc.robots": REPO / "robots",
}


def _modules(package: str, folder: Path) -> dict[str, Path]:
    """Dotted module name -> source file, for every module of ``package``."""
    modules = {}
    for path in sorted(folder.rglob("*.py")):
        parts = path.relative_to(folder).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join((package, *parts))] = path
    return modules


def _imported(module: str, path: Path) -> Iterator[str]:
    """Every dotted name ``module`` imports (a ``from`` import yields the module and module.name)."""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(
                    package[: len(package) - node.level + 1] + ([node.module] if node.module else [])
                )
            else:
                base = node.module or ""
            yield base
            yield from (f"{base}.{alias.name}" for alias in node.names)


def import_graph(package: str, folder: Path) -> dict[str, set[str]]:
    """Module -> the modules of the same package it imports."""
    modules = _modules(package, folder)
    return {m: {t for t in _imported(m, p) if t in modules and t != m} for m, p in modules.items()}


def find_cycle(graph: Mapping[str, set[str]]) -> list[str] | None:
    """One import cycle (the first module repeated at the end), or None."""
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as exc:
        return list(exc.args[1])
    return None


def test_find_cycle_reports_a_cycle() -> None:
    cycle = find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()})
    assert cycle is not None and cycle[0] == cycle[-1] and sorted(cycle[:-1]) == ["a", "b", "c"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_lazy_and_relative_imports_count() -> None:
    graph = import_graph("vlbc.compiler", PACKAGES["vlbc.compiler"])
    assert "vlbc.compiler.spec_document" in graph["vlbc.compiler.spec_loader"]
    assert "vlbc.compiler.errors" in graph["vlbc.compiler.spec_document"]


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_package_import_graph_has_no_cycle(package: str) -> None:
    cycle = find_cycle(import_graph(package, PACKAGES[package]))
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_the_compiler_imports_no_later_stage() -> None:
    """The compiler stands alone: neither the runtime, the robot descriptions nor MuJoCo."""
    forbidden = ("vlbc.runtime", "vlbc.robots", "mujoco")
    found = sorted(
        f"{module} imports {name}"
        for module, path in _modules("vlbc.compiler", PACKAGES["vlbc.compiler"]).items()
        for name in _imported(module, path)
        if name.startswith(forbidden)
    )
    assert found == []
