"""The process-wide-context renderer draws what mujoco.Renderer draws."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vlbc.robots.description import load_robot
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.rendering import OffscreenRenderer, shared_context
from vlbc.runtime.sim.tasks.registry import make_task


@pytest.fixture(scope="module")
def sim() -> Simulation:
    task = make_task("pouring")
    simulation = Simulation(
        load_robot("p1"), task.build_scene(task.sample_placement(np.random.default_rng(103), "id"))
    )
    simulation.step(0.1)
    return simulation


def _reference(sim: Simulation, camera: str, mode: str) -> np.ndarray:
    cam = sim.description.camera(camera)
    with mujoco.Renderer(sim.model, cam.height, cam.width) as renderer:
        if mode == "depth":
            renderer.enable_depth_rendering()
        if mode == "segmentation":
            renderer.enable_segmentation_rendering()
        renderer.update_scene(sim.data, camera)
        return renderer.render().copy()


@pytest.mark.parametrize("camera", ["scene", "scene_right"])
def test_rgb_depth_and_segmentation_equal_mujocos_renderer_pixel_for_pixel(
    sim: Simulation, camera: str
) -> None:
    cam = sim.description.camera(camera)
    camera_id = sim.model.camera(camera).id
    renderer = OffscreenRenderer(sim.model, cam.width, cam.height)
    try:
        np.testing.assert_array_equal(renderer.rgb(sim.data, camera_id), _reference(sim, camera, "rgb"))
        np.testing.assert_array_equal(renderer.depth_m(sim.data, camera_id), _reference(sim, camera, "depth"))
        seg = renderer.segmentation(sim.data, camera_id)
        np.testing.assert_array_equal(seg, _reference(sim, camera, "segmentation"))
        assert (seg[..., 0] >= 0).mean() > 0.5  # the table and the objects cover most of the view
    finally:
        renderer.close()


def test_renderers_of_later_models_share_the_process_context(sim: Simulation) -> None:
    first = shared_context()
    renderer = OffscreenRenderer(sim.model, 64, 48)
    renderer.close()
    assert shared_context() is first


def test_two_live_renderers_of_two_models_keep_their_own_images(sim: Simulation) -> None:
    task = make_task("inserting")
    other = Simulation(
        load_robot("p1"), task.build_scene(task.sample_placement(np.random.default_rng(104), "id"))
    )
    cam = sim.description.camera("scene")
    ours, theirs = (OffscreenRenderer(s.model, cam.width, cam.height) for s in (sim, other))
    try:
        scene_id = sim.model.camera("scene").id
        first = ours.rgb(sim.data, scene_id)
        theirs.rgb(other.data, other.model.camera("scene").id)
        np.testing.assert_array_equal(ours.rgb(sim.data, scene_id), first)
        np.testing.assert_array_equal(first, _reference(sim, "scene", "rgb"))
    finally:
        ours.close()
        theirs.close()
        other.close()


def test_a_closed_renderer_refuses_to_render_and_a_bad_camera_is_named(sim: Simulation) -> None:
    renderer = OffscreenRenderer(sim.model, 64, 48)
    with pytest.raises(ValueError, match="camera id 99"):
        renderer.rgb(sim.data, 99)
    renderer.close()
    with pytest.raises(RuntimeError, match="closed"):
        renderer.rgb(sim.data, 0)


def test_an_image_larger_than_the_offscreen_buffer_is_refused(sim: Simulation) -> None:
    with pytest.raises(ValueError, match="offscreen buffer"):
        OffscreenRenderer(sim.model, 100_000, 10)
