"""Alg. 2: anchors of deformable objects from their masks.

A rectangular object (a towel) is anchored by its four ordered corners; a linear one (a
cable) by K points at arc-length quantiles along its principal curve: the diameter path
of the mask's skeleton (scikit-image's thinning, scipy's graph shortest paths).
Coordinates are image ``(x, y)`` = (column, row).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.cable_curve import principal_curve
from vlbc.runtime.perception.cable_curve import principal_path as principal_path  # re-exported
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.perception.orientation import Array, Mask, largest_contour
from vlbc.runtime.perception.pointcloud import lift_mask, rays_to_plane


def smooth_mask(mask: Mask, close_px: int = 2, blur_sigma_px: float = 1.5) -> Mask:
    """Alg. 2 phase 1: morphological close, Gaussian blur and threshold at one half."""
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * close_px + 1, 2 * close_px + 1))
    closed = cv2.morphologyEx(mask.astype(np.uint8) * 255, cv2.MORPH_CLOSE, kernel)
    blurred = cv2.GaussianBlur(closed, (0, 0), blur_sigma_px)
    return np.asarray(blurred >= 128)


def _approx_quad(hull: NDArray[np.int32]) -> Array | None:
    """Four vertices (4, 2) of ApproxPolyDP on a closed hull, bisecting epsilon; None if none gives 4."""
    lo, hi = 0.0, cv2.arcLength(hull, True)
    for _ in range(60):
        eps = 0.5 * (lo + hi)
        approx = cv2.approxPolyDP(hull, eps, True).reshape(-1, 2)
        if len(approx) == 4:
            return approx.astype(np.float64)
        lo, hi = (eps, hi) if len(approx) > 4 else (lo, eps)
    return None


def order_corners(corners_xy: Array) -> Array:
    """Corners (4, 2) sorted by polar angle about their centroid, starting at the one nearest the origin."""
    d = corners_xy - corners_xy.mean(axis=0)  # (4, 2)
    ordered = corners_xy[np.argsort(np.arctan2(d[:, 1], d[:, 0]))]
    return np.roll(ordered, -int(np.argmin(np.linalg.norm(ordered, axis=1))), axis=0)


def rectangle_corners(mask: Mask) -> Array:
    """Alg. 2 (rectangular prior): four ordered corners (4, 2) ``(x, y)`` of a roughly rectangular mask.

    Close, blur and threshold the mask, take the convex hull of its largest external contour,
    reduce it to 4 vertices with ApproxPolyDP (epsilon found by bisection; the minimum-area
    rectangle when no epsilon gives exactly 4) and order them (see :func:`order_corners`).

    Raises:
        ObjectLostError: when the mask is empty.
    """
    contour = largest_contour(smooth_mask(mask)).astype(np.int32)  # (N, 2)
    hull = np.asarray(cv2.convexHull(contour.reshape(-1, 1, 2)), dtype=np.int32)  # (M, 1, 2)
    quad = _approx_quad(hull)
    if quad is None:
        quad = cv2.boxPoints(cv2.minAreaRect(hull)).astype(np.float64)
    return order_corners(quad)


def largest_component(mask: Mask) -> Mask:
    """The largest 8-connected component (H, W) of a bool mask (the mask itself when empty)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    if n <= 1:
        return mask.copy()
    return np.asarray(labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA])))


def smooth_path(path_xy: Array, sigma_px: float = 2.0, step_px: float = 0.5) -> Array:
    """Densify a polyline (N, 2) to ``step_px`` spacing and Gaussian-smooth it, keeping its endpoints."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path_xy, axis=0), axis=1))])  # (N,)
    if s[-1] == 0:
        return path_xy[:1].copy()
    t = np.linspace(0.0, s[-1], max(2, int(np.ceil(s[-1] / step_px)) + 1))
    dense = np.column_stack([np.interp(t, s, path_xy[:, 0]), np.interp(t, s, path_xy[:, 1])])  # (M, 2)
    half = int(np.ceil(3 * sigma_px / step_px))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) * step_px / sigma_px) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(dense, ((half, half), (0, 0)), mode="edge")
    smooth = np.column_stack([np.convolve(padded[:, i], kernel, mode="valid") for i in range(2)])
    smooth[0], smooth[-1] = dense[0], dense[-1]
    return smooth


def arc_length_quantiles(path_xy: Array, k: int, endpoint: bool = False) -> Array:
    """K points (K, 2) at arc-length fractions ``(k - 1) / K``, or ``(k - 1) / (K - 1)`` with ``endpoint``."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path_xy, axis=0), axis=1))])  # (M,)
    fractions = np.arange(k) / (k - 1 if endpoint and k > 1 else k)
    targets = fractions * s[-1]
    nearest = np.argmin(np.abs(s[None, :] - targets[:, None]), axis=1)  # (K,) m = argmin |L(m) - l_k|
    return path_xy[nearest]


def linear_quantiles(mask: Mask, k: int, endpoint: bool = False) -> Array:
    """Alg. 2 (linear prior): K ordered anchors (K, 2) ``(x, y)`` along a cable-like mask.

    Smooth the mask, keep its largest component, thin it (Zhang–Suen, scikit-image), take the skeleton
    graph's principal curve through its crossings (junction decoupling by tangent pairing,
    :func:`~vlbc.runtime.perception.cable_curve.principal_curve`; starting at the end nearer
    the image origin), densify and smooth it, and sample it at arc-length fractions
    ``(k - 1) / K`` as in the paper — the first anchor is an endpoint, the far endpoint is
    not sampled. With ``endpoint=True`` the fractions are ``(k - 1) / (K - 1)``, so both
    endpoints are returned.

    Raises:
        ObjectLostError: when the mask is empty.
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, got {k}")
    return arc_length_quantiles(cable_path_px(mask), k, endpoint)


CORNER_ROLES = ("near_right", "near_left", "far_right", "far_left")
"""A rectangle's corners by role, seen from a robot facing world +x (near: towards it, -x)."""


@dataclass(frozen=True)
class RectangleState:
    """A rectangular deformable object (a towel) on the table, from one mask (Alg. 2).

    Attributes:
        corners_m: its four corners (3,) in the world by role (:data:`CORNER_ROLES`), on the plane
            of its top surface.
        yaw_rad: the direction of its near-to-far sides (the mean of its two), about world z.
        top_z_m: the height of its top surface (the median height of its masked points).
    """

    corners_m: Mapping[str, Array]
    yaw_rad: float
    top_z_m: float

    @property
    def centre_m(self) -> Array:
        """The mean of the four corners (3,)."""
        return np.mean([self.corners_m[r] for r in CORNER_ROLES], axis=0)


CORNER_DIRECTIONS = {
    "near_right": (-1.0, -1.0),
    "near_left": (-1.0, 1.0),
    "far_right": (1.0, -1.0),
    "far_left": (1.0, 1.0),
}
"""The world direction (x, y) in which each corner is the rectangle's extreme point (while its
sides turn less than 45 deg from the world axes)."""


def top_height_m(mask: Mask, observation: CameraObservation, min_points: int = 30) -> float:
    """The height of a deformable object's top surface: the median height of its mask's valid 3-D points.

    Raises:
        ObjectLostError: when the mask has fewer than ``min_points`` valid points.
    """
    points = lift_mask(mask, observation)
    points = points[np.isfinite(points).all(axis=1)]
    if len(points) < min_points:
        raise ObjectLostError("", f"only {len(points)} valid 3-D point(s) in the mask, need {min_points}")
    return float(np.median(points[:, 2]))


def rectangle_state(mask: Mask, observation: CameraObservation, min_points: int = 30) -> RectangleState:
    """A rectangular object's corners in the world from its mask in one depth frame.

    Alg. 2 with the corners found on the table rather than in the image: the smoothed mask's
    pixels (:func:`smooth_mask`) are carried along their camera rays onto the plane of the
    object's top surface (the median height of the mask's 3-D points), and each corner is the
    point farthest along its diagonal direction (:data:`CORNER_DIRECTIONS`), a vertex of the
    points' convex hull. Unlike a four-vertex approximation of the whole hull, a corner found so
    stays where it is while another part of the object is lifted or pinched (a hull whose right
    side a pinch had raised moved the quad's left corners 18 cm).

    Raises:
        ObjectLostError: when the mask is empty or has fewer than ``min_points`` valid points.
    """
    top_z_m = top_height_m(mask, observation, min_points)
    rows, cols = np.nonzero(smooth_mask(mask))
    uv_px = np.column_stack([cols, rows]).astype(np.float64)  # (N, 2)
    on_plane = rays_to_plane(uv_px, top_z_m, observation)  # (N, 3)
    on_plane = on_plane[np.isfinite(on_plane).all(axis=1)]
    corners = {}
    for role, (dx, dy) in CORNER_DIRECTIONS.items():
        corners[role] = on_plane[int(np.argmax(on_plane[:, 0] * dx + on_plane[:, 1] * dy))]
    along = (corners["far_right"] - corners["near_right"]) + (corners["far_left"] - corners["near_left"])
    return RectangleState(corners, float(np.arctan2(along[1], along[0])), top_z_m)


@dataclass(frozen=True)
class LinearState:
    """A linear deformable object (a cable) on the table, from one mask (Alg. 2, linear prior).

    Attributes:
        path_m: its principal curve (N, 3) in the world, on the plane of its top surface,
            quantile 0 first: the end on the robot's left (world +y; see :func:`linear_state`).
        path_px: the same curve (N, 2) ``(x, y)`` in the image.
        top_z_m: the height of its top surface (the median height of its masked points).
    """

    path_m: Array
    path_px: Array
    top_z_m: float

    @property
    def length_m(self) -> float:
        """The curve's length."""
        return float(np.sum(np.linalg.norm(np.diff(self.path_m, axis=0), axis=1)))

    def at(self, quantile: float) -> tuple[Array, float]:
        """The point (3,) at arc-length fraction ``quantile`` of the curve and the yaw (rad) of its
        tangent there (towards quantile 1), the tangent taken over a chord of 2 cm about it."""
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self.path_m, axis=0), axis=1))])
        target = float(np.clip(quantile, 0.0, 1.0)) * s[-1]
        point = np.array([np.interp(target, s, self.path_m[:, i]) for i in range(3)])
        lo, hi = max(target - TANGENT_HALF_CHORD_M, 0.0), min(target + TANGENT_HALF_CHORD_M, s[-1])
        a = np.array([np.interp(lo, s, self.path_m[:, i]) for i in range(2)])
        b = np.array([np.interp(hi, s, self.path_m[:, i]) for i in range(2)])
        return point, float(np.arctan2(b[1] - a[1], b[0] - a[0]))


TANGENT_HALF_CHORD_M = 0.01
"""Half the chord over which :meth:`LinearState.at` measures a cable's tangent."""


def cable_path_px(mask: Mask) -> Array:
    """Alg. 2 (linear prior) up to the curve: the smoothed principal curve (N, 2) ``(x, y)`` of a
    cable-like mask's skeleton, through its crossings (junction decoupling by tangent pairing,
    :func:`~vlbc.runtime.perception.cable_curve.principal_curve`), as :func:`linear_quantiles`
    samples it.

    Raises:
        ObjectLostError: when the mask is empty.
    """
    from skimage.morphology import skeletonize  # imported on first use: only linear objects need it

    cable = largest_component(smooth_mask(mask))
    return smooth_path(principal_curve(cable, skeletonize(cable, method="zhang")))


def linear_state(mask: Mask, observation: CameraObservation, min_points: int = 30) -> LinearState:
    """A cable's principal curve in the world from its mask in one depth frame.

    Alg. 2 (linear prior): the skeleton's diameter path (:func:`cable_path_px`), its pixels
    carried along their camera rays onto the plane of the cable's top surface (the median height
    of the mask's 3-D points). The curve is ordered so that quantile 0 is the end on the robot's
    left (the larger world y): the image's own order (from the end nearer its origin) turns with
    the camera, the world's does not. A cable that crosses itself is followed through its
    crossings (:func:`cable_path_px`).

    Raises:
        ObjectLostError: when the mask is empty or has fewer than ``min_points`` valid points.
    """
    top_z_m = top_height_m(mask, observation, min_points)
    path_px = cable_path_px(mask)
    path_m = rays_to_plane(path_px, top_z_m, observation)
    finite = np.isfinite(path_m).all(axis=1)
    path_px, path_m = path_px[finite], path_m[finite]
    if len(path_m) < 2:
        raise ObjectLostError("", "the cable's skeleton has fewer than 2 points on the table")
    if path_m[0, 1] < path_m[-1, 1]:
        path_px, path_m = path_px[::-1], path_m[::-1]
    return LinearState(path_m, path_px, top_z_m)
