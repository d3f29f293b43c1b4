"""Pictures of Alg. 2 (linear prior) on a cable: its mask, skeleton, principal curve and quantiles.

:func:`draw_cable` draws one grounding; :class:`CableViews` is an episode observer that keeps
the first grounding of the cable and, once the episode ends, grounds it once more (the final
coil), and writes both with :func:`draw_cable`. It sees only what the runtime sees (the
grounder's masks and the robot's camera)::

    python -c "from vlbc.runtime.debug.alg2 import write_episode_views as w; w(100, 'docs/images/alg2')"
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.perception.deformable import largest_component, linear_state, smooth_mask
from vlbc.runtime.perception.grounder import Grounder
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.perception.orientation import Mask
from vlbc.runtime.robot.protocol import Robot

QUANTILE_COLOURS = {
    0.0: (40, 40, 230),
    0.25: (0, 160, 255),
    0.5: (60, 200, 60),
    0.75: (230, 160, 0),
    1.0: (200, 40, 200),
}
"""The quantile points drawn, with their BGR colours (0: the end on the robot's left)."""
CROP_MARGIN_PX = 30
SCALE = 4


def draw_cable(mask: Mask, observation: CameraObservation, title: str = "") -> NDArray[np.uint8]:
    """One grounding of a cable, cropped about it and enlarged :data:`SCALE` times (BGR): the mask
    grey, its skeleton white (Zhang-Suen), the principal curve orange, the quantile points of
    :data:`QUANTILE_COLOURS` as labelled dots."""
    from skimage.morphology import skeletonize

    rows, cols = np.nonzero(mask)
    r0, r1 = max(rows.min() - CROP_MARGIN_PX, 0), min(rows.max() + CROP_MARGIN_PX, mask.shape[0])
    c0, c1 = max(cols.min() - CROP_MARGIN_PX, 0), min(cols.max() + CROP_MARGIN_PX, mask.shape[1])
    skeleton = skeletonize(largest_component(smooth_mask(mask)), method="zhang")
    image = np.zeros((*mask.shape, 3), np.uint8)
    image[mask] = (110, 110, 110)
    image = cv2.resize(image[r0:r1, c0:c1], None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)
    for r, c in zip(*np.nonzero(skeleton[r0:r1, c0:c1]), strict=True):
        cv2.circle(image, (int(c * SCALE + SCALE // 2), int(r * SCALE + SCALE // 2)), 1, (255, 255, 255), -1)
    state = linear_state(mask, observation)
    curve = ((state.path_px - [c0, r0]) * SCALE + SCALE // 2).astype(np.int32)
    cv2.polylines(image, [curve.reshape(-1, 1, 2)], False, (0, 140, 255), 2)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(state.path_px, axis=0), axis=1))])
    for q, colour in QUANTILE_COLOURS.items():
        x, y = curve[int(np.argmin(np.abs(s - q * s[-1])))]
        cv2.circle(image, (int(x), int(y)), 7, colour, -1)
        cv2.putText(image, f"{q:g}", (int(x) + 9, int(y) - 9), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1)
    text = f"{title}  length {state.length_m * 100:.0f} cm"
    cv2.putText(image, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1)
    return np.asarray(image, dtype=np.uint8)


@dataclass
class CableViews:
    """An episode observer that keeps the cable's first grounding and its final one.

    Attributes:
        prompt: the cable's prompt.
        camera: the camera the runtime observes with.
        first: the first (mask, observation) the runtime grounded the cable with.
        last: the cable grounded once more after the episode was judged.
    """

    prompt: str = "the cable"
    camera: str = "scene"
    first: tuple[Mask, CameraObservation] | None = None
    last: tuple[Mask, CameraObservation] | None = None
    _grounder: Grounder | None = field(default=None, repr=False)
    _robot: Robot | None = field(default=None, repr=False)

    def wrap_grounder(self, grounder: Grounder, tree_ir: TreeIR) -> Grounder:
        self._grounder = grounder
        views = self

        class _Keeping:
            def ground(self, prompt: str, observation: CameraObservation) -> NDArray[np.bool_]:
                mask = grounder.ground(prompt, observation)
                if views.first is None and prompt == views.prompt:
                    views.first = (mask.copy(), observation)
                return mask

        return _Keeping()

    def begin(self, start: object) -> None:
        del start

    def on_sample(self, robot: Robot) -> None:
        self._robot = robot

    def after_tick(self, tick: object) -> None:
        del tick

    def finish(self, result: object) -> None:
        del result
        if self._robot is not None and self._grounder is not None:
            observation = self._robot.observe(self.camera)
            self.last = (self._grounder.ground(self.prompt, observation), observation)

    def close(self) -> None:
        pass


def write_episode_views(seed: int, out_dir: str | Path, spec: str = "specs/coil_cable.yaml") -> list[Path]:
    """Run one realistic episode of ``spec`` and write its cable's first and final groundings
    (``cable_start_<seed>.png``, ``cable_end_<seed>.png``) with :func:`draw_cable`."""
    from vlbc.compiler.compile import compile_spec
    from vlbc.compiler.spec_loader import load_spec
    from vlbc.runtime.evaluation.episode import EpisodeConfig, run_episode

    views = CableViews()
    result = run_episode(compile_spec(load_spec(spec)), EpisodeConfig(seed=seed), observers=[views])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    outcome = "coiled" if result.success else "not coiled"
    for name, view, title in (
        ("start", views.first, f"seed {seed}: start"),
        ("end", views.last, f"seed {seed}: end ({outcome})"),
    ):
        if view is None:
            continue
        path = out / f"cable_{name}_{seed}.png"
        cv2.imwrite(str(path), draw_cable(*view, title=title))
        written.append(path)
    return written
