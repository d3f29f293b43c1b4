"""Object-centric geometric anchors (paper Sec. "Object-Centric Geometric Anchoring").

Rigid objects: a representative point (robust point-cloud centroid or the foremost
object–table contact point), an optional yaw from image moments (Alg. 1) applied to a
bird's-eye rasterisation of the object's points, and a robust extent for size changes.
Deformable objects (Alg. 2): four ordered corners of a rectangular mask, or K points at
arc-length quantiles along the principal curve of a linear mask.

Image conventions: x = column, y = row (pixel ``(u, v)``), so angles in images turn from
+x towards +y (clockwise on screen).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.perception.pointcloud import lift_mask

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]

ANCHOR_KINDS = ("centroid", "contact_point")
BELOW_TABLE_TOLERANCE_M = 0.005
TABLE_CLEARANCE_M = 0.004  # points this close to the table may be table pixels in a dilated mask
MIN_FOOTPRINT_POINTS = 10
RESTING_BAND_M = 0.01  # an object seen this close to the table rests on it
OUTLIER_GAP_M = 0.03  # an empty slab this wide separates outliers from the object (> point spacing)
MIN_ELONGATION = 1.15  # below it a footprint is round: its principal axis (Alg. 1) is noise

# ---------------------------------------------------------------------------------------------
# Alg. 1: orientation from image moments with front/back disambiguation
# ---------------------------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------------------------
# Rigid anchors from world points
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BirdseyeMask:
    """Top-down orthographic rasterisation of world points.

    Pixel ``(row, col)`` covers world ``x in origin_x + [col, col + 1) * res`` and
    ``y in origin_y + [row, row + 1) * res``: columns grow with world x, rows with world y,
    so an image angle ``atan2(row, col)`` on this mask is a world yaw about +z.

    Attributes:
        mask: (H, W) bool occupancy.
        origin_xy_m: (2,) world (x, y) of the corner of pixel (0, 0).
        resolution_m: pixel size in metres.
    """

    mask: Mask
    origin_xy_m: Array
    resolution_m: float

    def pixel_to_world_xy(self, uv_px: Array) -> Array:
        """World (x, y) (N, 2) of pixel coordinates (N, 2) ``(col, row)`` (integers = pixel centres)."""
        return self.origin_xy_m + (np.asarray(uv_px, float) + 0.5) * self.resolution_m

    def contains(self, xy_m: Array, dilate_px: int = 0) -> NDArray[np.bool_]:
        """Whether world (x, y) points (N, 2) fall on the (optionally dilated) mask."""
        mask = self.mask
        if dilate_px > 0:
            kernel = np.ones((2 * dilate_px + 1, 2 * dilate_px + 1), np.uint8)
            mask = cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)
        cols_rows = np.floor((np.asarray(xy_m, float) - self.origin_xy_m) / self.resolution_m).astype(int)
        h, w = mask.shape
        inside = (cols_rows >= 0).all(axis=1) & (cols_rows[:, 0] < w) & (cols_rows[:, 1] < h)
        result = np.zeros(len(cols_rows), bool)
        result[inside] = mask[cols_rows[inside, 1], cols_rows[inside, 0]]
        return result


def birdseye_mask(points_world: Array, resolution_m: float = 0.002, close_px: int = 3) -> BirdseyeMask:
    """Rasterise world points (N, 3) top-down, then close holes up to about ``2 * close_px`` pixels.

    Raises:
        ObjectLostError: when there are no points.
    """
    if len(points_world) == 0:
        raise ObjectLostError("", "no 3-D points to rasterise")
    pad = close_px + 2
    origin_xy_m = points_world[:, :2].min(axis=0) - pad * resolution_m  # (2,)
    cols_rows = np.floor((points_world[:, :2] - origin_xy_m) / resolution_m).astype(int)  # (N, 2)
    height, width = cols_rows[:, 1].max() + 1 + pad, cols_rows[:, 0].max() + 1 + pad
    grid = np.zeros((height, width), np.uint8)
    grid[cols_rows[:, 1], cols_rows[:, 0]] = 1
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * close_px + 1, 2 * close_px + 1))
    closed = cv2.morphologyEx(grid, cv2.MORPH_CLOSE, kernel)
    return BirdseyeMask(closed.astype(bool), origin_xy_m, resolution_m)


def raised_points(points: Array, table_z_m: float, clearance_m: float = TABLE_CLEARANCE_M) -> Array:
    """Points (M, 3) more than ``clearance_m`` above the table, or all (N, 3) when too few are.

    Table pixels that bled into a dilated mask lie on the table; dropping them keeps the
    bird's-eye footprint to the object itself.
    """
    raised = points[points[:, 2] > table_z_m + clearance_m]
    return raised if len(raised) >= MIN_FOOTPRINT_POINTS else points


def height_range(points: Array, table_z_m: float | None = None) -> tuple[float, float]:
    """Robust lowest and highest z of points (N, 3) (see :func:`robust_range`).

    With ``table_z_m``, an object whose lowest visible point is within
    :data:`RESTING_BAND_M` of the table is taken to rest on it, so its bottom is the table
    height itself rather than its lowest visible pixel row (which lies up to one pixel
    footprint higher, depending on the view).
    """
    z_lo, z_hi = robust_range(points[:, 2])
    if table_z_m is not None and z_lo <= table_z_m + RESTING_BAND_M:
        z_lo = table_z_m
    return z_lo, z_hi


def yaw_from_points(
    points_world: Array,
    resolution_m: float = 0.002,
    radius_m: float | None = None,
    table_z_m: float | None = None,
) -> float:
    """World yaw (radians, in (-pi, pi]) of an object's front direction: Alg. 1 on its bird's-eye mask.

    Args:
        points_world: (N, 3) object points.
        resolution_m: bird's-eye pixel size.
        radius_m: Alg. 1 endpoint radius in metres (default: a quarter of the object's length).
        table_z_m: when given, points on the table (see :func:`raised_points`) are left out.
    """
    footprint = points_world if table_z_m is None else raised_points(points_world, table_z_m)
    bev = birdseye_mask(footprint, resolution_m)
    radius_px = None if radius_m is None else radius_m / resolution_m
    theta_rad = np.radians(orientation_from_mask(bev.mask, radius_px))
    return float(np.pi - (np.pi - theta_rad) % (2 * np.pi))


def footprint_elongation(points_world: Array, table_z_m: float | None = None) -> float:
    """Ratio of the footprint's principal second moments (>= 1; 1 for a round object)."""
    footprint = points_world if table_z_m is None else raised_points(points_world, table_z_m)
    bev = birdseye_mask(footprint)
    rows, cols = np.nonzero(bev.mask)
    d = np.column_stack([cols, rows]).astype(float)  # (N, 2)
    eig = np.linalg.eigvalsh(np.cov(d.T))
    return float(eig[1] / max(eig[0], 1e-12))


def centroid_anchor(points: Array, resolution_m: float = 0.002, table_z_m: float | None = None) -> Array:
    """Robust, viewpoint-stable centroid (3,) of an object's visible points (N, 3).

    (x, y) is the centroid of the object's bird's-eye footprint (the top-down analogue of the
    paper's 2-D mask centroid: the visible sides project onto the footprint's rim, so the
    point does not drift towards the camera as a median of the points would); z is the
    middle of the robust height range (see :func:`height_range`). With ``table_z_m`` the
    footprint leaves out points on the table (see :func:`raised_points`).
    """
    footprint = points if table_z_m is None else raised_points(points, table_z_m)
    bev = birdseye_mask(footprint, resolution_m)
    m = cv2.moments(bev.mask.astype(np.uint8), binaryImage=True)
    xy_m = bev.pixel_to_world_xy(np.array([[m["m10"] / m["m00"], m["m01"] / m["m00"]]]))[0]  # (2,)
    z_lo, z_hi = height_range(points, table_z_m)
    return np.array([xy_m[0], xy_m[1], 0.5 * (z_lo + z_hi)])


def _table_band(points: Array, table_z_m: float, band_m: float) -> Array:
    """Points (M, 3) within ``band_m`` above the table, or the lowest 5% when none are."""
    near = points[points[:, 2] <= table_z_m + band_m]
    if len(near):
        return near
    return points[points[:, 2] <= np.quantile(points[:, 2], 0.05)]


def _under_footprint(band: Array, above: Array, resolution_m: float) -> Array:
    """Band points (M, 3) under the (1-pixel dilated) bird's-eye footprint of the points above them."""
    if len(above) < MIN_FOOTPRINT_POINTS:
        return band
    bev = birdseye_mask(above, resolution_m)
    inside = bev.contains(band[:, :2], dilate_px=1)  # (M,)
    return band[inside] if inside.any() else band


def _foremost_xy(xy_m: Array, direction: Array, tolerance_m: float) -> Array:
    """Foremost (x, y) (2,) of points (M, 2) along a unit direction (2,).

    The points within ``tolerance_m`` of the most advanced one form the front set: its mean
    advance, and the middle of its sideways range (insensitive to uneven point density).
    """
    sideways = np.array([-direction[1], direction[0]])  # (2,)
    advance = xy_m @ direction  # (M,)
    front = advance >= advance.max() - tolerance_m  # (M,)
    across = xy_m[front] @ sideways  # (F,)
    return advance[front].mean() * direction + 0.5 * (across.min() + across.max()) * sideways


def contact_point_anchor(
    points: Array,
    toward_xy: Array,
    table_z_m: float = 0.0,
    band_m: float = 0.01,
    front_tolerance_m: float = 0.002,
    resolution_m: float = 0.002,
) -> Array:
    """Foremost object–table contact point (3,), on the table plane.

    Takes the points (N, 3) near the table (within ``band_m`` above it, else the lowest 5%)
    that lie under the footprint of the object's body just above that band (which drops table
    pixels that bled into the mask, but not those under an overhang such as a mug's handle),
    and returns their foremost point along ``toward_xy`` (2,) (see :func:`_foremost_xy`) at
    ``z = table_z_m``.
    """
    band = _table_band(points, table_z_m, band_m)  # (M, 3)
    band_top_m = band[:, 2].max()
    lower_body = points[(points[:, 2] > band_top_m) & (points[:, 2] <= band_top_m + 2 * band_m)]  # (K, 3)
    band = _under_footprint(band, lower_body, resolution_m)
    direction = np.asarray(toward_xy, float) / np.linalg.norm(toward_xy)  # (2,)
    return np.array([*_foremost_xy(band[:, :2], direction, front_tolerance_m), table_z_m])


def robust_range(values_m: Array, gap_m: float = OUTLIER_GAP_M) -> tuple[float, float]:
    """Min and max of the largest run of values (N,) with no empty gap wider than ``gap_m``.

    Isolated outliers (flying pixels, background that bled into the mask) are cut off by the
    gap, while the extremes of the dense object surface are kept exactly — unlike
    percentiles, whose bias depends on how many points each face happens to contribute.
    """
    s = np.sort(values_m)  # (N,)
    breaks = np.nonzero(np.diff(s) > gap_m)[0]  # (B,) last index of each run but the final one
    starts, ends = np.concatenate([[0], breaks + 1]), np.concatenate([breaks, [len(s) - 1]])
    best = int(np.argmax(ends - starts))
    return float(s[starts[best]]), float(s[ends[best]])


def extent_m(points: Array, gap_m: float = OUTLIER_GAP_M, table_z_m: float | None = None) -> Array:
    """Robust size (3,) in metres of points (N, 3) along world x, y, z (see :func:`robust_range`).

    With ``table_z_m`` the x and y sizes leave out points on the table (see
    :func:`raised_points`) and the height of a resting object starts at the table (see
    :func:`height_range`).
    """
    footprint = points if table_z_m is None else raised_points(points, table_z_m)
    ranges = [robust_range(footprint[:, 0], gap_m), robust_range(footprint[:, 1], gap_m)]
    ranges.append(height_range(points, table_z_m))
    return np.array([hi - lo for lo, hi in ranges])


@dataclass(frozen=True)
class ObjectAnchor:
    """A rigid object's anchor in the world frame.

    Attributes:
        position_m: (3,) representative point (centroid or contact point).
        yaw_rad: front-direction yaw about world +z, or None when orientation was not asked for.
        extent_m: (3,) robust size along world x, y, z.
        n_points: number of 3-D points the anchor was computed from.
    """

    position_m: Array
    yaw_rad: float | None
    extent_m: Array
    n_points: int


def object_points(
    mask: Mask, observation: CameraObservation, table_z_m: float = 0.0, min_points: int = 30, prompt: str = ""
) -> Array:
    """World points (N, 3) of a mask, without those below the table; ObjectLostError if too few."""
    if not mask.any():
        raise ObjectLostError(prompt, "the mask is empty")
    points = lift_mask(mask, observation)  # (N, 3)
    points = points[points[:, 2] >= table_z_m - BELOW_TABLE_TOLERANCE_M]
    if len(points) < min_points:
        raise ObjectLostError(prompt, f"only {len(points)} valid 3-D point(s) in the mask, need {min_points}")
    return points


def compute_anchor(
    mask: Mask,
    observation: CameraObservation,
    anchor: str,
    orientation: bool,
    toward_xy: tuple[float, float] = (0.0, -1.0),
    table_z_m: float = 0.0,
    min_points: int = 30,
    prompt: str = "",
) -> ObjectAnchor:
    """Anchor of a rigid object from its mask in one depth frame.

    Args:
        mask: (H, W) bool object mask from the grounder.
        observation: the frame the mask belongs to.
        anchor: "centroid" or "contact_point".
        orientation: whether to estimate the yaw (Alg. 1); only for direction-sensitive skills.
        toward_xy: (2,) world direction that "foremost" refers to (e.g. towards the robot).
        table_z_m: height of the table plane.
        min_points: fewest valid 3-D points for the object to count as seen.
        prompt: object prompt, only used in error messages.

    Raises:
        ObjectLostError: when the mask is empty or has fewer than ``min_points`` valid points.
        ValueError: for an unknown ``anchor`` kind.
    """
    if anchor not in ANCHOR_KINDS:
        raise ValueError(f"unknown anchor kind '{anchor}'; valid choices: {', '.join(ANCHOR_KINDS)}")
    points = object_points(mask, observation, table_z_m, min_points, prompt)  # (N, 3)
    if anchor == "centroid":
        position_m = centroid_anchor(points, table_z_m=table_z_m)
    else:
        position_m = contact_point_anchor(points, np.asarray(toward_xy, float), table_z_m)
    yaw_rad = None
    if orientation and footprint_elongation(points, table_z_m) >= MIN_ELONGATION:
        yaw_rad = yaw_from_points(points, table_z_m=table_z_m)
    return ObjectAnchor(position_m, yaw_rad, extent_m(points, table_z_m=table_z_m), len(points))


# ---------------------------------------------------------------------------------------------
# Alg. 2: anchors of deformable objects
# ---------------------------------------------------------------------------------------------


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


def _neighbour_stack(img: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """The 8 neighbours P2..P9 (clockwise from north) of every pixel, as (8, H, W)."""
    p = np.pad(img, 1)
    h, w = img.shape
    offsets = [(-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1)]
    return np.stack([p[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w] for dr, dc in offsets])


def _thinning_pass(img: NDArray[np.uint8], first: bool) -> NDArray[np.bool_]:
    """Pixels that one Zhang–Suen sub-iteration deletes."""
    n = _neighbour_stack(img)  # (8, H, W): P2..P9
    b = n.sum(axis=0)
    a = ((n == 0) & (np.roll(n, -1, axis=0) == 1)).sum(axis=0)
    p2, p4, p6, p8 = n[0], n[2], n[4], n[6]
    c = (p2 * p4 * p6 == 0) & (p4 * p6 * p8 == 0) if first else (p2 * p4 * p8 == 0) & (p2 * p6 * p8 == 0)
    return (img == 1) & (b >= 2) & (b <= 6) & (a == 1) & c


def _zhang_suen(img: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """Thin a 0/1 image in place until no Zhang–Suen sub-iteration deletes a pixel."""
    while True:
        changed = False
        for first in (True, False):
            delete = _thinning_pass(img, first)
            if delete.any():
                img[delete] = 0
                changed = True
        if not changed:
            return img


def skeletonize(mask: Mask) -> Mask:
    """Zhang–Suen thinning of a bool mask (H, W) to a one-pixel-wide skeleton (on its bounding box)."""
    skeleton = np.zeros(mask.shape, bool)
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return skeleton
    box = (slice(rows.min(), rows.max() + 1), slice(cols.min(), cols.max() + 1))
    skeleton[box] = _zhang_suen(mask[box].astype(np.uint8)).astype(bool)
    return skeleton


def largest_component(mask: Mask) -> Mask:
    """The largest 8-connected component (H, W) of a bool mask (the mask itself when empty)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    if n <= 1:
        return mask.copy()
    return np.asarray(labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA])))


def _skeleton_graph(skeleton: Mask) -> tuple[Array, list[list[tuple[int, float]]]]:
    """Pixel graph of a skeleton: node coordinates (N, 2) ``(x, y)`` and 8-connected weighted adjacency."""
    rows, cols = np.nonzero(skeleton)
    index = -np.ones(skeleton.shape, int)
    index[rows, cols] = np.arange(len(rows))
    padded = np.pad(index, 1, constant_values=-1)
    adjacency: list[list[tuple[int, float]]] = [[] for _ in range(len(rows))]
    for dr, dc in [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]:
        neighbours = padded[rows + 1 + dr, cols + 1 + dc]  # (N,)
        for i in np.nonzero(neighbours >= 0)[0]:
            adjacency[i].append((int(neighbours[i]), float(np.hypot(dr, dc))))
    return np.column_stack([cols, rows]).astype(np.float64), adjacency


def _dijkstra(adjacency: list[list[tuple[int, float]]], source: int) -> tuple[Array, NDArray[np.int64]]:
    """Geodesic distances (N,) from ``source`` and the predecessor (N,) of every node (-1 = none)."""
    dist = np.full(len(adjacency), np.inf)
    parent = -np.ones(len(adjacency), np.int64)
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, i = heapq.heappop(heap)
        if d > dist[i]:
            continue
        for j, w in adjacency[i]:
            if d + w < dist[j]:
                dist[j], parent[j] = d + w, i
                heapq.heappush(heap, (d + w, j))
    return dist, parent


def principal_path(skeleton: Mask) -> Array:
    """The skeleton's longest shortest path (N, 2) ``(x, y)``: diameter by a double Dijkstra sweep.

    The path starts at the end nearer the image origin.

    Raises:
        ObjectLostError: when the skeleton is empty.
    """
    nodes, adjacency = _skeleton_graph(skeleton)
    if len(nodes) == 0:
        raise ObjectLostError("", "the mask has no skeleton")
    dist, _ = _dijkstra(adjacency, 0)
    a = int(np.argmax(np.where(np.isfinite(dist), dist, -1.0)))
    dist, parent = _dijkstra(adjacency, a)
    b = int(np.argmax(np.where(np.isfinite(dist), dist, -1.0)))
    chain = [b]
    while parent[chain[-1]] >= 0:
        chain.append(int(parent[chain[-1]]))
    path = nodes[chain]
    return path if np.linalg.norm(path[0]) <= np.linalg.norm(path[-1]) else path[::-1]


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

    Smooth the mask, keep its largest component, thin it (Zhang–Suen), take the skeleton
    graph's diameter path (starting at the end nearer the image origin), densify and smooth
    it, and sample it at arc-length fractions ``(k - 1) / K`` as in the paper — the first
    anchor is an endpoint, the far endpoint is not sampled. With ``endpoint=True`` the
    fractions are ``(k - 1) / (K - 1)``, so both endpoints are returned. Crossing decoupling
    at junctions is not implemented: a self-crossing cable gives its longest simple path.

    Raises:
        ObjectLostError: when the mask is empty.
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, got {k}")
    path = smooth_path(principal_path(skeletonize(largest_component(smooth_mask(mask)))))
    return arc_length_quantiles(path, k, endpoint)
