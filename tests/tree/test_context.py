"""Each object's stereo footprint mode, decided on the demo; views, round objects and expected heights
(vlbc.runtime.tree.context)."""

from __future__ import annotations

from pathlib import Path

import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.demo import Demo, load_demo
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.perception.demo_view import demo_observation
from vlbc.runtime.perception.stereo import StereoParams
from vlbc.runtime.tree.context import (
    demo_anchors,
    demo_footprint_modes,
    expected_heights_m,
    is_round,
    views_differ,
)

SCOOP_SPEC = Path(__file__).resolve().parents[2] / "specs" / "tool_use_scoop.yaml"


@pytest.fixture(scope="module")
def scoop() -> tuple[TreeIR, Demo]:
    tree = compile_spec(load_spec(SCOOP_SPEC))
    return tree, load_demo(Path(tree.demo_path))


def test_stereo_footprint_modes_take_the_sparse_spoon_and_the_flat_bowl_from_their_masks(
    scoop: tuple[TreeIR, Demo],
) -> None:
    tree, demo = scoop
    modes = demo_footprint_modes(tree, demo, demo_observation(demo.frame0, StereoParams(), tree.demo_path))
    assert modes == {"spoon": "plane", "source_bowl": "plane", "target_bowl": "points"}


def test_exact_depth_has_no_footprint_modes(scoop: tuple[TreeIR, Demo]) -> None:
    tree, demo = scoop
    assert demo_footprint_modes(tree, demo, demo_observation(demo.frame0, None)) == {}


UNSCREW_SPEC = SCOOP_SPEC.parent / "unscrew.yaml"


@pytest.fixture(scope="module")
def unscrew() -> tuple[TreeIR, Demo]:
    tree = compile_spec(load_spec(UNSCREW_SPEC))
    return tree, load_demo(Path(tree.demo_path))


def test_p1s_demo_camera_and_p2s_head_camera_see_from_different_places(unscrew: tuple[TreeIR, Demo]) -> None:
    _, demo = unscrew
    T_world_demo_cam = demo_observation(demo.frame0, None).T_world_cam
    assert not views_differ(T_world_demo_cam, load_robot("p1").camera("scene").T_world_cam)
    assert views_differ(T_world_demo_cam, load_robot("p2").camera("scene").T_world_cam)


def test_only_centroid_objects_without_a_direction_are_taken_to_be_round(
    unscrew: tuple[TreeIR, Demo],
) -> None:
    tree, _ = unscrew
    assert is_round(tree.object("bottle")) and is_round(tree.object("bottle_cap"))
    pen = compile_spec(load_spec(SCOOP_SPEC.parent / "inserting.yaml")).object("pen")  # Alg. 1: a direction
    assert not is_round(pen)


def test_a_part_is_expected_at_its_demo_anchors_height_and_a_resting_object_on_the_table(
    unscrew: tuple[TreeIR, Demo],
) -> None:
    tree, demo = unscrew
    anchors = demo_anchors(tree, demo)
    bottom_m, height_m = expected_heights_m(tree, anchors, tree.skill("approach_cap")) or (0.0, 0.0)
    cap = anchors["approach_cap"]
    assert bottom_m + 0.5 * height_m == pytest.approx(cap.position_m[2])
    assert bottom_m > 0.05  # on top of the bottle, not on the table
    assert expected_heights_m(tree, anchors, tree.skill("approach_bottle")) == (
        0.0,
        anchors["approach_bottle"].extent_m[2],
    )
