"""The environment recorded in every eval JSON."""

from __future__ import annotations

import importlib.metadata
import platform
from pathlib import Path

from vlbc.runtime.evaluation.environment import environment, source_commit

REQUIRED = ("vlbc", "commit", "python", "mujoco", "pinocchio", "toppra")


def test_environment_names_the_versions_the_issue_requires() -> None:
    info = environment()
    assert set(REQUIRED) <= set(info)
    assert info["mujoco"] == importlib.metadata.version("mujoco")
    assert info["pinocchio"] == importlib.metadata.version("pin")
    assert info["python"] == platform.python_version()


def test_the_installed_versions_are_the_pinned_ones() -> None:
    constraints = Path(__file__).resolve().parents[2] / "constraints.txt"
    pins = dict(line.split("==") for line in constraints.read_text().split() if "==" in line)
    info = environment()
    installed = (info["mujoco"], info["pinocchio"], info["toppra"])
    assert installed == (pins["mujoco"], pins["pin"], pins["toppra"])


def test_the_commit_is_unknown_outside_a_git_checkout(tmp_path: Path) -> None:
    assert source_commit(tmp_path) == "unknown"


def test_environment_records_the_cpu_and_the_numeric_kernels_results_depend_on() -> None:
    info = environment()
    assert info["cpu"] and info["cpu"] != ""
    assert info["numeric_kernels"].startswith("numpy ")
    assert ", openblas " in info["numeric_kernels"]
