"""Stereo depth: SGBM on synthetic rectified pairs with known disparities."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vlbc.runtime.perception.stereo import StereoMatcher, StereoParams, StereoRig, depth_from_disparity

K = np.array([[460.0, 0.0, 160.0], [0.0, 460.0, 120.0], [0.0, 0.0, 1.0]])
RIG = StereoRig(K=K, baseline_m=0.12)


def _texture(height: int, width: int, seed: int) -> np.ndarray:
    noise = np.random.default_rng(seed).integers(0, 256, size=(height, width), dtype=np.uint8)
    return cv2.GaussianBlur(noise, (3, 3), 0.8)


def _pair(disparity_px: np.ndarray, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Left and right RGB images (H, W, 3) of a textured scene with integer disparities (H, W)."""
    height, width = disparity_px.shape
    left = _texture(height, width, seed)
    cols = np.arange(width)[None, :] - disparity_px  # right pixel u_r = u_l - d
    right = np.zeros_like(left)
    for v in range(height):
        keep = cols[v] >= 0
        right[v, cols[v][keep]] = left[v, keep]
    return np.repeat(left[..., None], 3, axis=2), np.repeat(right[..., None], 3, axis=2)


def test_a_fronto_parallel_plane_comes_back_at_its_depth() -> None:
    depth_true_m = 1.2
    d = round(RIG.disparity_px(depth_true_m))
    left, right = _pair(np.full((240, 320), d, dtype=int))
    depth = StereoMatcher(RIG).depth_m(left, right)
    inner = depth[20:-20, 120:-20]  # (H', W') away from the unmatched left border
    valid = inner > 0
    assert valid.mean() > 0.95
    assert np.median(inner[valid]) == pytest.approx(RIG.focal_px * RIG.baseline_m / d, abs=0.01)


def test_a_near_box_in_front_of_a_far_plane_keeps_its_edges() -> None:
    disparity = np.full((240, 320), 40, dtype=int)
    disparity[80:160, 150:250] = 60  # (80, 100) box nearer the camera
    left, right = _pair(disparity, seed=1)
    depth = StereoMatcher(RIG).depth_m(left, right)
    box, plane = depth[90:150, 170:240], depth[20:60, 150:300]
    assert np.median(box[box > 0]) == pytest.approx(RIG.focal_px * RIG.baseline_m / 60, abs=0.01)
    assert np.median(plane[plane > 0]) == pytest.approx(RIG.focal_px * RIG.baseline_m / 40, abs=0.02)


def test_a_textureless_image_gives_no_depth_rather_than_a_wrong_one() -> None:
    flat = np.full((240, 320, 3), 128, dtype=np.uint8)
    depth = StereoMatcher(RIG).depth_m(flat, flat)
    assert (depth > 0).mean() < 0.05


def test_depths_outside_the_valid_range_are_dropped() -> None:
    params = StereoParams(min_depth_m=0.5, max_depth_m=2.0)
    disparity = np.array([[RIG.disparity_px(0.4), RIG.disparity_px(1.0), RIG.disparity_px(2.5), np.nan]])
    depth = depth_from_disparity(disparity.astype(np.float32), RIG, params)
    assert depth.tolist() == [[0.0, pytest.approx(1.0, abs=1e-6), 0.0, 0.0]]


@pytest.mark.parametrize(
    ("field", "value"), [("num_disparities_px", 40), ("block_size_px", 4), ("median_px", 7)]
)
def test_invalid_matcher_parameters_are_refused(field: str, value: int) -> None:
    with pytest.raises(ValueError, match=field):
        StereoParams(**{field: value})
