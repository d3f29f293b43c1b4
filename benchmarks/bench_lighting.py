"""What each ``--lighting`` condition does to the images and the stereo depth of one scene.

Run: ``python benchmarks/bench_lighting.py [--task pouring] [--seeds 100,101] [--images DIR]``.
For each seed it sets out the task's objects as an episode of that seed would, lets them
settle, and for each lighting condition prints, from the scene camera:

- ``mean_rgb``: the mean 8-bit value of the left colour frame (what the sensor records, noise
  included) and its ratio to ``normal``'s;
- ``table_p95/p5``: the ratio of the 95th to the 5th percentile of the grey level of the
  table's pixels (how uneven the light on the table is);
- ``valid``: per task object, the fraction of its visible pixels with a valid SGBM depth;
- ``err_mm``: the median absolute error of those depths against the renderer's exact depth;
- ``anchor_mm``: how far the centroid anchor from the stereo depth lies from the one the same
  (exact) mask gives with the renderer's exact depth: what the depth alone moves the anchor by.

With ``--images DIR`` it writes ``<task>_<lighting>_rgb.png`` and ``<task>_<lighting>_depth.png``
(the stereo depth, 0.5 to 1.5 m as grey, black where invalid) of the first seed, halved in size.
The object pixels come from the segmentation render: a measurement, not the runtime's view.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import argparse
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.robots.description import load_robot
from vlbc.runtime.perception.anchors import compute_anchor
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.perception.stereo import StereoParams
from vlbc.runtime.sim.lighting import LIGHTINGS, lighting_for, noise_rng
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.robot import MujocoRobot
from vlbc.runtime.sim.tasks.registry import make_task

CAMERA = "scene"
SETTLE_S = 0.3
DEPTH_RANGE_M = (0.5, 1.5)


def measure(task_name: str, seed: int, lighting: str, images: Path | None) -> dict[str, object]:
    """The figures of one (task, seed, lighting); writes the images when ``images`` is given."""
    task = make_task(task_name)
    placement = task.sample_placement(np.random.default_rng(seed), "id")
    sim = Simulation(load_robot("p1"), task.build_scene(placement), lighting_for(lighting, seed))
    try:
        sim.step(SETTLE_S)
        light = sim.lighting
        robot = MujocoRobot(sim, StereoParams(), noise=light.noise, noise_rng=noise_rng(seed))
        obs = robot.observe(CAMERA, with_rgb=True)
        assert obs.rgb is not None
        truth_m = sim.render_depth(CAMERA)
        body_ids = sim.render_body_ids(CAMERA)
        table = body_ids == sim.model.geom_bodyid[sim.model.geom("table").id]
        grey = cv2.cvtColor(obs.rgb, cv2.COLOR_RGB2GRAY).astype(np.float64)
        p5, p95 = np.percentile(grey[table], [5, 95]) if table.any() else (np.nan, np.nan)
        valid: dict[str, float] = {}
        err_mm: dict[str, float] = {}
        anchor_mm: dict[str, float] = {}
        exact = replace(obs, depth_m=truth_m, stereo_errors=None)
        for body in task.build_scene(placement).bodies:
            pixels = body_ids == sim.body_id(body.name)
            if not pixels.any():
                continue
            ok = pixels & (obs.depth_m > 0)
            valid[body.name] = float(ok.sum() / pixels.sum())
            err_mm[body.name] = (
                float(np.median(np.abs(obs.depth_m[ok] - truth_m[ok])) * 1000) if ok.any() else np.nan
            )
            anchor_mm[body.name] = _anchor_shift_mm(pixels, obs, exact)
        if images is not None:
            _write_images(images, task_name, lighting, obs.rgb, obs.depth_m)
        return {
            "mean_rgb": float(obs.rgb.mean()),
            "table_ratio": float(p95 / max(p5, 1.0)),
            "valid": valid,
            "err_mm": err_mm,
            "anchor_mm": anchor_mm,
            "kelvin": light.kelvin,
            "shadow_lights": sum(lt.castshadow for lt in light.lights),
        }
    finally:
        sim.close()


def _anchor_shift_mm(pixels: NDArray[np.bool_], stereo: CameraObservation, exact: CameraObservation) -> float:
    """The distance (mm) between the centroid anchors of one mask in the stereo and the exact depth."""
    try:
        a = compute_anchor(pixels, stereo, "centroid", False).position_m
        b = compute_anchor(pixels, exact, "centroid", False).position_m
    except ObjectLostError:
        return float("nan")
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) * 1000)


def _write_images(
    folder: Path, task: str, lighting: str, rgb: NDArray[np.uint8], depth_m: NDArray[np.float32]
) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    half = (rgb.shape[1] // 2, rgb.shape[0] // 2)
    bgr = cv2.cvtColor(cv2.resize(rgb, half, interpolation=cv2.INTER_AREA), cv2.COLOR_RGB2BGR)
    cv2.imwrite(str(folder / f"{task}_{lighting}_rgb.png"), bgr)
    near, far = DEPTH_RANGE_M
    scaled = np.clip((far - depth_m) / (far - near), 0.0, 1.0) * 205 + 50  # near: light
    grey = np.where(depth_m > 0, scaled, 0).astype(np.uint8)
    cv2.imwrite(
        str(folder / f"{task}_{lighting}_depth.png"), cv2.resize(grey, half, interpolation=cv2.INTER_NEAREST)
    )


def main() -> None:
    """Print the figures of every lighting condition on the given seeds."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="pouring")
    parser.add_argument("--seeds", default="100")
    parser.add_argument("--images", type=Path, default=None)
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    for n, seed in enumerate(seeds):
        base = None
        for lighting in LIGHTINGS:
            m = measure(args.task, seed, lighting, args.images if n == 0 else None)
            base = m["mean_rgb"] if base is None else base
            assert isinstance(base, float) and isinstance(m["mean_rgb"], float)
            valid = " ".join(f"{k}={v:.2f}" for k, v in m["valid"].items())  # type: ignore[attr-defined]
            err = " ".join(f"{k}={v:.1f}" for k, v in m["err_mm"].items())  # type: ignore[attr-defined]
            shift = " ".join(f"{k}={v:.1f}" for k, v in m["anchor_mm"].items())  # type: ignore[attr-defined]
            kelvin = f" {m['kelvin']:.0f} K" if m["kelvin"] else ""
            print(
                f"{args.task} seed {seed} {lighting:7s} mean_rgb={m['mean_rgb']:6.1f}"
                f" (x{m['mean_rgb'] / base:.2f}) table_p95/p5={m['table_ratio']:.1f}"
                f" shadow_lights={m['shadow_lights']}{kelvin} | valid {valid} | err_mm {err}"
                f" | anchor_mm {shift}",
                flush=True,
            )


if __name__ == "__main__":
    main()
