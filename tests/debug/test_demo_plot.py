"""`vlbc demo plot`: the PNG of a demo's speeds, grippers, keyposes and skill segments."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from vlbc.compiler.demo import Demo
from vlbc.runtime.cli import main
from vlbc.runtime.debug.demo_plot import BAND_FILL, LINEAR, WIDTH_PX, demo_signals, nice_ticks


def _pixels_of(img: np.ndarray, bgr: tuple[int, int, int]) -> int:
    return int(np.all(img == np.array(bgr, np.uint8), axis=2).sum())


@pytest.fixture(scope="module")
def plots(tmp_path_factory: pytest.TempPathFactory, pouring_spec_path: Path) -> dict[str, np.ndarray]:
    """The pouring demo plotted without and with its spec."""
    out = tmp_path_factory.mktemp("plots")
    demo = pouring_spec_path.parent / "pouring_demo.npz"
    assert main(["demo", "plot", str(demo), "-o", str(out / "plain.png")]) == 0
    assert (
        main(["demo", "plot", str(demo), "-o", str(out / "spec.png"), "--spec", str(pouring_spec_path)]) == 0
    )
    return {name: cv2.imread(str(out / f"{name}.png")) for name in ("plain", "spec")}


def test_plot_is_a_png_of_the_documented_width_with_drawn_content(plots: dict[str, np.ndarray]) -> None:
    img = plots["plain"]
    assert img is not None and img.shape[1] == WIDTH_PX and 600 < img.shape[0] < 1200
    not_white = np.any(img < 250, axis=2).mean()
    assert 0.02 < not_white < 0.6
    assert _pixels_of(img, LINEAR) > 500  # the speed curves


def test_plot_shades_skill_segments_only_with_a_spec(plots: dict[str, np.ndarray]) -> None:
    assert _pixels_of(plots["plain"], BAND_FILL["SC"]) < 500  # only the legend swatch, if at all
    assert _pixels_of(plots["spec"], BAND_FILL["SC"]) > 20_000
    assert _pixels_of(plots["spec"], BAND_FILL["SI"]) > 20_000


def test_plot_reports_what_it_wrote(
    tmp_path: Path, pouring_spec_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    demo = pouring_spec_path.parent / "pouring_demo.npz"
    out = tmp_path / "d.png"
    assert main(["demo", "plot", str(demo), "-o", str(out), "--spec", str(pouring_spec_path)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out} (20 keyposes, 8 skills)"


def test_signals_are_speeds_of_the_demo(pouring_demo: Demo) -> None:
    signals = demo_signals(pouring_demo)
    assert signals.linear_m_s["right"].shape == (pouring_demo.n_frames,)
    assert 0.05 < float(signals.linear_m_s["right"].max()) < 1.0
    assert float(signals.linear_m_s["left"][0]) == pytest.approx(0.0, abs=1e-6)  # at rest at the start
    assert float(signals.angular_rad_s["right"].max()) > 0.5  # the pour tilts the bottle


def test_nice_ticks_are_round_and_cover_the_range() -> None:
    assert nice_ticks(0.0, 14.8, 16) == [float(v) for v in range(15)]
    assert nice_ticks(0.0, 0.21, 5) == [0.0, 0.05, 0.1, 0.15, 0.2]
    assert all(str(v) != "-0.0" for v in nice_ticks(-0.02, 3.0, 4))


def test_plot_of_a_missing_demo_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "plot", str(tmp_path / "nope.npz"), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "bad demo file" in err
    assert not (tmp_path / "x.png").exists()


def test_plot_of_a_file_that_is_not_a_demo_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_text("not a zip")
    assert main(["demo", "plot", str(bad), "-o", str(tmp_path / "x.png")]) == 2
    assert "bad demo file" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("name", "problem"), [("missing/x.png", "no such folder"), ("x.txt", "image format")]
)
def test_plot_to_a_bad_output_exits_2(
    tmp_path: Path, pouring_spec_path: Path, capsys: pytest.CaptureFixture[str], name: str, problem: str
) -> None:
    demo = pouring_spec_path.parent / "pouring_demo.npz"
    assert main(["demo", "plot", str(demo), "-o", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert "cannot write" in err and problem in err
