"""The simulated grounder: plays Florence-2 + SAM2 with MuJoCo's segmentation render.

Given a language prompt it picks the scene object whose label words occur in the
prompt (open-vocabulary matching by words) and returns that object's visible
pixels, optionally perturbed like a real segmenter's mask.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.grounder import perturb_mask
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import GroundingLabel


class SimGrounder:
    """A :class:`~vlbc.runtime.perception.grounder.Grounder` over a simulated scene.

    Args:
        sim: the simulation whose segmentation render stands in for the VLM.
        labels: the scene bodies it can recognise, by words.
        camera: the camera the observations come from.
        noise_px: maximum mask erosion/dilation in pixels (0: exact masks).
        rng: randomness for the mask noise.
    """

    def __init__(
        self,
        sim: Simulation,
        labels: Sequence[GroundingLabel],
        camera: str,
        noise_px: int = 0,
        rng: np.random.Generator | None = None,
    ) -> None:
        self._sim = sim
        self._labels = tuple(labels)
        self._camera = camera
        self._noise_px = noise_px
        self._rng = rng if rng is not None else np.random.default_rng(0)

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
        mask = body_ids == self._sim.body_id(label.body)
        if self._noise_px > 0:
            mask = perturb_mask(mask, self._rng, self._noise_px)
        if not mask.any():
            raise ObjectLostError(prompt, "the object is not visible from the camera")
        return mask
