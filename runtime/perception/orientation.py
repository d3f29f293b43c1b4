"""Alg. 1: orientation of an object's mask from image moments, with front/back disambiguation.

Image conventions: x = column, y = row (pixel ``(u, v)``), so angles in images turn from
+x towards +y (clockwise on screen).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.errors import ObjectLostError

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]


def largest_contour(mask: Mask) -> Array:
    """Points (N, 2) ``(x, y)`` of the largest external contour of a mask (every boundary pixel).

    Raises:
        ObjectLostError: when the mask has no foreground pixel.
    """
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise ObjectLostError("", "the mask is empty")
    best = max(contours, key=lambda c: (cv2.contourArea(c), len(c)))
    return best.reshape(-1, 2).astype(np.float64)


def principal_axis(points_xy: Array) -> tuple[Array, Array]:
    """Centroid (2,) and unit dominant eigenvector (2,) of the points' second-order central moments."""
    centroid = points_xy.mean(axis=0)  # (2,) first-order moments
    d = points_xy - centroid  # (N, 2)
    mu20, mu02, mu11 = np.mean(d[:, 0] ** 2), np.mean(d[:, 1] ** 2), np.mean(d[:, 0] * d[:, 1])
    eigvals, eigvecs = np.linalg.eigh(np.array([[mu20, mu11], [mu11, mu02]]))
    axis = eigvecs[:, int(np.argmax(eigvals))]
    # Canonical sign so that ties in the front/back test resolve deterministically.
    if axis[0] < 0 or (axis[0] == 0 and axis[1] < 0):
        axis = -axis
    return centroid, axis


def _end_width(points_xy: Array, end_xy: Array, axis: Array, radius_px: float) -> float:
    """Extent perpendicular to ``axis`` of the contour points within ``radius_px`` of an endpoint."""
    near = points_xy[np.linalg.norm(points_xy - end_xy, axis=1) <= radius_px]  # (M, 2)
    q = near @ np.array([-axis[1], axis[0]])  # (M,) perpendicular coordinates
    return float(q.max() - q.min())


def orientation_from_mask(mask: Mask, radius_px: float | None = None) -> float:
    """Alg. 1: orientation of a mask's principal axis, pointing towards its narrower ("front") end.

    Args:
        mask: (H, W) bool object mask.
        radius_px: radius around each axis endpoint within which the perpendicular width is
            measured; default a quarter of the contour's length along the axis.

    Returns:
        theta in degrees in [0, 360), ``atan2(a_y, a_x)`` with x = column and y = row.

    Raises:
        ObjectLostError: when the mask is empty.
    """
    contour = largest_contour(mask)  # (N, 2)
    centroid, axis = principal_axis(contour)
    p = (contour - centroid) @ axis  # (N,) projections on the principal axis
    e_max, e_min = contour[int(np.argmax(p))], contour[int(np.argmin(p))]
    r = 0.25 * float(p.max() - p.min()) if radius_px is None else radius_px
    w_max, w_min = _end_width(contour, e_max, axis, r), _end_width(contour, e_min, axis, r)
    e_front = e_max if w_max < w_min else e_min
    if axis @ (e_front - centroid) < 0:
        axis = -axis
    return float(np.degrees(np.arctan2(axis[1], axis[0])) % 360.0)
