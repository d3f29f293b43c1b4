"""Registry of simulated tasks, by factory."""

from __future__ import annotations

from collections.abc import Callable

from vlbc.compiler.errors import UnknownTaskError
from vlbc.runtime.tasks.base import Task
from vlbc.runtime.tasks.pouring import PouringTask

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


register_task("pouring", PouringTask)
