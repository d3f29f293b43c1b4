"""The prop library: builders produce the declared dimensions; novel instances differ where declared."""

from __future__ import annotations

import importlib
import pkgutil

import mujoco
import numpy as np
import pytest

import vlbc.runtime.sim.props as props_pkg
from vlbc.robots.description import load_robot
from vlbc.runtime.sim.mjcf import build_mjcf
from vlbc.runtime.sim.props import boxes, containers, pens, pumps, spoons
from vlbc.runtime.sim.props.shells import open_cylinder, prism_walls, slab_ring
from vlbc.runtime.sim.props.variants import DEMO, Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, SceneSpec


def _catalogues() -> list[tuple[str, Variants[object]]]:
    """Every instance catalogue in the prop library's modules."""
    found = []
    for info in pkgutil.iter_modules(props_pkg.__path__):
        module = importlib.import_module(f"{props_pkg.__name__}.{info.name}")
        for name, value in vars(module).items():
            if isinstance(value, Variants) and value.novel:
                found.append((f"{info.name}.{name}", value))
    return found


CATALOGUES = _catalogues()


def _extent(geoms: tuple[GeomSpec, ...], axis: int) -> tuple[float, float]:
    """Lower and upper bound of axis-aligned (unturned) boxes and upright cylinders along ``axis``."""
    lo, hi = np.inf, -np.inf
    for g in geoms:
        if g.type == "box":
            half = g.size[axis] if g.yaw_rad == 0.0 else max(g.size[:2]) if axis < 2 else g.size[2]
        else:  # cylinder: (radius, half height)
            half = g.size[0] if axis < 2 else g.size[1]
        lo, hi = min(lo, g.pos[axis] - half), max(hi, g.pos[axis] + half)
    return float(lo), float(hi)


def test_the_library_has_catalogues_of_every_family() -> None:
    names = {name for name, _ in CATALOGUES}
    for expected in (
        "containers.BOTTLES",
        "containers.MUGS",
        "containers.CUPS",
        "containers.GLASSES",
        "pens.PENS",
        "pens.CAPPED_PENS",
        "pens.CAPS",
        "pumps.PUMPS",
        "spoons.SPOONS",
    ):
        assert expected in names


@pytest.mark.parametrize(("name", "catalogue"), CATALOGUES, ids=[n for n, _ in CATALOGUES])
def test_every_novel_instance_differs_from_the_demo_in_its_declared_dimension(
    name: str, catalogue: Variants[object]
) -> None:
    demo = catalogue.demo
    assert next(iter(catalogue)) == DEMO
    for variant, novel in catalogue.novel.items():
        assert catalogue[variant] is novel.shape
        assert novel.differs, f"{name}[{variant}] says nothing about what differs"
        before, after = getattr(demo, novel.dimension), getattr(novel.shape, novel.dimension)
        if isinstance(before, float):
            change = abs(after / before - 1.0)
            # a remade family's limit, stated
            clamped = f"(here {(after / before - 1.0) * 100:+.0f} %)" in novel.differs
            weak = f"{name}[{variant}].{novel.dimension} changes only {change:.0%}"
            assert change >= 0.245 or clamped, weak
        else:
            assert after != before, f"{name}[{variant}].{novel.dimension} is the demo's"


def test_variants_map_names_to_shapes_demo_first() -> None:
    v = Variants(1.0, big=Novel(2.0, "real", "doubled"))
    assert dict(v) == {"demo": 1.0, "big": 2.0} and v.demo == 1.0 and len(v) == 2
    assert v.novel["big"].differs == "doubled"


@pytest.mark.parametrize("variant", list(containers.MUGS))
def test_a_container_has_the_declared_radius_height_and_handle(variant: str) -> None:
    shape = containers.MUGS[variant]
    body = containers.mug("mug", (0.1, 0.2), 0.0, shape)
    walls = body.geoms[1 : 1 + shape.sides]
    assert _extent(walls, 2) == pytest.approx((0.0, shape.height_m))
    radial = [np.hypot(g.pos[0], g.pos[1]) + g.size[0] for g in walls]  # outer face of each wall
    assert radial == pytest.approx([shape.radius_m] * shape.sides)
    assert len(body.geoms) == 1 + shape.sides + int(shape.handle)
    assert body.pos == (0.1, 0.2, containers.SETTLE_GAP_M)
    assert sum(g.mass_kg for g in body.geoms[: 1 + shape.sides]) == pytest.approx(containers.MUG_LOOK.mass_kg)


@pytest.mark.parametrize("catalogue", [pens.PENS, pens.CAPPED_PENS])
def test_a_pen_has_the_declared_length_width_and_height(catalogue: Variants[pens.PenShape]) -> None:
    for shape in catalogue.values():
        geoms = pens.pen_geoms(shape)
        assert _extent(geoms, 0) == pytest.approx((-shape.length_m / 2, shape.length_m / 2))
        assert _extent(geoms, 1) == pytest.approx((-shape.half_width_m, shape.half_width_m))
        assert _extent(geoms, 2) == pytest.approx((-shape.half_height_m, shape.half_height_m))
        assert geoms[1].size[1] == shape.tip_half_m < shape.half_width_m  # the narrow tip is the front
        assert sum(g.mass_kg for g in geoms) == pytest.approx(shape.mass_kg)


def test_a_cap_has_the_declared_length_and_bore() -> None:
    for shape in pens.CAPS.values():
        geoms = pens.cap_geoms(shape)
        assert _extent(geoms, 0) == pytest.approx((-shape.length_m / 2, shape.length_m / 2))
        assert _extent(geoms, 1) == pytest.approx((-shape.half_width_m, shape.half_width_m))
        top, bottom = geoms[0], geoms[1]
        assert top.pos[2] - top.size[2] == pytest.approx(shape.bore_half_m)  # the bore's ceiling
        assert bottom.pos[2] + bottom.size[2] == pytest.approx(-shape.bore_half_m)


def test_a_spoon_has_the_declared_head_and_handle() -> None:
    for shape in spoons.SPOONS.values():
        head, handle = spoons.spoon_geoms(shape)
        assert _extent((handle,), 0) == pytest.approx((0.0, shape.handle_length_m))
        assert 2 * handle.size[1] == pytest.approx(shape.handle_width_m)
        assert head.type == ("cylinder" if shape.head == "round" else "box")
        assert -shape.head_length_m < spoons.footprint_centre_x(shape) < shape.handle_length_m


def test_a_pump_bottle_nests_its_sprung_head() -> None:
    for shape in pumps.PUMPS.values():
        body = pumps.pump_bottle("pump", (0.0, 0.0), 0.0, shape)
        (head,) = body.children
        assert head.name == "pump/head" and head.pos[2] == pumps.head_rest_z_m(shape)
        (spring,) = head.joints or ()
        assert spring.type == "slide" and spring.range == (-pumps.HEAD_TRAVEL_M, 0.0)
        assert body.geoms[0].size[0] == shape.radius_m
        assert body.geoms[0].type == ("box" if shape.square else "cylinder")


def test_a_handled_box_has_the_declared_size_and_two_handle_widths() -> None:
    shape = boxes.HANDLED_BOXES.demo
    body_geom, narrow, wide = boxes.box_geoms(shape)
    reach = shape.length_m / 2 + shape.handle_length_m
    assert _extent((body_geom, narrow, wide), 0) == pytest.approx((-reach, reach))
    assert 2 * narrow.size[1] == shape.narrow_handle_width_m < 2 * wide.size[1] == shape.wide_handle_width_m
    assert boxes.handled_box("box", (0.0, 0.0), 0.0, shape).pos[2] == pytest.approx(
        shape.height_m / 2 + 0.0005
    )


def test_shells_build_rings_plates_and_slab_cones() -> None:
    walls = prism_walls(0.05, 0.004, 8, 0.1, 0.02, 0.01, (1.0, 1.0, 1.0, 1.0))
    assert len(walls) == 8 and all(g.pos[2] == 0.1 and g.size[2] == 0.02 for g in walls)
    cone = slab_ring(0.03, 0.05, (0.02, 0.01, 0.002), 4, np.deg2rad(30.0), 0.01, (1.0, 1.0, 1.0, 1.0))
    assert all(g.quat is not None for g in cone)
    bottom, *rest = open_cylinder(0.04, 0.1, 0.005, 0.17, (1.0, 1.0, 1.0, 1.0), sides=16)
    assert bottom.type == "cylinder" and len(rest) == 16
    assert sum(g.mass_kg for g in (bottom, *rest)) == pytest.approx(0.17)


def test_every_builder_compiles_in_mujoco() -> None:
    bodies: list[BodySpec] = [
        containers.bottle("bottle", (0.0, -0.2), 0.0, containers.BOTTLES["square"]),
        containers.mug("mug", (0.0, 0.2), 0.3, containers.MUGS.demo),
        pens.pen("pen", (0.1, -0.1), 0.0, pens.PENS.demo),
        pens.cap("cap", (0.1, 0.1), 0.0, pens.CAPS.demo),
        spoons.spoon("spoon", (-0.1, 0.0), 0.0, spoons.SPOONS["shovel"]),
        pumps.pump_bottle("pump", (0.2, 0.0), 0.0, pumps.PUMPS["square"]),
        boxes.handled_box("box", (0.25, 0.2), 0.0, boxes.HANDLED_BOXES.demo),
    ]
    model = mujoco.MjModel.from_xml_string(build_mjcf(load_robot("p1"), SceneSpec(bodies=tuple(bodies))))
    for b in bodies:
        assert model.body(b.name).id > 0
    assert model.joint("pump/head").type == mujoco.mjtJoint.mjJNT_SLIDE
