"""Bowls: declared dimensions, inner and outer radii, what lies inside."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.compiler.geometry import make_transform, rot_z
from vlbc.robots.description import load_robot
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import bowls
from vlbc.runtime.sim.props.bowls import SOURCE_BOWLS, TARGET_BOWLS
from vlbc.runtime.sim.props.containers import ContainerShape
from vlbc.runtime.sim.scene import SceneSpec


@pytest.mark.parametrize("catalogue", [SOURCE_BOWLS, TARGET_BOWLS])
def test_each_novel_bowl_differs_from_the_demo_in_its_declared_dimension(catalogue) -> None:
    assert len(catalogue.novel) >= 2
    for name, novel in catalogue.novel.items():
        assert getattr(novel.shape, novel.dimension) != getattr(catalogue.demo, novel.dimension), name


def _rim_height_and_inner_radius_m(shape: ContainerShape) -> tuple[float, float]:
    """The rim's height and the walls' inner radius of a bowl, measured on the built MuJoCo model."""
    sim = Simulation(load_robot("p1"), SceneSpec(bodies=(bowls.source_bowl("bowl", (0.0, 0.0), 0.0, shape),)))
    sim.step(0.2)
    model, data = sim.model, sim.data
    ids = np.nonzero(model.geom_bodyid == model.body("bowl").id)[0][1:]  # the walls (the floor is first)
    centre = data.body("bowl").xpos
    rim = max(data.geom_xpos[g][2] + model.geom_size[g][2] for g in ids)
    inner = min(np.linalg.norm(data.geom_xpos[g][:2] - centre[:2]) - min(model.geom_size[g][:2]) for g in ids)
    sim.close()
    return float(rim), float(inner)


def test_novel_source_proportions_move_the_rim_and_the_walls() -> None:
    rim_demo, inner_demo = _rim_height_and_inner_radius_m(SOURCE_BOWLS.demo)
    rim_w, inner_w = _rim_height_and_inner_radius_m(SOURCE_BOWLS["wide_shallow"])
    rim_n, inner_n = _rim_height_and_inner_radius_m(SOURCE_BOWLS["narrow_deep"])
    assert rim_w / rim_demo <= 0.75 and inner_w / inner_demo >= 1.25  # wide and shallow
    assert rim_n / rim_demo >= 1.25 and inner_n / inner_demo <= 0.85  # narrow and deep
    assert inner_demo == pytest.approx(bowls.inner_radius_m(SOURCE_BOWLS.demo), abs=0.001)


def test_radii_of_a_square_bowl() -> None:
    square = TARGET_BOWLS["square"]
    assert bowls.circumradius_m(square) == pytest.approx(square.radius_m * np.sqrt(2.0))
    assert bowls.inner_radius_m(square) == pytest.approx(square.radius_m - bowls.BOWL_WALL_M)


def test_a_square_bowl_holds_its_corners_a_round_one_does_not() -> None:
    T = make_transform(np.array([0.1, 0.0, 0.0]), rot_z(0.3))
    corner = 0.9 * bowls.inner_radius_m(TARGET_BOWLS["square"]) * np.array([1.0, 1.0, 0.0]) + [0, 0, 0.01]
    world = (T[:3, :3] @ corner + T[:3, 3])[None, :]
    assert bowls.particles_inside(world, T, TARGET_BOWLS["square"]).tolist() == [True]
    round_bowl = TARGET_BOWLS.demo
    corner_r = 0.9 * bowls.inner_radius_m(round_bowl) * np.array([1.0, 1.0, 0.0]) + [0, 0, 0.01]
    assert bowls.particles_inside((T[:3, :3] @ corner_r + T[:3, 3])[None, :], T, round_bowl).tolist() == [
        False
    ]


def test_bowls_are_built_with_their_look() -> None:
    white = bowls.source_bowl("b", (0.0, 0.0), 0.0, SOURCE_BOWLS.demo)
    green = bowls.target_bowl("b", (0.0, 0.0), 0.0, TARGET_BOWLS.demo)
    assert white.geoms[0].rgba == bowls.SOURCE_LOOK.rgba and green.geoms[0].rgba == bowls.TARGET_LOOK.rgba
    assert sum(g.mass_kg for g in white.geoms) == pytest.approx(bowls.BOWL_MASS_KG)
