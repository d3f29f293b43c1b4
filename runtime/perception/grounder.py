"""The interface between language prompts and object masks, plus mask noise for robustness tests."""

from __future__ import annotations

from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.observation import CameraObservation

__all__ = ["Grounder", "ObjectLostError", "perturb_mask"]


class Grounder(Protocol):
    """Anything that turns a language prompt into a binary object mask (Florence-2 + SAM2 in the paper)."""

    def ground(self, prompt: str, observation: CameraObservation) -> NDArray[np.bool_]:
        """Segment the object named by ``prompt``.

        Args:
            prompt: task-relevant object prompt, e.g. "the blue mug".
            observation: the current camera frame.

        Returns:
            (H, W) bool mask of the object's pixels.

        Raises:
            ObjectLostError: when nothing matching the prompt is visible.
        """
        ...


def perturb_mask(mask: NDArray[np.bool_], rng: np.random.Generator, max_px: int) -> NDArray[np.bool_]:
    """Simulate segmentation noise: erode or dilate the mask by a random 0..max_px pixels.

    Args:
        mask: (H, W) bool mask.
        rng: random generator (draws the radius and whether to erode or dilate).
        max_px: largest erosion/dilation radius in pixels.

    Returns:
        (H, W) bool perturbed mask (may be empty after a strong erosion of a thin object).
    """
    radius_px = int(rng.integers(0, max_px + 1)) if max_px > 0 else 0
    erode = bool(rng.integers(0, 2))
    if radius_px == 0:
        return mask.copy()
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius_px + 1, 2 * radius_px + 1))
    op = cv2.erode if erode else cv2.dilate
    return op(mask.astype(np.uint8), kernel).astype(bool)
