"""The software and machine an evaluation ran on, recorded in every eval JSON.

A published number is reproducible only with the versions it was measured under:
``constraints.txt`` pins them for a fresh install, and :func:`environment` records
what was actually imported, the source commit and the machine.
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import subprocess
from functools import cache
from pathlib import Path

from vlbc.compiler.numerics import numeric_kernels

DISTRIBUTIONS = (
    "vlbc",
    "mujoco",
    "pin",
    "toppra",
    "casadi",
    "numpy",
    "scipy",
    "opencv-python-headless",
    "py_trees",
    "pydantic",
)
"""The distributions whose versions an eval JSON records (``pin`` is pinocchio's)."""

_KEYS = {"pin": "pinocchio", "opencv-python-headless": "opencv", "py_trees": "py_trees"}
SOURCE_DIR = Path(__file__).resolve().parents[2]


def distribution_version(name: str) -> str:
    """The installed version of a distribution, or ``"not installed"``."""
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def source_commit(source_dir: Path = SOURCE_DIR) -> str:
    """The git commit of the vlbc source tree, ``+dirty`` when it has uncommitted changes.

    ``"unknown"`` when the source is not a git checkout (an installed wheel) or git is absent.
    """
    try:
        head = _git(source_dir, "rev-parse", "HEAD")
        dirty = _git(source_dir, "status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def _git(cwd: Path, *args: str) -> str:
    done = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, check=True, timeout=10)
    return done.stdout.strip()


def cpu_model(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The CPU's model name (Linux's ``/proc/cpuinfo``; ``platform.processor()`` elsewhere)."""
    try:
        lines = cpuinfo.read_text(encoding="ascii", errors="replace").splitlines()
    except OSError:
        return platform.processor() or "unknown"
    names = [line.partition(":")[2].strip() for line in lines if line.startswith("model name")]
    return names[0] if names else platform.processor() or "unknown"


@cache
def environment() -> dict[str, str]:
    """Versions, commit and machine of this process (the ``environment`` object of an eval JSON).

    Keys: ``vlbc``, ``commit``, ``python``, ``mujoco``, ``pinocchio``, ``toppra`` and the
    other :data:`DISTRIBUTIONS`, then ``numeric_kernels`` (NumPy's SIMD target and OpenBLAS's
    core: :func:`~vlbc.compiler.numerics.numeric_kernels`; results depend on them), ``platform``,
    ``machine``, ``cpu`` (its model) and ``cpus``.
    """
    info = {_KEYS.get(name, name): distribution_version(name) for name in DISTRIBUTIONS}
    info["commit"] = source_commit()
    info["python"] = platform.python_version()
    info["numeric_kernels"] = numeric_kernels()
    info["platform"] = platform.platform()
    info["machine"] = platform.machine()
    info["cpu"] = cpu_model()
    info["cpus"] = str(os.cpu_count())
    return info
