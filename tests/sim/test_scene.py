"""Scene elements as data: full 3-D placement of geoms and bodies, joints, nested bodies."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vlbc.compiler.geometry import matrix_to_quat, rot_x, rot_y, rot_z
from vlbc.robots.description import load_robot
from vlbc.runtime.sim.mjcf import build_mjcf
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, JointSpec, SceneSpec, quat_of


def _vec(values: object) -> str:
    return " ".join(f"{v:.6g}" for v in values)  # type: ignore[attr-defined]


def test_a_geom_turns_by_its_yaw_or_by_a_full_quaternion() -> None:
    yawed = GeomSpec("box", (0.01, 0.02, 0.03), yaw_rad=0.4)
    assert f'quat="{_vec(matrix_to_quat(rot_z(0.4)))}"' in yawed.xml("g")
    R = rot_z(0.4) @ rot_y(0.3)
    tilted = GeomSpec("box", (0.01, 0.02, 0.03), yaw_rad=0.4, quat=quat_of(R))
    assert f'quat="{_vec(matrix_to_quat(R))}"' in tilted.xml("g")
    assert tilted.xml("g").replace(f'quat="{_vec(matrix_to_quat(R))}"', "") == yawed.xml("g").replace(
        f'quat="{_vec(matrix_to_quat(rot_z(0.4)))}"', ""
    )


def test_a_body_renders_a_free_joint_unless_it_declares_its_joints() -> None:
    g = (GeomSpec("sphere", (0.01,)),)
    free = BodySpec("ball", g, (0.1, 0.2, 0.3), damping=0.5).xml()
    assert free.splitlines()[1] == '<joint type="free" name="ball/free" damping="0.5"/>'
    assert 'name="ball/g0"' in free
    hinge = JointSpec("lid/hinge", "hinge", axis=(0.0, 0.0, 1.0), range=(0.0, 6.3), damping=0.02)
    child = BodySpec("ball/lid", g, (0.0, 0.0, 0.05), joints=(hinge,), geom_prefix="ball/lid_g")
    nested = BodySpec("ball", g, (0.1, 0.2, 0.3), joints=(JointSpec("ball/free"),), children=(child,)).xml()
    assert '<joint name="ball/free" type="free"/>' in nested
    assert '<joint name="lid/hinge" type="hinge" axis="0 0 1" range="0 6.3" damping="0.02"/>' in nested
    assert 'name="ball/lid_g0"' in nested and nested.count("</body>") == 2


def test_a_lying_body_is_placed_by_its_quaternion_and_compiles() -> None:
    R = rot_z(0.5) @ rot_y(np.pi / 2) @ rot_x(0.1)
    lying = BodySpec("log", (GeomSpec("cylinder", (0.02, 0.08)),), (0.1, 0.0, 0.03), quat=quat_of(R))
    model = mujoco.MjModel.from_xml_string(build_mjcf(load_robot("p1"), SceneSpec(bodies=(lying,))))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.body("log").xmat.reshape(3, 3) == pytest.approx(R, abs=1e-5)
    assert data.body("log").xpos == pytest.approx([0.1, 0.0, 0.03])
