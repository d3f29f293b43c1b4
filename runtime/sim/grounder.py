"""The simulated grounder: plays Florence-2 + SAM2 with MuJoCo's segmentation render.

Given a language prompt it picks the scene object whose label words occur in the
prompt (open-vocabulary matching by words) and returns that object's visible
pixels: exactly (the oracle), perturbed by a uniform erosion/dilation (``--mask-noise``),
or degraded like a real segmenter's mask by a
:class:`~vlbc.runtime.sim.mask_errors.MaskErrorModel` (realistic perception).
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.grounder import perturb_mask
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.sim.mask_errors import MaskErrorModel, MaskScene, Rgb, degrade
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import GroundingLabel


class SimGrounder:
    """A :class:`~vlbc.runtime.perception.grounder.Grounder` over a simulated scene.

    Args:
        sim: the simulation whose segmentation render stands in for the VLM.
        labels: the scene bodies it can recognise, by words.
        camera: the camera the observations come from.
        noise_px: maximum mask erosion/dilation in pixels (0: exact masks).
        rng: randomness for the mask noise and the error model.
        errors: a real segmenter's errors to play (None: none beyond ``noise_px``).

    Attributes:
        events: how often each error of the model happened (``missed``, ``merged``, ...).
    """

    def __init__(
        self,
        sim: Simulation,
        labels: Sequence[GroundingLabel],
        camera: str,
        noise_px: int = 0,
        rng: np.random.Generator | None = None,
        errors: MaskErrorModel | None = None,
    ) -> None:
        self._sim = sim
        self._labels = tuple(labels)
        self._camera = camera
        self._noise_px = noise_px
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._errors = errors
        self._objects = tuple(sim.body_id(b.name) for b in sim.scene.bodies)
        self._colours = {i: _mean_colour(sim, i) for i in self._objects} if errors is not None else {}
        self._largest_px: dict[int, int] = {}
        self.events: Counter[str] = Counter()

    def _match(self, prompt: str) -> GroundingLabel:
        words = set(re.findall(r"[a-z]+", prompt.lower()))
        for label in self._labels:
            if words & set(label.words):
                return label
        known = ", ".join(w for lab in self._labels for w in lab.words)
        raise ObjectLostError(prompt, f"nothing in the scene matches the prompt (the scene shows: {known})")

    def ground(self, prompt: str, observation: CameraObservation) -> NDArray[np.bool_]:
        """Mask (H, W) of the object the prompt names, as seen in ``observation``.

        Raises:
            ObjectLostError: the prompt names nothing in the scene, or the object is not visible.
        """
        label = self._match(prompt)
        body_ids = self._sim.render_body_ids(self._camera)
        target = self._sim.body_id(label.body)
        mask = body_ids == target if self._errors is None else self._degraded(body_ids, target, self._errors)
        mask = mask | _touching_parts(
            body_ids, body_ids == target, [self._sim.body_id(p) for p in label.parts]
        )
        if self._noise_px > 0:
            mask = perturb_mask(mask, self._rng, self._noise_px)
        if not mask.any():
            raise ObjectLostError(prompt, "the object is not visible from the camera")
        return mask

    def _degraded(
        self, body_ids: NDArray[np.int32], target: int, errors: MaskErrorModel
    ) -> NDArray[np.bool_]:
        area_px = int((body_ids == target).sum())
        self._largest_px[target] = max(self._largest_px.get(target, 0), area_px)
        scene = MaskScene(body_ids, self._objects, self._colours)
        out = degrade(errors, scene, target, self._largest_px[target], self._rng)
        self.events.update(out.events)
        return out.mask


def _touching_parts(
    body_ids: NDArray[np.int32], target: NDArray[np.bool_], parts: Sequence[int]
) -> NDArray[np.bool_]:
    """The pixels (H, W) of the parts whose image touches the target's (within one pixel)."""
    grown = target.copy()
    grown[1:] |= target[:-1]
    grown[:-1] |= target[1:]
    grown[:, 1:] |= target[:, :-1]
    grown[:, :-1] |= target[:, 1:]
    out = np.zeros_like(target)
    for part in parts:
        pixels = body_ids == part
        if (pixels & grown).any():
            out |= pixels
    return out


def _mean_colour(sim: Simulation, body_id: int) -> Rgb:
    """The mean RGB of the geoms of a root body (what a look-alike is judged by)."""
    geoms = sim.model.body_rootid[sim.model.geom_bodyid] == body_id
    r, g, b = sim.model.geom_rgba[geoms, :3].mean(axis=0)
    return (float(r), float(g), float(b))
