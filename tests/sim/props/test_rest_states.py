"""Round props posed lying on their side or upside down, and the one-body capped bottle."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.compiler.geometry import tilt_rad
from vlbc.robots.description import load_robot
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import containers, rest_states, threaded
from vlbc.runtime.sim.props.containers import ContainerShape
from vlbc.runtime.sim.scene import SceneSpec

MUG = ContainerShape(0.042, 0.12, handle=True)


def test_a_lying_pose_lays_the_axis_along_the_yaw_with_the_middle_above_the_spot() -> None:
    T = rest_states.rest_pose("lying", (0.1, -0.2), np.deg2rad(30.0), MUG)
    axis = T[:3, 2]
    np.testing.assert_allclose(axis, [np.cos(np.deg2rad(30.0)), np.sin(np.deg2rad(30.0)), 0.0], atol=1e-12)
    np.testing.assert_allclose(T[:3, 0], [0.0, 0.0, 1.0], atol=1e-12)  # body +x (a handle) up
    np.testing.assert_allclose(T[:2, 3], [0.1, -0.2], atol=1e-12)  # the centre frame: the axis's middle
    assert T[2, 3] == pytest.approx(MUG.radius_m, abs=1e-3)
    base = rest_states.base_point_m(T, MUG.height_m)
    np.testing.assert_allclose(base, T[:3, 3] - 0.06 * axis, atol=1e-12)


def test_an_upside_down_pose_points_the_axis_down_from_the_objects_height() -> None:
    T = rest_states.rest_pose("upside_down", (0.0, 0.1), np.deg2rad(80.0), MUG)
    np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(T[:2, 0], [np.cos(np.deg2rad(80.0)), np.sin(np.deg2rad(80.0))], atol=1e-12)
    assert T[2, 3] == pytest.approx(MUG.height_m / 2, abs=1e-3)
    assert rest_states.base_point_m(T, MUG.height_m)[2] == pytest.approx(MUG.height_m, abs=1e-3)


def test_an_unknown_rest_state_is_refused_naming_the_valid_ones() -> None:
    with pytest.raises(ValueError, match="valid: lying, upside_down"):
        rest_states.rest_rotation("sideways", 0.0)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("state", "tilt_deg"), [("lying", 90.0), ("upside_down", 180.0)], ids=["lying", "upside_down"]
)
def test_a_posed_mug_settles_in_its_rest_state_on_the_table(
    state: rest_states.RestState, tilt_deg: float
) -> None:
    build = rest_states.posed_builder(containers.mug, state)
    sim = Simulation(load_robot("p2"), SceneSpec(bodies=(build("mug", (0.1, -0.15), 0.3, MUG),)))
    sim.step(0.5)
    with sim.privileged("evaluator"):
        T = sim.object_pose("mug")
        speed = sim.body_speed_m_s("mug")
    sim.close()
    assert float(np.degrees(tilt_rad(T))) == pytest.approx(tilt_deg, abs=3.0)
    assert speed < 0.01


def test_a_capped_bottle_is_one_body_with_its_cap_on_the_neck() -> None:
    shape = threaded.LONG_CAP_BOTTLES.demo
    body = rest_states.capped_bottle("bottle", (0.0, 0.0), 0.0, shape)
    tops = [g.pos[2] for g in body.geoms]
    assert max(tops) > shape.cap_bottom_m  # the cap's geoms stand on the neck
    assert len(body.geoms) == len(threaded.closed_body_geoms(shape)) + len(threaded.cap_geoms(shape))
    assert not body.children and body.joints is None  # one free body: the cap never comes off
