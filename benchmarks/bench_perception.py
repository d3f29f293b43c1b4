"""Per-frame cost of perception at the camera resolution: oracle against realistic.

Run: ``python benchmarks/bench_perception.py [--repeats R]``. On the pouring demo scene
it prints, in milliseconds (median over repeats), each stage of one observation + one
grounding + one anchor, for both perception modes:

- oracle: depth-buffer render, segmentation render, anchor;
- realistic: left + right colour renders, SGBM depth, segmentation render + the segmenter
  error model, anchor.

The budget of the issue is 30 ms per frame for what realistic perception adds on top of
rendering the images (the renders stand in for the camera driver, which a real
system does not pay for in software): ``SGBM + error model``.

``--compare`` also times SGBM with the previous disparity range (16-80 px, 0.69-3.46 m)
against the current one, interleaved call by call so that a loaded machine slows both alike.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import argparse
import dataclasses
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from bench_pipeline import median_ms  # run as a script: benchmarks/ is on the path

from vlbc.robots.description import load_robot
from vlbc.runtime.perception.anchors import compute_anchor
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.perception.stereo import StereoMatcher, StereoParams, StereoRig
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.mask_errors import MaskErrorModel
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.registry import make_task

CAMERA = "scene"
PREVIOUS_RANGE = {"min_disparity_px": 16, "num_disparities_px": 64}


def interleaved_median_ms(fns: dict[str, Callable[[], Any]], repeats: int) -> dict[str, float]:
    """The median wall time (ms) of each function, calling them in turn ``repeats`` times."""
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[name].append((time.perf_counter() - t0) * 1000)
    return {name: statistics.median(t) for name, t in times.items()}


def _scene() -> Simulation:
    task = make_task("pouring")
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(0.3)
    return sim


def bench(repeats: int, compare: bool = False) -> None:
    """Print the stage timings of both modes."""
    sim = _scene()
    labels = make_task("pouring").labels
    cam = sim.description.camera(CAMERA)
    pair = sim.description.stereo_partner(CAMERA)
    assert pair is not None, "the P1 rig has a stereo pair"
    right, baseline_m = pair
    matcher = StereoMatcher(StereoRig(cam.intrinsics, baseline_m), StereoParams())
    oracle = SimGrounder(sim, labels, CAMERA)
    realistic = SimGrounder(sim, labels, CAMERA, rng=np.random.default_rng(0), errors=MaskErrorModel())

    rows: list[tuple[str, float]] = []
    t, depth = median_ms(lambda: sim.render_depth(CAMERA), repeats)
    rows.append(("oracle: depth render", t))
    obs = CameraObservation(depth, cam.intrinsics, cam.T_world_cam, sim.time_s)
    t, mask = median_ms(lambda: oracle.ground("the mug", obs), repeats)
    rows.append(("oracle: segmentation render (grounding)", t))
    t, _ = median_ms(lambda: compute_anchor(mask, obs, "centroid", True, prompt="mug"), repeats)
    rows.append(("oracle: anchor", t))

    t, images = median_ms(lambda: (sim.render_rgb(CAMERA), sim.render_rgb(right.name)), repeats)
    rows.append(("realistic: left + right colour renders", t))
    t_sgbm, stereo_depth = median_ms(lambda: matcher.depth_m(*images), repeats)
    rows.append(("realistic: SGBM depth + filtering", t_sgbm))
    t_seg, _ = median_ms(lambda: sim.render_body_ids(CAMERA), repeats)
    t_ground, mask_r = median_ms(lambda: realistic.ground("the mug", obs), repeats)
    rows.append(("realistic: segmentation render + error model", t_ground))
    obs_r = CameraObservation(stereo_depth, cam.intrinsics, cam.T_world_cam, sim.time_s)
    t, _ = median_ms(lambda: compute_anchor(mask_r, obs_r, "centroid", True, prompt="mug"), repeats)
    rows.append(("realistic: anchor", t))

    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {cam.width}x{cam.height}")
    for name, ms in rows:
        print(f"{name:48s} {ms:7.1f} ms")
    added = t_sgbm + max(t_ground - t_seg, 0.0)
    print(f"{'realistic adds (SGBM + error model)':48s} {added:7.1f} ms  (budget 30 ms)")
    if compare:
        previous = StereoMatcher(matcher.rig, dataclasses.replace(StereoParams(), **PREVIOUS_RANGE))
        fns = {"current": lambda: matcher.depth_m(*images), "previous": lambda: previous.depth_m(*images)}
        for name, ms in interleaved_median_ms(fns, repeats).items():
            print(f"{'SGBM depth, interleaved, ' + name + ' range':48s} {ms:7.1f} ms")
    sim.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--compare", action="store_true", help="time SGBM ranges")
    args = parser.parse_args()
    bench(args.repeats, args.compare)


if __name__ == "__main__":
    main()
