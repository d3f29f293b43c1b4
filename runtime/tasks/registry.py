"""Registry of simulated tasks, by factory.

Each task module in :data:`TASK_MODULES` defines ``TASK``, a :class:`Task`
subclass; modules not (yet) present are skipped.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable

from vlbc.compiler.errors import UnknownTaskError
from vlbc.runtime.tasks.base import Task

TASK_MODULES = (
    "pouring",
    "plugpen",
    "inserting",
    "unscrew",
    "pressing",
    "handover",
    "reorient_unscrew",
    "unscrew_pouring",
    "tool_use_scoop",
    "tool_use_funnel",
)

_FACTORIES: dict[str, Callable[[], Task]] = {}


def register_task(name: str, factory: Callable[[], Task]) -> None:
    """Register a task factory under ``name``."""
    _FACTORIES[name] = factory


def task_names() -> tuple[str, ...]:
    """The registered task names."""
    return tuple(sorted(_FACTORIES))


def make_task(name: str) -> Task:
    """A fresh task instance (raises UnknownTaskError listing the registered names)."""
    if name not in _FACTORIES:
        raise UnknownTaskError(name, task_names())
    return _FACTORIES[name]()


def _discover() -> None:
    for module_name in TASK_MODULES:
        qualified = f"vlbc.runtime.tasks.{module_name}"
        if importlib.util.find_spec(qualified) is None:
            continue
        task_cls = importlib.import_module(qualified).TASK
        register_task(task_cls.name, task_cls)


_discover()
