"""Pens and caps: the novel instances change the functional parts (tip, bore, centre-line height).

Measured on the built MuJoCo model after the objects settle on the table, not on the catalogue's
parameters.
"""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.robots.description import load_robot
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import pens
from vlbc.runtime.sim.props.pens import CAPPED_PENS, CAPS
from vlbc.runtime.sim.scene import SceneSpec


def _geom_boxes_body(sim: Simulation, body: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """(centre (3,), half sizes (3,)) of each box geom of ``body`` in the body's frame."""
    model = sim.model
    ids = np.nonzero(model.geom_bodyid == model.body(body).id)[0]
    return [(model.geom_pos[g].copy(), model.geom_size[g].copy()) for g in ids]


def _settled(pen: pens.PenShape, cap: pens.CapShape) -> Simulation:
    scene = SceneSpec(
        bodies=(
            pens.sliding_pen("pen", (0.0, 0.15), 0.0, pen),
            pens.cap("cap", (0.0, -0.15), 0.0, cap),
        )
    )
    sim = Simulation(load_robot("p1"), scene)
    sim.step(0.5)
    return sim


def _pen_tip(sim: Simulation) -> tuple[float, float, float]:
    """The pen's tip: length, half section, and the height of its centre line above the table."""
    _, (centre, half) = _geom_boxes_body(sim, "pen")  # body, tip
    z_world = float(sim.data.body("pen").xpos[2] + centre[2])
    return 2 * float(half[0]), float(half[1]), z_world


def _cap_bore(sim: Simulation) -> tuple[float, float]:
    """The cap's bore: half width (between the top and bottom walls) and its centre line's height."""
    top, bottom = _geom_boxes_body(sim, "cap")[:2]
    bore_half = 0.5 * ((top[0][2] - top[1][2]) - (bottom[0][2] + bottom[1][2]))
    centre_z = float(
        sim.data.body("cap").xpos[2] + 0.5 * (top[0][2] - top[1][2] + bottom[0][2] + bottom[1][2])
    )
    return float(bore_half), centre_z


@pytest.fixture(scope="module")
def measured() -> dict[str, dict[str, tuple[float, ...]]]:
    tips, bores = {}, {}
    names = sorted(set(CAPPED_PENS) | set(CAPS))
    for name in names:
        sim = _settled(CAPPED_PENS.get(name, CAPPED_PENS.demo), CAPS.get(name, CAPS.demo))
        if name in CAPPED_PENS:
            tips[name] = _pen_tip(sim)
        if name in CAPS:
            bores[name] = _cap_bore(sim)
        sim.close()
    return {"tips": tips, "bores": bores}


def test_novel_tips_differ_in_length_or_section(measured) -> None:
    tips = measured["tips"]
    length_demo, half_demo, _ = tips["demo"]
    assert tips["fine_tip"][1] / half_demo <= 0.75
    assert tips["long_tip"][0] / length_demo >= 1.3


def test_the_marker_lies_with_its_tip_3_mm_higher(measured) -> None:
    tips = measured["tips"]
    assert tips["marker"][2] - tips["demo"][2] == pytest.approx(0.003, abs=0.0007)
    assert tips["demo"][2] == pytest.approx(CAPPED_PENS.demo.half_height_m, abs=0.0007)


def test_novel_caps_differ_in_bore_or_its_height(measured) -> None:
    bores = measured["bores"]
    half_demo, z_demo = bores["demo"]
    assert bores["wide_bore"][0] / half_demo >= 1.25
    assert bores["wide_bore"][1] - z_demo == pytest.approx(0.0017, abs=0.0007)
    assert bores["thick"][0] == pytest.approx(half_demo, abs=1e-6)
    assert bores["thick"][1] - z_demo == pytest.approx(0.003, abs=0.0007)


def test_every_tip_enters_every_bore_with_clearance_on_each_side(measured) -> None:
    for cap_name, (bore_half, _) in measured["bores"].items():
        for pen_name, (_, tip_half, _) in measured["tips"].items():
            assert 0.0015 <= bore_half - tip_half <= 0.0055, (pen_name, cap_name)


def test_every_novel_pen_and_cap_names_what_differs() -> None:
    for catalogue in (CAPPED_PENS, CAPS):
        for name, novel in catalogue.novel.items():
            assert getattr(novel.shape, novel.dimension) != getattr(catalogue.demo, novel.dimension), name
            assert novel.differs, name
    assert {"fine_tip", "long_tip", "marker"} <= set(CAPPED_PENS.novel)
    assert {"wide_bore", "thick"} <= set(CAPS.novel)
