"""The picture of a consecutive run (``vlbc eval --consecutive N --plot FILE.png``).

Two panels over the trial number: the running success rate with each trial's outcome
(a green dot a success, a red cross a failure), and the resident memory (MB) and wall
time (s) after each trial, the soak's flatness at a glance. Drawn with OpenCV (already a
dependency) from the cell :meth:`~vlbc.runtime.evaluation.consecutive.ConsecutiveReport.to_json`
writes, so a saved eval JSON can be drawn again.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.errors import VlbcError

WIDTH_PX, HEIGHT_PX = 1000, 700
MARGIN_LEFT_PX, MARGIN_RIGHT_PX = 80, 80
Color = tuple[int, int, int]  # BGR
BLUE: Color = (180, 90, 30)
GREEN: Color = (60, 160, 60)
RED: Color = (40, 40, 210)
PURPLE: Color = (140, 60, 130)
ORANGE: Color = (20, 140, 240)
GREY: Color = (200, 200, 200)
BLACK: Color = (30, 30, 30)
FONT = cv2.FONT_HERSHEY_SIMPLEX


class PlotWriteError(VlbcError):
    """The plot could not be written (the folder is missing or the suffix is not an image's)."""

    def __init__(self, path: str) -> None:
        self.path = path
        super().__init__(f"{path}: could not write the plot; give a .png path in an existing folder")


class _Panel:
    """A plot area: trials 1..n along x, ``lo..hi`` along y, in a pixel box of the canvas."""

    def __init__(self, top_px: int, bottom_px: int, n: int, lo: float, hi: float) -> None:
        self.top, self.bottom = top_px, bottom_px
        self.left, self.right = MARGIN_LEFT_PX, WIDTH_PX - MARGIN_RIGHT_PX
        self.n, self.lo, self.hi = max(n, 2), lo, hi if hi > lo else lo + 1.0

    def x(self, trial: float) -> int:
        return round(self.left + (trial - 1) / (self.n - 1) * (self.right - self.left))

    def y(self, value: float, lo: float | None = None, hi: float | None = None) -> int:
        lo = self.lo if lo is None else lo
        hi = self.hi if hi is None else hi
        span = hi - lo if hi > lo else 1.0
        return round(self.bottom - (value - lo) / span * (self.bottom - self.top))

    def frame(self, img: NDArray[np.uint8], title: str) -> None:
        cv2.rectangle(img, (self.left, self.top), (self.right, self.bottom), BLACK, 1)
        cv2.putText(img, title, (self.left, self.top - 10), FONT, 0.55, BLACK, 1, cv2.LINE_AA)
        for trial in _ticks(self.n):
            x = self.x(trial)
            cv2.line(img, (x, self.bottom), (x, self.bottom + 5), BLACK, 1)
            cv2.putText(img, str(trial), (x - 8, self.bottom + 20), FONT, 0.4, BLACK, 1, cv2.LINE_AA)

    def polyline(
        self, img: NDArray[np.uint8], values: Sequence[float], color: Color, lo: float, hi: float
    ) -> None:
        points = np.array([[self.x(i + 1), self.y(v, lo, hi)] for i, v in enumerate(values)], np.int32)
        cv2.polylines(img, [points], False, color, 2, cv2.LINE_AA)

    def axis_labels(
        self, img: NDArray[np.uint8], lo: float, hi: float, color: Color, right: bool, fmt: str
    ) -> None:
        for value in np.linspace(lo, hi, 5):
            y = self.y(float(value), lo, hi)
            x = self.right + 6 if right else 8
            cv2.putText(img, fmt.format(value), (x, y + 4), FONT, 0.4, color, 1, cv2.LINE_AA)
            if not right:
                cv2.line(img, (self.left, y), (self.right, y), GREY, 1)


def _ticks(n: int) -> list[int]:
    step = max(1, int(np.ceil(n / 10)))
    return sorted({1, *range(step, n + 1, step)})


def draw_consecutive(cell: Mapping[str, Any]) -> NDArray[np.uint8]:
    """The picture (H, W, 3) BGR of a consecutive cell.

    Args:
        cell: :meth:`~vlbc.runtime.evaluation.consecutive.ConsecutiveReport.to_json`.
    """
    episodes = cell["episodes"]
    n = len(episodes)
    rate = [100.0 * r for r in cell["running_success_rate"]]
    rss = [float(e["rss_mb"]) for e in episodes]
    wall = [float(e["wall_s"]) for e in episodes]
    img = np.full((HEIGHT_PX, WIDTH_PX, 3), 255, np.uint8)
    title = (
        f"{cell['task']} ({cell['setting']}, {cell['perception']} perception, interference"
        f" {cell['interference']}): {cell['successes']}/{n} consecutive trials succeeded,"
        f" first seed {episodes[0]['seed']}"
    )
    cv2.putText(img, title, (MARGIN_LEFT_PX, 30), FONT, 0.5, BLACK, 1, cv2.LINE_AA)
    top = _Panel(75, 330, n, 0.0, 100.0)
    top.frame(img, "running success rate (%): green dot success, red cross failure")
    top.axis_labels(img, 0.0, 100.0, BLACK, False, "{:.0f}")
    top.polyline(img, rate, BLUE, 0.0, 100.0)
    for i, e in enumerate(episodes):
        x, y = top.x(i + 1), top.y(rate[i])
        if e["success"]:
            cv2.circle(img, (x, y), 4, GREEN, -1, cv2.LINE_AA)
        else:
            cv2.drawMarker(img, (x, y), RED, cv2.MARKER_TILTED_CROSS, 10, 2, cv2.LINE_AA)
    bottom = _Panel(400, 640, n, 0.0, 1.0)
    bottom.frame(img, "resident memory after each trial (MB, purple, left) and wall time (s, orange, right)")
    rss_lo, rss_hi = _range(rss)
    wall_lo, wall_hi = 0.0, max(wall) * 1.1 if max(wall) > 0 else 1.0
    bottom.axis_labels(img, rss_lo, rss_hi, PURPLE, False, "{:.0f}")
    bottom.axis_labels(img, wall_lo, wall_hi, ORANGE, True, "{:.1f}")
    bottom.polyline(img, rss, PURPLE, rss_lo, rss_hi)
    bottom.polyline(img, wall, ORANGE, wall_lo, wall_hi)
    cv2.putText(img, "trial", (WIDTH_PX // 2 - 20, HEIGHT_PX - 25), FONT, 0.5, BLACK, 1, cv2.LINE_AA)
    return img


def _range(values: Sequence[float]) -> tuple[float, float]:
    """A y range about ``values`` at least 20 % of their mean wide (a flat line stays flat)."""
    lo, hi = min(values), max(values)
    mid, half = 0.5 * (lo + hi), max(0.5 * (hi - lo) * 1.2, 0.1 * float(np.mean(values)), 1.0)
    return max(0.0, mid - half), mid + half


def write_plot(path: Path, cell: Mapping[str, Any]) -> None:
    """Write :func:`draw_consecutive` of ``cell`` as an image (PNG).

    Raises:
        PlotWriteError: OpenCV could not write ``path``.
    """
    try:
        written = cv2.imwrite(str(path), draw_consecutive(cell))
    except cv2.error:
        written = False
    if not written:
        raise PlotWriteError(str(path))
