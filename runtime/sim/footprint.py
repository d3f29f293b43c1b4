"""Footprints on the table: convex polygons in the world's xy plane and their distances.

The interference injector keeps a displaced object clear of the others by these polygons. A
bounding circle about each body's origin was too coarse for long or large objects: P2's 18 cm
fork and spoon and its mat could then never be moved (stop 25: 5 of 60 strikes delivered).
"""

from __future__ import annotations

import numpy as np

from vlbc.compiler.geometry import Array


def convex_hull_xy(points_xy: Array) -> Array:
    """The convex hull (k, 2), counter-clockwise, of points (n, 2) (Andrew's monotone chain).

    The chain runs on Python floats (the same IEEE doubles as NumPy's, so the same hull), about
    five times faster than on NumPy scalars: the interference injector takes a footprint of
    each object it may strike every control period.

    Args:
        points_xy: (n, 2) points, n >= 1.

    Returns:
        The hull's vertices (k, 2); a single point or a segment for degenerate input.
    """
    pts = np.unique(np.asarray(points_xy, dtype=float), axis=0)  # sorted by x, then y
    if len(pts) <= 2:
        return pts
    rows: list[tuple[float, float]] = [(float(x), float(y)) for x, y in pts]
    lower = _half_hull(rows)
    upper = _half_hull(rows[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _half_hull(pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
    hull: list[tuple[float, float]] = []
    for p in pts:
        while len(hull) >= 2 and _cross(hull[-2], hull[-1], p) <= 0.0:
            hull.pop()
        hull.append(p)
    return hull


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def polygon_distance_m(a_xy: Array, b_xy: Array) -> float:
    """Least distance (m) between two convex polygons (k, 2); 0 where they overlap."""
    if _overlap(a_xy, b_xy):
        return 0.0
    return min(_points_to_edges_m(a_xy, b_xy), _points_to_edges_m(b_xy, a_xy))


def point_distance_m(point_xy: Array, polygon_xy: Array) -> float:
    """Least distance (m) from a point (2,) to a convex polygon (k, 2); 0 inside it."""
    return polygon_distance_m(np.asarray(point_xy, dtype=float).reshape(1, 2), polygon_xy)


def _overlap(a_xy: Array, b_xy: Array) -> bool:
    """Whether two convex polygons intersect (no separating axis among their edge normals)."""
    if len(a_xy) == 1 and len(b_xy) == 1:
        return bool(np.allclose(a_xy, b_xy))
    for poly in (a_xy, b_xy):
        for normal in _edge_normals(poly):
            pa, pb = a_xy @ normal, b_xy @ normal
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _edge_normals(poly_xy: Array) -> Array:
    """Normals (k, 2) of a polygon's edges (a segment's and a point's too)."""
    if len(poly_xy) == 1:
        return np.zeros((0, 2))
    edges = np.roll(poly_xy, -1, axis=0) - poly_xy  # (k, 2)
    edges = edges[np.linalg.norm(edges, axis=1) > 0.0]
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    if len(poly_xy) == 2:  # a segment: its direction separates too
        normals = np.concatenate([normals, edges])
    return normals


def _points_to_edges_m(points_xy: Array, poly_xy: Array) -> float:
    """Least distance (m) from any of ``points_xy`` (n, 2) to the edges (or vertex) of ``poly_xy``."""
    start = poly_xy  # (k, 2)
    end = np.roll(poly_xy, -1, axis=0)
    seg = end - start  # (k, 2)
    length2 = np.maximum((seg**2).sum(axis=1), 1e-18)  # (k,)
    rel = points_xy[:, None, :] - start[None, :, :]  # (n, k, 2)
    t = np.clip((rel * seg[None]).sum(axis=2) / length2[None], 0.0, 1.0)  # (n, k)
    nearest = start[None] + t[..., None] * seg[None]  # (n, k, 2)
    return float(np.min(np.linalg.norm(points_xy[:, None, :] - nearest, axis=2)))
