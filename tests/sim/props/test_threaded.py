"""Threaded-cap bottles: declared dimensions, catalogues, the thread's joints and the teacher's frames."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vlbc.runtime.sim.props import threaded
from vlbc.runtime.sim.props.threaded import (
    LONG_CAP_BOTTLES,
    NECK_GAP_M,
    SCREW_BOTTLES,
    THREAD_END_RAD,
    WATER_BOTTLES,
)


def _model(*xml: str) -> mujoco.MjModel:
    bodies, equalities = xml[0], "\n".join(xml[1:])
    return mujoco.MjModel.from_xml_string(
        f"<mujoco><worldbody>{bodies}</worldbody><equality>{equalities}</equality></mujoco>"
    )


@pytest.mark.parametrize("catalogue", [SCREW_BOTTLES, LONG_CAP_BOTTLES, WATER_BOTTLES])
def test_each_novel_bottle_differs_from_the_demo_in_its_declared_dimension(catalogue) -> None:
    demo = catalogue.demo
    assert len(catalogue.novel) >= 3
    for name, novel in catalogue.novel.items():
        assert getattr(novel.shape, novel.dimension) != getattr(demo, novel.dimension), name


def test_derived_catalogues_change_every_instance_alike() -> None:
    for name, shape in SCREW_BOTTLES.items():
        assert LONG_CAP_BOTTLES[name].cap_height_m == threaded.LONG_CAP_HEIGHT_M
        assert threaded.NECK_RADIUS_M < LONG_CAP_BOTTLES[name].cap_radius_m < shape.radius_m
        assert WATER_BOTTLES[name].mass_kg == pytest.approx(0.7 * shape.mass_kg, abs=1e-3)
        assert WATER_BOTTLES[name].radius_m == shape.radius_m


def test_standing_bottle_holds_a_free_cap_on_a_nut_with_a_hinge_and_a_slide() -> None:
    shape = SCREW_BOTTLES.demo
    m = _model(
        threaded.standing_bottle("bottle", (0.1, 0.0), 0.3, shape).xml(), *threaded.thread_equalities()
    )
    assert shape.cap_bottom_m == shape.body_height_m + NECK_GAP_M
    assert m.body("bottle/nut").pos.tolist() == pytest.approx([0.0, 0.0, shape.cap_bottom_m])
    cap = m.body(threaded.cap_name("bottle"))
    assert cap.parentid[0] == 0 and cap.mass[0] == pytest.approx(
        threaded.CAP_MASS_KG
    )  # a root body of its own
    assert [m.joint(j).name for j in range(m.njnt)] == [
        "bottle/free",
        "bottle/cap_hinge",
        "bottle/cap_slide",
        "bottle_cap/free",
    ]
    assert m.eq("bottle/thread").data[1] == pytest.approx(threaded.THREAD_PITCH_M_PER_RAD)  # polycoef[1]
    weld = m.eq("bottle/engaged")
    assert weld.type[0] == mujoco.mjtEq.mjEQ_WELD
    assert {m.body(weld.obj1id[0]).name, m.body(weld.obj2id[0]).name} == {"bottle/nut", "bottle_cap"}


def test_water_bottle_has_a_hollow_neck_and_the_same_thread() -> None:
    shape = WATER_BOTTLES.demo
    m = _model(threaded.water_bottle("bottle", (0.0, 0.0), 0.0, shape).xml(), *threaded.thread_equalities())
    joints = {m.joint(j).name for j in range(m.njnt)}
    assert {"bottle/free", "bottle/cap_hinge", "bottle/cap_slide", "bottle_cap/free"} == joints
    assert m.neq == 2
    assert 0.0 < threaded.neck_bore_m(shape) < shape.neck_radius_m


def test_lying_bottle_rests_on_its_side_with_the_grasp_point_above_its_spot() -> None:
    shape = LONG_CAP_BOTTLES.demo
    T = threaded.lying_pose((0.06, 0.2), -np.pi / 2, shape)
    axis = T[:3, 2]
    assert axis == pytest.approx([0.0, -1.0, 0.0])  # the cap end along the yaw
    assert (T[:3, 3] + threaded.GRASP_Z_M * axis)[:2] == pytest.approx([0.06, 0.2])
    assert T[2, 3] == pytest.approx(shape.radius_m + threaded.SETTLE_GAP_M)


def _cap(turn_rad: float, engaged: bool, above_m: float, off_m: float, touches: bool) -> threaded.CapState:
    return threaded.CapState(turn_rad, engaged, above_m, off_m, touches, np.eye(4))


def test_cap_counts_as_off_once_let_go_and_clear_of_the_neck() -> None:
    shape = SCREW_BOTTLES.demo
    aside = shape.cap_radius_m + shape.neck_radius_m + threaded.CAP_CLEAR_ASIDE_M
    assert threaded.cap_off(_cap(THREAD_END_RAD, False, 0.04, 0.0, False), shape)[0]
    assert threaded.cap_off(_cap(THREAD_END_RAD, False, 0.0, aside + 0.001, False), shape)[0]
    assert not threaded.cap_off(_cap(THREAD_END_RAD, True, 0.04, 0.0, False), shape)[0]  # still engaged
    assert not threaded.cap_off(_cap(THREAD_END_RAD, False, 0.02, 0.0, False), shape)[0]  # not high enough
    assert not threaded.cap_off(_cap(THREAD_END_RAD, False, 0.04, 0.0, True), shape)[0]  # rests on the bottle


def test_cap_twist_turns_the_fingers_and_rises_by_the_thread_pitch() -> None:
    shape, xy = SCREW_BOTTLES.demo, np.array([0.06, -0.215])
    moves = [s for s in threaded.cap_unscrew_steps(shape, xy) if hasattr(s, "goals")]
    grasp, twisted = moves[1].goals["right"], moves[2].goals["right"]
    rise = twisted[2, 3] - grasp[2, 3]
    assert rise == pytest.approx(threaded.THREAD_PITCH_M_PER_RAD * threaded.TWIST_RAD)
    turn = np.arccos(np.clip(grasp[:3, 1] @ twisted[:3, 1], -1.0, 1.0))
    assert turn == pytest.approx(threaded.TWIST_RAD)
    assert np.allclose(moves[-1].goals["right"], threaded.lifted_cap_pose(shape, xy))
    twists = [m for m in moves[:-1] if np.allclose(m.goals["right"][:3, :3], twisted[:3, :3])]
    assert len(twists) == threaded.N_TWISTS
    assert threaded.N_TWISTS * threaded.TWIST_RAD > THREAD_END_RAD  # a full turn needs the regrasps
