"""The scripted teacher records a demo that the compiler accepts."""

from __future__ import annotations

import numpy as np

from vlbc.compiler.demo import Demo
from vlbc.robots.description import load_robot
from vlbc.runtime.sim.demo_recorder import record_demo
from vlbc.runtime.sim.tasks.registry import make_task


def test_recorded_pouring_demo_matches_the_shipped_one(pouring_demo: Demo) -> None:
    task = make_task("pouring")
    demo = record_demo(task, load_robot("p1"), task.demo_script)
    assert demo.fps == 10.0
    assert demo.n_frames == pouring_demo.n_frames
    for arm in ("left", "right"):
        assert demo.gripper_closed[arm].any() and not demo.gripper_closed[arm][0]
        np.testing.assert_allclose(demo.ee_pos_m[arm], pouring_demo.ee_pos_m[arm], atol=1e-3)
    assert set(demo.frame0.masks) == {"bottle", "mug"}
    assert demo.frame0.right_rgb is not None and pouring_demo.frame0.right_rgb is not None
    np.testing.assert_array_equal(demo.frame0.right_rgb, pouring_demo.frame0.right_rgb)
    assert demo.frame0.stereo_baseline_m == pouring_demo.frame0.stereo_baseline_m == 0.12
    # the fingers' measured opening: fully open before each grasp, on the object after it
    assert demo.gripper_opening_m is not None and pouring_demo.gripper_opening_m is not None
    for arm, object_width_m in (("right", 0.060), ("left", 0.080)):  # the bottle, the mug's body
        opening_m = demo.gripper_opening_m[arm]
        closed = demo.gripper_closed[arm]
        assert opening_m[0] > 0.1
        assert np.median(opening_m[closed]) > object_width_m
        np.testing.assert_allclose(opening_m, pouring_demo.gripper_opening_m[arm], atol=2e-3)
