"""Picking the object a prompt means among detections of one category, by the prompt's attributes.

An open-vocabulary detector (Florence-2) returns every object of the prompt's category
("mug": the red mug and the blue one beside it); the prompt's attributes decide which one
is meant, judged from the observation only:

- a **colour word** (``red``, ``blue``, ...; :data:`COLOURS`): the candidate whose segment's mean
  RGB in the camera image is nearest the named colour (hue for chromatic names, saturation and
  value for white, grey and black); a candidate scoring :data:`MAX_COLOUR_SCORE` or worse is no
  match at all (a red bottle is not "the white bottle", even when it is the only bottle in view);
- a **size word** (``tall``/``short``: the segment's height above the table from the depth;
  ``large``/``big``/``small``: its visible area in m²; ``long``: its longest horizontal extent):
  the extreme candidate;
- no attribute, or candidates that the attribute cannot tell apart: the pick is ambiguous
  (:class:`AttributePick` with ``ambiguous`` set), and the caller draws among the tied ones.
"""

from __future__ import annotations

import colorsys
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.observation import CameraObservation

Mask = NDArray[np.bool_]


@dataclass(frozen=True)
class NamedColour:
    """A colour word's appearance: a hue (deg; None for white, grey, black) or a value band."""

    hue_deg: float | None
    value_range: tuple[float, float] = (0.0, 1.0)


COLOURS: Mapping[str, NamedColour] = {
    "red": NamedColour(0.0),
    "orange": NamedColour(25.0),
    "yellow": NamedColour(50.0),
    "green": NamedColour(120.0),
    "blue": NamedColour(220.0),
    "purple": NamedColour(280.0),
    "pink": NamedColour(330.0),
    "white": NamedColour(None, (0.7, 1.0)),
    "grey": NamedColour(None, (0.3, 0.7)),
    "gray": NamedColour(None, (0.3, 0.7)),
    "black": NamedColour(None, (0.0, 0.3)),
}
"""The colour words the grounder understands."""

ACHROMATIC_SATURATION = 0.25
"""Below this saturation a segment has no hue (white, grey or black)."""

SIZE_WORDS: Mapping[str, tuple[str, int]] = {
    "tall": ("height", +1),
    "short": ("height", -1),
    "large": ("area", +1),
    "big": ("area", +1),
    "small": ("area", -1),
    "long": ("length", +1),
}
"""Size words: the measured quantity and whether the largest (+1) or smallest (-1) is meant."""

MAX_COLOUR_SCORE = 0.5
"""A segment whose colour scores this or worse for the prompt's colour word does not match it
(a hue 90 deg off, or a saturated colour for white, grey or black)."""
TIE_COLOUR = 0.05
"""Colour scores closer than this cannot be told apart."""
TIE_SIZE_FRACTION = 0.1
"""Sizes within this fraction of the largest one cannot be told apart."""


@dataclass(frozen=True)
class PromptAttributes:
    """What a prompt says about its object besides the category."""

    colour: str | None = None
    size: str | None = None

    @property
    def any(self) -> bool:
        """The prompt names an attribute."""
        return self.colour is not None or self.size is not None


@dataclass(frozen=True)
class AttributePick:
    """The candidates (indices into the given segments) that best fit the prompt's attributes.

    Attributes:
        best: the indices of the best-fitting candidates (one unless tied; none when no candidate
            has the prompt's colour).
        ambiguous: more than one candidate fits equally (or the prompt names no attribute).
    """

    best: tuple[int, ...]

    @property
    def ambiguous(self) -> bool:
        return len(self.best) > 1


def prompt_attributes(prompt: str) -> PromptAttributes:
    """The first colour word and the first size word of ``prompt`` (lower-cased words)."""
    words = re.findall(r"[a-z]+", prompt.lower())
    colour = next((w for w in words if w in COLOURS), None)
    size = next((w for w in words if w in SIZE_WORDS), None)
    return PromptAttributes(colour, size)


def colour_score(rgb: tuple[float, float, float], name: str) -> float:
    """How far a mean RGB in [0, 1] is from the colour word ``name`` (0: a perfect fit, up to ~2)."""
    hue, saturation, value = colorsys.rgb_to_hsv(*rgb)
    named = COLOURS[name]
    if named.hue_deg is None:
        if saturation >= ACHROMATIC_SATURATION:
            return 1.0 + saturation  # a colour, not white, grey or black
        lo, hi = named.value_range
        off_band = max(lo - value, value - hi, 0.0)
        return saturation + off_band
    if saturation < ACHROMATIC_SATURATION:
        return 1.0 + (ACHROMATIC_SATURATION - saturation)
    distance_deg = abs((hue * 360.0 - named.hue_deg + 180.0) % 360.0 - 180.0)
    return distance_deg / 180.0


def mean_rgb(rgb: NDArray[np.uint8], mask: Mask) -> tuple[float, float, float]:
    """The mean colour in [0, 1] of the masked pixels of an (H, W, 3) image."""
    r, g, b = (rgb[mask].astype(np.float64).mean(axis=0) / 255.0).tolist()
    return (float(r), float(g), float(b))


def world_points(observation: CameraObservation, mask: Mask) -> NDArray[np.float64]:
    """The masked pixels with a depth return, back-projected to world points (n, 3)."""
    v, u = np.nonzero(mask)
    z = observation.depth_m[v, u].astype(np.float64)
    ok = np.isfinite(z) & (z > 0.0)
    u, v, z = u[ok], v[ok], z[ok]
    K = observation.K
    x = (u - K[0, 2]) * z / K[0, 0]
    y = (v - K[1, 2]) * z / K[1, 1]
    cam = np.stack([x, y, z, np.ones_like(z)])  # (4, n)
    points: NDArray[np.float64] = (observation.T_world_cam @ cam)[:3].T
    return points


def size_of(observation: CameraObservation, mask: Mask, quantity: str) -> float:
    """A segment's ``height`` (m above the table, 95th percentile), ``area`` (m² of visible
    surface) or ``length`` (m, longest horizontal extent, 5th-95th percentile) from the depth."""
    points = world_points(observation, mask)
    if len(points) == 0:
        return 0.0
    if quantity == "height":
        return float(np.quantile(points[:, 2], 0.95))
    if quantity == "area":
        z = observation.depth_m[mask]
        z = z[np.isfinite(z) & (z > 0.0)].astype(np.float64)
        return float(np.sum(z**2) / (observation.K[0, 0] * observation.K[1, 1]))
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    _, _, axes = np.linalg.svd(xy, full_matrices=False)
    along = xy @ axes[0]
    return float(np.quantile(along, 0.95) - np.quantile(along, 0.05))


def pick_by_attributes(
    attributes: PromptAttributes,
    segments: Sequence[Mask],
    observation: CameraObservation,
    rgb: NDArray[np.uint8] | None,
) -> AttributePick:
    """The segments (candidates of the prompt's category) that fit ``attributes`` best.

    Args:
        attributes: the prompt's attributes.
        segments: one mask (H, W) per candidate detection.
        observation: the frame (its depth for size words).
        rgb: the frame's colour image (H, W, 3) (needed for a colour word).
    """
    best = tuple(range(len(segments)))
    if attributes.colour is not None and rgb is not None and best:
        scores = [colour_score(mean_rgb(rgb, segments[i]), attributes.colour) for i in best]
        low = min(scores)
        best = tuple(
            i for i, s in zip(best, scores, strict=True) if s - low < TIE_COLOUR and s < MAX_COLOUR_SCORE
        )
    if attributes.size is not None and len(best) > 1:
        quantity, sign = SIZE_WORDS[attributes.size]
        sizes = [sign * size_of(observation, segments[i], quantity) for i in best]
        top = max(sizes)
        scale = max(abs(s) for s in sizes) or 1.0
        best = tuple(i for i, s in zip(best, sizes, strict=True) if top - s < TIE_SIZE_FRACTION * scale)
    return AttributePick(best)
