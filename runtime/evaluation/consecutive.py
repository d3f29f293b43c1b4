"""``vlbc eval SPEC --consecutive N``: long-duration deployment, N trials in one scene without a reset.

The trials share one :class:`~vlbc.runtime.sim.physics.Simulation`. Trial ``i`` (1-based)
has the seed ``seed + i - 1``; its randomness is drawn as a lone episode's is (the
placement first, then the grounder's generator, then the injector's):

- trial 1 is the episode of its seed (:func:`~vlbc.runtime.evaluation.episode.run_episode`):
  the scene built at a drawn placement, the robot at home;
- before each later trial a person puts the objects back (:mod:`vlbc.runtime.sim.put_back`):
  a new trial placement, the same instances, clear of the robot. The robot is not reset:
  it starts from the joint state, commands and clock where the last trial left it;
- each trial builds a fresh behaviour tree from the same compiled tree (no object belief
  carries over: the tree knows the new placement only from its camera); an arm that starts
  away from its ready posture is first brought back to it by the tree itself, from its joint
  state (:func:`~vlbc.runtime.tree.builder.start_from_ready`: open, lift, joint space to
  ready), so the first observation sees the objects unhidden by the arm;
- each trial is disturbed by ``--interference K`` as a lone episode is (the injector counts
  each approach from the ready posture's TCP, where a lone episode's starts), and is judged
  by the task's predicate at its end.

A trial whose physics diverged (MuJoCo reset the state) is a failure like a lone episode's;
the scene is then no longer the run's, so the next trial starts a new simulation (the robot
at home), and its record says ``restarted``. Each trial's record also has the process's
resident memory after it (``rss_mb``, measured after :func:`release_freed_memory` returned the
heap's freed pages to the OS) and its wall time, for the soak. The same seed gives the same
trials.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import json
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from vlbc.compiler.demo import Demo, load_demo
from vlbc.compiler.errors import VlbcError
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.environment import environment
from vlbc.runtime.evaluation.episode import (
    EpisodeConfig,
    EpisodeResult,
    bind_episode,
    check_arms,
    play_episode,
)
from vlbc.runtime.evaluation.evaluate import STREAM_FORMAT, STREAM_VERSION, Progress, cell_of
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.sim.lighting import lighting_for
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.put_back import PutBackEvent, put_back
from vlbc.runtime.sim.tasks.base import Placement
from vlbc.runtime.sim.tasks.registry import make_task

SOAK_BASELINE_TRIALS = 20
"""Memory growth is measured from the resident memory after this many trials."""


class ConsecutiveArgumentError(VlbcError):
    """``--consecutive`` with an option it cannot go with.

    Args:
        option: the offending option and its value.
        why: why they do not go together.
        valid: what is valid instead.
    """

    def __init__(self, option: str, why: str, valid: str) -> None:
        self.option = option
        self.why = why
        self.valid = valid
        super().__init__(f"--consecutive with {option}: {why}; valid: {valid}")


class PlotWithoutConsecutiveError(VlbcError):
    """``vlbc eval --plot`` without ``--consecutive``: only a consecutive run is plotted.

    Args:
        path: the plot asked for.
    """

    def __init__(self, path: str) -> None:
        self.path = path
        super().__init__(
            f"--plot {path}: only a consecutive run draws a plot; valid: --plot with --consecutive N"
            " (`vlbc table` makes the tables of other evaluations)"
        )


def check_consecutive_arguments(
    specs: Sequence[str], cells: int, workers: int, resume: bool, trials: int | None
) -> None:
    """Refuse the combinations a consecutive run cannot have, before anything runs.

    Args:
        specs: the spec files given.
        cells: the setting × method × perception combinations asked for.
        workers: ``--workers``.
        resume: ``--resume``.
        trials: ``--trials`` if given.

    Raises:
        ConsecutiveArgumentError: several specs or cells, several workers, ``--resume`` or ``--trials``.
    """
    if len(specs) != 1:
        raise ConsecutiveArgumentError(
            f"{len(specs)} specs ({', '.join(specs)})",
            "the trials run one after another in the one scene of one task",
            "exactly one spec file",
        )
    if cells != 1:
        raise ConsecutiveArgumentError(
            f"{cells} setting/method/perception combinations",
            "one run has one setting, one method and one perception",
            "a single value for --setting, --method and --perception (no comma list)",
        )
    if workers != 1:
        raise ConsecutiveArgumentError(
            f"--workers {workers}",
            "each trial starts where the last one ended, so they cannot run in parallel",
            "--workers 1 (the default)",
        )
    if resume:
        raise ConsecutiveArgumentError(
            "--resume",
            "a trial depends on the scene and the robot the trials before it left,"
            " which the episode stream does not hold",
            "run the whole sequence again (the same seed gives the same trials)",
        )
    if trials is not None:
        raise ConsecutiveArgumentError(
            f"--trials {trials}", "--consecutive N sets the number of trials", "--consecutive N alone"
        )


@dataclass(frozen=True)
class Trial:
    """One judged trial of a consecutive run.

    Attributes:
        number: 1-based.
        result: the judged episode.
        rss_mb: the process's resident memory after the trial (MB).
        q_start_rad: per arm, its joint positions when the trial began (after the put-back).
        q_end_rad: per arm, its joint positions when the trial was judged.
        put_back: the put-back before it (None for the first trial and after a restart).
        restarted: the simulation was built anew for it (the previous trial's physics diverged).
    """

    number: int
    result: EpisodeResult
    rss_mb: float
    q_start_rad: Mapping[str, tuple[float, ...]]
    q_end_rad: Mapping[str, tuple[float, ...]]
    put_back: PutBackEvent | None
    restarted: bool = False

    def summary(self) -> dict[str, Any]:
        """The eval record of its episode (:meth:`EpisodeResult.summary`) with the trial's keys."""
        return {
            "trial": self.number,
            **self.result.summary(),
            "rss_mb": round(self.rss_mb, 1),
            "restarted": self.restarted,
            "put_back": None if self.put_back is None else self.put_back.summary(),
            "q_start_rad": {arm: [round(v, 6) for v in q] for arm, q in self.q_start_rad.items()},
            "q_end_rad": {arm: [round(v, 6) for v in q] for arm, q in self.q_end_rad.items()},
        }


@dataclass(frozen=True)
class ConsecutiveReport:
    """A consecutive run: its task, config (the first trial's seed) and trials in order."""

    task: str
    config: EpisodeConfig
    trials: tuple[Trial, ...]

    @property
    def successes(self) -> int:
        """Successful trials."""
        return sum(t.result.success for t in self.trials)

    def running_rate(self) -> list[float]:
        """The success rate after each trial (0..1)."""
        wins = np.cumsum([t.result.success for t in self.trials])
        return [float(w) / (i + 1) for i, w in enumerate(wins)]

    def soak(self) -> dict[str, float | int | None]:
        """Memory and wall time over the run: resident memory after trial
        :data:`SOAK_BASELINE_TRIALS` and at the end, its growth (%, None with fewer trials),
        and the mean wall time per trial of the first and the last 20 trials."""
        rss = [t.rss_mb for t in self.trials]
        wall = [t.result.wall_s for t in self.trials]
        base = rss[SOAK_BASELINE_TRIALS - 1] if len(rss) >= SOAK_BASELINE_TRIALS else None
        growth = None if base is None else 100.0 * (rss[-1] - base) / base
        return {
            "rss_mb_first": round(rss[0], 1),
            "rss_mb_after_baseline": None if base is None else round(base, 1),
            "rss_mb_last": round(rss[-1], 1),
            "rss_mb_max": round(max(rss), 1),
            "rss_growth_after_baseline_pct": None if growth is None else round(growth, 2),
            "baseline_trials": SOAK_BASELINE_TRIALS,
            "wall_s_mean_first_20": round(float(np.mean(wall[:20])), 2),
            "wall_s_mean_last_20": round(float(np.mean(wall[-20:])), 2),
            "restarts": sum(t.restarted for t in self.trials),
        }

    def to_json(self) -> dict[str, object]:
        """One cell of the eval JSON (:func:`~vlbc.runtime.evaluation.evaluate.eval_json`): an
        eval cell's keys, ``consecutive`` (N), ``running_success_rate`` (after each trial),
        ``soak`` (:meth:`soak`), and each episode record with its trial's keys (:meth:`Trial.summary`)."""
        return {
            **cell_of(self.task, self.config),
            "consecutive": len(self.trials),
            "trials": len(self.trials),
            "successes": self.successes,
            "running_success_rate": [round(r, 4) for r in self.running_rate()],
            "soak": self.soak(),
            "environment": environment(),
            "episodes": [t.summary() for t in self.trials],
        }


def release_freed_memory() -> None:
    """Collect garbage and hand the heap's freed pages back to the OS (glibc's ``malloc_trim``;
    nothing where the C library has none).

    Without it the resident memory of a long run grows with the allocator's fragmentation
    (images, trajectories and compiled scenes freed each trial), not with what is held: a
    200-trial soak of reorient rose 421 -> 451 MB from trial 20 to 48 with Python's traced
    heap flat at 13 MB; with it, the resident memory stays within 352-355 MB over 25 trials.
    """
    gc.collect()
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        trim = libc.malloc_trim
    except (OSError, AttributeError):
        return
    trim(0)


def resident_mb() -> float:
    """The process's resident memory now (MB), from ``/proc/self/statm``; the peak where it has none."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, IndexError, ValueError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    import os

    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def _joints(sim: Simulation) -> dict[str, tuple[float, ...]]:
    return {arm: tuple(float(v) for v in sim.arm_q(arm)) for arm in sim.description.arms}


def run_consecutive(
    tree_ir: TreeIR,
    config: EpisodeConfig,
    trials: int,
    progress: Progress = "none",
    stream: Path | None = None,
    demo: Demo | None = None,
) -> ConsecutiveReport:
    """Run ``trials`` trials one after another in one scene (see the module's docstring).

    Args:
        tree_ir: the compiled tree (each trial builds its own behaviour tree from it).
        config: the run's config; its seed is the first trial's.
        trials: N.
        progress: ``bar`` (tqdm), ``lines`` (one line per trial) or ``none``, on stderr.
        stream: JSON Lines file each judged trial is appended to as it ends.
        demo: the tree's demo (loaded from the tree's demo path when None).

    Raises:
        PutBackError: no placement clear of the robot was found before a trial.
    """
    description = load_robot(config.robot or tree_ir.robot)
    check_arms(tree_ir, description)
    demo = demo if demo is not None else load_demo(Path(tree_ir.demo_path))
    show = _TrialProgress(progress, tree_ir.task, trials)
    out = None
    if stream is not None:
        stream.parent.mkdir(parents=True, exist_ok=True)
        out = stream.open("w", encoding="utf-8")
    cell = {**cell_of(tree_ir.task, config), "consecutive": trials}
    ready_tcp_m = {  # the injector counts each approach from the ready posture the tree starts from
        arm: ArmKinematics(description, arm).fk(np.array(mount.home_rad))[:3, 3]
        for arm, mount in description.arms.items()
    }
    done: list[Trial] = []
    sim: Simulation | None = None
    placement: Placement = {}
    try:
        for number in range(1, trials + 1):
            trial_config = replace(config, seed=config.seed + number - 1)
            task = make_task(tree_ir.task)  # a fresh task: no physics-hook state carries over
            rng = np.random.default_rng(trial_config.seed)
            wall0 = time.perf_counter()
            event = None
            restarted = sim is None and number > 1
            if sim is None:
                placement = task.sample_placement(rng, config.setting)
                lighting = lighting_for(config.lighting, trial_config.seed)
                sim = Simulation(description, task.build_scene(placement), lighting)
            else:
                placement, event = put_back(sim, task, placement, rng, config.setting)
            q_start = _joints(sim)
            approach_from_m = ready_tcp_m if event is not None else None  # a fresh scene: as a lone episode
            ep = bind_episode(tree_ir, trial_config, demo, (), task, sim, placement, rng, approach_from_m)
            result = play_episode(ep, wall0)
            del ep
            release_freed_memory()
            trial = Trial(number, result, resident_mb(), q_start, _joints(sim), event, restarted)
            if result.diverged:
                sim.close()
                sim = None
            done.append(trial)
            if out is not None:
                line = {"format": STREAM_FORMAT, "version": STREAM_VERSION, "cell": cell}
                line |= {"episode": trial.summary(), "commit": environment()["commit"]}
                out.write(json.dumps(line) + "\n")
                out.flush()
            show(trial)
    finally:
        if sim is not None:
            sim.close()
        if out is not None:
            out.close()
        show.close()
    return ConsecutiveReport(tree_ir.task, config, tuple(done))


class _TrialProgress:
    """Progress on stderr: a tqdm bar (running success, memory), one line per trial, or nothing."""

    def __init__(self, mode: Progress, task: str, total: int) -> None:
        self.mode = mode
        self.task = task
        self.total = total
        self.successes = 0
        self.bar = tqdm(total=total, desc="trials", unit="trial", file=sys.stderr, disable=mode != "bar")

    def __call__(self, trial: Trial) -> None:
        self.successes += trial.result.success
        rate = f"{self.successes}/{trial.number}"
        if self.mode == "bar":
            self.bar.update(1)
            self.bar.set_postfix(success=rate, rss=f"{trial.rss_mb:.0f}MB")
        elif self.mode == "lines":
            where = f"[{trial.number}/{self.total}] {self.task}"
            print(f"{where} {trial_line(trial, self.successes)}", file=sys.stderr, flush=True)

    def close(self) -> None:
        self.bar.close()


def trial_line(trial: Trial, successes: int) -> str:
    """One trial in words: seed, outcome, failure class, wall time, memory, running rate, reason."""
    r = trial.result
    mark = "ok  " if r.success else "FAIL"
    failure = f" [{r.failure_class}]" if r.failure_class else ""
    running = f"{successes}/{trial.number} = {100.0 * successes / trial.number:5.1f} %"
    return (
        f"trial {trial.number:3d} seed {r.seed:4d} {mark} repairs={r.repairs} strikes={r.strikes}"
        f" {r.wall_s:5.1f}s {trial.rss_mb:6.0f} MB  running {running}{failure}  {r.reason}"
    )


def soak_line(soak: Mapping[str, Any]) -> str:
    """The soak's numbers in words (:meth:`ConsecutiveReport.soak`)."""
    base = soak["baseline_trials"]
    if soak["rss_mb_after_baseline"] is None:
        memory = f"{soak['rss_mb_first']} MB after trial 1, {soak['rss_mb_last']} MB at the end"
    else:
        memory = (
            f"{soak['rss_mb_first']} MB after trial 1, {soak['rss_mb_after_baseline']} MB after trial {base},"
            f" {soak['rss_mb_last']} MB at the end (growth after trial {base}:"
            f" {soak['rss_growth_after_baseline_pct']:+.2f} %)"
        )
    return (
        f"resident memory: {memory}; wall per trial: {soak['wall_s_mean_first_20']} s (first 20),"
        f" {soak['wall_s_mean_last_20']} s (last 20); restarts: {soak['restarts']}"
    )


CSV_COLUMNS = (
    "trial",
    "seed",
    "success",
    "failure_class",
    "repairs",
    "strikes",
    "sim_time_s",
    "wall_s",
    "rss_mb",
    "running_success_rate",
    "put_back_draws",
    "taken_from_gripper",
    "restarted",
    "reason",
)


def trials_csv(cell: Mapping[str, Any]) -> str:
    """One CSV row per trial of a consecutive cell (:meth:`ConsecutiveReport.to_json`)."""
    import csv
    import io

    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow(CSV_COLUMNS)
    for e, rate in zip(cell["episodes"], cell["running_success_rate"], strict=True):
        put = e["put_back"] or {}
        writer.writerow(
            [
                e["trial"],
                e["seed"],
                int(e["success"]),
                e["failure_class"] or "",
                e["repairs"],
                e["strikes"],
                e["sim_time_s"],
                e["wall_s"],
                e["rss_mb"],
                rate,
                put.get("draws", ""),
                " ".join(put.get("taken_from_gripper", [])),
                int(e["restarted"]),
                e["reason"],
            ]
        )
    return out.getvalue()
