"""Shared fixtures: the shipped pouring spec, its demo and its compiled tree; the tutorial's task."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before any test module imports mujoco

from pathlib import Path

import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.demo import Demo, load_demo
from vlbc.compiler.spec_loader import LoadedSpec, load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.sim.tasks import registry
from vlbc.runtime.sim.tasks.base import Task

REPO = Path(__file__).resolve().parents[1]
POURING_SPEC = REPO / "specs" / "pouring.yaml"
TUTORIAL_TASK = REPO / "docs" / "tutorial" / "box_lift" / "box_lift.py"


@pytest.fixture(scope="session")
def pouring_spec_path() -> Path:
    return POURING_SPEC


@pytest.fixture(scope="session")
def pouring_spec() -> LoadedSpec:
    return load_spec(POURING_SPEC)


@pytest.fixture(scope="session")
def pouring_demo(pouring_spec: LoadedSpec) -> Demo:
    return load_demo(pouring_spec.demo_path)


@pytest.fixture(scope="session")
def pouring_tree(pouring_spec: LoadedSpec) -> TreeIR:
    return compile_spec(pouring_spec)


@pytest.fixture()
def box_lift(monkeypatch: pytest.MonkeyPatch) -> Task:
    """The tutorial's task, registered through VLBC_TASKS as the tutorial does it."""
    monkeypatch.setattr(registry, "_FACTORIES", dict(registry._FACTORIES))
    monkeypatch.setattr(registry, "_ORIGINS", dict(registry._ORIGINS))
    monkeypatch.setattr(registry, "_LOADED_PLUGINS", {})
    monkeypatch.setenv(registry.PLUGIN_ENV_VAR, str(TUTORIAL_TASK))
    return registry.make_task("box_lift")
