"""The cranked scoop spoon and its beads: declared dimensions, poses of the head, beads on it."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.runtime.sim.props import scoop
from vlbc.runtime.sim.props.scoop import SPOONS


def test_each_novel_spoon_differs_from_the_demo_in_its_declared_dimension() -> None:
    assert len(SPOONS.novel) >= 3
    for name, novel in SPOONS.novel.items():
        assert getattr(novel.shape, novel.dimension) != getattr(SPOONS.demo, novel.dimension), name
        assert novel.shape.handle_length_m == SPOONS.demo.handle_length_m  # the grasp stays put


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
