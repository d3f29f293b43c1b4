"""Funnels: declared dimensions, the rest height on a rim, the holder and the heavy bottle."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.runtime.sim.props import funnel
from vlbc.runtime.sim.props.funnel import FUNNELS, HEAVY_BOTTLES, HOLDER, HOLDER_LOOK


def _z_extent(geoms) -> tuple[float, float]:
    lo = min(g.pos[2] - (g.size[2] if g.type == "box" else g.size[1]) for g in geoms)
    hi = max(g.pos[2] + (g.size[2] if g.type == "box" else g.size[1]) for g in geoms)
    return lo, hi


@pytest.mark.parametrize("catalogue", [FUNNELS, HEAVY_BOTTLES])
def test_each_novel_instance_differs_from_the_demo_in_its_declared_dimension(catalogue) -> None:
    assert len(catalogue.novel) >= 3
    for name, novel in catalogue.novel.items():
        assert getattr(novel.shape, novel.dimension) != getattr(catalogue.demo, novel.dimension), name


@pytest.mark.parametrize("variant", sorted(FUNNELS))
def test_funnel_spans_its_declared_height_from_the_spout_tip(variant: str) -> None:
    shape = FUNNELS[variant]
    geoms = funnel.funnel_geoms(shape)
    assert len(geoms) == 3 * shape.sides
    spout, collar = geoms[: shape.sides], geoms[2 * shape.sides :]
    assert _z_extent(spout) == pytest.approx((0.0, shape.spout_length_m))
    assert _z_extent(collar)[1] == pytest.approx(shape.height_m)
    assert sum(g.mass_kg for g in geoms) == pytest.approx(shape.mass_kg)


def test_cone_height_runs_from_the_spout_to_the_collar() -> None:
    shape = FUNNELS.demo
    assert shape.cone_z_at(shape.spout_radius_m) == pytest.approx(shape.spout_length_m)
    assert shape.cone_z_at(shape.top_radius_m) == pytest.approx(shape.spout_length_m + shape.cone_height_m)
    assert shape.spout_length_m < shape.grasp_z_m < shape.height_m


def test_funnel_rests_with_its_cone_on_the_rim_mid_wall() -> None:
    shape = FUNNELS.demo
    tip_z = funnel.funnel_rest_z(shape, HOLDER, HOLDER_LOOK.wall_m)
    contact_r = funnel.rim_contact_radius(HOLDER, HOLDER_LOOK.wall_m)
    assert tip_z + shape.cone_z_at(contact_r) == pytest.approx(HOLDER.height_m)
    element = funnel.funnel_in_holder("funnel", (0.0, 0.0), 0.0, shape)
    assert element.funnel.pos[2] == pytest.approx(tip_z + funnel.HOLDER_CLEARANCE_M)
    xml = element.xml()
    assert xml.index('name="funnel_holder"') < xml.index('name="funnel"')


def test_heavy_bottle_keeps_most_of_its_mass_in_its_floor() -> None:
    body = funnel.heavy_bottle("bottle", (0.0, 0.0), 0.0, HEAVY_BOTTLES.demo)
    masses = [g.mass_kg for g in body.geoms]
    assert sum(masses) == pytest.approx(funnel.HEAVY_BOTTLE_MASS_KG)
    assert masses[-1] == pytest.approx(0.75 * funnel.HEAVY_BOTTLE_MASS_KG)
    assert np.isclose(body.geoms[-1].size[-1] * 2, funnel.HEAVY_BOTTLE_FLOOR_M)
