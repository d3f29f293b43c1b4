"""Pictures of how each anchor is found on the masks an episode grounds (``vlbc run --anchor-images DIR``).

For every object the tree grounds, at most one picture per :data:`DEFAULT_PERIOD_S` of
simulated time: the camera image around the object's mask with the construction of its
anchor drawn over it.

- a **rectangular deformable** (``anchor: corner``, Alg. 2): the smoothed mask's outline
  (white), its convex hull (yellow), the hull's four-vertex approximation (cyan, numbered in
  the polar order of the paper), and the corners the runtime uses (magenta, by role: found on
  the table plane, see :func:`~vlbc.runtime.perception.deformable.rectangle_state`);
- a **linear deformable** (any other anchor on a deformable object, Alg. 2): the skeleton
  (red), its junctions (orange rings), the principal curve through the crossings (green) and
  :data:`QUANTILES` points at arc-length fractions (numbered from its start);
- any **other object** (Alg. 1): the mask's outline and its principal axis from image moments.

Like every observer it sees only what the robot sees: the grounder's masks and the frames
they were segmented from.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from vlbc.runtime.debug.trace import RecordingGrounder, project_point_px
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.perception.orientation import Array, Mask

if TYPE_CHECKING:
    from vlbc.compiler.tree_ir import TreeIR
    from vlbc.runtime.evaluation.episode import EpisodeResult, EpisodeStart, TickReport
    from vlbc.runtime.perception.grounder import Grounder
    from vlbc.runtime.robot.protocol import Robot

DEFAULT_PERIOD_S = 1.0
QUANTILES = 8
MARGIN_PX = 50
MIN_SIDE_PX = 360
_BGR = {
    "outline": (255, 255, 255),
    "hull": (0, 220, 255),
    "quad": (255, 220, 0),
    "corner": (255, 0, 255),
    "skeleton": (0, 0, 255),
    "junction": (0, 140, 255),
    "curve": (0, 220, 0),
    "axis": (0, 220, 0),
}


def _background(mask: Mask, observation: CameraObservation) -> Array:
    """The colour image (H, W, 3) BGR, or the depth as grey when there is none, the mask tinted."""
    if observation.rgb is not None:
        image = cv2.cvtColor(observation.rgb, cv2.COLOR_RGB2BGR)
    else:
        depth = np.nan_to_num(observation.depth_m, posinf=0.0)
        grey = cv2.normalize(depth, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
        image = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    tint = image.copy()
    tint[mask] = (0.5 * tint[mask] + 0.5 * np.array([255, 120, 0])).astype(np.uint8)
    return tint


def _pt(xy: Array) -> tuple[int, int]:
    return round(float(xy[0])), round(float(xy[1]))


def _label(image: Array, text: str, xy: Array, colour: tuple[int, int, int]) -> None:
    cv2.putText(image, text, _pt(xy + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.35, colour, 1, cv2.LINE_AA)


def draw_rectangle(image: Array, mask: Mask, observation: CameraObservation) -> None:
    """Alg. 2's rectangular construction and the runtime's corners by role, drawn on ``image``."""
    from vlbc.runtime.perception.deformable import rectangle_corners, rectangle_state, smooth_mask
    from vlbc.runtime.perception.orientation import largest_contour

    contour = largest_contour(smooth_mask(mask)).astype(np.int32)  # (N, 2)
    hull = cv2.convexHull(contour.reshape(-1, 1, 2))
    cv2.polylines(image, [contour.reshape(-1, 1, 2)], True, _BGR["outline"], 1)
    cv2.polylines(image, [hull], True, _BGR["hull"], 1)
    quad = rectangle_corners(mask)  # (4, 2)
    cv2.polylines(image, [np.round(quad).astype(np.int32).reshape(-1, 1, 2)], True, _BGR["quad"], 1)
    for i, xy in enumerate(quad):
        _label(image, str(i + 1), xy, _BGR["quad"])
    state = rectangle_state(mask, observation)
    for role, p_world_m in state.corners_m.items():
        uv = np.array(project_point_px(p_world_m, observation.K, observation.T_world_cam))
        cv2.circle(image, _pt(uv), 4, _BGR["corner"], -1)
        _label(image, role, uv, _BGR["corner"])


def draw_linear(image: Array, mask: Mask) -> None:
    """Alg. 2's linear construction: skeleton, junctions, principal curve and its quantile points."""
    from skimage.morphology import skeletonize

    from vlbc.runtime.perception.cable_curve import junction_regions, principal_curve, stroke_width_px
    from vlbc.runtime.perception.deformable import (
        arc_length_quantiles,
        largest_component,
        smooth_mask,
        smooth_path,
    )

    cable = largest_component(smooth_mask(mask))
    skeleton = np.asarray(skeletonize(cable, method="zhang"))
    image[skeleton] = _BGR["skeleton"]
    width_px = stroke_width_px(cable, skeleton)
    radius_px = max(2, round(width_px))
    _, centres = junction_regions(skeleton, radius_px)
    for xy in centres:
        cv2.circle(image, _pt(xy), radius_px + 2, _BGR["junction"], 1)
    curve = smooth_path(principal_curve(cable, skeleton))  # (M, 2)
    cv2.polylines(image, [np.round(curve).astype(np.int32).reshape(-1, 1, 2)], False, _BGR["curve"], 1)
    for i, xy in enumerate(arc_length_quantiles(curve, QUANTILES, endpoint=True)):
        cv2.circle(image, _pt(xy), 3, _BGR["corner"], -1)
        _label(image, f"q{i}", xy, _BGR["corner"])


def draw_axis(image: Array, mask: Mask) -> None:
    """Alg. 1: the mask's outline and its principal axis from second-order image moments."""
    from vlbc.runtime.perception.orientation import largest_contour, principal_axis

    contour = largest_contour(mask).astype(np.int32)
    cv2.polylines(image, [contour.reshape(-1, 1, 2)], True, _BGR["outline"], 1)
    rows, cols = np.nonzero(mask)
    centroid, axis = principal_axis(np.column_stack([cols, rows]).astype(np.float64))
    half_px = 0.5 * float(np.ptp(np.column_stack([cols, rows]) @ axis))
    cv2.arrowedLine(image, _pt(centroid - half_px * axis), _pt(centroid + half_px * axis), _BGR["axis"], 1)
    cv2.circle(image, _pt(centroid), 3, _BGR["axis"], -1)


def _crop(image: Array, mask: Mask) -> Array:
    """The part of ``image`` around the mask, its shorter side enlarged to at least ``MIN_SIDE_PX``."""
    rows, cols = np.nonzero(mask)
    h, w = mask.shape
    r0, r1 = max(0, rows.min() - MARGIN_PX), min(h, rows.max() + MARGIN_PX + 1)
    c0, c1 = max(0, cols.min() - MARGIN_PX), min(w, cols.max() + MARGIN_PX + 1)
    crop = image[r0:r1, c0:c1]
    scale = max(1.0, MIN_SIDE_PX / min(crop.shape[:2]))
    return cv2.resize(crop, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)


def anchor_picture(mask: Mask, observation: CameraObservation, kind: str, anchor: str) -> Array:
    """The picture (h, w, 3) BGR of one object's anchor construction on one grounded mask.

    Args:
        mask: the grounder's mask (H, W) of the object.
        observation: the frame it was segmented from.
        kind: the object's kind in the spec (``rigid``, ``articulated``, ``deformable``).
        anchor: its anchor type in the spec.

    Raises:
        ObjectLostError: when the construction fails on this mask (it is empty, too small).
    """
    if not mask.any():
        raise ObjectLostError("", "the mask is empty")
    image = _background(mask, observation)
    if kind == "deformable" and anchor == "corner":
        draw_rectangle(image, mask, observation)
    elif kind == "deformable":
        draw_linear(image, mask)
    else:
        draw_axis(image, mask)
    return _crop(image, mask)


class AnchorImages:
    """An episode observer that writes :func:`anchor_picture` PNGs into a folder.

    Args:
        folder: where the pictures go, named ``<sim time in ms>_<object>.png``.
        period_s: at most one picture per object per this much simulated time.
    """

    def __init__(self, folder: Path, period_s: float = DEFAULT_PERIOD_S) -> None:
        self.folder = folder
        self.period_s = period_s
        self.written: list[Path] = []
        self._objects: dict[str, tuple[str, str, str]] = {}  # prompt -> (name, kind, anchor)
        self._last_s: dict[str, float] = {}

    def wrap_grounder(self, grounder: Grounder, tree_ir: TreeIR) -> Grounder:
        """The grounder, wrapped so that every mask it returns reaches :meth:`on_mask`."""
        self._objects = {o.prompt: (o.name, o.kind, o.anchor) for o in tree_ir.objects}
        self.folder.mkdir(parents=True, exist_ok=True)
        return RecordingGrounder(grounder, self.on_mask)

    def on_mask(self, prompt: str, mask: Mask, observation: CameraObservation) -> None:
        """Write the picture of this mask, unless one of the object was written less than a period ago."""
        name, kind, anchor = self._objects.get(prompt, (prompt, "rigid", "centroid"))
        if observation.time_s - self._last_s.get(name, -np.inf) < self.period_s:
            return
        try:
            picture = anchor_picture(mask, observation, kind, anchor)
        except ObjectLostError:
            return  # the tree reports a lost object itself; there is nothing to draw
        self._last_s[name] = observation.time_s
        path = self.folder / f"{round(observation.time_s * 1000):06d}_{_file_name(name)}.png"
        cv2.imwrite(str(path), picture)
        self.written.append(path)

    def begin(self, start: EpisodeStart) -> None:
        """Nothing to prepare."""

    def on_sample(self, robot: Robot) -> None:
        """Nothing to do per control sample."""

    def after_tick(self, tick: TickReport) -> None:
        """Nothing to do per tick."""

    def finish(self, result: EpisodeResult) -> None:
        """Nothing to close: each picture is written when its mask comes."""

    def close(self) -> None:
        """Nothing to release."""


def _file_name(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
