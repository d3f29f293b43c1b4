"""The cranked scoop spoon and its beads: declared dimensions, poses of the head, beads on it."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.robots.description import load_robot
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import scoop
from vlbc.runtime.sim.props.scoop import SPOONS
from vlbc.runtime.sim.scene import SceneSpec


def test_each_novel_spoon_differs_from_the_demo_in_its_declared_dimension() -> None:
    assert len(SPOONS.novel) >= 5
    for name, novel in SPOONS.novel.items():
        assert getattr(novel.shape, novel.dimension) != getattr(SPOONS.demo, novel.dimension), name
        assert novel.differs, name


def _head_from_footprint_centroid_m(shape: scoop.ScoopSpoonShape, resolution_m: float = 0.0005) -> float:
    """Distance (along the handle) from the head's centre to the centroid of the spoon's top-down
    footprint (what the grasp is adapted to), both measured on the built MuJoCo model."""
    sim = Simulation(load_robot("p1"), SceneSpec(bodies=(scoop.spoon("spoon", (0.0, 0.0), 0.0, shape),)))
    model = sim.model
    ids = np.nonzero(model.geom_bodyid == model.body("spoon").id)[0]
    pos, half = model.geom_pos[ids], model.geom_size[ids]  # (n, 3) boxes in the body frame
    sim.close()
    x = np.arange((pos[:, 0] - half[:, 0]).min(), (pos[:, 0] + half[:, 0]).max(), resolution_m)
    y = np.arange((pos[:, 1] - half[:, 1]).min(), (pos[:, 1] + half[:, 1]).max(), resolution_m)
    X, Y = np.meshgrid(x, y)
    covered = np.zeros_like(X, bool)
    for p, h in zip(pos, half, strict=True):
        covered |= (np.abs(X - p[0]) <= h[0]) & (np.abs(Y - p[1]) <= h[1])
    plate_x = pos[0, 0]  # the head's floor plate is the first geom
    return float(X[covered].mean() - plate_x)


@pytest.mark.parametrize(("name", "moves_m"), [("long_handle", 0.015), ("short_handle", -0.012)])
def test_a_novel_handle_length_moves_the_head_relative_to_the_footprint_centroid(
    name: str, moves_m: float
) -> None:
    demo = _head_from_footprint_centroid_m(SPOONS.demo)
    novel = _head_from_footprint_centroid_m(SPOONS[name])
    assert SPOONS.novel[name].dimension == "handle_length_m"
    assert (novel - demo) / moves_m >= 1.0  # the head lies that much farther (nearer)


@pytest.mark.parametrize("variant", sorted(SPOONS))
def test_spoon_lies_on_head_and_foot_with_the_handle_raised_on_the_crank(variant: str) -> None:
    shape = SPOONS[variant]
    plate, wall, _, back, crank, handle, foot = scoop.spoon_geoms(shape)
    assert plate.pos[0] - plate.size[0] == pytest.approx(-shape.head_length_m)  # the open front edge
    assert wall.pos[2] + wall.size[2] == pytest.approx(shape.wall_height_m)
    assert handle.pos[2] - handle.size[2] == pytest.approx(shape.crank_height_m)
    assert foot.pos[0] + foot.size[0] == pytest.approx(shape.handle_length_m)
    assert crank.pos[2] - crank.size[2] == foot.pos[2] - foot.size[2] == plate.pos[2] - plate.size[2] == 0.0
    total = sum(g.mass_kg for g in scoop.spoon_geoms(shape))
    assert total == pytest.approx(shape.head_mass_kg + shape.handle_mass_kg)
    assert back.pos[0] + back.size[0] == pytest.approx(0.0)


def test_spoon_pose_puts_the_body_point_where_asked_and_pitch_lowers_the_head() -> None:
    shape = SPOONS.demo
    lip = scoop.lip_body_m(shape)
    target = np.array([0.1, -0.05, 0.03])
    T = scoop.spoon_pose(0.4, 15.0, target, lip)
    assert (T[:3, :3] @ lip + T[:3, 3]) == pytest.approx(target)
    centre = T[:3, :3] @ scoop.head_centre_body_m(shape) + T[:3, 3]
    handle_end = T[:3, :3] @ np.array([shape.handle_length_m, 0.0, 0.0]) + T[:3, 3]
    assert centre[2] < handle_end[2]


def test_beads_are_frictional_spheres_named_in_order() -> None:
    bodies = scoop.beads(np.zeros((3, 3)))
    assert [b.name for b in bodies] == ["bead0", "bead1", "bead2"]
    (geom,) = bodies[0].geoms
    assert geom.friction == scoop.BEAD_FRICTION and geom.size == (scoop.BEAD_RADIUS_M,)
