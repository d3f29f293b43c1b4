"""Depth from a calibrated, rectified stereo pair: OpenCV's semi-global block matching.

The paper's P1 sees the table through a third-person stereo RGB camera and
reconstructs a dense point cloud by stereo matching. This module is that step for
any rectified pair (a simulated one or a real camera's): grey images -> SGBM
disparity with the usual filtering (left-right consistency, uniqueness, speckle
removal, a median filter, a valid-range gate) -> z-depth in the left camera.

Conventions as :mod:`vlbc.runtime.perception.observation`: OpenCV camera frame,
z-depth in metres, 0 where matching gave no valid disparity.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.observation import StereoDepthErrors

DISPARITY_SCALE = 16.0
"""SGBM returns fixed-point disparities with four fractional bits."""


@dataclass(frozen=True)
class StereoParams:
    """SGBM matching and filtering parameters.

    Attributes:
        min_disparity_px: smallest disparity searched (the farthest depth seen).
        num_disparities_px: width of the disparity search range (a multiple of 16).
        block_size_px: odd matching window side.
        uniqueness_ratio_pct: the best match must beat the second by this margin.
        disp12_max_diff_px: left-right consistency tolerance.
        speckle_window_px: connected regions smaller than this are removed as speckles.
        speckle_range_px: disparity variation allowed inside one connected region.
        median_px: side of the median filter applied to the disparity: 3 or 5 (0: none).
        min_depth_m: nearer returns are discarded.
        max_depth_m: farther returns are discarded.
    """

    min_disparity_px: int = 32
    num_disparities_px: int = 48
    block_size_px: int = 5
    uniqueness_ratio_pct: int = 10
    disp12_max_diff_px: int = 1
    speckle_window_px: int = 100
    speckle_range_px: int = 2
    median_px: int = 3
    min_depth_m: float = 0.3
    max_depth_m: float = 3.0

    def __post_init__(self) -> None:
        if self.num_disparities_px <= 0 or self.num_disparities_px % 16:
            raise ValueError(
                f"num_disparities_px must be a positive multiple of 16, got {self.num_disparities_px}"
            )
        if self.block_size_px < 1 or self.block_size_px % 2 == 0:
            raise ValueError(f"block_size_px must be odd and positive, got {self.block_size_px}")
        if self.median_px not in (0, 3, 5):
            raise ValueError(f"median_px must be 0, 3 or 5 (OpenCV's 16-bit median), got {self.median_px}")


@dataclass(frozen=True)
class StereoRig:
    """A rectified pair: both cameras share the intrinsics; the right one sits ``baseline_m``
    along the left camera's +x axis.

    Attributes:
        K: (3, 3) intrinsics of the rectified images.
        baseline_m: distance between the optical centres.
    """

    K: NDArray[np.float64]
    baseline_m: float

    @property
    def focal_px(self) -> float:
        """Horizontal focal length in pixels."""
        return float(self.K[0, 0])

    def disparity_px(self, depth_m: float) -> float:
        """The disparity of a point at ``depth_m``."""
        return self.focal_px * self.baseline_m / depth_m


class StereoMatcher:
    """Semi-global block matching with filtering, for one rig.

    Args:
        rig: the rectified pair.
        params: matching and filtering parameters.
    """

    def __init__(self, rig: StereoRig, params: StereoParams | None = None) -> None:
        self.rig = rig
        self.params = params if params is not None else StereoParams()

    @cached_property
    def _sgbm(self) -> cv2.StereoSGBM:
        p = self.params
        channels_area = p.block_size_px**2
        return cv2.StereoSGBM.create(
            minDisparity=p.min_disparity_px,
            numDisparities=p.num_disparities_px,
            blockSize=p.block_size_px,
            P1=8 * channels_area,
            P2=32 * channels_area,
            disp12MaxDiff=p.disp12_max_diff_px,
            uniquenessRatio=p.uniqueness_ratio_pct,
            speckleWindowSize=p.speckle_window_px,
            speckleRange=p.speckle_range_px,
            mode=cv2.StereoSGBM_MODE_SGBM_3WAY,
        )

    @property
    def depth_errors(self) -> StereoDepthErrors:
        """Where this matcher's depth is unreliable: a depth jump drags the nearer depth up to
        half a block plus half the median filter across it."""
        p = self.params
        return StereoDepthErrors(edge_window_px=p.block_size_px // 2 + p.median_px // 2)

    def disparity_px(self, left_rgb: NDArray[np.uint8], right_rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
        """Filtered disparity (H, W) in pixels of the left image; NaN where invalid."""
        left, right = _grey(left_rgb), _grey(right_rgb)
        raw = self._sgbm.compute(left, right)  # (H, W) int16, fixed point
        invalid = raw < self.params.min_disparity_px * DISPARITY_SCALE
        if self.params.median_px:
            raw = cv2.medianBlur(raw, self.params.median_px)
            invalid |= raw < self.params.min_disparity_px * DISPARITY_SCALE
        disparity = raw.astype(np.float32) / DISPARITY_SCALE
        disparity[invalid] = np.nan
        return disparity

    def depth_m(self, left_rgb: NDArray[np.uint8], right_rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
        """Z-depth (H, W) in metres in the left camera; 0 where there is no valid match.

        Equal to :func:`depth_from_disparity` of :meth:`disparity_px`, computed on the
        fixed-point disparity in fewer passes over the image.
        """
        p = self.params
        raw = self._sgbm.compute(_grey(left_rgb), _grey(right_rgb))  # (H, W) int16, fixed point
        lowest = p.min_disparity_px * DISPARITY_SCALE
        invalid = raw < lowest
        if p.median_px:
            raw = cv2.medianBlur(raw, p.median_px)
            invalid |= raw < lowest
        scaled = np.float32(self.rig.focal_px * self.rig.baseline_m * DISPARITY_SCALE)
        # fixed point: depth = f b / (raw / 16); a raw disparity below the lowest one is invalid anyway
        depth = scaled / np.maximum(raw, np.int16(lowest)).astype(np.float32)
        invalid |= (depth < p.min_depth_m) | (depth > p.max_depth_m)
        depth[invalid] = 0.0
        return depth


def depth_from_disparity(
    disparity_px: NDArray[np.float32], rig: StereoRig, params: StereoParams
) -> NDArray[np.float32]:
    """``f * b / d`` where the disparity is valid and the depth in range; 0 elsewhere."""
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = (rig.focal_px * rig.baseline_m / disparity_px).astype(np.float32)
    keep = np.isfinite(depth) & (depth >= params.min_depth_m) & (depth <= params.max_depth_m)
    return np.where(keep, depth, np.float32(0.0))


def _grey(rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
    return np.asarray(cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY), dtype=np.uint8)
