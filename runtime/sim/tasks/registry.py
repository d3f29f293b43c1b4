"""Registry of simulated tasks, by factory: the built-in tasks and the user's task plugins.

Each task module in :data:`TASK_MODULES` defines ``TASK``, a :class:`Task`
subclass; modules not (yet) present are skipped.

A person's own task needs no edit of vlbc: put the task in a Python file that ends
with ``TASK = MyTask`` and name the file in the environment variable
:data:`PLUGIN_ENV_VAR` (several files separated by ``os.pathsep``, ``:`` on Linux)::

    export VLBC_TASKS=/path/to/box_lift.py:/path/to/other_task.py

Naming the files is the user's explicit action; a spec only names the task
(``task: box_lift``), it never names or runs code. The files are loaded the first
time a task is looked up (:func:`make_task`, :func:`task_names`), in every process
that looks one up: ``vlbc eval --workers W`` starts its workers with the same
environment, so they load the same plugins.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType

from vlbc.compiler.errors import VlbcError
from vlbc.runtime.sim.tasks.base import Task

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

PLUGIN_ENV_VAR = "VLBC_TASKS"
"""Environment variable naming the user's task files, separated by ``os.pathsep``."""

_FACTORIES: dict[str, Callable[[], Task]] = {}
_ORIGINS: dict[str, str] = {}
_LOADED_PLUGINS: dict[Path, str] = {}


class UnknownTaskError(VlbcError):
    """No simulated task is registered under this name."""

    def __init__(self, name: str, choices: Sequence[str]) -> None:
        self.name = name
        self.choices = tuple(choices)
        super().__init__(
            f"no simulated task named '{name}'; valid choices: {', '.join(self.choices)}"
            " (a task of your own: set VLBC_TASKS=path/to/task.py, see docs/tutorial.md)"
        )


class TaskPluginError(VlbcError):
    """A task plugin named by ``VLBC_TASKS`` cannot be loaded.

    Args:
        path: the plugin file as named in the environment variable.
        problem: what is wrong, in a few words (for an import failure: the exception's text).
    """

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"task plugin {path} (named by {PLUGIN_ENV_VAR}): {problem}")


def register_task(name: str, factory: Callable[[], Task], origin: str = "") -> None:
    """Register a task factory under ``name``.

    Args:
        name: the task name a spec's ``task`` selects.
        factory: builds a fresh task (usually the :class:`Task` subclass itself).
        origin: where the task comes from (module or file), shown when a name is taken twice.
    """
    _FACTORIES[name] = factory
    _ORIGINS[name] = origin


def task_names() -> tuple[str, ...]:
    """The registered task names (built-in and plugins)."""
    load_task_plugins()
    return tuple(sorted(_FACTORIES))


def make_task(name: str) -> Task:
    """A fresh task instance.

    Raises:
        UnknownTaskError: no task has this name (the error lists the registered names).
        TaskPluginError: a file named by ``VLBC_TASKS`` cannot be loaded.
    """
    load_task_plugins()
    if name not in _FACTORIES:
        raise UnknownTaskError(name, task_names())
    return _FACTORIES[name]()


def plugin_paths(value: str | None = None) -> tuple[str, ...]:
    """The plugin files named by ``value`` (default: the ``VLBC_TASKS`` environment variable)."""
    raw = os.environ.get(PLUGIN_ENV_VAR, "") if value is None else value
    return tuple(part.strip() for part in raw.split(os.pathsep) if part.strip())


def load_task_plugins(value: str | None = None) -> tuple[str, ...]:
    """Load and register the task files named by ``value`` (default: ``VLBC_TASKS``).

    A file already loaded is not loaded again.

    Returns:
        The names of the tasks the files define, in the order of the files.

    Raises:
        TaskPluginError: a file is missing, is not a Python file, fails to import,
            defines no ``TASK``, or its task is not a usable :class:`Task` subclass or
            takes a name that is already registered.
    """
    return tuple(load_task_plugin(path) for path in plugin_paths(value))


def load_task_plugin(path: str) -> str:
    """Load one task file and register its ``TASK``; returns the task's name.

    Raises:
        TaskPluginError: see :func:`load_task_plugins`.
    """
    resolved = Path(path).expanduser().resolve()
    if resolved in _LOADED_PLUGINS:
        return _LOADED_PLUGINS[resolved]
    if not resolved.is_file():
        raise TaskPluginError(path, "no such file")
    if resolved.suffix != ".py":
        raise TaskPluginError(path, f"not a Python file (expected a .py file, got '{resolved.suffix}')")
    module = _import_file(path, resolved)
    task_cls = _task_class(path, module)
    name = str(task_cls.name)
    if name in _FACTORIES:
        raise TaskPluginError(
            path, f"its task name '{name}' is already taken by {_ORIGINS[name]}; give the task another name"
        )
    register_task(name, task_cls, origin=str(resolved))
    _LOADED_PLUGINS[resolved] = name
    return name


def _import_file(path: str, resolved: Path) -> ModuleType:
    digest = hashlib.sha256(str(resolved).encode()).hexdigest()[:8]
    module_name = f"vlbc_task_plugin_{resolved.stem}_{digest}"
    spec = importlib.util.spec_from_file_location(module_name, resolved)
    if spec is None or spec.loader is None:
        raise TaskPluginError(path, "cannot be imported as a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module  # dataclasses and pickling look classes up by module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # the user's code: report its failure as data, not a traceback
        del sys.modules[module_name]
        raise TaskPluginError(path, f"importing it failed{_where(exc, resolved)}: {_describe(exc)}") from None
    return module


def _describe(exc: Exception) -> str:
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _where(exc: Exception, resolved: Path) -> str:
    """`` at line N`` of the plugin file where the exception was raised, when known."""
    if isinstance(exc, SyntaxError) and exc.lineno is not None:
        return f" at line {exc.lineno}"
    lines = [f.lineno for f in traceback.extract_tb(exc.__traceback__) if Path(f.filename) == resolved]
    return f" at line {lines[-1]}" if lines else ""


def _task_class(path: str, module: ModuleType) -> type[Task]:
    task_cls = getattr(module, "TASK", None)
    if task_cls is None:
        raise TaskPluginError(
            path,
            "it defines no TASK; end the file with `TASK = MyTask`"
            " (a vlbc.runtime.sim.tasks.base.Task subclass)",
        )
    if not (inspect.isclass(task_cls) and issubclass(task_cls, Task)):
        raise TaskPluginError(
            path, f"its TASK is {task_cls!r}, not a subclass of vlbc.runtime.sim.tasks.base.Task"
        )
    if inspect.isabstract(task_cls):
        missing = ", ".join(sorted(getattr(task_cls, "__abstractmethods__", ())))
        raise TaskPluginError(path, f"its TASK {task_cls.__name__} does not implement: {missing}")
    missing_attrs = [a for a in ("name", "time_limit_s", "settle_s") if not hasattr(task_cls, a)]
    if missing_attrs:
        raise TaskPluginError(path, f"its TASK {task_cls.__name__} does not set: {', '.join(missing_attrs)}")
    return task_cls


def _discover() -> None:
    for module_name in TASK_MODULES:
        qualified = f"vlbc.runtime.sim.tasks.{module_name}"
        if importlib.util.find_spec(qualified) is None:
            continue
        task_cls = importlib.import_module(qualified).TASK
        register_task(task_cls.name, task_cls, origin=f"the built-in module {qualified}")


_discover()
