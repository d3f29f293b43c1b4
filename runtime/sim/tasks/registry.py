"""Registry of simulated tasks, by factory: the built-in tasks and the user's task plugins.

Each task module in :data:`TASK_MODULES` defines ``TASK``, a :class:`Task`
subclass; modules not (yet) present are skipped.

A person's own task needs no edit of vlbc: put the task in a Python file that ends
with ``TASK = MyTask`` and name the file in the environment variable
:data:`PLUGIN_ENV_VAR` (several files separated by ``os.pathsep``, ``:`` on Linux)::

    export VLBC_TASKS=/path/to/box_lift.py:/path/to/other_task.py

An installed Python package can register tasks instead, as entry points of the group
:data:`ENTRY_POINT_GROUP` in its ``pyproject.toml``; an entry point names a module that
ends with ``TASK = MyTask`` (like a ``VLBC_TASKS`` file), a :class:`Task` subclass, or a
factory that takes no arguments and returns a task::

    [project.entry-points."vlbc.tasks"]
    box_lift = "my_tasks.box_lift"                 # a module with TASK
    box_turn = "my_tasks.turn:BoxTurnTask"         # a Task subclass
    box_tilt = "my_tasks.tilt:make_tilt_task"      # a factory

The task's own ``name`` is the name a spec selects; the entry point's name only
identifies it in errors.

Naming the files, or installing the package, is the user's explicit action; a spec
only names the task (``task: box_lift``), it never names or runs code. Files and entry
points are loaded the first time a task is looked up (:func:`make_task`,
:func:`task_names`), in every process that looks one up: ``vlbc eval --workers W``
starts its workers with the same environment and packages, so they load the same
plugins.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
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
    "reorient",
    "upright",
    "flatting",
    "flipping",
    "place_bottle_mug",
    "place_fork_spoon",
    "fold_towel",
    "coil_cable",
    "zip_penbag",
)

PLUGIN_ENV_VAR = "VLBC_TASKS"
"""Environment variable naming the user's task files, separated by ``os.pathsep``."""

_FACTORIES: dict[str, Callable[[], Task]] = {}
_ORIGINS: dict[str, str] = {}
_LOADED_PLUGINS: dict[Path, str] = {}

ENTRY_POINT_GROUP = "vlbc.tasks"
"""Entry point group of installed packages' task plugins."""

_LOADED_ENTRY_POINTS: dict[tuple[str, str], str] = {}


class UnknownTaskError(VlbcError):
    """No simulated task is registered under this name."""

    def __init__(self, name: str, choices: Sequence[str]) -> None:
        self.name = name
        self.choices = tuple(choices)
        super().__init__(
            f"no simulated task named '{name}'; valid choices: {', '.join(self.choices)}"
            " (a task of your own: set VLBC_TASKS=path/to/task.py or install a package with a"
            f" '{ENTRY_POINT_GROUP}' entry point, see docs/tutorial.md)"
        )


class TaskPluginError(VlbcError):
    """A task plugin named by ``VLBC_TASKS`` or a ``vlbc.tasks`` entry point cannot be loaded.

    Args:
        path: the plugin file as named in the environment variable, or the entry point
            as ``name = value``.
        problem: what is wrong, in a few words (for an import failure: the exception's text).
        named_by: what named the plugin: :data:`PLUGIN_ENV_VAR`, or the entry point's group
            and package.
    """

    def __init__(self, path: str, problem: str, named_by: str = PLUGIN_ENV_VAR) -> None:
        self.path = path
        self.problem = problem
        self.named_by = named_by
        super().__init__(f"task plugin {path} (named by {named_by}): {problem}")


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
    _load_all_plugins()
    return tuple(sorted(_FACTORIES))


def make_task(name: str) -> Task:
    """A fresh task instance.

    Raises:
        UnknownTaskError: no task has this name (the error lists the registered names).
        TaskPluginError: a file named by ``VLBC_TASKS`` or a ``vlbc.tasks`` entry point
            cannot be loaded.
    """
    _load_all_plugins()
    if name not in _FACTORIES:
        raise UnknownTaskError(name, task_names())
    return _FACTORIES[name]()


def _load_all_plugins() -> None:
    """Load the files named by ``VLBC_TASKS``, then the installed ``vlbc.tasks`` entry points."""
    load_task_plugins()
    load_task_entry_points()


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
    name = _register_plugin(path, PLUGIN_ENV_VAR, str(task_cls.name), task_cls, str(resolved))
    _LOADED_PLUGINS[resolved] = name
    return name


def _register_plugin(path: str, named_by: str, name: str, factory: Callable[[], Task], origin: str) -> str:
    """Register a plugin's task under ``name`` unless another task has it; returns ``name``."""
    if name in _FACTORIES:
        raise TaskPluginError(
            path,
            f"its task name '{name}' is already taken by {_ORIGINS[name]}; give the task another name",
            named_by,
        )
    register_task(name, factory, origin=origin)
    return name


def task_entry_points() -> tuple[importlib.metadata.EntryPoint, ...]:
    """The installed entry points of :data:`ENTRY_POINT_GROUP`, sorted by name."""
    return tuple(sorted(importlib.metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda ep: ep.name))


def load_task_entry_points() -> tuple[str, ...]:
    """Load and register the tasks of the installed ``vlbc.tasks`` entry points.

    An entry point already loaded is not loaded again.

    Returns:
        The names of the tasks the entry points define, in entry point name order.

    Raises:
        TaskPluginError: an entry point fails to load, names a module without ``TASK``,
            names something that is not a module, a usable :class:`Task` subclass or a
            factory returning a :class:`Task`, or its task takes a name that is already
            registered. The error names the entry point.
    """
    return tuple(load_task_entry_point(ep) for ep in task_entry_points())


def load_task_entry_point(entry_point: importlib.metadata.EntryPoint) -> str:
    """Load one ``vlbc.tasks`` entry point and register its task; returns the task's name.

    Raises:
        TaskPluginError: see :func:`load_task_entry_points`.
    """
    key = (entry_point.name, entry_point.value)
    if key in _LOADED_ENTRY_POINTS:
        return _LOADED_ENTRY_POINTS[key]
    path = f"{entry_point.name} = {entry_point.value}"
    dist = getattr(entry_point, "dist", None)
    package = f", package {dist.name}" if dist is not None and getattr(dist, "name", None) else ""
    named_by = f"entry point group {ENTRY_POINT_GROUP}{package}"
    try:
        target = entry_point.load()
    except Exception as exc:  # the user's code: report its failure as data, not a traceback
        raise TaskPluginError(path, f"loading it failed: {_describe(exc)}", named_by) from None
    name, factory = _entry_point_task(path, named_by, target)
    _register_plugin(path, named_by, name, factory, f"the entry point {path} ({named_by})")
    _LOADED_ENTRY_POINTS[key] = name
    return name


def _entry_point_task(path: str, named_by: str, target: object) -> tuple[str, Callable[[], Task]]:
    """The task name and factory of what an entry point loaded: a module, a Task subclass or a factory."""
    if isinstance(target, ModuleType):
        task_cls = _task_class(path, target, named_by)
        return str(task_cls.name), task_cls
    if inspect.isclass(target):
        task_cls = _checked_task_class(path, target, "the class it names", named_by)
        return str(task_cls.name), task_cls
    if not callable(target):
        raise TaskPluginError(
            path, f"it names {target!r}: expected a module with TASK, a Task subclass or a factory", named_by
        )
    factory = target  # called once here to learn the task's name, then once per make_task
    try:
        task = factory()
    except Exception as exc:  # the user's code: report its failure as data, not a traceback
        raise TaskPluginError(path, f"calling its factory failed: {_describe(exc)}", named_by) from None
    if not isinstance(task, Task):
        raise TaskPluginError(
            path, f"its factory returned {task!r}, not a vlbc.runtime.sim.tasks.base.Task", named_by
        )
    return str(task.name), factory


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


def _task_class(path: str, module: ModuleType, named_by: str = PLUGIN_ENV_VAR) -> type[Task]:
    task_cls = getattr(module, "TASK", None)
    if task_cls is None:
        raise TaskPluginError(
            path,
            "it defines no TASK; end the file with `TASK = MyTask`"
            " (a vlbc.runtime.sim.tasks.base.Task subclass)",
            named_by,
        )
    return _checked_task_class(path, task_cls, "its TASK", named_by)


def _checked_task_class(path: str, task_cls: object, what: str, named_by: str) -> type[Task]:
    """``task_cls`` if it is a concrete :class:`Task` subclass with its class attributes set."""
    if not (inspect.isclass(task_cls) and issubclass(task_cls, Task)):
        raise TaskPluginError(
            path, f"{what} is {task_cls!r}, not a subclass of vlbc.runtime.sim.tasks.base.Task", named_by
        )
    if inspect.isabstract(task_cls):
        missing = ", ".join(sorted(getattr(task_cls, "__abstractmethods__", ())))
        raise TaskPluginError(path, f"{what} {task_cls.__name__} does not implement: {missing}", named_by)
    missing_attrs = [a for a in ("name", "time_limit_s", "settle_s") if not hasattr(task_cls, a)]
    if missing_attrs:
        raise TaskPluginError(
            path, f"{what} {task_cls.__name__} does not set: {', '.join(missing_attrs)}", named_by
        )
    return task_cls


def _discover() -> None:
    for module_name in TASK_MODULES:
        qualified = f"vlbc.runtime.sim.tasks.{module_name}"
        if importlib.util.find_spec(qualified) is None:
            continue
        task_cls = importlib.import_module(qualified).TASK
        register_task(task_cls.name, task_cls, origin=f"the built-in module {qualified}")


_discover()
