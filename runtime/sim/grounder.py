"""The simulated grounder: plays Florence-2 + SAM2 with MuJoCo's segmentation render.

Given a language prompt it picks the scene object whose label words occur in the
prompt (open-vocabulary matching by words) and returns that object's visible
pixels: exactly (the oracle), perturbed by a uniform erosion/dilation (``--mask-noise``),
or degraded like a real segmenter's mask by a
:class:`~vlbc.runtime.sim.mask_errors.MaskErrorModel` (realistic perception).

In a cluttered scene (``--clutter N``, :mod:`vlbc.runtime.sim.clutter`) it is a detector, not an
oracle: the label words are a category, every visible body whose label shares the prompt's
category word is a candidate segment (the segmentation render only splits the image into
segments, as SAM would), and the prompt's attributes, judged from the frame's colour image and
depth (:mod:`vlbc.runtime.perception.attributes`), pick one of them; candidates the prompt
cannot tell apart are drawn among by a seeded generator. A segment that is not the prompt's
object is counted as ``wrong_pick`` in :attr:`SimGrounder.events` (bookkeeping only: the
pick never reads which body is the target).
"""

from __future__ import annotations

import copy
import re
from collections import Counter
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from vlbc.runtime.perception.attributes import pick_by_attributes, prompt_attributes
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.grounder import perturb_mask
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.sim.mask_errors import MaskErrorModel, MaskScene, Rgb, degrade
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import GroundingLabel

MIN_SEGMENT_PX = 20
"""A body with fewer visible pixels is no detection (with distractors)."""


class SimGrounder:
    """A :class:`~vlbc.runtime.perception.grounder.Grounder` over a simulated scene.

    Args:
        sim: the simulation whose segmentation render stands in for the VLM.
        labels: the scene bodies it can recognise, by words.
        camera: the camera the observations come from.
        noise_px: maximum mask erosion/dilation in pixels (0: exact masks).
        rng: randomness for the mask noise and the error model.
        errors: a real segmenter's errors to play (None: none beyond ``noise_px``).
        distractors: the labels of the clutter's bodies (look-alikes carry their target's category
            words); none: the prompt's object is the first label its words match, as without clutter.
        pick_rng: the draws among candidates the prompt cannot tell apart (its own stream, so that
            the mask errors' draws do not shift).

    Attributes:
        events: how often each error of the model happened (``missed``, ``merged``, ...), and with
            distractors ``wrong_pick`` (a frame whose returned segment was a look-alike's),
            ``lookalike_rejected`` (one with several candidates, the right one picked) and
            ``ambiguous`` (one whose pick was drawn), ``no_match`` (one whose candidates all lacked
            the prompt's colour: the object is lost).
    """

    def __init__(
        self,
        sim: Simulation,
        labels: Sequence[GroundingLabel],
        camera: str,
        noise_px: int = 0,
        rng: np.random.Generator | None = None,
        errors: MaskErrorModel | None = None,
        distractors: Sequence[GroundingLabel] = (),
        pick_rng: np.random.Generator | None = None,
    ) -> None:
        self._sim = sim
        self._labels = tuple(labels)
        self._camera = camera
        self._noise_px = noise_px
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._errors = errors
        roots = tuple(sim.body_id(b.name) for b in sim.scene.bodies)
        # labels of child bodies (a pen bag's zipper pull) are parts segmented on their own
        self._parts = frozenset(sim.body_id(b.body) for b in self._labels) - set(roots)
        self._objects = (*roots, *sorted(self._parts))
        self._colours = {i: _mean_colour(sim, i) for i in self._objects} if errors is not None else {}
        self._largest_px: dict[int, int] = {}
        self._distractors = tuple(distractors)
        self._pick_rng = pick_rng if pick_rng is not None else np.random.default_rng(1)
        self._drawn: dict[str, int] = {}  # prompt -> the segment drawn when the prompt was ambiguous
        self.events: Counter[str] = Counter()

    def aside(self, rng: np.random.Generator) -> SimGrounder:
        """This grounder with its errors drawn from ``rng`` and its own event counts: the
        segmenter asked about the objects a plan looks at besides its skill's own (a real one
        answers both alike), leaving this one's draws as they were."""
        other = copy.copy(self)
        other._rng = rng
        other._pick_rng = copy.deepcopy(self._pick_rng)
        other._drawn = dict(self._drawn)
        other._largest_px = dict(self._largest_px)
        other.events = Counter()
        return other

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
        body_ids = self._sim.render_body_ids(self._camera, self._parts)
        if self._distractors:
            label = self._detect(prompt, label, body_ids, observation)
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

    def _detect(
        self, prompt: str, named: GroundingLabel, body_ids: NDArray[np.int32], observation: CameraObservation
    ) -> GroundingLabel:
        """The candidate segment the prompt's attributes pick (``named``: the prompt's object, only
        to count a wrong pick).

        The candidates are the visible bodies whose labels share the prompt's category word;
        their segments are judged by :func:`~vlbc.runtime.perception.attributes.pick_by_attributes`
        on the frame's colour image (``observation.rgb``, else the camera's render of this instant)
        and depth.

        Raises:
            ObjectLostError: no candidate is in view, or none has the prompt's colour.
        """
        category = set(re.findall(r"[a-z]+", prompt.lower())) & set(named.words)
        labels = [lab for lab in (*self._labels, *self._distractors) if category & set(lab.words)]
        visible = [
            lab for lab in labels if int((body_ids == self._sim.body_id(lab.body)).sum()) >= MIN_SEGMENT_PX
        ]
        if not visible:
            raise ObjectLostError(prompt, "the object is not visible from the camera")
        segments = [body_ids == self._sim.body_id(lab.body) for lab in visible]
        attributes = prompt_attributes(prompt)
        rgb = observation.rgb
        if rgb is None and attributes.colour is not None:
            rgb = self._sim.render_rgb(self._camera)
        best = pick_by_attributes(attributes, segments, observation, rgb).best
        if not best:
            self.events["no_match"] += 1
            raise ObjectLostError(prompt, f"no {'/'.join(sorted(category))} in view is {attributes.colour}")
        picked = visible[best[0]] if len(best) == 1 else self._draw(prompt, [visible[i] for i in best])
        if picked.body != named.body:
            self.events["wrong_pick"] += 1
        elif len(visible) > 1:
            self.events["lookalike_rejected"] += 1
        return picked

    def _draw(self, prompt: str, tied: Sequence[GroundingLabel]) -> GroundingLabel:
        """One of the candidates the prompt cannot tell apart: the one drawn before for this prompt
        while it stays among them (the segmenter tracks it), else a fresh seeded draw."""
        self.events["ambiguous"] += 1
        ids = [self._sim.body_id(lab.body) for lab in tied]
        if self._drawn.get(prompt) not in ids:
            self._drawn[prompt] = ids[int(self._pick_rng.integers(len(ids)))]
        return tied[ids.index(self._drawn[prompt])]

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
    model = sim.model
    owner = model.body_rootid if model.body_rootid[body_id] == body_id else np.arange(model.nbody)
    geoms = owner[model.geom_bodyid] == body_id  # a part (a child body): its own geoms
    if geoms.any():
        r, g, b = model.geom_rgba[geoms, :3].mean(axis=0)
    else:  # a flex (a towel): its vertices' root body has no geoms
        flexes = model.body_rootid[model.flex_vertbodyid[model.flex_vertadr]] == body_id
        r, g, b = model.flex_rgba[flexes, :3].mean(axis=0)
    return (float(r), float(g), float(b))
