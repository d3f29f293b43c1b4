"""Lifting masked depth pixels to world points and projecting world points to pixels."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.observation import CameraObservation

Array = NDArray[np.float64]


def _check_mask(mask: NDArray[np.bool_], observation: CameraObservation) -> None:
    if mask.shape != observation.depth_m.shape:
        raise ValueError(f"mask shape {mask.shape} differs from the depth image {observation.depth_m.shape}")


def backproject(uv_px: Array, depth_m: Array, observation: CameraObservation) -> Array:
    """World points (N, 3) of pixels (N, 2) ``(u, v)`` at z-depths (N,)."""
    K = observation.K
    z = np.asarray(depth_m, dtype=np.float64)  # (N,)
    x = (uv_px[:, 0] - K[0, 2]) * z / K[0, 0]
    y = (uv_px[:, 1] - K[1, 2]) * z / K[1, 1]
    points_cam = np.column_stack([x, y, z])  # (N, 3)
    T = observation.T_world_cam
    return points_cam @ T[:3, :3].T + T[:3, 3]


def rays_to_plane(uv_px: Array, plane_z_m: float, observation: CameraObservation) -> Array:
    """World points (N, 3) where the camera rays of pixels (N, 2) ``(u, v)`` meet the plane ``z = plane_z_m``.

    No depth is used: the points follow from the calibration alone (rays parallel to the plane,
    which a camera looking down at the table does not have for its pixels, give non-finite points).
    """
    K, T = observation.K, observation.T_world_cam
    d_cam = np.column_stack(
        [(uv_px[:, 0] - K[0, 2]) / K[0, 0], (uv_px[:, 1] - K[1, 2]) / K[1, 1], np.ones(len(uv_px))]
    )  # (N, 3) ray directions in the camera frame, unit z
    d_world = d_cam @ T[:3, :3].T  # (N, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (plane_z_m - T[2, 3]) / d_world[:, 2]  # (N,)
    return T[:3, 3] + s[:, None] * d_world


def reliable_depth(observation: CameraObservation) -> NDArray[np.bool_]:
    """(H, W) True where a depth pixel can be lifted: valid and, for stereo depth, not on the
    near side of a depth jump (see :class:`~vlbc.runtime.perception.observation.StereoDepthErrors`).
    """
    valid = observation.valid_depth
    errors = observation.stereo_errors
    if errors is None:
        return valid
    depth_m = np.where(valid, observation.depth_m, np.float32(0.0)).astype(np.float32)  # (H, W)
    side = 2 * errors.edge_window_px + 1
    farthest_m = cv2.dilate(depth_m, np.ones((side, side), np.uint8))  # (H, W) max depth in the window
    return np.asarray(valid & (farthest_m - depth_m <= errors.edge_jump_m))


def lift_mask(mask: NDArray[np.bool_], observation: CameraObservation) -> Array:
    """World points of the masked pixels that hold a valid depth.

    Args:
        mask: (H, W) bool object mask.
        observation: the camera frame the mask was segmented from.

    Returns:
        (N, 3) world points in metres, in row-major pixel order.
    """
    _check_mask(mask, observation)
    r0, r1, c0, c1 = _bounding_box(mask)
    depth_m = observation.depth_m[r0:r1, c0:c1]  # the mask's box only
    window = mask[r0:r1, c0:c1] & np.isfinite(depth_m) & (depth_m > 0)  # valid depth, as valid_depth
    rows, cols = np.nonzero(window)  # (N,), (N,)
    rows, cols = rows + r0, cols + c0
    uv_px = np.column_stack([cols, rows]).astype(np.float64)  # (N, 2)
    return backproject(uv_px, observation.depth_m[rows, cols], observation)


def _bounding_box(mask: NDArray[np.bool_]) -> tuple[int, int, int, int]:
    """Row and column ranges ``[r0, r1) x [c0, c1)`` holding every pixel of a mask (empty: 0s)."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0:
        return 0, 0, 0, 0
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def project_points(points_world: Array, observation: CameraObservation) -> Array:
    """Pixel coordinates (N, 2) ``(u, v)`` of world points (N, 3) (no visibility or bounds check)."""
    T = observation.T_world_cam
    points_cam = (np.asarray(points_world, float) - T[:3, 3]) @ T[:3, :3]  # (N, 3) = R^T (p - t)
    uvw = points_cam @ observation.K.T  # (N, 3)
    return uvw[:, :2] / uvw[:, 2:3]


def lift_pixels(uv_px: Array, observation: CameraObservation, window_px: int = 2) -> Array:
    """World points (N, 3) of pixels (N, 2), using the median valid depth in a small window.

    Useful to lift 2-D anchors (e.g. towel corners) to 3-D. Pixels with no valid depth in
    their window give NaN rows.
    """
    valid = observation.valid_depth
    out = np.full((len(uv_px), 3), np.nan)
    for i, (u, v) in enumerate(np.rint(uv_px).astype(int)):
        r0, c0 = max(v - window_px, 0), max(u - window_px, 0)
        patch = observation.depth_m[r0 : v + window_px + 1, c0 : u + window_px + 1]
        good = patch[valid[r0 : v + window_px + 1, c0 : u + window_px + 1]]
        if good.size:
            out[i] = backproject(np.asarray(uv_px[i : i + 1], float), np.median(good)[None], observation)[0]
    return out
