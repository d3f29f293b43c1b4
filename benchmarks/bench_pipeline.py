"""Speed of the pipeline: one SC skill at n = 6, and an episode against raw MuJoCo stepping.

Run: ``python benchmarks/bench_pipeline.py [--repeats R] [--seed S]``. Prints, in
milliseconds (median over repeats), anchor extraction from a mask, adaptation
(Eq. 7 + Eq. 9), progressive IK over all waypoints (Eq. 8) and TOPP-RA timing for
the ``approach_bottle`` skill; then one full episode's wall time against the
wall time of stepping the same scene for the same number of physics steps.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import argparse
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.demo import load_demo
from vlbc.compiler.spec_loader import load_spec
from vlbc.robots.description import load_robot
from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode
from vlbc.runtime.motion.adaptation import adapt_pose, compensate, state_change
from vlbc.runtime.motion.kinematics import ArmKinematics, progressive_ik
from vlbc.runtime.motion.timing import time_path
from vlbc.runtime.perception.anchors import compute_anchor
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.registry import make_task
from vlbc.runtime.tree.context import demo_anchors, skill_pose

SPEC = Path(__file__).resolve().parents[1] / "specs" / "pouring.yaml"


def median_ms(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """The median wall time (ms) of ``repeats`` calls of ``fn``, and its last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append((time.perf_counter() - t0) * 1000)
    return statistics.median(times), out


@dataclass(frozen=True)
class SkillCase:
    """Everything the approach_bottle SC skill is re-composed from: one observation, its mask, the arm."""

    stages: dict[str, Callable[[Any], Any]]
    """Stage name -> the stage as a function of the previous stage's output, in order."""
    n: int
    sim: Simulation
    time_coarse: Callable[[Any, int], Any]
    """TOPP-RA of the IK stage's output with another ``min_gridpoints`` than the default."""


def skill_case(seed: int) -> SkillCase:
    """The approach_bottle skill of pouring.yaml on the scene of ``seed``, after 0.3 s of settling."""
    import numpy as np

    tree = compile_spec(load_spec(SPEC))
    skill = tree.skill("approach_bottle")
    obj = tree.object(skill.object)
    desc = load_robot(tree.robot)
    task = make_task(tree.task)
    sim = Simulation(desc, task.build_scene(task.sample_placement(np.random.default_rng(seed), "id")))
    sim.step(0.3)
    obs = sim.observe("scene")
    mask = SimGrounder(sim, task.labels, "scene").ground(obj.prompt, obs)
    demo = demo_anchors(tree, load_demo(Path(tree.demo_path)))[skill.name]
    kin = ArmKinematics(desc, "right")
    q0 = sim.arm_q("right")
    s = tree.settings
    n = s.interpolation_n
    vel, acc = desc.velocity_limits_rad_s * 0.5, desc.accel_limits_rad_s2 * 0.5

    def adapt(anchor: Any) -> Any:
        change = state_change(demo, anchor, s.geometry_m)
        return compensate(
            adapt_pose(change, skill_pose(skill, "right", -1)), s.compensation_base_m, s.compensation_z_m
        )

    stages: dict[str, Callable[[Any], Any]] = {
        "anchors": lambda _: compute_anchor(mask, obs, obj.anchor, obj.orientation),
        "adaptation": adapt,
        "ik": lambda goal: progressive_ik(kin, kin.fk(q0), goal, n, q0),
        "toppra": lambda path: time_path(np.vstack([q0, path]), vel, acc, desc.control_period_s),
    }

    def time_coarse(path: Any, min_gridpoints: int) -> Any:
        waypoints = np.vstack([q0, path])
        return time_path(waypoints, vel, acc, desc.control_period_s, min_gridpoints=min_gridpoints)

    return SkillCase(stages, n, sim, time_coarse)


def time_skill(case: SkillCase, repeats: int) -> tuple[dict[str, list[float]], dict[str, Any]]:
    """Per-repeat wall times (ms) of each stage and of the whole re-composition, and each stage's output.

    One warm-up pass first (caches that live for a whole process, e.g. toppra's constraint
    objects, are then warm as in every skill after an episode's first).
    """
    times: dict[str, list[float]] = {name: [] for name in (*case.stages, "total")}
    outputs: dict[str, Any] = {}
    for i in range(repeats + 1):
        out: Any = None
        total = 0.0
        for name, stage in case.stages.items():
            t0 = time.perf_counter()
            out = stage(out)
            dt = (time.perf_counter() - t0) * 1000
            outputs[name] = out
            total += dt
            if i:
                times[name].append(dt)
        if i:
            times["total"].append(total)
    return times, outputs


def bench_skill(repeats: int, seed: int) -> None:
    """Stage timings of the approach_bottle SC skill."""
    case = skill_case(seed)
    times, out = time_skill(case, repeats)
    case.sim.close()
    med = {name: statistics.median(t) for name, t in times.items()}
    n = case.n
    print(f"SC skill approach_bottle, n = {n}, median of {repeats}:")
    print(f"  anchors from mask     {med['anchors']:8.2f} ms  ({out['anchors'].n_points} points)")
    print(f"  adaptation (Eq. 7, 9) {med['adaptation']:8.3f} ms")
    print(f"  IK over {n} waypoints   {med['ik']:8.2f} ms")
    print(f"  TOPP-RA               {med['toppra']:8.2f} ms  (trajectory {out['toppra'].duration_s:.2f} s)")
    print(f"  total                 {med['total']:8.2f} ms (median of the per-repeat sums)")


def bench_episode(seed: int) -> None:
    """One episode's wall time against raw MuJoCo stepping of the same number of steps."""
    import numpy as np

    tree = compile_spec(load_spec(SPEC))
    result = run_episode(tree, EpisodeConfig(perception="oracle", seed=seed))
    desc = load_robot(tree.robot)
    task = make_task(tree.task)
    sim = Simulation(desc, task.build_scene(task.sample_placement(np.random.default_rng(seed), "id")))
    steps = round(result.sim_time_s / sim.model.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(sim.model, sim.data, nstep=steps)
    raw_s = time.perf_counter() - t0
    sim.close()
    verdict = "success" if result.success else "failure"
    print(f"episode seed {seed}: {verdict}, {result.sim_time_s:.2f} s simulated")
    print(f"  episode wall time     {result.wall_s:8.2f} s")
    print(f"  raw mj_step x {steps:<6d}  {raw_s:8.2f} s (robot at rest)")
    print(f"  ratio episode / raw   {result.wall_s / raw_s:8.2f}")


def main() -> None:
    """Parse arguments and run both benchmarks."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    cpu = platform.processor() or "cpu"
    py = platform.python_version()
    print(f"machine: {platform.machine()}, {cpu}, python {py}, mujoco {mujoco.__version__}")
    bench_skill(args.repeats, args.seed)
    bench_episode(args.seed)


if __name__ == "__main__":
    main()
