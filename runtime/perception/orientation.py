"""Alg. 1: orientation of an object's mask from image moments, with front/back disambiguation.

Image conventions: x = column, y = row (pixel ``(u, v)``), so angles in images turn from
+x towards +y (clockwise on screen).
"""

from __future__ import annotations

from typing import NamedTuple

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.errors import ObjectLostError

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]

FRONT_WIDTH_MARGIN = 0.2
"""The two ends' widths must differ by this fraction of the wider one for the narrower to count
as the front. Closer widths (a round object, or a handle blurred by stereo depth, whose end then
reads as wide as the other: measured 24.5 against 23.9 px where exact depth gives 8 against 26)
leave the front undecided: the axis is known, its sense is not."""

FRONT_SKEW_MIN = 0.2
"""The mask's area must also be skewed towards the narrow end (its standardised third moment
along the axis, which points to the thin tail: a handle, a tip) by at least this much. Exact
masks of the shipped objects give 0.21 to 0.30; stereo footprints that lose a part lying on the
table (a spoon's handle end) can turn the width test round while their skew drops below 0.15."""


class Orientation(NamedTuple):
    """Alg. 1's result: the principal axis, and whether its front end could be told apart.

    Attributes:
        theta_deg: angle in [0, 360) of the axis pointing to the narrower end.
        front_decided: whether the ends' widths differ by :data:`FRONT_WIDTH_MARGIN` and the
            area is skewed towards the narrow end (:data:`FRONT_SKEW_MIN`); when False,
            ``theta_deg`` is only known modulo 180 degrees.
    """

    theta_deg: float
    front_decided: bool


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


def axis_skew(mask: Mask, axis: Array) -> float:
    """Standardised third moment of the mask's pixels along a unit axis (2,) ``(x, y)``.

    Positive when the area trails off towards ``+axis`` (a thin tail there); 0 when symmetric.
    """
    m = cv2.moments(mask.astype(np.uint8), binaryImage=True)
    if m["m00"] == 0:
        return 0.0
    ax, ay = float(axis[0]), float(axis[1])
    m2 = ax * ax * m["mu20"] + 2 * ax * ay * m["mu11"] + ay * ay * m["mu02"]
    m3 = ax**3 * m["mu30"] + 3 * ax * ax * ay * m["mu21"] + 3 * ax * ay * ay * m["mu12"] + ay**3 * m["mu03"]
    if m2 <= 0:
        return 0.0
    return float((m3 / m["m00"]) / (m2 / m["m00"]) ** 1.5)


def orientation_from_mask(mask: Mask, radius_px: float | None = None) -> float:
    """Alg. 1: orientation of a mask's principal axis, pointing towards its narrower ("front") end.

    The angle of :func:`orientation_estimate` (which also says whether the front was decided).
    """
    return orientation_estimate(mask, radius_px).theta_deg


def orientation_estimate(mask: Mask, radius_px: float | None = None) -> Orientation:
    """Alg. 1 with the confidence of its front/back test.

    Args:
        mask: (H, W) bool object mask.
        radius_px: radius around each axis endpoint within which the perpendicular width is
            measured; default a quarter of the contour's length along the axis.

    Returns:
        theta in degrees in [0, 360), ``atan2(a_y, a_x)`` with x = column and y = row, and
        whether the front is decided: the ends' widths differ by :data:`FRONT_WIDTH_MARGIN`
        of the wider one and the area is skewed towards the narrow end by
        :data:`FRONT_SKEW_MIN` (see :func:`axis_skew`).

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
    widths_differ = abs(w_max - w_min) >= FRONT_WIDTH_MARGIN * max(w_max, w_min)
    decided = widths_differ and axis_skew(mask, axis) >= FRONT_SKEW_MIN
    return Orientation(float(np.degrees(np.arctan2(axis[1], axis[0])) % 360.0), bool(decided))
