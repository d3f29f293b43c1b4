"""The demo's first frame perceived like the run's frames (vlbc.runtime.perception.demo_view)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vlbc.compiler.demo import Demo
from vlbc.runtime.perception.anchors import compute_anchor
from vlbc.runtime.perception.demo_view import DemoStereoError, demo_observation
from vlbc.runtime.perception.stereo import StereoParams


def test_exact_depth_uses_the_recorded_depth_image(pouring_demo: Demo) -> None:
    obs = demo_observation(pouring_demo.frame0, None)
    np.testing.assert_array_equal(obs.depth_m, pouring_demo.frame0.depth_m)
    assert obs.stereo_errors is None


def test_stereo_depth_matches_the_recorded_pair(pouring_demo: Demo) -> None:
    frame0 = pouring_demo.frame0
    obs = demo_observation(frame0, StereoParams())
    assert obs.stereo_errors is not None
    workspace = frame0.depth_m < 1.5  # (H, W) the table and the objects on it
    matched = workspace & (obs.depth_m > 0)
    assert matched.sum() > 0.85 * workspace.sum()
    assert np.median(np.abs(obs.depth_m[matched] - frame0.depth_m[matched])) < 0.008


def test_stereo_anchor_of_the_demo_lies_near_the_exact_one(pouring_demo: Demo) -> None:
    frame0 = pouring_demo.frame0
    mask = frame0.masks["bottle"]
    exact = compute_anchor(mask, demo_observation(frame0, None), "centroid", False, prompt="bottle")
    stereo = compute_anchor(
        mask, demo_observation(frame0, StereoParams()), "centroid", False, prompt="bottle"
    )
    assert np.linalg.norm(stereo.position_m - exact.position_m) < 0.01


def test_stereo_without_a_recorded_pair_names_the_demo_and_the_ways_out(pouring_demo: Demo) -> None:
    frame0 = dataclasses.replace(pouring_demo.frame0, right_rgb=None, stereo_baseline_m=None)
    with pytest.raises(DemoStereoError) as info:
        demo_observation(frame0, StereoParams(), "specs/old_demo.npz")
    message = str(info.value)
    assert (
        "specs/old_demo.npz" in message and "vlbc demo record" in message and "--perception oracle" in message
    )
