"""The same floating-point results on every x86-64 machine: NumPy's and OpenBLAS's kernels pinned to AVX2.

NumPy picks its SIMD loops (``np.sin``, ``np.exp``, reductions) and OpenBLAS its BLAS kernels
by the CPU they run on. On a machine with AVX-512 both give results that differ from an AVX2
machine's in the last bits, and a contact-rich simulation turns last bits into another
episode: on an AVX-512 machine the bench's pouring episode (seed 101, oracle) ended in
another final state (``qpos`` sha 03875102379b against the published 37d26d7937bd) and
fold_towel's seed 101 no longer folded. The published numbers were measured on AVX2
machines, so a process that imports vlbc before NumPy runs the AVX2 kernels everywhere:
``OPENBLAS_CORETYPE=Haswell`` on an x86-64 CPU with AVX2, and ``NPY_DISABLE_CPU_FEATURES``
naming NumPy's AVX-512 targets on one that has them. With both, that machine reproduces the
published pouring episodes bit for bit (oracle and realistic). A variable already set is kept.

This module imports nothing but the standard library: it must run before NumPy is loaded.
"""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path

NUMPY_AVX512_TARGETS = "X86_V4 AVX512_ICL AVX512_SPR"
"""NumPy's dispatch targets above AVX2 (numpy 2.4 names), disabled on a CPU that has AVX-512."""

OPENBLAS_CORE = "Haswell"
"""OpenBLAS's AVX2 kernels."""


def cpu_flags(cpuinfo: Path = Path("/proc/cpuinfo")) -> frozenset[str]:
    """The CPU's feature flags as Linux lists them (empty where there is no ``/proc/cpuinfo``)."""
    try:
        text = cpuinfo.read_text(encoding="ascii", errors="replace")
    except OSError:
        return frozenset()
    for line in text.splitlines():
        if line.startswith("flags"):
            return frozenset(line.partition(":")[2].split())
    return frozenset()


def kernel_settings(flags: frozenset[str], machine: str) -> dict[str, str]:
    """The environment variables that give this CPU the AVX2 kernels (none off x86-64 or without AVX2)."""
    if machine not in ("x86_64", "AMD64") or "avx2" not in flags:
        return {}
    settings = {"OPENBLAS_CORETYPE": OPENBLAS_CORE}
    if "avx512f" in flags:
        settings["NPY_DISABLE_CPU_FEATURES"] = NUMPY_AVX512_TARGETS
    return settings


def pin_numeric_kernels() -> bool:
    """Set :func:`kernel_settings` for this process and its children, unless NumPy is loaded already.

    Returns:
        False when NumPy was imported before (its kernels are chosen then); :func:`numeric_kernels`
        records what it runs.
    """
    if "numpy" in sys.modules:
        return False
    for name, value in kernel_settings(cpu_flags(), platform.machine()).items():
        os.environ.setdefault(name, value)
    return True


def numeric_kernels() -> str:
    """What this process's NumPy and OpenBLAS run: ``numpy <highest SIMD target>, openblas <core>``.

    The OpenBLAS core is the ``OPENBLAS_CORETYPE`` this process started with (``cpu`` when unset:
    OpenBLAS's own choice for the CPU).
    """
    import importlib

    umath = importlib.import_module("numpy._core._multiarray_umath")  # NumPy's dispatch tables, untyped

    features = umath.__cpu_features__
    active = [target for target in umath.__cpu_dispatch__ if features.get(target)]
    simd = active[-1] if active else umath.__cpu_baseline__[-1]
    return f"numpy {simd}, openblas {os.environ.get('OPENBLAS_CORETYPE', 'cpu')}"
