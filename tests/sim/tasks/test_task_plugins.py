"""User task plugins: task files named by VLBC_TASKS register their TASK without editing vlbc."""

from __future__ import annotations

import os
import pickle
import textwrap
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
