"""``vlbc demo plot DEMO``: a PNG of a demo's end-effector speeds, grippers and keyposes.

One panel per arm shows the TCP's linear speed (m/s, left axis) and angular speed
(rad/s, right axis) over demo time with the rest threshold and the detected keyposes
(marker shape and colour by cause); a last panel shows when each gripper is closed.
With ``--spec`` the keyposes are those of the spec's decomposition and every skill's
segment is shaded (SC blue, SI green) and named in the panels of the arms it moves.
Drawn with OpenCV only (imported lazily, like everything heavy in CLI modules).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.decompose import Keypose, decompose, detect_keyposes
from vlbc.compiler.demo import ARMS, Demo, load_demo
from vlbc.compiler.errors import OutputFileError
from vlbc.compiler.spec_loader import load_spec

Image = NDArray[np.uint8]  # (H, W, 3) BGR

Color = tuple[int, int, int]  # BGR

REST_SPEED_M_S = 0.01  # decompose's default linear rest threshold
WIDTH_PX = 1600
MARGIN_LEFT_PX, MARGIN_RIGHT_PX = 96, 96
HEADER_PX, FOOTER_PX = 74, 70
SPEED_PANEL_PX, GRIPPER_PANEL_PX, PANEL_GAP_PX = 250, 110, 46
FONT = 0  # cv2.FONT_HERSHEY_SIMPLEX
WHITE: Color = (255, 255, 255)
INK: Color = (40, 40, 40)
MUTED: Color = (120, 120, 120)
GRID: Color = (232, 232, 232)
LINEAR: Color = (180, 100, 30)  # blue
ANGULAR: Color = (40, 140, 240)  # orange
BAND_FILL: dict[str, Color] = {"SC": (250, 236, 220), "SI": (222, 243, 224)}
BAND_TEXT: dict[str, Color] = {"SC": (150, 90, 40), "SI": (60, 120, 50)}
GRIPPER_FILL: dict[str, Color] = {"left": (120, 90, 200), "right": (60, 150, 60)}
# cause -> (legend text, colour, marker)
KEYPOSE_STYLE: dict[str, tuple[str, Color, str]] = {
    "motion_start": ("motion start (rest)", (90, 90, 90), "triangle_up"),
    "motion_end": ("motion end (rest)", (90, 90, 90), "triangle_down"),
    "velocity_minimum": ("velocity valley", (170, 60, 170), "diamond"),
    "acceleration_discontinuity": ("acceleration", (30, 30, 200), "cross"),
    "gripper_close": ("gripper close", (40, 130, 40), "circle_filled"),
    "gripper_open": ("gripper open", (40, 130, 40), "circle"),
}


@dataclass(frozen=True)
class DemoSignals:
    """Per-frame signals of a demo for plotting.

    Attributes:
        t_s: (T,) frame times.
        linear_m_s: per arm, (T,) central-difference TCP speed in m/s.
        angular_rad_s: per arm, (T,) central-difference TCP angular speed in rad/s.
        closed: per arm, (T,) True where the gripper is closed.
    """

    t_s: NDArray[np.float64]
    linear_m_s: Mapping[str, NDArray[np.float64]]
    angular_rad_s: Mapping[str, NDArray[np.float64]]
    closed: Mapping[str, NDArray[np.bool_]]


@dataclass(frozen=True)
class SkillBand:
    """A skill's demo segment, shaded in the panels of its arms.

    Attributes:
        name: skill name.
        arms: the arms it moves.
        skill_type: ``SI`` or ``SC``.
        start_s: segment start (demo time).
        end_s: segment end (demo time).
    """

    name: str
    arms: tuple[str, ...]
    skill_type: str
    start_s: float
    end_s: float


def demo_signals(demo: Demo) -> DemoSignals:
    """Linear and angular TCP speeds (central differences) and gripper states of both arms."""
    i = np.arange(demo.n_frames)
    lo, hi = np.maximum(i - 1, 0), np.minimum(i + 1, demo.n_frames - 1)
    dt_s = demo.t_s[hi] - demo.t_s[lo]
    linear, angular = {}, {}
    for arm in ARMS:
        pos, quat = demo.ee_pos_m[arm], demo.ee_quat_wxyz[arm]
        linear[arm] = np.linalg.norm(pos[hi] - pos[lo], axis=1) / dt_s
        dot = np.abs(np.sum(quat[lo] * quat[hi], axis=1))
        angular[arm] = 2.0 * np.arccos(np.clip(dot, 0.0, 1.0)) / dt_s
    return DemoSignals(demo.t_s, linear, angular, {a: demo.gripper_closed[a] for a in ARMS})


def nice_ticks(lo: float, hi: float, max_ticks: int = 8) -> list[float]:
    """Round tick values (1, 2, 2.5 or 5 times a power of ten) covering ``[lo, hi]``."""
    span = max(hi - lo, 1e-9)
    raw = span / max(max_ticks, 1)
    power = 10.0 ** np.floor(np.log10(raw))
    step = next(m * power for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * power >= raw)
    first = np.ceil(lo / step - 1e-9) * step
    return [round(float(v), 9) + 0.0 for v in np.arange(first, hi + step * 1e-6, step)]


def _tick_text(value: float, step: float) -> str:
    """A tick label with as many decimals as the tick step needs."""
    decimals = next((d for d in range(7) if abs(round(step, d) - step) < 1e-9), 6)
    return f"{value:.{decimals}f}"


@dataclass(frozen=True)
class _Axes:
    """A plot area in pixels and the data range it shows."""

    x0: int
    y0: int
    x1: int
    y1: int
    t0_s: float
    t1_s: float
    v0: float = 0.0
    v1: float = 1.0

    def px(self, t_s: float | NDArray[np.float64]) -> NDArray[np.float64]:
        return self.x0 + (np.asarray(t_s) - self.t0_s) / (self.t1_s - self.t0_s) * (self.x1 - self.x0)

    def py(self, value: float | NDArray[np.float64], v0: float, v1: float) -> NDArray[np.float64]:
        return self.y1 - (np.asarray(value) - v0) / (v1 - v0) * (self.y1 - self.y0)


def _text(
    img: Image, text: str, org: tuple[float, float], scale: float, color: Color, thick: int = 1
) -> None:
    import cv2

    cv2.putText(img, text, (int(org[0]), int(org[1])), FONT, scale, color, thick, cv2.LINE_AA)


def _text_size(text: str, scale: float, thick: int = 1) -> tuple[int, int]:
    import cv2

    (w, h), _ = cv2.getTextSize(text, FONT, scale, thick)
    return int(w), int(h)


def _marker(img: Image, center: tuple[float, float], shape: str, color: Color, size: int = 6) -> None:
    """A keypose marker."""
    import cv2

    x, y = int(center[0]), int(center[1])
    s = size
    polygons = {
        "triangle_up": [(x, y - s), (x - s, y + s - 1), (x + s, y + s - 1)],
        "triangle_down": [(x, y + s), (x - s, y - s + 1), (x + s, y - s + 1)],
        "diamond": [(x, y - s), (x + s, y), (x, y + s), (x - s, y)],
    }
    if shape in polygons:
        cv2.fillPoly(img, [np.array(polygons[shape], np.int32)], color, cv2.LINE_AA)
    elif shape == "cross":
        cv2.line(img, (x - s, y - s), (x + s, y + s), color, 2, cv2.LINE_AA)
        cv2.line(img, (x - s, y + s), (x + s, y - s), color, 2, cv2.LINE_AA)
    else:
        cv2.circle(img, (x, y), s, color, -1 if shape == "circle_filled" else 2, cv2.LINE_AA)


def _dashed_vline(img: Image, x: float, y0: int, y1: int, color: Color, dash_px: int = 4) -> None:
    import cv2

    for y in range(y0, y1, 2 * dash_px):
        cv2.line(img, (int(x), y), (int(x), min(y + dash_px, y1)), color, 1, cv2.LINE_AA)


def _dashed_hline(img: Image, y: float, x0: int, x1: int, color: Color, dash_px: int = 6) -> None:
    import cv2

    for x in range(x0, x1, 2 * dash_px):
        cv2.line(img, (x, int(y)), (min(x + dash_px, x1), int(y)), color, 1, cv2.LINE_AA)


def _polyline(img: Image, xs: NDArray[np.float64], ys: NDArray[np.float64], color: Color, thick: int) -> None:
    import cv2

    points = np.stack([xs, ys], axis=1).round().astype(np.int32)
    cv2.polylines(img, [points], False, color, thick, cv2.LINE_AA)


def _time_grid(img: Image, ax: _Axes, ticks: Sequence[float]) -> None:
    import cv2

    for t in ticks:
        x = int(ax.px(t))
        cv2.line(img, (x, ax.y0), (x, ax.y1), GRID, 1)


def _bands(img: Image, ax: _Axes, bands: Sequence[SkillBand], arm: str | None) -> None:
    """Shade the skill segments of ``arm`` (all arms when None) and name them above the data."""
    import cv2

    for band in bands:
        if arm is not None and arm not in band.arms:
            continue
        xa, xb = int(ax.px(band.start_s)), int(ax.px(band.end_s))
        cv2.rectangle(img, (xa, ax.y0), (xb, ax.y1), BAND_FILL[band.skill_type], -1)
        label, scale = _fit_label(band.name, xb - xa - 6)
        w, h = _text_size(label, scale)
        _text(img, label, ((xa + xb - w) / 2, ax.y0 + h + 6), scale, BAND_TEXT[band.skill_type])


def _fit_label(text: str, width_px: int) -> tuple[str, float]:
    """``text`` and a font scale that fit ``width_px``: a smaller font first, then truncated."""
    for scale in (0.42, 0.36):
        if _text_size(text, scale)[0] <= width_px:
            return text, scale
    while len(text) > 1 and _text_size(text + ".", 0.36)[0] > width_px:
        text = text[:-1]
    return text + ".", 0.36


def _frame(img: Image, ax: _Axes) -> None:
    import cv2

    cv2.rectangle(img, (ax.x0, ax.y0), (ax.x1, ax.y1), (170, 170, 170), 1)


def _speed_panel(
    img: Image,
    ax: _Axes,
    arm: str,
    signals: DemoSignals,
    keyposes: Sequence[Keypose],
    bands: Sequence[SkillBand],
    t_ticks: Sequence[float],
    lin_max: float,
    ang_max: float,
) -> None:
    """One arm's speeds, rest threshold, skill bands and keyposes."""
    import cv2

    _bands(img, ax, bands, arm)
    _time_grid(img, ax, t_ticks)
    lin_ticks, ang_ticks = nice_ticks(0.0, lin_max, 5), nice_ticks(0.0, ang_max, 5)
    for v in lin_ticks:
        y = int(ax.py(v, 0.0, lin_max))
        cv2.line(img, (ax.x0, y), (ax.x1, y), GRID, 1)
        label = _tick_text(v, lin_ticks[1] - lin_ticks[0])
        w, h = _text_size(label, 0.42)
        _text(img, label, (ax.x0 - 8 - w, y + h / 2), 0.42, LINEAR)
    for v in ang_ticks:
        y = int(ax.py(v, 0.0, ang_max))
        _text(img, _tick_text(v, ang_ticks[1] - ang_ticks[0]), (ax.x1 + 8, y + 5), 0.42, ANGULAR)
    y_rest = float(ax.py(REST_SPEED_M_S, 0.0, lin_max))
    _dashed_hline(img, y_rest, ax.x0, ax.x1, MUTED)
    rest_label = f"rest {REST_SPEED_M_S:g} m/s"
    w, h = _text_size(rest_label, 0.36)
    cv2.rectangle(img, (ax.x1 - w - 12, int(y_rest) - h - 9), (ax.x1 - 4, int(y_rest) - 3), WHITE, -1)
    _text(img, rest_label, (ax.x1 - w - 8, y_rest - 6), 0.36, MUTED)
    xs = ax.px(signals.t_s)
    _polyline(img, xs, ax.py(signals.angular_rad_s[arm], 0.0, ang_max), ANGULAR, 1)
    _polyline(img, xs, ax.py(signals.linear_m_s[arm], 0.0, lin_max), LINEAR, 2)
    for k in keyposes:
        _, color, shape = KEYPOSE_STYLE[k.reason]
        x = float(ax.px(k.time_s))
        _dashed_vline(img, x, ax.y0 + 22, ax.y1, color)
        _marker(img, (x, ax.y1 - 9), shape, color)
    _frame(img, ax)
    _text(img, f"{arm} arm", (ax.x0 + 8, ax.y0 - 10), 0.6, INK, 2)
    w, _ = _text_size("m/s", 0.42)
    _text(img, "m/s", (ax.x0 - 8 - w, ax.y0 - 10), 0.42, LINEAR)
    _text(img, "rad/s", (ax.x1 + 8, ax.y0 - 10), 0.42, ANGULAR)


def _gripper_panel(img: Image, ax: _Axes, signals: DemoSignals, t_ticks: Sequence[float]) -> None:
    """One lane per arm, filled where the gripper is closed."""
    import cv2

    _time_grid(img, ax, t_ticks)
    lane_px = (ax.y1 - ax.y0) / len(ARMS)
    for lane, arm in enumerate(ARMS):
        yc = ax.y0 + (lane + 0.5) * lane_px
        cv2.line(img, (ax.x0, int(yc)), (ax.x1, int(yc)), (200, 200, 200), 1, cv2.LINE_AA)
        closed = signals.closed[arm]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], closed.astype(np.int8), [0]])))
        for start, stop in zip(edges[::2], edges[1::2], strict=True):
            t_end = signals.t_s[min(stop, len(signals.t_s) - 1)]
            xa, xb = int(ax.px(signals.t_s[start])), int(ax.px(t_end))
            cv2.rectangle(img, (xa, int(yc - 11)), (xb, int(yc + 11)), GRIPPER_FILL[arm], -1, cv2.LINE_AA)
            if xb - xa > 60:
                _text(img, "closed", (xa + 6, yc + 5), 0.42, WHITE)
        w, _ = _text_size(arm, 0.45)
        _text(img, arm, (ax.x0 - 10 - w, yc + 5), 0.45, INK)
    _frame(img, ax)
    _text(img, "gripper", (ax.x0 + 8, ax.y0 - 10), 0.6, INK, 2)


def _time_axis(img: Image, ax: _Axes, t_ticks: Sequence[float]) -> None:
    step = t_ticks[1] - t_ticks[0] if len(t_ticks) > 1 else 1.0
    for t in t_ticks:
        label = _tick_text(t, step)
        w, h = _text_size(label, 0.45)
        _text(img, label, (float(ax.px(t)) - w / 2, ax.y1 + h + 10), 0.45, INK)
    w, _ = _text_size("demo time (s)", 0.5)
    _text(img, "demo time (s)", ((ax.x0 + ax.x1 - w) / 2, ax.y1 + 50), 0.5, INK)


def _legend(img: Image, x: int, y: int, with_bands: bool) -> None:
    """The keypose causes (and skill band colours) in one row."""
    import cv2

    for text, color, thick in (("linear speed (m/s)", LINEAR, 2), ("angular speed (rad/s)", ANGULAR, 1)):
        cv2.line(img, (x, y - 5), (x + 24, y - 5), color, thick, cv2.LINE_AA)
        _text(img, text, (x + 30, y), 0.42, INK)
        x += 44 + _text_size(text, 0.42)[0]
    for text, color, shape in KEYPOSE_STYLE.values():
        _marker(img, (x + 6, y - 5), shape, color)
        _text(img, text, (x + 18, y), 0.42, INK)
        x += 30 + _text_size(text, 0.42)[0]
    if with_bands:
        for kind, label in (("SC", "SC skill"), ("SI", "SI skill")):
            cv2.rectangle(img, (x, y - 12), (x + 22, y + 2), BAND_FILL[kind], -1)
            cv2.rectangle(img, (x, y - 12), (x + 22, y + 2), BAND_TEXT[kind], 1)
            _text(img, label, (x + 28, y), 0.42, INK)
            x += 40 + _text_size(label, 0.42)[0]


def plot_demo(
    demo: Demo,
    keyposes: Mapping[str, Sequence[Keypose]],
    bands: Sequence[SkillBand] = (),
    title: str = "",
) -> Image:
    """The demo plot as a BGR image.

    Args:
        demo: the demonstration.
        keyposes: per arm, the keyposes to mark.
        bands: skill segments to shade and name (empty without a spec).
        title: the headline; defaults to the demo's task, robot, frames and duration.

    Returns:
        (H, W, 3) uint8 BGR image, :data:`WIDTH_PX` wide.
    """
    signals = demo_signals(demo)
    height = HEADER_PX + 3 * PANEL_GAP_PX + 2 * SPEED_PANEL_PX + GRIPPER_PANEL_PX + FOOTER_PX
    img = np.full((height, WIDTH_PX, 3), 255, np.uint8)
    t0, t1 = float(demo.t_s[0]), float(demo.t_s[-1])
    t_ticks = nice_ticks(t0, t1, 16)
    lin_max = 1.08 * max(max(float(signals.linear_m_s[a].max()) for a in ARMS), 2 * REST_SPEED_M_S)
    ang_max = 1.08 * max(max(float(signals.angular_rad_s[a].max()) for a in ARMS), 0.1)
    headline = title or (
        f"demo of {demo.task} on {demo.robot}: {demo.n_frames} frames at {demo.fps:g} FPS, "
        f"{demo.duration_s:.1f} s"
    )
    _text(img, headline, (MARGIN_LEFT_PX - 80, 32), 0.7, INK, 2)
    _legend(img, MARGIN_LEFT_PX - 80, 64, bool(bands))
    y = HEADER_PX + PANEL_GAP_PX
    x0, x1 = MARGIN_LEFT_PX, WIDTH_PX - MARGIN_RIGHT_PX
    for arm in ARMS:
        ax = _Axes(x0, y, x1, y + SPEED_PANEL_PX, t0, t1)
        _speed_panel(img, ax, arm, signals, keyposes.get(arm, ()), bands, t_ticks, lin_max, ang_max)
        y += SPEED_PANEL_PX + PANEL_GAP_PX
    ax = _Axes(x0, y, x1, y + GRIPPER_PANEL_PX, t0, t1)
    _gripper_panel(img, ax, signals, t_ticks)
    _time_axis(img, ax, t_ticks)
    return img


def save_png(img: Image, path: str) -> None:
    """Write ``img`` to ``path`` (the suffix picks the format: .png, .jpg).

    Raises:
        OutputFileError: the folder is missing, the suffix is unknown or writing failed.
    """
    import cv2

    out = Path(path)
    if not out.parent.is_dir():
        raise OutputFileError(path, f"no such folder '{out.parent}'")
    try:
        params = [cv2.IMWRITE_PNG_COMPRESSION, 9] if out.suffix.lower() == ".png" else []
        ok = cv2.imwrite(str(out), img, params)
    except cv2.error:
        raise OutputFileError(path, "unknown image format; use a .png or .jpg name") from None
    if not ok:
        raise OutputFileError(path, "the image could not be written")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``vlbc demo plot``."""
    parser.add_argument("demo", help="the demo file (.npz)")
    parser.add_argument("-o", "--output", help="the PNG to write (default: <demo name>.png here)")
    parser.add_argument(
        "--spec", help="a spec for this demo: mark its decomposition's keyposes and shade its skills"
    )


def run_command(args: argparse.Namespace) -> int:
    """Plot the demo; exit code 0.

    Raises:
        DemoError: the demo file is missing or malformed.
        SpecError, DecompositionError: ``--spec`` is invalid or does not fit the demo.
        OutputFileError: the PNG cannot be written.
    """
    demo = load_demo(args.demo)
    bands: list[SkillBand] = []
    if args.spec:
        decomposition = decompose(load_spec(args.spec).spec, demo)
        keyposes: Mapping[str, Sequence[Keypose]] = decomposition.keyposes
        bands = [
            SkillBand(s.skill, s.arms, s.skill_type.short, s.start_s, s.end_s) for s in decomposition.segments
        ]
    else:
        keyposes = {arm: detect_keyposes(demo, arm) for arm in ARMS}
    output = args.output or Path(args.demo).with_suffix(".png").name
    save_png(plot_demo(demo, keyposes, bands), output)
    n_keyposes = sum(len(k) for k in keyposes.values())
    print(f"wrote {output} ({n_keyposes} keyposes, {len(bands)} skills)")
    return 0
