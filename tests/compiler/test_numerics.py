"""NumPy's and OpenBLAS's kernels pinned to AVX2 on every x86-64 machine (compiler/numerics.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from vlbc.compiler.numerics import (
    NUMPY_AVX512_TARGETS,
    OPENBLAS_CORE,
    cpu_flags,
    kernel_settings,
    numeric_kernels,
    pin_numeric_kernels,
)

AVX2 = frozenset({"sse4_2", "avx", "avx2", "fma"})
AVX512 = AVX2 | {"avx512f", "avx512bw", "avx512vl"}
BOTH = {"OPENBLAS_CORETYPE": OPENBLAS_CORE, "NPY_DISABLE_CPU_FEATURES": NUMPY_AVX512_TARGETS}


@pytest.mark.parametrize(
    ("flags", "machine", "expected"),
    [
        (AVX512, "x86_64", BOTH),
        (AVX2, "x86_64", {"OPENBLAS_CORETYPE": OPENBLAS_CORE}),
        (frozenset({"sse4_2", "avx"}), "x86_64", {}),
        (frozenset({"fp", "asimd"}), "aarch64", {}),
    ],
    ids=["avx-512", "avx2", "no avx2", "arm"],
)
def test_kernel_settings_give_an_x86_cpu_the_avx2_kernels(
    flags: frozenset[str], machine: str, expected: dict[str, str]
) -> None:
    assert kernel_settings(flags, machine) == expected


def test_cpu_flags_are_read_from_cpuinfo_and_empty_without_it(tmp_path: Path) -> None:
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text("processor\t: 0\nmodel name\t: Some CPU\nflags\t\t: fpu avx avx2 avx512f\n")
    assert cpu_flags(cpuinfo) == {"fpu", "avx", "avx2", "avx512f"}
    assert cpu_flags(tmp_path / "missing") == frozenset()


def test_pinning_after_numpy_was_imported_changes_nothing() -> None:
    before = dict(os.environ)
    assert "numpy" in sys.modules
    assert pin_numeric_kernels() is False
    assert dict(os.environ) == before


def test_a_fresh_process_that_imports_vlbc_first_runs_the_avx2_kernels() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    code = "import vlbc.compiler.numerics as n, numpy; print(n.numeric_kernels())"
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    expected = kernel_settings(cpu_flags(), os.uname().machine)
    if "NPY_DISABLE_CPU_FEATURES" in expected:
        assert "X86_V4" not in done.stdout and "AVX512" not in done.stdout
    assert f"openblas {expected.get('OPENBLAS_CORETYPE', 'cpu')}" in done.stdout


def test_this_test_process_runs_the_pinned_kernels() -> None:
    expected = kernel_settings(cpu_flags(), os.uname().machine)
    assert numeric_kernels().endswith(f"openblas {expected.get('OPENBLAS_CORETYPE', 'cpu')}")
