"""How a real open-vocabulary segmenter errs, as a seeded model over the simulator's true masks.

Florence-2 + SAM2 on a real camera do not return the exact visible pixels of an
object. :class:`MaskErrorModel` degrades the segmentation render the way they do:

- **boundary noise**: the outline wobbles (a smooth random field added to the signed
  distance of the mask, ``boundary_sigma_px``) and the whole mask grows or shrinks by up
  to ``boundary_bias_px``;
- **occlusion**: once less than ``occluded_below`` of the largest area seen of the object is
  visible, SAM2 returns only the largest visible part (``p_partial``) or nothing
  (``p_missed``);
- **merges**: a touching object (within ``touch_px``) is segmented with it (``p_merge``);
- **false positives**: a look-alike surface (an object of a similar colour, RGB distance below
  ``lookalike_rgb``) is added to the mask (``p_false_positive``).

Every draw comes from the grounder's seeded generator, so an episode's errors depend only
on its seed. The rates are assumptions (no data set of the paper's segmenter errors is
available here); docs/results.md lists them beside the numbers they produced.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

Mask = NDArray[np.bool_]
Rgb = tuple[float, float, float]

EVENTS = ("boundary", "partial", "missed", "merged", "false_positive")
"""What can happen to one mask (``boundary`` always does when the model is on)."""


@dataclass(frozen=True)
class MaskErrorModel:
    """Rates and sizes of segmentation errors (see the module docstring)."""

    boundary_sigma_px: float = 1.0
    boundary_smooth_px: float = 4.0
    boundary_bias_px: float = 1.0
    occluded_below: float = 0.5
    p_partial: float = 0.3
    p_missed: float = 0.1
    touch_px: int = 2
    p_merge: float = 0.1
    lookalike_rgb: float = 0.15
    p_false_positive: float = 0.05


@dataclass(frozen=True)
class MaskScene:
    """What the error model may use of one frame: the per-pixel body ids and body colours.

    Attributes:
        body_ids: (H, W) root-body id per pixel (-1: background).
        object_ids: the ids of free objects that can be confused with the target (no robot, no table).
        colours: mean RGB in [0, 1] per object id.
    """

    body_ids: NDArray[np.int32]
    object_ids: tuple[int, ...]
    colours: Mapping[int, Rgb]


@dataclass(frozen=True)
class DegradedMask:
    """A segmenter's mask and what happened to it."""

    mask: Mask
    events: tuple[str, ...]


def degrade(
    model: MaskErrorModel, scene: MaskScene, target_id: int, reference_area_px: int, rng: np.random.Generator
) -> DegradedMask:
    """The mask a real segmenter would return for ``target_id`` in this frame.

    Args:
        model: error rates and sizes.
        scene: body ids and colours of the frame.
        target_id: the body the prompt names.
        reference_area_px: the largest visible area of the target seen so far (for occlusion).
        rng: the grounder's seeded generator (always drawn the same number of times).
    """
    draws = rng.random(4)  # (4,) one uniform per event, whether or not it can happen
    truth = scene.body_ids == target_id
    events: list[str] = []
    mask = truth
    if _occluded(model, int(truth.sum()), reference_area_px):
        if draws[0] < model.p_missed:
            return DegradedMask(np.zeros_like(truth), ("missed",))
        if draws[0] < model.p_missed + model.p_partial:
            mask, events = largest_part(mask), ["partial"]
    neighbour = _touching_object(model, scene, truth, target_id)
    if neighbour is not None and draws[1] < model.p_merge:
        mask, events = mask | (scene.body_ids == neighbour), [*events, "merged"]
    lookalike = _lookalike_object(model, scene, target_id)
    if lookalike is not None and draws[2] < model.p_false_positive:
        mask, events = mask | (scene.body_ids == lookalike), [*events, "false_positive"]
    mask = wobble_boundary(mask, model, rng, bias_draw=float(draws[3]))
    return DegradedMask(mask, (*events, "boundary"))


def _occluded(model: MaskErrorModel, area_px: int, reference_area_px: int) -> bool:
    return reference_area_px > 0 and area_px < model.occluded_below * reference_area_px


def largest_part(mask: Mask) -> Mask:
    """The largest 8-connected component of a mask (all False for an empty one)."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    if count <= 1:
        return np.zeros_like(mask)
    biggest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return np.asarray(labels == biggest)


def _touching_object(model: MaskErrorModel, scene: MaskScene, truth: Mask, target_id: int) -> int | None:
    """The object with the most pixels within ``touch_px`` of the target's mask, if any."""
    if not truth.any():
        return None
    kernel = np.ones((2 * model.touch_px + 1, 2 * model.touch_px + 1), np.uint8)
    ring = cv2.dilate(truth.astype(np.uint8), kernel).astype(bool) & ~truth
    ids, counts = np.unique(scene.body_ids[ring], return_counts=True)
    pairs = zip(ids.tolist(), counts.tolist(), strict=True)
    candidates = [(count, i) for i, count in pairs if _confusable(scene, i, target_id)]
    return max(candidates)[1] if candidates else None


def _lookalike_object(model: MaskErrorModel, scene: MaskScene, target_id: int) -> int | None:
    """The visible object whose colour is closest to the target's, if closer than ``lookalike_rgb``."""
    if target_id not in scene.colours:
        return None
    target = np.asarray(scene.colours[target_id])
    visible = set(np.unique(scene.body_ids).tolist())
    distances = [
        (float(np.linalg.norm(np.asarray(scene.colours[i]) - target)), i)
        for i in scene.object_ids
        if i in visible and i in scene.colours and _confusable(scene, i, target_id)
    ]
    best = min(distances, default=None)
    return best[1] if best is not None and best[0] < model.lookalike_rgb else None


def _confusable(scene: MaskScene, body_id: int, target_id: int) -> bool:
    return body_id != target_id and body_id in scene.object_ids


def wobble_boundary(mask: Mask, model: MaskErrorModel, rng: np.random.Generator, bias_draw: float) -> Mask:
    """Move the outline by a smooth random field and a uniform grow/shrink.

    The signed distance to the outline (positive inside) gets a bias uniform in
    ``±boundary_bias_px`` and smoothed Gaussian noise of ``boundary_sigma_px``; the mask is where
    the sum stays positive. Only a window around the mask is touched (and drawn for).
    """
    if not mask.any():
        return mask
    margin = int(np.ceil(3 * model.boundary_smooth_px + model.boundary_bias_px + 2 * model.boundary_sigma_px))
    rows, cols = np.nonzero(mask)
    r0, c0 = max(rows.min() - margin, 0), max(cols.min() - margin, 0)
    r1, c1 = min(rows.max() + margin + 1, mask.shape[0]), min(cols.max() + margin + 1, mask.shape[1])
    window = mask[r0:r1, c0:c1]  # (h, w)
    inside = cv2.distanceTransform(window.astype(np.uint8), cv2.DIST_L2, 3)
    outside = cv2.distanceTransform((~window).astype(np.uint8), cv2.DIST_L2, 3)
    signed_px = inside - outside + 0.5  # (h, w), > 0 inside
    bias_px = (2.0 * bias_draw - 1.0) * model.boundary_bias_px
    noise = rng.standard_normal(window.shape).astype(np.float32)  # (h, w)
    smooth = np.asarray(cv2.GaussianBlur(noise, (0, 0), model.boundary_smooth_px), dtype=np.float32)
    smooth = smooth * (model.boundary_sigma_px / max(float(smooth.std()), 1e-6))
    out = np.zeros_like(mask)
    out[r0:r1, c0:c1] = signed_px + bias_px + smooth > 0
    return out
