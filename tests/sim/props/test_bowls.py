"""Bowls: declared dimensions, inner and outer radii, what lies inside."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.compiler.geometry import make_transform, rot_z
from vlbc.runtime.sim.props import bowls
from vlbc.runtime.sim.props.bowls import SOURCE_BOWLS, TARGET_BOWLS


@pytest.mark.parametrize("catalogue", [SOURCE_BOWLS, TARGET_BOWLS])
def test_each_novel_bowl_differs_from_the_demo_in_its_declared_dimension(catalogue) -> None:
    assert len(catalogue.novel) >= 2
    for name, novel in catalogue.novel.items():
        assert getattr(novel.shape, novel.dimension) != getattr(catalogue.demo, novel.dimension), name


def test_novel_source_bowls_fit_the_demo_spoon_head() -> None:
    for shape in SOURCE_BOWLS.values():
        assert bowls.inner_radius_m(shape) >= bowls.inner_radius_m(SOURCE_BOWLS.demo)
        assert shape.height_m == SOURCE_BOWLS.demo.height_m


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
