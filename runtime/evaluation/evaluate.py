"""``vlbc eval``: many seeded episodes, optionally on a process pool, one report.

Every finished episode is appended, as it completes, to a JSON Lines stream (one
``{"cell": ..., "episode": ...}`` object a line, flushed at once), so an interrupted or
crashed evaluation keeps every episode it finished; a later evaluation with ``resume``
reads the stream back and runs only the seeds it lacks. Each episode depends only on
its own seed, so the results are the same for any number of workers, on this machine
or on a Dask cluster (``cluster``, :mod:`.cluster`), and any split into resumed runs.
"""

from __future__ import annotations

import json
import multiprocessing
import sys
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Literal

from tqdm import tqdm

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.environment import environment
from vlbc.runtime.evaluation.episode import EpisodeConfig, EpisodeResult, run_episode
from vlbc.runtime.evaluation.report import EVAL_SCHEMA_VERSION

if TYPE_CHECKING:
    from vlbc.runtime.evaluation.cluster import ClusterInfo, ClusterSession

Progress = Literal["bar", "lines", "none"]
"""How :func:`evaluate_many` shows progress on stderr: a tqdm bar, one line per episode, or nothing."""

STREAM_FORMAT = "vlbc-eval-episodes"
STREAM_VERSION = 1


class NoNovelInstancesError(VlbcError):
    """``--setting ood`` on a task some of whose objects have no novel instance.

    Args:
        task: the task.
        objects: its objects without a novel instance.
    """

    def __init__(self, task: str, objects: Sequence[str]) -> None:
        self.task = task
        self.objects = tuple(objects)
        super().__init__(
            f"task {task!r} has no novel (OOD) instance of {', '.join(self.objects)}: --setting ood draws one"
            " for every object; valid settings for this task: id (see `vlbc instances` for the catalogue)"
        )


class StreamFileError(VlbcError):
    """An episode stream (``--resume``) that cannot be read back.

    Args:
        path: the stream.
        line: 1-based line of the bad record.
        problem: what is wrong.
    """

    def __init__(self, path: str, line: int, problem: str) -> None:
        self.path = path
        self.line = line
        self.problem = problem
        super().__init__(f"{path}:{line}: bad episode stream: {problem}")


class EvalInterruptedError(VlbcError):
    """An evaluation stopped by the user (Ctrl-C); every finished episode is in the stream.

    Args:
        stream: the JSON Lines file holding the finished episodes.
        finished: episodes finished (resumed ones included).
        total: episodes the evaluation was to run.
    """

    def __init__(self, stream: Path, finished: int, total: int) -> None:
        self.stream = stream
        self.finished = finished
        self.total = total
        super().__init__(
            f"interrupted after {finished}/{total} episodes; every finished episode is kept in {stream}:"
            " run the same command with --resume to run only the rest"
        )


@dataclass(frozen=True)
class EpisodeRecord:
    """One finished episode as the eval JSON records it (:meth:`EpisodeResult.summary`)."""

    seed: int
    success: bool
    reason: str
    failure_class: str | None
    repairs: int
    wall_s: float
    sim_time_s: float
    record: Mapping[str, Any]

    @classmethod
    def of(cls, result: EpisodeResult) -> EpisodeRecord:
        """The record of a just-finished episode."""
        return cls.from_json(result.summary())

    @classmethod
    def from_json(cls, record: Mapping[str, Any]) -> EpisodeRecord:
        """The record read back from an eval JSON or an episode stream.

        Raises:
            KeyError, TypeError, ValueError: a field is missing or of the wrong type.
        """
        return cls(
            seed=int(record["seed"]),
            success=bool(record["success"]),
            reason=str(record["reason"]),
            failure_class=None if record["failure_class"] is None else str(record["failure_class"]),
            repairs=int(record["repairs"]),
            wall_s=float(record["wall_s"]),
            sim_time_s=float(record["sim_time_s"]),
            record=dict(record),
        )

    def summary(self) -> dict[str, Any]:
        """The JSON record of ``vlbc eval``."""
        return dict(self.record)


@dataclass(frozen=True)
class EvalReport:
    """All episodes of one task × setting × method.

    Attributes:
        task: the task.
        config: the base config (its seed is the first seed).
        episodes: the records in seed order.
        cluster: the Dask cluster the evaluation ran its episodes on (None: this machine).
    """

    task: str
    config: EpisodeConfig
    episodes: tuple[EpisodeRecord, ...]
    cluster: ClusterInfo | None = None

    @property
    def successes(self) -> int:
        """Number of successful episodes."""
        return int(sum(bool(e.success) for e in self.episodes))

    def to_json(self) -> dict[str, object]:
        """One cell of the eval JSON (:func:`eval_json`): ``{task, setting, method, interference,
        perception, options, trials, successes, environment, episodes}``; ``environment`` is
        :func:`.environment.environment`'s object (with ``cluster``: ``{address, workers, hosts}``
        when the episodes ran on a Dask cluster), each episode :meth:`EpisodeRecord.summary`."""
        ran_on = {"cluster": self.cluster.to_json()} if self.cluster is not None else {}
        return {
            **cell_of(self.task, self.config),
            "trials": len(self.episodes),
            "successes": self.successes,
            "environment": {**environment(), **ran_on},
            "episodes": [e.summary() for e in self.episodes],
        }


def eval_json(cells: Sequence[Mapping[str, object]]) -> dict[str, object]:
    """The eval JSON ``vlbc eval --json`` writes, of one shape for any number of cells.

    Args:
        cells: each group's :meth:`EvalReport.to_json`.

    Returns:
        ``{"schema_version": 2, "cells": [cell, ...]}`` (:data:`.report.EVAL_SCHEMA_VERSION`).
    """
    return {"schema_version": EVAL_SCHEMA_VERSION, "cells": [dict(cell) for cell in cells]}


def cell_of(task: str, config: EpisodeConfig) -> dict[str, Any]:
    """What identifies a group's episodes besides their seeds (the key of a resumed episode)."""
    return {
        "task": task,
        "setting": config.setting,
        "method": config.method,
        "interference": config.interference,
        "perception": config.perception,
        "options": dict(config.options.__dict__),
        **({"robot": config.robot} if config.robot else {}),  # another platform than the spec's
        **({"fault": config.fault} if config.fault else {}),  # an injected execution fault
        **({"lighting": config.lighting} if config.lighting != "normal" else {}),  # --lighting
        **({"grounder": config.grounder} if config.grounder != "sim" else {}),  # a model grounder
        **({"clutter": config.clutter} if config.clutter else {}),  # distractors (``--clutter N``)
    }


def run_record(task: str, config: EpisodeConfig, result: EpisodeResult) -> dict[str, object]:
    """The JSON record of ``vlbc run --json``: one episode's eval record with its config.

    Args:
        task: the tree's task.
        config: the episode's config.
        result: the judged episode.

    Returns:
        :func:`cell_of`'s keys (task, setting, method, interference, perception, options),
        then the episode's record as an eval JSON holds it (:meth:`EpisodeResult.summary`,
        seed first), then ``environment``.
    """
    return {**cell_of(task, config), **EpisodeRecord.of(result).summary(), "environment": environment()}


def _cell_key(cell: Mapping[str, Any]) -> str:
    return json.dumps(cell, sort_keys=True)


def check_cell(task_name: str, config: EpisodeConfig) -> None:
    """Refuse, before any episode runs, a setting or an interference the task cannot have.

    Raises:
        NoNovelInstancesError: ``ood`` on a task with an object without novel instances.
        NoInterferenceError: interference on a task that declares no disturbance.
        UnknownTaskError: no task of that name is registered.
    """
    from vlbc.runtime.sim.interference import NoInterferenceError
    from vlbc.runtime.sim.tasks.registry import make_task, task_names

    task = make_task(task_name)
    if config.setting == "ood":
        lacking = [
            name
            for name in task.demo_placement()
            if not [k for k in task.instances.get(name, {}) if k != "demo"]
        ]
        if lacking:
            raise NoNovelInstancesError(task_name, lacking)
    if config.interference > 0 and not task.interference:
        raise NoInterferenceError(task_name, [n for n in task_names() if make_task(n).interference])


def stream_path_for(json_path: Path) -> Path:
    """The episode stream beside an eval JSON: ``results.json`` -> ``results.episodes.jsonl``."""
    return json_path.with_suffix(".episodes.jsonl")


def read_stream(path: Path) -> dict[tuple[str, int], EpisodeRecord]:
    """The finished episodes of a stream by (cell key, seed); a missing file has none.

    A last line cut short (the process killed while writing it) is ignored.

    Raises:
        StreamFileError: a line that is not an episode record.
    """
    if not path.is_file():
        return {}
    lines = path.read_text(encoding="utf-8").splitlines()
    done: dict[tuple[str, int], EpisodeRecord] = {}
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            data = json.loads(line)
        except json.JSONDecodeError as exc:
            if number == len(lines):
                break  # the episode being written when the process died
            raise StreamFileError(str(path), number, f"invalid JSON: {exc.msg}") from None
        if not isinstance(data, dict) or data.get("format") != STREAM_FORMAT:
            raise StreamFileError(str(path), number, f"not a {STREAM_FORMAT!r} record")
        try:
            episode = EpisodeRecord.from_json(data["episode"])
            done[(_cell_key(data["cell"]), episode.seed)] = episode
        except (KeyError, TypeError, ValueError) as exc:
            raise StreamFileError(str(path), number, f"bad episode record ({exc})") from None
    return done


def _run(args: tuple[TreeIR, EpisodeConfig]) -> EpisodeResult:
    tree, config = args
    return run_episode(tree, config)


def evaluate(
    tree: TreeIR,
    base: EpisodeConfig,
    trials: int,
    workers: int = 1,
    progress: bool | Progress = True,
    cluster: str | None = None,
) -> EvalReport:
    """Run ``trials`` episodes with seeds ``base.seed, base.seed + 1, ...``.

    Each episode depends only on its own seed, so results are identical for any
    number of workers and on a cluster (``cluster``: a Dask scheduler's address).
    """
    return evaluate_many([(tree, base)], trials, workers, progress, cluster=cluster)[0]


def evaluate_many(
    groups: Sequence[tuple[TreeIR, EpisodeConfig]],
    trials: int,
    workers: int = 1,
    progress: bool | Progress = True,
    stream: Path | None = None,
    resume: bool = False,
    cluster: str | None = None,
) -> list[EvalReport]:
    """Evaluate several task × setting × method groups on one process pool or one Dask cluster.

    Args:
        groups: per group, the tree and the base config (its seed is the first seed).
        trials: episodes per group.
        workers: processes (1: in this process); unused with ``cluster``.
        progress: ``bar``/True (tqdm), ``lines`` (one line per episode) or ``none``/False, on stderr.
        stream: JSON Lines file each finished episode is appended to as it completes.
        resume: read ``stream`` first and run only the seeds it lacks (otherwise it is started anew).
        cluster: a Dask scheduler's address (``tcp://HOST:8786``): run the episodes on its
            workers (the optional extra ``cluster``); connected to and checked before ``stream``
            is touched. The results are the same as on this machine, seed for seed.

    Raises:
        EvalInterruptedError: Ctrl-C; the finished episodes are in ``stream``.
        ClusterExtraMissingError, ClusterUnreachableError, ClusterNoWorkersError,
            ClusterThreadsError, ClusterVersionMismatchError: ``cluster`` cannot be used
            (:func:`.cluster.connect_cluster`).
    """
    cells = [_cell_key(cell_of(tree.task, base)) for tree, base in groups]
    done = read_stream(stream) if (stream is not None and resume) else {}
    wanted = [(g, base.seed + i) for g, (_, base) in enumerate(groups) for i in range(trials)]
    records = {(g, seed): done[(cells[g], seed)] for g, seed in wanted if (cells[g], seed) in done}
    todo = [(g, seed) for g, seed in wanted if (g, seed) not in records]
    jobs = [(groups[g][0], replace(groups[g][1], seed=seed)) for g, seed in todo]
    session = _connect(cluster)
    show = _progress(progress, len(wanted), len(records))
    out = _open_stream(stream, append=resume)
    try:
        for (g, seed), result in zip(todo, episode_results(jobs, workers, session), strict=False):
            record = EpisodeRecord.of(result)
            records[(g, seed)] = record
            if out is not None:
                cell = cell_of(groups[g][0].task, groups[g][1])
                line = {"format": STREAM_FORMAT, "version": STREAM_VERSION, "cell": cell}
                line |= {"episode": record.summary(), "commit": environment()["commit"]}
                out.write(json.dumps(line) + "\n")
                out.flush()
            show(groups[g][0].task, record)
    except KeyboardInterrupt:
        if stream is None:
            raise
        raise EvalInterruptedError(stream, len(records), len(wanted)) from None
    finally:
        if out is not None:
            out.close()
        show.close()
        if session is not None:
            session.close()
    ran_on = session.info if session is not None else None
    return [
        EvalReport(tree.task, base, tuple(records[(g, base.seed + i)] for i in range(trials)), ran_on)
        for g, (tree, base) in enumerate(groups)
    ]


def _connect(cluster: str | None) -> ClusterSession | None:
    if cluster is None:
        return None
    from vlbc.runtime.evaluation.cluster import connect_cluster

    return connect_cluster(cluster)


def _open_stream(stream: Path | None, append: bool) -> IO[str] | None:
    if stream is None:
        return None
    stream.parent.mkdir(parents=True, exist_ok=True)
    return stream.open("a" if append else "w", encoding="utf-8")


class _Progress:
    """Progress on stderr: a tqdm bar on a terminal, plain lines when piped, or nothing."""

    def __init__(self, mode: Progress, total: int, resumed: int) -> None:
        self.mode = mode
        self.total = total
        self.n = resumed
        self.successes = 0
        self.bar = tqdm(
            total=total, initial=resumed, desc="episodes", unit="ep", file=sys.stderr, disable=mode != "bar"
        )
        if resumed and mode == "lines":
            print(f"resumed {resumed}/{total} episodes from the stream", file=sys.stderr, flush=True)

    def __call__(self, task: str, record: EpisodeRecord) -> None:
        self.n += 1
        self.successes += record.success
        if self.mode == "bar":
            self.bar.update(1)
            self.bar.set_postfix(success=f"{self.successes}/{self.n}")
        elif self.mode == "lines":
            mark = "ok  " if record.success else "FAIL"
            where = f"[{self.n}/{self.total}] {task} seed {record.seed}"
            print(f"{where} {mark} {record.wall_s:.1f}s  {record.reason}", file=sys.stderr, flush=True)

    def close(self) -> None:
        self.bar.close()


def _progress(progress: bool | Progress, total: int, resumed: int) -> _Progress:
    mode: Progress = "bar" if progress is True else "none" if progress is False else progress
    return _Progress(mode, total, resumed)


def episode_results(
    jobs: Sequence[tuple[TreeIR, EpisodeConfig]], workers: int = 1, cluster: ClusterSession | None = None
) -> Iterator[EpisodeResult]:
    """Run the jobs and yield their results in the jobs' order, whatever order they finish in.

    Args:
        jobs: each episode's tree and config.
        workers: local processes (1: in this process); unused with ``cluster``.
        cluster: a connected Dask cluster (:func:`.cluster.connect_cluster`) to run them on instead.
    """
    if cluster is not None:
        yield from cluster.results(jobs)
        return
    if workers <= 1:
        yield from map(_run, jobs)
        return
    # spawn, not fork: a forked child would inherit the parent's GL contexts and threads.
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
    try:
        yield from pool.map(_run, jobs)
    except BaseException:
        # Ctrl-C (or the caller gave up): do not wait for the episodes still running,
        # their seeds are not in the stream and a resumed evaluation runs them again
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
