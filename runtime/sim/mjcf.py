"""MJCF generation: the robot from its description, and the scene around it.

Everything the simulator loads is generated here from data (the robot YAML and
the task's object list), so the pinocchio models and the MuJoCo model can never
drift apart.
"""

from __future__ import annotations

from collections.abc import Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

from vlbc.robots.description import Camera, JawBoxSpec, RobotDescription
from vlbc.runtime.sim.lighting import NORMAL, Lighting
from vlbc.runtime.sim.scene import WORLD_CONTACT, SceneSpec, _quat_attr, _vec

# Collision classes: robot links never touch each other; everything else collides.
ROBOT_CONTACT = 'contype="2" conaffinity="1"'
TABLE_HALF_XY_M = (0.5, 0.45)
"""Half extents of the table top in x and y; its top is the world's z = 0."""
TABLE_HALF_THICKNESS_M = 0.02
FINGER_RGBA = "0.2 0.2 0.2 1"
PAD_RGBA = "0.9 0.4 0.1 1"


MIN_LINK_LENGTH_M = 1e-3
"""A link shorter than this (two joints at one point, a flange on its joint) is drawn as a sphere:
MuJoCo rejects a capsule whose ends coincide."""


def _link_geom(to_m: tuple[float, float, float], radius_m: float) -> str:
    """The opening of a link's geom from its joint to the next (``to_m``, in the link's frame)."""
    if float(np.linalg.norm(to_m)) < MIN_LINK_LENGTH_M:
        return f'<geom type="sphere" size="{radius_m:.4g}"'
    return f'<geom type="capsule" fromto="0 0 0 {_vec(to_m)}" size="{radius_m:.4g}"'


def _arm_body_xml(desc: RobotDescription, arm: str) -> str:
    model = desc.arm_model
    r = model.link_radius_m
    opened: list[str] = []
    for i, joint in enumerate(model.joints):
        nxt = model.joints[i + 1].origin.xyz if i + 1 < len(model.joints) else model.flange.xyz
        lo, hi = joint.limit_rad
        opened.append(
            f'<body name="{arm}/{joint.name}" pos="{_vec(joint.origin.xyz)}" '
            f'quat="{_quat_attr(joint.origin.transform[:3, :3])}" gravcomp="1">\n'
            f'<joint name="{arm}/{joint.name}" axis="{_vec(joint.axis)}" range="{lo} {hi}" '
            f'damping="{0.03 * joint.kp:.4g}" armature="0.1"/>\n'
            f"{_link_geom(nxt, r * (0.8 if i > 2 else 1.0))} "
            f'mass="{joint.mass_kg}" rgba="0.75 0.77 0.8 1" {ROBOT_CONTACT}/>'
        )
    closing = "</body>\n" * len(model.joints)
    T_world_base = desc.T_world_base(arm)
    pedestal = model.pedestal
    return (
        f'<body name="{arm}/base" pos="{_vec(T_world_base[:3, 3])}" quat="{_quat_attr(T_world_base[:3, :3])}">\n'
        f'<geom type="cylinder" size="{_vec((pedestal.radius_m, pedestal.half_height_m))}" '
        f'pos="0 0 {pedestal.half_height_m:.6g}" rgba="0.3 0.3 0.35 1" {ROBOT_CONTACT}/>\n'
        + "\n".join(opened)
        + "\n"
        + _gripper_xml(desc, arm)
        + "\n"
        + closing
        + "</body>"
    )


def _jaw_box_xml(box: JawBoxSpec, sign: float, tcp_m: float, attrs: str) -> str:
    pos = f"0 {sign * box.closing_offset_m:.4g} {tcp_m + box.tcp_offset_m:.4g}"
    return f'type="box" size="{_vec(box.half_m)}" pos="{pos}" mass="{box.mass_kg:.6g}" {attrs}'


def _gripper_xml(desc: RobotDescription, arm: str) -> str:
    grip = desc.gripper
    tcp = grip.tcp_offset_m
    pad = (
        f'friction="{grip.pad_friction} 0.02 0.002" condim="4" solref="0.004 1" solimp="0.95 0.99 0.001" '
        f"{ROBOT_CONTACT}"
    )
    finger_attrs = f'rgba="{FINGER_RGBA}" {ROBOT_CONTACT}'
    pad_attrs = f'rgba="{PAD_RGBA}" {pad}'
    fingers = []
    for side, sign in (("a", 1.0), ("b", -1.0)):
        fingers.append(
            f'<body name="{arm}/finger_{side}" pos="0 0 0">\n'
            f'<joint name="{arm}/finger_{side}" type="slide" axis="0 {sign:g} 0" range="0 {grip.finger_travel_m}" '
            f'damping="{grip.finger_damping:.6g}" armature="0.01"/>\n'
            f"<geom {_jaw_box_xml(grip.finger, sign, tcp, finger_attrs)}/>\n"
            f'<geom name="{arm}/pad_{side}" {_jaw_box_xml(grip.pad, sign, tcp, pad_attrs)}/>\n'
            f"</body>"
        )
    f, palm = desc.arm_model.flange, grip.palm
    bridge_z_m = 2 * palm.half_length_m + palm.bridge_half_m[2]
    return (
        f'<body name="{arm}/gripper" pos="{_vec(f.xyz)}" quat="{_quat_attr(f.transform[:3, :3])}" gravcomp="1">\n'
        f'<geom type="cylinder" size="{_vec((palm.radius_m, palm.half_length_m))}" '
        f'pos="0 0 {palm.half_length_m:.6g}" mass="{palm.mass_kg:.6g}" rgba="0.25 0.25 0.28 1" '
        f"{ROBOT_CONTACT}/>\n"
        f'<geom type="box" size="{_vec(palm.bridge_half_m)}" pos="0 0 {bridge_z_m:.6g}" '
        f'mass="{palm.mass_kg:.6g}" rgba="0.25 0.25 0.28 1" {ROBOT_CONTACT}/>\n'
        f'<site name="{arm}/tcp" pos="0 0 {tcp:.4g}" size="0.005" rgba="1 0 0 0.5"/>\n'
        + "\n".join(fingers)
        + "\n</body>"
    )


def _actuators_xml(desc: RobotDescription, arm: str) -> str:
    lines = []
    for joint in desc.arm_model.joints:
        lo, hi = joint.limit_rad
        lines.append(
            f'<position name="{arm}/{joint.name}" joint="{arm}/{joint.name}" kp="{joint.kp}" '
            f'ctrlrange="{lo} {hi}" forcerange="-300 300"/>'
        )
    grip = desc.gripper
    for side in ("a", "b"):
        lines.append(
            f'<position name="{arm}/finger_{side}" joint="{arm}/finger_{side}" kp="{grip.finger_kp:.6g}" '
            f'ctrlrange="0 {grip.finger_travel_m}" forcerange="{-grip.force_n} {grip.force_n}"/>'
        )
    return "\n".join(lines)


def _body_boxes_xml(desc: RobotDescription) -> str:
    """The platform's fixed body boxes (a torso), colliding as the robot's links do."""
    geoms = []
    for box in desc.body_boxes:
        T = desc.T_world_box(box)
        geoms.append(
            f'<geom name="body/{box.name}" type="box" size="{_vec(box.half_m)}" pos="{_vec(T[:3, 3])}" '
            f'quat="{_quat_attr(T[:3, :3])}" rgba="0.3 0.3 0.35 1" {ROBOT_CONTACT}/>'
        )
    return "".join(f"{g}\n" for g in geoms)


def _camera_xml(cam: Camera) -> str:
    T = cam.T_world_cam
    # MuJoCo cameras look along -z with y up: flip the OpenCV y and z axes.
    R_mj = T[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    return (
        f'<camera name="{cam.name}" pos="{_vec(T[:3, 3])}" quat="{_quat_attr(R_mj)}" fovy="{cam.fovy_deg}"/>'
    )


def build_mjcf(
    desc: RobotDescription,
    scene: SceneSpec,
    arms: Sequence[str] | None = None,
    lighting: Lighting = NORMAL,
) -> str:
    """The complete MJCF document of robot + table + scene bodies.

    Args:
        desc: the robot description.
        scene: the bodies on the table.
        arms: which arms to include (all of the description's by default).
        lighting: the scene's lights and headlight (:mod:`vlbc.runtime.sim.lighting`).

    Returns:
        The MJCF XML text.
    """
    arms = tuple(desc.arms) if arms is None else tuple(arms)
    width = max(c.width for c in desc.cameras)
    height = max(c.height for c in desc.cameras)
    bodies = "\n".join(b.xml() for b in scene.bodies)
    return f"""<mujoco model={quoteattr(desc.name)}>
<compiler angle="radian" autolimits="true"/>
<option timestep="{scene.timestep_s}" integrator="{scene.integrator}" cone="elliptic" impratio="10" solver="CG" iterations="60" tolerance="1e-7"/>
<size memory="64M"/>
<visual><global offwidth="{width}" offheight="{height}"/><quality shadowsize="2048"/>{lighting.headlight.xml()}</visual>
<asset>
<texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.45 0.35" rgb2="0.5 0.4 0.3" width="256" height="256"/>
<material name="table" texture="grid" texrepeat="6 6"/>
</asset>
<worldbody>
{lighting.lights_xml()}
<geom name="floor" type="plane" size="3 3 0.1" pos="0 0 -0.75" rgba="0.3 0.3 0.3 1" {WORLD_CONTACT}/>
<geom name="table" type="box" size="{_vec((*TABLE_HALF_XY_M, TABLE_HALF_THICKNESS_M))}" pos="0 0 -0.02" material="table" friction="0.8 0.01 0.001" {WORLD_CONTACT}/>
{chr(10).join(_camera_xml(c) for c in desc.cameras)}
{_body_boxes_xml(desc)}{chr(10).join(_arm_body_xml(desc, a) for a in arms)}
{bodies}
</worldbody>
<equality>
{chr(10).join(scene.equalities)}
</equality>
<actuator>
{chr(10).join(_actuators_xml(desc, a) for a in arms)}
</actuator>
</mujoco>
"""
