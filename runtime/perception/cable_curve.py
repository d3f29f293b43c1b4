"""Alg. 2 (linear prior) through crossings: a cable's principal curve from its mask's skeleton.

A cable that crosses itself (a loop, a coil whose end lies over its start) thins to a
skeleton with junctions, and its longest shortest path cuts every loop short. Here the
skeleton is cut at its junctions into segments, the short spurs thinning leaves are dropped,
and at each junction the segment ends ("ports") are paired so that the curve goes straight
through: the pairing whose tangents are the most nearly opposite (tangent pairing). The
segments joined through those pairs form chains (an Eulerian walk of the segment graph
that turns the least at every junction); the longest chain is the principal curve.
Coordinates are image ``(x, y)`` = (column, row).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np

from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.orientation import Array, Mask

if TYPE_CHECKING:
    from scipy.sparse import coo_array

TANGENT_SPAN_PX = 10
"""How far back along a segment its end's tangent is taken."""

_NEIGHBOUR_KERNEL = np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]], np.uint8)
_NEIGHBOURS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))  # (d_row, d_col)


@dataclass(frozen=True)
class Port:
    """One end of a segment at a junction.

    Attributes:
        segment: the segment's index.
        end: 0 for the segment's first pixel, 1 for its last.
        junction: the junction's index.
        direction_xy: unit vector (2,) along the segment towards the junction.
    """

    segment: int
    end: int
    junction: int
    direction_xy: Array


def _skeleton_graph(skeleton: Mask) -> tuple[Array, coo_array]:
    """Pixel graph of a skeleton: node coordinates (N, 2) ``(x, y)`` and the (N, N) 8-neighbour distances."""
    rows, cols = np.nonzero(skeleton)
    index = -np.ones(skeleton.shape, int)
    index[rows, cols] = np.arange(len(rows))
    padded = np.pad(index, 1, constant_values=-1)
    edges_i, edges_j, weights = [], [], []
    for dr, dc in _NEIGHBOURS:
        neighbours = padded[rows + 1 + dr, cols + 1 + dc]  # (N,) -1 where no skeleton pixel
        has = neighbours >= 0
        edges_i.append(np.nonzero(has)[0])
        edges_j.append(neighbours[has])
        weights.append(np.full(int(has.sum()), np.hypot(dr, dc)))
    from scipy.sparse import coo_array  # imported on first use: vlbc run need not pay for it

    shape = (len(rows), len(rows))
    graph = coo_array((np.concatenate(weights), (np.concatenate(edges_i), np.concatenate(edges_j))), shape)
    return np.column_stack([cols, rows]).astype(np.float64), graph


def _farthest(dist: Array) -> int:
    """The node farthest from the source among those it reaches."""
    return int(np.argmax(np.where(np.isfinite(dist), dist, -1.0)))


def principal_path(skeleton: Mask) -> Array:
    """The skeleton's longest shortest path (N, 2) ``(x, y)``: diameter by a double Dijkstra sweep.

    The path starts at the end nearer the image origin.

    Raises:
        ObjectLostError: when the skeleton is empty.
    """
    from scipy.sparse.csgraph import dijkstra  # imported on first use

    nodes, graph = _skeleton_graph(skeleton)
    if len(nodes) == 0:
        raise ObjectLostError("", "the mask has no skeleton")
    a = _farthest(dijkstra(graph, indices=0))
    dist, parent = dijkstra(graph, indices=a, return_predecessors=True)
    chain = [_farthest(dist)]
    while parent[chain[-1]] >= 0:  # scipy marks the source's predecessor with a negative value
        chain.append(int(parent[chain[-1]]))
    path = nodes[chain]
    return path if np.linalg.norm(path[0]) <= np.linalg.norm(path[-1]) else path[::-1]


def skeleton_degree(skeleton: Mask) -> Array:
    """The number of 8-neighbours (H, W) of each skeleton pixel (0 off the skeleton)."""
    count = cv2.filter2D(skeleton.astype(np.uint8), -1, _NEIGHBOUR_KERNEL, borderType=cv2.BORDER_CONSTANT)
    return np.where(skeleton, count, 0)


def stroke_width_px(mask: Mask, skeleton: Mask) -> float:
    """The mask's typical stroke width: twice the median distance to its edge along the skeleton.

    A centre pixel's distance counts to the first pixel off the mask, half a pixel too far on each side.
    """
    distance = cv2.distanceTransform(np.pad(mask, 1).astype(np.uint8), cv2.DIST_L2, 3)[1:-1, 1:-1]
    on_skeleton = distance[skeleton]
    return max(1.0, 2.0 * float(np.median(on_skeleton)) - 1.0) if on_skeleton.size else 1.0


def junction_regions(skeleton: Mask, radius_px: int) -> tuple[Array, Array]:
    """Junction labels (H, W) (0: none, i + 1: junction i) and their centres (J, 2) ``(x, y)``.

    Skeleton pixels with three or more neighbours, grown by ``radius_px``; junction pixels
    closer than that (the two forks of one crossing) become one region.
    """
    forks = (skeleton_degree(skeleton) >= 3).astype(np.uint8)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius_px + 1, 2 * radius_px + 1))
    n, labels = cv2.connectedComponents(cv2.dilate(forks, kernel), connectivity=8)
    centres = np.zeros((n - 1, 2))
    for i in range(1, n):
        rows, cols = np.nonzero((labels == i) & (forks > 0))
        centres[i - 1] = (cols.mean(), rows.mean())
    return labels, centres


def _ordered_pixels(component: Mask) -> Array:
    """A thin component's pixels (N, 2) ``(x, y)`` in order from one end to the other (its diameter path)."""
    return principal_path(component)


def skeleton_segments(skeleton: Mask, junctions: Array) -> list[Array]:
    """The skeleton's pieces outside the junction regions, each an ordered polyline (N, 2)."""
    rest = (skeleton & (junctions == 0)).astype(np.uint8)
    n, labels = cv2.connectedComponents(rest, connectivity=8)
    return [_ordered_pixels(labels == i) for i in range(1, n)]


def _arc_length_px(path_xy: Array) -> float:
    return float(np.linalg.norm(np.diff(path_xy, axis=0), axis=1).sum()) if len(path_xy) > 1 else 0.0


def _end_direction(path_xy: Array, end: int) -> Array:
    """Unit vector (2,) from a point ``TANGENT_SPAN_PX`` inside the segment to its end."""
    span = min(TANGENT_SPAN_PX, len(path_xy) - 1)
    tip, inner = (path_xy[0], path_xy[span]) if end == 0 else (path_xy[-1], path_xy[-1 - span])
    d = tip - inner
    norm = float(np.linalg.norm(d))
    return d / norm if norm > 0 else np.zeros(2)


def _junction_at(point_xy: Array, junctions: Array, reach_px: int) -> int:
    """The junction (index) within ``reach_px`` of a segment end, or -1."""
    h, w = junctions.shape
    x, y = round(float(point_xy[0])), round(float(point_xy[1]))
    rows = slice(max(0, y - reach_px), min(h, y + reach_px + 1))
    window = junctions[rows, max(0, x - reach_px) : min(w, x + reach_px + 1)]
    found = window[window > 0]
    return int(np.bincount(found).argmax()) - 1 if found.size else -1


def segment_ports(segments: Sequence[Array], junctions: Array) -> list[Port]:
    """Every segment end that touches a junction region."""
    ports = []
    for i, path in enumerate(segments):
        for end in (0, 1):
            junction = _junction_at(path[0] if end == 0 else path[-1], junctions, 2)
            if junction >= 0:
                ports.append(Port(i, end, junction, _end_direction(path, end)))
    return ports


def _spurs(segments: Sequence[Array], ports: Sequence[Port], min_length_px: float) -> set[int]:
    """Segments with a free end, shorter than ``min_length_px``: thinning's whiskers."""
    ends: dict[int, int] = {}
    for port in ports:
        ends[port.segment] = ends.get(port.segment, 0) + 1
    short = {i for i, path in enumerate(segments) if _arc_length_px(path) < min_length_px}
    return {i for i in short if ends.get(i, 0) == 1}


def pair_ports(ports: Sequence[Port]) -> list[tuple[Port, Port]]:
    """At one junction, the pairing of ports that goes straightest through it.

    Each pair scores ``-d_a . d_b`` (1 for a straight continuation); with an odd number of
    ports one stays unpaired (a cable end that stops in the crossing). Exhaustive over the
    pairings (a junction has a handful of ports).
    """
    if len(ports) < 2:
        return []
    best: tuple[float, list[tuple[Port, Port]]] = (-np.inf, [])
    for pairs in _pairings(list(range(len(ports)))):
        score = sum(-float(ports[a].direction_xy @ ports[b].direction_xy) for a, b in pairs)
        if score > best[0]:
            best = (score, [(ports[a], ports[b]) for a, b in pairs])
    return best[1]


def _pairings(items: list[int]) -> list[list[tuple[int, int]]]:
    """Every maximal matching of ``items`` (all paired; one left out when their number is odd)."""
    if len(items) < 2:
        return [[]]
    if len(items) % 2:
        return [p for skip in items for p in _pairings([i for i in items if i != skip])]
    first, rest = items[0], items[1:]
    out: list[list[tuple[int, int]]] = []
    for partner in rest:
        remaining = [i for i in rest if i != partner]
        out.extend([(first, partner), *tail] for tail in _pairings(remaining))
    return out


def _links(ports: Sequence[Port]) -> dict[tuple[int, int], tuple[int, int]]:
    """(segment, end) -> the (segment, end) it continues into through its junction."""
    links: dict[tuple[int, int], tuple[int, int]] = {}
    for junction in {p.junction for p in ports}:
        for a, b in pair_ports([p for p in ports if p.junction == junction]):
            links[(a.segment, a.end)] = (b.segment, b.end)
            links[(b.segment, b.end)] = (a.segment, a.end)
    return links


_Links = dict[tuple[int, int], tuple[int, int]]


def _walk(start: tuple[int, int], segments: Sequence[Array], links: _Links, seen: set[int]) -> Array:
    """The chain of segments entered at ``start`` (segment, end), followed through the links."""
    pieces: list[Array] = []
    node = start
    while node[0] not in seen:
        seen.add(node[0])
        path = segments[node[0]]
        pieces.append(path if node[1] == 0 else path[::-1])
        exit_end = (node[0], 1 - node[1])
        if exit_end not in links:
            break
        node = links[exit_end]
    return np.concatenate(pieces, axis=0)


def chains(segments: Sequence[Array], links: dict[tuple[int, int], tuple[int, int]]) -> list[Array]:
    """Every chain of linked segments, from its free ends first (then closed loops)."""
    seen: set[int] = set()
    starts = [(i, e) for i in range(len(segments)) for e in (0, 1) if (i, e) not in links]
    starts += [(i, 0) for i in range(len(segments))]
    return [_walk(s, segments, links, seen) for s in starts if s[0] not in seen]


def principal_curve(mask: Mask, skeleton: Mask) -> Array:
    """The cable's curve (N, 2) ``(x, y)`` through its own crossings, from the end nearer the image origin.

    Args:
        mask: the (smoothed) mask the skeleton was thinned from: it gives the stroke width,
            which sizes the junction regions and the spurs that are dropped.
        skeleton: its one-pixel skeleton.

    Raises:
        ObjectLostError: when the skeleton is empty.
    """
    width_px = stroke_width_px(mask, skeleton)
    junctions, _ = junction_regions(skeleton, max(2, round(width_px)))
    if junctions.max() == 0:
        return principal_path(skeleton)
    segments = skeleton_segments(skeleton, junctions)
    spurs = _spurs(segments, segment_ports(segments, junctions), 2.0 * width_px)
    segments = [s for i, s in enumerate(segments) if i not in spurs]
    if not segments:
        return principal_path(skeleton)
    curve = max(chains(segments, _links(segment_ports(segments, junctions))), key=_arc_length_px)
    return curve if np.linalg.norm(curve[0]) <= np.linalg.norm(curve[-1]) else curve[::-1]
