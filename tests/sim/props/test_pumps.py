"""Pump bottles: the novel heights move the functional parts (the head's top, the nozzle outlet).

Measured on the built MuJoCo model at rest, not on the catalogue's parameters.
"""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.robots.description import load_robot
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import pumps
from vlbc.runtime.sim.props.pumps import PUMPS
from vlbc.runtime.sim.scene import SceneSpec


def _body_geoms_world_box_m(sim: Simulation, body: str) -> np.ndarray:
    """World-frame corners (8 per geom, (8 n, 3)) of the local bounding boxes of a body's own geoms."""
    model, data = sim.model, sim.data
    ids = np.nonzero(model.geom_bodyid == model.body(body).id)[0]
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)  # (8, 3)
    corners = []
    for g in ids:
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        local = centre + signs * half  # (8, 3)
        corners.append(data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T)
    return np.vstack(corners)


def _head_top_and_outlet_m(shape: pumps.PumpShape) -> tuple[float, np.ndarray]:
    """The head's top z and the outlet tip's lowest point (3,) of the pump at rest, from the model."""
    sim = Simulation(load_robot("p1"), SceneSpec(bodies=(pumps.pump_bottle("pump", (0.0, 0.0), 0.0, shape),)))
    sim.step(0.3)
    head = _body_geoms_world_box_m(sim, "pump/head")
    tip = head[-8:]  # the outlet tip is the head's last geom
    outlet = np.array([*tip[:, :2].mean(axis=0), tip[:, 2].min()])
    sim.close()
    return float(head[:, 2].max()), outlet


@pytest.mark.parametrize("name", ["short", "tall"])
def test_a_novel_height_moves_the_head_and_the_nozzle_outlet(name: str) -> None:
    top_demo, outlet_demo = _head_top_and_outlet_m(PUMPS.demo)
    top, outlet = _head_top_and_outlet_m(PUMPS[name])
    scale = PUMPS[name].height_scale
    assert PUMPS.novel[name].dimension == "height_scale"
    assert abs(top / top_demo - 1.0) >= 0.24  # the head's top moves with the bottle
    assert top == pytest.approx(pumps.pump_height_m(PUMPS[name]), abs=0.002)
    assert abs(outlet[2] - outlet_demo[2]) >= 0.03  # the outlet is 4 cm lower / higher
    assert np.sign(outlet[2] - outlet_demo[2]) == np.sign(scale - 1.0)
    assert np.linalg.norm(outlet[:2] - outlet_demo[:2]) < 0.002  # at the same reach


def test_the_model_outlet_is_where_the_predicate_looks_for_it() -> None:
    for shape in PUMPS.values():
        _, outlet = _head_top_and_outlet_m(shape)
        expected = np.array([0.0, 0.0, pumps.head_rest_z_m(shape)]) + pumps.outlet_local_m(shape)
        np.testing.assert_allclose(outlet, expected, atol=0.0025)


def test_every_novel_pump_names_what_differs() -> None:
    assert {"short", "tall"} <= set(PUMPS.novel) and len(PUMPS.novel) >= 5
    for name, novel in PUMPS.novel.items():
        assert getattr(novel.shape, novel.dimension) != getattr(PUMPS.demo, novel.dimension), name
        assert novel.differs, name
