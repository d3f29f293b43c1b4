"""The decision core stands on the Robot and Grounder protocols, not on the simulator.

The core (runtime/tree, motion, perception, robot) imports neither MuJoCo nor the
simulation backend (vlbc.runtime.sim, with its tasks) nor the world-side packages
that hold a simulation (evaluation, debug): not when it runs, and not in its source,
where a lazy or TYPE_CHECKING-only import would count as well.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

RUNTIME = Path(__file__).resolve().parents[2] / "runtime"
CORE = ("tree", "motion", "perception", "robot")
FORBIDDEN = ("mujoco", "vlbc.runtime.sim", "vlbc.runtime.evaluation", "vlbc.runtime.debug")


def core_modules() -> list[str]:
    """Dotted names of every module of the core packages."""
    names = []
    for package in CORE:
        for path in sorted((RUNTIME / package).rglob("*.py")):
            parts = path.relative_to(RUNTIME).with_suffix("").parts
            names.append(".".join(("vlbc.runtime", *(parts[:-1] if parts[-1] == "__init__" else parts))))
    return names


def forbidden(name: str) -> bool:
    """Whether a dotted module name is MuJoCo, the simulation backend or a world-side package."""
    return any(name == f or name.startswith(f + ".") for f in FORBIDDEN)


def test_the_core_is_all_the_core_packages() -> None:
    modules = core_modules()
    assert "vlbc.runtime.tree.leaves" in modules and "vlbc.runtime.robot.protocol" in modules
    assert not [m for m in modules if forbidden(m)]


def test_importing_the_core_loads_no_simulator() -> None:
    script = (
        "import importlib, json, sys\n"
        f"for name in {core_modules()!r}:\n"
        "    importlib.import_module(name)\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    loaded = json.loads(done.stdout)
    assert "vlbc.runtime.tree.leaves" in loaded
    assert [m for m in loaded if forbidden(m)] == []


@pytest.mark.parametrize("module", core_modules())
def test_core_source_imports_no_simulator(module: str) -> None:
    parts = module.split(".")[2:]
    path = RUNTIME.joinpath(*parts).with_suffix(".py")
    if not path.exists():
        path = RUNTIME.joinpath(*parts, "__init__.py")
    imported = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            imported += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            imported += [node.module, *(f"{node.module}.{alias.name}" for alias in node.names)]
        elif isinstance(node, ast.ImportFrom) and node.level:
            pytest.fail(f"{path}: relative import (the check reads absolute module names)")
    assert [name for name in imported if forbidden(name)] == []


def test_the_checks_see_a_simulator_import() -> None:
    assert forbidden("mujoco") and forbidden("vlbc.runtime.sim.tasks.pouring")
    assert not forbidden("vlbc.runtime.simulated") and not forbidden("vlbc.runtime.robot.io")
