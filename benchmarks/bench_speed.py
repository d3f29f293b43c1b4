"""Every speed figure of issue 14, with the machine they were measured on.

Run: ``python benchmarks/bench_speed.py [--quick] [--sections S,...] [--vs OTHER_PYTHON]``.

Sections (``--sections``, default all):

- ``skill``: re-composition of the approach_bottle SC skill of pouring.yaml (anchors from
  the mask, Eq. 7/9, n = 6 progressive IK, TOPP-RA), median over repeats of each stage
  and of their sum (:mod:`bench_pipeline`).
- ``first_tick``: seconds from starting ``vlbc run specs/pouring.yaml --perception oracle``
  (a fresh interpreter) to its tree's first tick, and of that the imports with the spec's
  compilation, the episode's setup (scene, robot, grounder, demo anchors, tree) and its 0.3 s of
  settling physics.
- ``episode``: one pouring episode (seed 101) under oracle and realistic perception: its
  wall time against the time spent inside ``mj_step`` for the same steps, with the
  perception (``RobotIO.observe`` and ``ground``: rendering, stereo matching, masks)
  reported separately, per frame (the first frame of an episode also creates its renderers);
  and a fingerprint of the final state (``qpos``), so
  that two checkouts can be shown to run the same episode.
- ``physics``: ms per ``mj_step`` of the pouring scene (50 spheres in the bottle) and
  MuJoCo's own timers (``data.timer``): what dominates a step; contacts, constraint rows,
  solver iterations.
- ``eval``: ``vlbc eval specs/plugpen.yaml`` on a tiny set with 1 and with 2 workers.
- ``interference``: the interference injector's cost per control period before a strike
  (reorient, one interference: the bottle's footprint and the TCP's distance to it, every
  period of the approach), and ms per footprint (the convex hull of the bottle's 36 geoms'
  boxes, 288 corners).

With ``--vs OTHER_PYTHON`` (the interpreter of another checkout's environment, e.g. a
worktree of the commit before a change) each section runs in a fresh process of each
interpreter in turn, A B A B ..., and the table shows both medians and their ratio, so
that a comparison holds on a noisy, shared machine. ``--opt NAME=VALUE`` overrides a MuJoCo
option (``model.opt``, e.g. ``iterations=30``) in A's episode and physics sections only: with
``--vs`` this interpreter it measures a what-if against the shipped scene (nothing shipped
changes).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import argparse
import hashlib
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
POURING = REPO / "specs" / "pouring.yaml"
PLUGPEN = REPO / "specs" / "plugpen.yaml"
SECTIONS = ("skill", "first_tick", "episode", "physics", "eval", "protocol", "interference")
Figures = dict[str, float]
MODEL_OPT: dict[str, float] = {}
"""``--opt NAME=VALUE``: MuJoCo options (``model.opt``) the episode and physics sections override."""

FIRST_TICK_PROBE = """
import os, sys, time
t0 = float(sys.argv[1])
import py_trees.trees
import vlbc.runtime.evaluation.episode as episode  # imported by `vlbc run` in any case
marks = {}

def marking(name, fn):
    def wrapper(*args, **kwargs):
        marks.setdefault(name, time.time() - t0)
        return fn(*args, **kwargs)
    return wrapper

def first_tick(self, *args, **kwargs):
    marks["first_tick"] = time.time() - t0
    print("FIRST_TICK", " ".join(f"{k}={v:.6f}" for k, v in marks.items()), flush=True)
    os._exit(0)

episode.run_episode = marking("episode", episode.run_episode)  # imports and the spec's compilation done
episode.play_episode = marking("play", episode.play_episode)  # the scene, robot, grounder and tree built
py_trees.trees.BehaviourTree.tick = first_tick
from vlbc.runtime.cli import main
sys.exit(main(sys.argv[2:]))
"""


# -- the machine ------------------------------------------------------------------------------------


def machine() -> dict[str, str]:
    """What the figures were measured on: CPU, cores, memory, load, versions, commit."""
    import mujoco
    import numpy as np

    model = next(
        (
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        ),
        platform.processor() or "unknown",
    )
    mem_kb = next(
        (
            int(line.split()[1])
            for line in Path("/proc/meminfo").read_text().splitlines()
            if "MemTotal" in line
        ),
        0,
    )
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    return {
        "cpu": model,
        "cores": f"{len(os.sched_getaffinity(0))} usable of {os.cpu_count()}",
        "memory": f"{mem_kb / 2**20:.0f} GiB",
        "load average (1, 5, 15 min)": load,
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "checkout": checkout(),
    }


def checkout() -> str:
    """The commit (and whether modified) of the vlbc checkout this interpreter imports."""
    import vlbc.runtime

    root = Path(vlbc.runtime.__file__).resolve().parents[1]
    git = ["git", "-C", str(root)]
    commit = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    dirty = subprocess.run(
        [*git, "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True
    )
    mark = " (modified)" if dirty.stdout.strip() else ""
    return f"{root} at {commit.stdout.strip() or 'unknown'}{mark}"


# -- sections ---------------------------------------------------------------------------------------


def section_skill(quick: bool) -> Figures:
    """Median ms of each re-composition stage and of their sum."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import numpy as np
    from bench_pipeline import skill_case, time_skill

    repeats = 10 if quick else 30
    case = skill_case(seed=101)
    times, out = time_skill(case, repeats)
    figures = {f"{name}_ms": statistics.median(t) for name, t in times.items()}
    try:  # the off-by-default coarser TOPP-RA grid, where the checkout has it
        for min_grid in (30,):
            coarse = case.time_coarse(out["ik"], min_grid)
            runs = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                case.time_coarse(out["ik"], min_grid)
                runs.append(1000 * (time.perf_counter() - t0))
            n = min(coarse.n_samples, out["toppra"].n_samples)
            figures[f"toppra_min_grid_{min_grid}_ms"] = statistics.median(runs)
            figures[f"toppra_min_grid_{min_grid}_duration_change_s"] = (
                coarse.duration_s - out["toppra"].duration_s
            )
            dq = np.abs(coarse.q_rad[:n] - out["toppra"].q_rad[:n])
            figures[f"toppra_min_grid_{min_grid}_max_dq_rad"] = float(dq.max())
    except TypeError:
        pass
    case.sim.close()
    return figures


def section_first_tick(quick: bool) -> Figures:
    """Median seconds from a fresh ``vlbc run`` to its first tick."""
    argv = ["run", str(POURING), "--seed", "101", "--perception", "oracle"]
    runs: list[dict[str, float]] = []
    for _ in range(2 if quick else 5):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.time()
            out = subprocess.run(
                [sys.executable, "-c", FIRST_TICK_PROBE, f"{t0:.6f}", *argv],
                capture_output=True,
                text=True,
                cwd=tmp,
                check=True,
            )
        fields = out.stdout.split("FIRST_TICK")[1].split("\n")[0].split()
        runs.append({k: float(v) for k, v in (field.split("=") for field in fields)})
    first = [r["first_tick"] for r in runs]
    return {
        "first_tick_s": statistics.median(first),
        "first_tick_min_s": min(first),
        "of_which_imports_and_compile_s": statistics.median(r["episode"] for r in runs),
        "of_which_episode_setup_s": statistics.median(r["play"] - r["episode"] for r in runs),
        "of_which_settling_physics_s": statistics.median(r["first_tick"] - r["play"] for r in runs),
    }


@contextmanager
def accounting() -> Iterator[dict[str, Any]]:
    """Wall time spent inside ``mj_step`` and inside the robot's perception while inside the block.

    Also the sha256 of the last closed simulation's ``qpos`` (the episode's final state).
    """
    import mujoco

    from vlbc.runtime.robot.io import RobotIO
    from vlbc.runtime.sim.physics import Simulation

    acc: dict[str, Any] = {"mj_step_s": 0.0, "steps": 0, "perception_s": 0.0, "observe": [], "ground": []}
    originals = (mujoco.mj_step, RobotIO.observe, RobotIO.ground, Simulation.close, Simulation.__init__)

    def mj_step(m: Any, d: Any, nstep: int = 1) -> None:
        t0 = time.perf_counter()
        originals[0](m, d, nstep=nstep)
        acc["mj_step_s"] += time.perf_counter() - t0
        acc["steps"] += nstep

    def timed(fn: Callable[..., Any], calls: str) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                acc["perception_s"] += time.perf_counter() - t0
                acc[calls].append(time.perf_counter() - t0)

        return wrapper

    def close(sim: Simulation) -> None:
        acc["qpos_sha"] = hashlib.sha256(sim.data.qpos.tobytes()).hexdigest()[:12]
        originals[3](sim)

    def init(sim: Simulation, *args: Any, **kwargs: Any) -> None:
        originals[4](sim, *args, **kwargs)
        override_opt(sim.model)

    mujoco.mj_step = mj_step
    RobotIO.observe = timed(originals[1], "observe")  # type: ignore[method-assign]
    RobotIO.ground = timed(originals[2], "ground")  # type: ignore[method-assign]
    Simulation.close = close  # type: ignore[method-assign]
    Simulation.__init__ = init  # type: ignore[method-assign]
    try:
        yield acc
    finally:
        mujoco.mj_step, RobotIO.observe, RobotIO.ground, Simulation.close, Simulation.__init__ = originals


def override_opt(model: Any) -> None:
    """Set the ``--opt`` overrides on a MuJoCo model (a measured what-if; nothing shipped changes)."""
    for name, value in MODEL_OPT.items():
        setattr(model.opt, name, type(getattr(model.opt, name))(value))


def episode_figures(spec: Path, perception: str, seed: int) -> tuple[Figures, dict[str, Any]]:
    """Wall, mj_step and perception time of one episode, and its outcome (success, sim time, final state)."""
    from vlbc.compiler.compile import compile_spec
    from vlbc.compiler.spec_loader import load_spec
    from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode

    tree = compile_spec(load_spec(spec))
    with accounting() as acc:
        result = run_episode(tree, EpisodeConfig(seed=seed, perception=perception))
    wall, step, seen = result.wall_s, acc["mj_step_s"], acc["perception_s"]
    observe, ground = acc["observe"] or [0.0], acc["ground"] or [0.0]
    figures = {
        "wall_s": wall,
        "mj_step_s": step,
        "ms_per_step": 1000 * step / max(1, acc["steps"]),
        "perception_s": seen,
        "perception_ms_per_frame": 1000 * seen / len(observe),
        "observe_first_ms": 1000 * observe[0],  # the episode's renderers are created here
        "observe_later_median_ms": 1000 * statistics.median(observe[1:] or observe),
        "ground_median_ms": 1000 * statistics.median(ground),
        "other_s": wall - step - seen,
        "wall_over_mj_step": wall / step,
        "wall_less_perception_over_mj_step": (wall - seen) / step,
    }
    outcome = {
        "success": result.success,
        "sim_time_s": round(result.sim_time_s, 4),
        "steps": acc["steps"],
        "frames": len(acc["observe"]),
        "masks": len(acc["ground"]),
        "qpos_sha": acc.get("qpos_sha"),
    }
    return figures, outcome


def section_episode(quick: bool) -> Figures:
    """The pouring episode of seed 101 under each perception mode (quick: oracle only)."""
    figures: Figures = {}
    for perception in ("oracle",) if quick else ("oracle", "realistic"):
        ep, outcome = episode_figures(POURING, perception, seed=101)
        figures.update({f"{perception}_{k}": v for k, v in ep.items()})
        print(f"  [pouring seed 101 {perception}: {json.dumps(outcome)}]", file=sys.stderr)
    return figures


def section_physics(quick: bool) -> Figures:
    """ms per mj_step of the pouring scene at rest after settling, and MuJoCo's timer breakdown."""
    import mujoco
    import numpy as np

    from vlbc.compiler.compile import compile_spec
    from vlbc.compiler.spec_loader import load_spec
    from vlbc.robots.description import load_robot
    from vlbc.runtime.sim.physics import Simulation
    from vlbc.runtime.sim.tasks.registry import make_task

    tree = compile_spec(load_spec(POURING))
    task = make_task(tree.task)
    sim = Simulation(
        load_robot(tree.robot), task.build_scene(task.sample_placement(np.random.default_rng(101), "id"))
    )
    m, d = sim.model, sim.data
    override_opt(m)
    mujoco.mj_step(m, d, nstep=150)  # the spheres settle in the bottle
    sig = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(m, sig))
    mujoco.mj_getState(m, d, state, sig)
    n = 200 if quick else 500

    def run(timed: bool) -> Figures:
        mujoco.mj_setState(m, d, state, sig)
        for i in range(len(d.timer)):
            d.timer[i].duration, d.timer[i].number = 0.0, 0
        sums = dict.fromkeys(("contacts", "constraint_rows", "solver_iters_all_islands"), 0.0)
        sums["largest_island_solver_iters"] = sums["largest_island_dofs"] = 0.0
        mujoco.set_mjcb_time(time.perf_counter if timed else None)
        t0 = time.perf_counter()
        try:
            for _ in range(n):
                mujoco.mj_step(m, d)
                islands = max(1, d.nisland)
                largest = int(np.argmax(d.island_nv[:islands])) if d.nisland else 0
                sums["contacts"] += d.ncon
                sums["constraint_rows"] += d.nefc
                sums["solver_iters_all_islands"] += float(np.sum(d.solver_niter[:islands]))
                sums["largest_island_solver_iters"] += float(d.solver_niter[largest])
                sums["largest_island_dofs"] += float(d.island_nv[largest]) if d.nisland else float(m.nv)
        finally:
            mujoco.set_mjcb_time(None)
        return {"ms_per_step": 1000 * (time.perf_counter() - t0) / n} | {k: v / n for k, v in sums.items()}

    walls = [run(timed=False)["ms_per_step"] for _ in range(3)]
    figures = run(timed=True)  # MuJoCo's timers run only with a time callback, which costs a little
    figures["ms_per_step"] = statistics.median(walls)
    step_s = d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].duration
    for name in (
        "POS_COLLISION",
        "POS_MAKE",
        "CONSTRAINT",
        "POS_KINEMATICS",
        "VELOCITY",
        "ACTUATION",
        "ADVANCE",
    ):
        share = d.timer[int(getattr(mujoco.mjtTimer, f"mjTIMER_{name}"))].duration / step_s
        figures[f"share_{name.lower()}"] = share
    figures["timestep_ms"] = 1000 * m.opt.timestep
    figures["solver_max_iters"] = m.opt.iterations
    sim.close()
    return figures


def section_eval(quick: bool) -> Figures:
    """Wall seconds of ``vlbc eval`` of plugpen (oracle) with 1 and 2 workers, and the speed-up."""
    trials = 4 if quick else 8
    figures: Figures = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-m", "vlbc.runtime.cli", "eval", str(PLUGPEN), "--trials", str(trials)]
            cmd += ["--seed", "100", "--workers", str(workers), "--perception", "oracle", "-q"]
            t0 = time.perf_counter()
            subprocess.run(cmd, capture_output=True, text=True, cwd=tmp, check=True)
            figures[f"eval_{workers}w_s"] = time.perf_counter() - t0
    figures["speedup_1_to_2"] = figures["eval_1w_s"] / figures["eval_2w_s"]
    figures["episodes"] = trials
    return figures


P1_TASKS = [
    "pouring",
    "handover",
    "inserting",
    "pressing",
    "unscrew",
    "plugpen",
    "tool-use-funnel",
    "reorient+unscrew",
    "unscrew+pouring",
    "tool-use-scoop",
]
PRIMARY_TASKS = ["pouring", "handover", "inserting", "pressing", "unscrew", "plugpen"]
P2_TASKS = ["reorient", "upright", "flatting", "flipping", "place_bottle_mug", "place_fork_spoon"]
PROTOCOL: tuple[tuple[str, tuple[str, ...], int, int, int, str], ...] = (
    # (table, tasks, vlbiman cells and replay cells per task, trials per cell, perception)
    ("Table B, oracle (ID/OOD x vlbiman/replay)", tuple(P1_TASKS), 2, 2, 25, "oracle"),
    ("Table B, realistic (ID/OOD, vlbiman)", tuple(P1_TASKS), 2, 0, 25, "realistic"),
    ("interference K = 1..5 and 4 ablation rows", tuple(PRIMARY_TASKS), 9, 0, 10, "realistic"),
    ("ablations (benchmarks/ablations.sh)", tuple(PRIMARY_TASKS), 11, 0, 10, "realistic"),
    (
        "Table C rearrangement (ID/OOD x vlbiman/replay, +interference 1)",
        tuple(P2_TASKS),
        4,
        2,
        25,
        "realistic",
    ),
    ("long-duration: 20 trials and the 200-trial soak", ("reorient",), 1, 0, 220, "realistic"),
    ("--fault slip with and without recovery", tuple(PRIMARY_TASKS), 2, 0, 25, "realistic"),
)
"""The protocol of docs/results.md's tables, as episode counts (the tables' own commands)."""


def section_protocol(quick: bool) -> Figures:
    """Episodes of the whole protocol and its estimated wall time on 2 workers, from published timings.

    Running the protocol takes hours, so this section does not run it: it multiplies each
    table's episode count by the median wall time of that task's published episodes of that
    method under that perception (every eval JSON under docs/results; they ran 2 workers on a
    shared machine, so each episode's wall time includes its share of the contention) and
    divides by 2 workers (perfect scaling).
    """
    del quick
    walls = _published_walls(REPO / "docs" / "results")
    figures: Figures = {}
    total_s = 0.0
    for i, (_, tasks, full, replay, trials, perception) in enumerate(PROTOCOL):
        table_s = sum(
            trials * (full * _median_wall(walls, task, perception, "vlbiman") + replay * _replay(walls, task))
            for task in tasks
        )
        figures[f"table_{i}_episodes"] = float(len(tasks) * (full + replay) * trials)
        figures[f"table_{i}_min_on_2_workers"] = table_s / 2.0 / 60.0
        total_s += table_s
    figures["protocol_episodes"] = sum(v for k, v in figures.items() if k.endswith("_episodes"))
    figures["protocol_min_on_2_workers"] = total_s / 2.0 / 60.0
    figures["goal_min"] = 60.0
    return figures


def _published_walls(root: Path) -> dict[tuple[str, str, str], list[float]]:
    """Wall seconds of every published episode by (task, perception, method)."""
    walls: dict[tuple[str, str, str], list[float]] = {}
    for path in sorted(root.rglob("*.json")):
        try:
            cells = json.loads(path.read_text()).get("cells", [])
        except (json.JSONDecodeError, AttributeError):
            continue
        for cell in cells if isinstance(cells, list) else []:
            if not isinstance(cell, dict):
                continue
            key = (str(cell.get("task")), str(cell.get("perception", "oracle")), str(cell.get("method")))
            for episode in cell.get("episodes", []):
                if isinstance(episode, dict) and "wall_s" in episode:
                    walls.setdefault(key, []).append(float(episode["wall_s"]))
    return walls


def _median_wall(
    walls: dict[tuple[str, str, str], list[float]], task: str, perception: str, method: str
) -> float:
    """The median published wall time of a task's episodes (the other perception's if none)."""
    for other in (perception, "realistic", "oracle"):
        if walls.get((task, other, method)):
            return statistics.median(walls[(task, other, method)])
    raise KeyError(f"no published {method} episode of {task}")


def _replay(walls: dict[tuple[str, str, str], list[float]], task: str) -> float:
    """A replay episode's published median wall time; a vlbiman one's where no replay was published."""
    try:
        return _median_wall(walls, task, "realistic", "replay")
    except KeyError:
        return _median_wall(walls, task, "oracle", "vlbiman")


def section_interference(quick: bool) -> Figures:
    """Median ms of one injector update before its strike, and of one footprint of reorient's bottle."""
    from vlbc.compiler.compile import compile_spec
    from vlbc.compiler.spec_loader import load_spec
    from vlbc.runtime.evaluation.episode import EpisodeConfig, _setup

    repeats = 50 if quick else 200
    tree = compile_spec(load_spec(REPO / "specs" / "reorient.yaml"))
    ep = _setup(tree, EpisodeConfig(seed=101, interference=1), None, ())
    assert ep.injector is not None
    updates, footprints = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        ep.injector.update(ep.sim)  # the arm at rest: nothing is due
        t1 = time.perf_counter()
        with ep.sim.privileged("interference"):
            ep.sim.footprint_xy("bottle")
        footprints.append(1000 * (time.perf_counter() - t1))
        updates.append(1000 * (t1 - t0))
    assert not ep.injector.events, "the injector struck at rest"
    ep.sim.close()
    return {"injector_update_ms": statistics.median(updates), "footprint_ms": statistics.median(footprints)}


RUNNERS: dict[str, Callable[[bool], Figures]] = {
    "skill": section_skill,
    "first_tick": section_first_tick,
    "episode": section_episode,
    "physics": section_physics,
    "eval": section_eval,
    "protocol": section_protocol,
    "interference": section_interference,
}


# -- running and printing ---------------------------------------------------------------------------


def run_section_in(python: str, name: str, quick: bool, opt: dict[str, float]) -> tuple[Figures, str]:
    """One section's figures in a fresh process of ``python`` with MuJoCo overrides ``opt``, and its notes."""
    cmd = [python, str(Path(__file__).resolve()), "--emit", name] + (["--quick"] if quick else [])
    cmd += [f"--opt={k}={v}" for k, v in opt.items()]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    figures: Figures = json.loads(out.stdout.strip().splitlines()[-1])
    return figures, out.stderr.strip()


def paired(names: list[str], other: str, rounds: int, quick: bool) -> None:
    """Each section in turn in this and the other interpreter, ``rounds`` times; medians and ratios."""
    what_if = f", MuJoCo options overridden: {MODEL_OPT}" if MODEL_OPT else ""
    print(f"A: {sys.executable} ({checkout()}{what_if})")
    here = str(Path(__file__).resolve().parent)
    probe = f"import sys; sys.path.insert(0, {here!r}); import bench_speed as b; print(b.checkout())"
    other_checkout = subprocess.run([other, "-c", probe], capture_output=True, text=True).stdout.strip()
    print(f"B: {other} ({other_checkout})")
    for name in names:
        runs: dict[str, list[Figures]] = {"A": [], "B": []}
        for _ in range(rounds):
            for label, python, opt in (("A", sys.executable, MODEL_OPT), ("B", other, {})):
                figures, notes = run_section_in(python, name, quick, opt)
                runs[label].append(figures)
                for line in notes.splitlines():
                    if line.strip().startswith("["):
                        print(f"  {label} {line.strip()}")
        print(f"{name} (median of {rounds} paired rounds, A B A B ...)")
        print(f"  {'figure':40s} {'A':>10s} {'B':>10s} {'A/B':>7s}")
        for key in runs["A"][0]:
            a = statistics.median(r[key] for r in runs["A"])
            b = (
                statistics.median(r[key] for r in runs["B"] if key in r)
                if key in runs["B"][0]
                else float("nan")
            )
            ratio = a / b if b else float("nan")
            print(f"  {key:40s} {a:10.3f} {b:10.3f} {ratio:7.2f}")


def main() -> None:
    """Parse arguments, print the machine, run the sections."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick", action="store_true", help="fewer repeats, oracle episode only, 2 eval trials"
    )
    parser.add_argument("--sections", default=",".join(SECTIONS), help=f"comma list of {', '.join(SECTIONS)}")
    parser.add_argument(
        "--vs", metavar="PYTHON", help="pair every section against another checkout's interpreter"
    )
    parser.add_argument("--rounds", type=int, default=3, help="paired rounds per section with --vs")
    parser.add_argument(
        "--opt",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="what-if: override a MuJoCo option (e.g. iterations=30) in the episode and physics sections",
    )
    parser.add_argument("--emit", choices=SECTIONS, help=argparse.SUPPRESS)  # one section's figures as JSON
    args = parser.parse_args()
    for item in args.opt:
        name, _, value = item.partition("=")
        MODEL_OPT[name] = float(value)
    if args.emit:
        print(json.dumps(RUNNERS[args.emit](args.quick)))
        return
    names = [n.strip() for n in args.sections.split(",") if n.strip()]
    bad = [n for n in names if n not in SECTIONS]
    if bad:
        parser.error(f"unknown section(s) {bad}; valid: {', '.join(SECTIONS)}")
    for key, value in machine().items():
        print(f"{key}: {value}")
    if args.vs:
        paired(names, args.vs, args.rounds, args.quick)
    else:
        for name in names:
            print(name)
            for key, value in RUNNERS[name](args.quick).items():
                print(f"  {key:40s} {value:10.3f}")
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
