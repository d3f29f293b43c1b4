"""User task plugins: task files named by VLBC_TASKS register their TASK without editing vlbc."""

from __future__ import annotations

import importlib.metadata
import os
import pickle
import textwrap
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.errors import VlbcError
from vlbc.compiler.spec_loader import load_spec
from vlbc.runtime import cli
from vlbc.runtime.evaluation.episode import EpisodeConfig
from vlbc.runtime.evaluation.evaluate import evaluate
from vlbc.runtime.sim.tasks import registry
from vlbc.runtime.sim.tasks.handover import HandoverTask
from vlbc.runtime.sim.tasks.registry import (
    ENTRY_POINT_GROUP,
    PLUGIN_ENV_VAR,
    TaskPluginError,
    UnknownTaskError,
    load_task_plugins,
    make_task,
    task_names,
)

TUTORIAL = Path(__file__).resolve().parents[3] / "docs" / "tutorial" / "box_lift"

# A complete task in a few lines: the shipped handover under another name.
HANDOVER_COPY = """
from vlbc.runtime.sim.tasks.handover import HandoverTask


class {cls}(HandoverTask):
    name = "{name}"


TASK = {cls}
"""


@pytest.fixture(autouse=True)
def isolated_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each test sees the built-in tasks only and leaves the registry as it found it."""
    monkeypatch.delenv(PLUGIN_ENV_VAR, raising=False)
    built_in = {n for n, origin in registry._ORIGINS.items() if origin.startswith("the built-in module")}
    factories = {n: f for n, f in registry._FACTORIES.items() if n in built_in}
    monkeypatch.setattr(registry, "_FACTORIES", factories)
    monkeypatch.setattr(registry, "_ORIGINS", {n: registry._ORIGINS[n] for n in factories})
    monkeypatch.setattr(registry, "_LOADED_PLUGINS", {})
    monkeypatch.setattr(registry, "_LOADED_ENTRY_POINTS", {})


def _write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    return path


def _task_file(tmp_path: Path, name: str, cls: str = "MyTask") -> Path:
    return _write(tmp_path / f"{name}.py", HANDOVER_COPY.format(cls=cls, name=name))


def test_a_file_named_by_the_environment_variable_registers_its_task(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(PLUGIN_ENV_VAR, str(_task_file(tmp_path, "my_handover")))
    task = make_task("my_handover")
    assert isinstance(task, HandoverTask)
    assert task.name == "my_handover"
    assert "my_handover" in task_names()
    assert "pouring" in task_names()  # the built-in tasks stay


def test_several_files_are_separated_by_the_path_separator(tmp_path: Path) -> None:
    a, b = _task_file(tmp_path, "task_a", "A"), _task_file(tmp_path, "task_b", "B")
    assert load_task_plugins(f"{a}{os.pathsep}{os.pathsep}{b}") == ("task_a", "task_b")
    assert {"task_a", "task_b"} <= set(task_names())


def test_loading_the_same_file_twice_registers_it_once(tmp_path: Path) -> None:
    path = _task_file(tmp_path, "twice")
    assert load_task_plugins(str(path)) == ("twice",)
    assert load_task_plugins(str(path)) == ("twice",)


def test_without_the_variable_an_unknown_task_lists_the_registered_names() -> None:
    with pytest.raises(UnknownTaskError) as err:
        make_task("box_lift")
    assert "pouring" in err.value.choices


def test_a_missing_file_is_a_plugin_error(tmp_path: Path) -> None:
    missing = tmp_path / "nope.py"
    with pytest.raises(TaskPluginError) as err:
        load_task_plugins(str(missing))
    assert isinstance(err.value, VlbcError)
    assert err.value.path == str(missing)
    assert "no such file" in str(err.value)
    assert PLUGIN_ENV_VAR in str(err.value)


def test_a_file_that_is_not_python_is_refused(tmp_path: Path) -> None:
    path = _write(tmp_path / "task.yaml", "task: box_lift\n")
    with pytest.raises(TaskPluginError, match=r"not a Python file"):
        load_task_plugins(str(path))


def test_an_import_failure_shows_the_exception_text_and_line(tmp_path: Path) -> None:
    path = _write(tmp_path / "broken.py", "import math\n\nraise ValueError('the box is too heavy')\n")
    with pytest.raises(TaskPluginError) as err:
        load_task_plugins(str(path))
    assert "importing it failed at line 3: ValueError: the box is too heavy" in str(err.value)
    assert err.value.__cause__ is None  # no chained traceback from the user's code


def test_a_syntax_error_names_its_line(tmp_path: Path) -> None:
    path = _write(tmp_path / "typo.py", "x = 1\ndef oops(:\n")
    with pytest.raises(TaskPluginError, match=r"at line 2: SyntaxError"):
        load_task_plugins(str(path))


def test_a_file_without_task_says_how_to_define_it(tmp_path: Path) -> None:
    path = _write(tmp_path / "empty.py", "X = 1\n")
    with pytest.raises(TaskPluginError, match=r"defines no TASK; end the file with `TASK = MyTask`"):
        load_task_plugins(str(path))


def test_a_task_that_is_not_a_task_subclass_is_refused(tmp_path: Path) -> None:
    path = _write(tmp_path / "wrong.py", "TASK = 42\n")
    with pytest.raises(TaskPluginError, match=r"its TASK is 42, not a subclass"):
        load_task_plugins(str(path))


def test_an_incomplete_task_lists_its_missing_methods(tmp_path: Path) -> None:
    path = _write(
        tmp_path / "half.py",
        """
        from vlbc.runtime.sim.tasks.base import Task

        class Half(Task):
            name = "half"
            time_limit_s = 10.0
            settle_s = 1.0

        TASK = Half
        """,
    )
    with pytest.raises(TaskPluginError, match=r"does not implement: build_scene, demo_placement"):
        load_task_plugins(str(path))


def test_a_plugin_cannot_take_a_built_in_name(tmp_path: Path) -> None:
    path = _task_file(tmp_path, "pouring")
    with pytest.raises(TaskPluginError, match=r"'pouring' is already taken by the built-in module"):
        load_task_plugins(str(path))


def test_a_plugin_error_survives_the_trip_back_from_an_eval_worker() -> None:
    err = TaskPluginError("/x/box_lift.py", "no such file")
    back = pickle.loads(pickle.dumps(err))
    assert isinstance(back, TaskPluginError)
    assert (back.path, back.problem, str(back)) == (err.path, err.problem, str(err))


def test_the_cli_reports_a_broken_plugin_as_an_error_not_a_traceback(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path / "broken.py", "raise RuntimeError('no handles')\n")
    monkeypatch.setenv(PLUGIN_ENV_VAR, str(path))
    code = cli.main(["demo", "record", "broken", "-o", str(tmp_path / "demo.npz")])
    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT
    assert err.startswith(f"error: task plugin {path} (named by {PLUGIN_ENV_VAR}): importing it failed")
    assert "RuntimeError: no handles" in err
    assert "Traceback" not in err


def test_eval_workers_load_the_plugin_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(PLUGIN_ENV_VAR, str(TUTORIAL / "box_lift.py"))
    tree = compile_spec(load_spec(TUTORIAL / "box_lift.yaml"))
    report = evaluate(tree, EpisodeConfig(perception="oracle", seed=100), trials=2, workers=2, progress=False)
    assert [e.seed for e in report.episodes] == [100, 101]
    assert report.successes == 2


# --------------------------------------------------------------------------- entry points


class EntryPointHandover(HandoverTask):
    name = "ep_handover"


@dataclass
class FakeEntryPoint:
    """An installed entry point as importlib.metadata gives it: name, value, load()."""

    name: str
    value: str
    loads: Callable[[], object]
    calls: list[int] = field(default_factory=list)
    dist: object = None

    def load(self) -> object:
        self.calls.append(1)
        return self.loads()


def _install(monkeypatch: pytest.MonkeyPatch, *installed: object) -> list[str]:
    """Make importlib.metadata.entry_points report ``installed``; returns the groups asked for."""
    groups: list[str] = []

    def fake_entry_points(*, group: str) -> tuple[object, ...]:
        groups.append(group)
        return installed if group == ENTRY_POINT_GROUP else ()

    monkeypatch.setattr(importlib.metadata, "entry_points", fake_entry_points)
    return groups


def _raise(exc: Exception) -> Callable[[], object]:
    def load() -> object:
        raise exc

    return load


def test_an_entry_point_naming_a_task_class_registers_it(monkeypatch: pytest.MonkeyPatch) -> None:
    groups = _install(
        monkeypatch, FakeEntryPoint("ep", "my_pkg.tasks:EntryPointHandover", lambda: EntryPointHandover)
    )
    task = make_task("ep_handover")
    assert isinstance(task, EntryPointHandover)
    assert "ep_handover" in task_names() and "pouring" in task_names()
    assert set(groups) == {"vlbc.tasks"}


def test_an_entry_point_naming_a_module_registers_its_task(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _task_file(tmp_path, "module_handover", "ModuleHandover")
    monkeypatch.syspath_prepend(str(tmp_path))
    real = importlib.metadata.EntryPoint(name="mine", value="module_handover", group=ENTRY_POINT_GROUP)
    _install(monkeypatch, real)
    task = make_task("module_handover")
    assert isinstance(task, HandoverTask) and type(task).__name__ == "ModuleHandover"


def test_an_entry_point_naming_a_factory_registers_what_it_builds(monkeypatch: pytest.MonkeyPatch) -> None:
    built: list[EntryPointHandover] = []

    def make() -> EntryPointHandover:
        built.append(EntryPointHandover())
        return built[-1]

    _install(monkeypatch, FakeEntryPoint("factory", "my_pkg:make", lambda: make))
    task = make_task("ep_handover")
    assert task is built[-1] and len(built) == 2  # once to learn the name, once for this lookup


def test_an_entry_point_is_loaded_once(monkeypatch: pytest.MonkeyPatch) -> None:
    entry_point = FakeEntryPoint("ep", "my_pkg:EntryPointHandover", lambda: EntryPointHandover)
    _install(monkeypatch, entry_point)
    make_task("ep_handover")
    make_task("ep_handover")
    assert task_names().count("ep_handover") == 1
    assert len(entry_point.calls) == 1


def test_a_broken_entry_point_is_a_plugin_error_naming_it(monkeypatch: pytest.MonkeyPatch) -> None:
    broken = FakeEntryPoint(
        "box_lift", "no_such_pkg.box_lift", _raise(ModuleNotFoundError("No module named 'no_such_pkg'"))
    )
    _install(monkeypatch, broken)
    with pytest.raises(TaskPluginError) as err:
        make_task("pouring")  # a broken plugin is reported on any lookup, as a VLBC_TASKS file is
    assert isinstance(err.value, VlbcError)
    assert err.value.path == "box_lift = no_such_pkg.box_lift"
    assert str(err.value) == (
        "task plugin box_lift = no_such_pkg.box_lift (named by entry point group vlbc.tasks): "
        "loading it failed: ModuleNotFoundError: No module named 'no_such_pkg'"
    )
    assert err.value.__cause__ is None


def test_a_broken_entry_point_names_its_package(monkeypatch: pytest.MonkeyPatch) -> None:
    @dataclass(frozen=True)
    class Dist:
        name: str

    broken = FakeEntryPoint("bad", "pkg:x", _raise(ValueError("oops")), dist=Dist("my-vlbc-tasks"))
    _install(monkeypatch, broken)
    with pytest.raises(
        TaskPluginError, match=r"\(named by entry point group vlbc.tasks, package my-vlbc-tasks\)"
    ):
        task_names()


@pytest.mark.parametrize(
    ("target", "problem"),
    [
        (42, r"it names 42: expected a module with TASK, a Task subclass or a factory"),
        (dict, r"the class it names is <class 'dict'>, not a subclass of vlbc.runtime.sim.tasks.base.Task"),
        (lambda: 42, r"its factory returned 42, not a vlbc.runtime.sim.tasks.base.Task"),
        (_raise(RuntimeError("no scene")), r"calling its factory failed: RuntimeError: no scene"),
    ],
)
def test_an_entry_point_that_names_no_task_is_refused(
    monkeypatch: pytest.MonkeyPatch, target: object, problem: str
) -> None:
    _install(monkeypatch, FakeEntryPoint("odd", "pkg:odd", lambda: target))
    with pytest.raises(
        TaskPluginError,
        match=r"^task plugin odd = pkg:odd \(named by entry point group vlbc.tasks\): " + problem,
    ):
        task_names()


def test_an_entry_point_module_without_task_says_how_to_define_it(monkeypatch: pytest.MonkeyPatch) -> None:
    _install(monkeypatch, FakeEntryPoint("empty", "pkg.empty", lambda: textwrap))
    with pytest.raises(TaskPluginError, match=r"empty = pkg.empty .*defines no TASK"):
        task_names()


def test_an_entry_point_cannot_take_a_built_in_name(monkeypatch: pytest.MonkeyPatch) -> None:
    class Pouring(HandoverTask):
        name = "pouring"

    _install(monkeypatch, FakeEntryPoint("p", "pkg:Pouring", lambda: Pouring))
    with pytest.raises(TaskPluginError, match=r"'pouring' is already taken by the built-in module"):
        task_names()


def test_an_entry_point_and_a_file_cannot_share_a_task_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(PLUGIN_ENV_VAR, str(_task_file(tmp_path, "ep_handover")))
    _install(monkeypatch, FakeEntryPoint("ep", "pkg:EntryPointHandover", lambda: EntryPointHandover))
    with pytest.raises(TaskPluginError, match=r"'ep_handover' is already taken by .*ep_handover.py"):
        task_names()


def test_an_entry_point_plugin_error_survives_pickling() -> None:
    err = TaskPluginError("bad = pkg:x", "loading it failed: ValueError", "entry point group vlbc.tasks")
    back = pickle.loads(pickle.dumps(err))
    assert (back.path, back.problem, back.named_by, str(back)) == (
        err.path,
        err.problem,
        err.named_by,
        str(err),
    )
