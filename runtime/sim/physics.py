"""The embedded MuJoCo simulation: physics, cameras and the robot's own I/O.

Object state is private: :meth:`Simulation.object_pose` only answers inside a
:meth:`Simulation.privileged` block, which only the success evaluator, the
interference injector, the between-trial put-back of a consecutive evaluation
(:mod:`vlbc.runtime.sim.put_back`) and the demo recorder open. The runtime (tree leaves,
adaptation, planning) never holds a simulation: it gets a
:class:`~vlbc.runtime.robot.io.RobotIO` over a :class:`~vlbc.runtime.sim.robot.MujocoRobot`,
which forwards joint state, commands and camera images, nothing else.
"""

from __future__ import annotations

import os
from collections.abc import Collection, Iterator, Sequence
from contextlib import contextmanager

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array, make_transform
from vlbc.robots.description import RobotDescription
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.sim.footprint import convex_hull_xy
from vlbc.runtime.sim.lighting import NORMAL, Lighting
from vlbc.runtime.sim.mjcf import build_mjcf
from vlbc.runtime.sim.rendering import OffscreenRenderer
from vlbc.runtime.sim.scene import SceneSpec

PRIVILEGED_ROLES = ("evaluator", "interference", "put_back", "demo_recorder")


DIVERGENCE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)
"""MuJoCo's warnings after which it resets the state (a NaN or huge position, velocity, acceleration)."""


class SimulationUnstableError(VlbcError):
    """The physics diverged: MuJoCo found a NaN or huge position, velocity or acceleration and reset.

    After such a reset the scene is no longer the episode's, so the episode ends here.

    Args:
        time_s: the simulated time just before the reset.
        dof: the degree of freedom MuJoCo reported.
    """

    def __init__(self, time_s: float, dof: int) -> None:
        self.time_s = time_s
        self.dof = dof
        super().__init__(
            f"the simulation became unstable at {time_s:.2f} s"
            f" (a NaN or huge state at DOF {dof}; MuJoCo reset it)"
        )


class SceneLayoutError(VlbcError):
    """:meth:`Simulation.place_objects` was given a scene whose joints are not the running scene's.

    Args:
        running: the running scene's object joints.
        given: the given scene's object joints.
    """

    def __init__(self, running: Sequence[str], given: Sequence[str]) -> None:
        self.running = tuple(running)
        self.given = tuple(given)
        super().__init__(
            f"the objects cannot be put back: the given scene has the joints {list(self.given)}, the"
            f" running scene {list(self.running)}; give the same objects (the same instances) at new poses"
        )


class PrivilegedAccessError(VlbcError):
    """Object state was read outside the evaluator, the injector, the put-back or the demo recorder."""

    def __init__(self, what: str) -> None:
        self.what = what
        super().__init__(
            f"{what}: object state is readable only by {', '.join(PRIVILEGED_ROLES)}; "
            "the runtime must perceive objects through the camera"
        )


class Simulation:
    """Robot + scene physics with position-controlled arms and grippers.

    Args:
        description: the robot description.
        scene: the bodies on the table.
        lighting: the scene's illumination (:mod:`vlbc.runtime.sim.lighting`; the fixed
            ``normal`` lighting by default).
    """

    def __init__(self, description: RobotDescription, scene: SceneSpec, lighting: Lighting = NORMAL) -> None:
        self.description = description
        self.scene = scene
        self.lighting = lighting
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(description, scene, lighting=lighting))
        self.data = mujoco.MjData(self.model)
        self._role: str | None = None
        self._renderers: dict[tuple[int, int], OffscreenRenderer] = {}
        self._arm_qadr = {a: self._qpos_adr(description.arm_joint_names(a)) for a in description.arms}
        self._arm_act = {a: self._actuator_ids(description.arm_joint_names(a)) for a in description.arms}
        self._finger_qadr = {a: self._qpos_adr([f"{a}/finger_a", f"{a}/finger_b"]) for a in description.arms}
        self._finger_act = {
            a: self._actuator_ids([f"{a}/finger_a", f"{a}/finger_b"]) for a in description.arms
        }
        self.reset_robot()

    # --- construction helpers -------------------------------------------------
    def _qpos_adr(self, joint_names: Sequence[str]) -> NDArray[np.int64]:
        return np.array([self.model.joint(n).qposadr[0] for n in joint_names])

    def _actuator_ids(self, names: Sequence[str]) -> NDArray[np.int64]:
        return np.array([self.model.actuator(n).id for n in names])

    def reset_robot(self) -> None:
        """Put both arms at home with open grippers, and settle the scene."""
        for arm, mount in self.description.arms.items():
            self.data.qpos[self._arm_qadr[arm]] = mount.home_rad
            self.data.ctrl[self._arm_act[arm]] = mount.home_rad
            self.set_gripper(arm, closed=False)
            self.data.qpos[self._finger_qadr[arm]] = self.description.gripper.open_m
        mujoco.mj_forward(self.model, self.data)

    # --- time -------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated time since the start of the episode."""
        return float(self.data.time)

    def step(self, duration_s: float) -> None:
        """Advance the physics by ``duration_s`` (a whole number of timesteps).

        Raises:
            SimulationUnstableError: MuJoCo detected a diverging acceleration and reset the state.
        """
        steps = max(1, round(duration_s / self.model.opt.timestep))
        warnings = [self.data.warning[int(w)] for w in DIVERGENCE_WARNINGS]
        counts, time_s = [int(w.number) for w in warnings], self.time_s
        mujoco.mj_step(self.model, self.data, nstep=steps)
        for warning, count in zip(warnings, counts, strict=True):
            if int(warning.number) > count:
                raise SimulationUnstableError(time_s + duration_s, int(warning.lastinfo))

    # --- robot I/O --------------------------------------------------------------
    def arm_q(self, arm: str) -> Array:
        """Measured joint positions (6,) of one arm."""
        return self.data.qpos[self._arm_qadr[arm]].copy()

    def command_arm(self, arm: str, q_rad: Array) -> None:
        """Set one arm's joint position targets (6,)."""
        self.data.ctrl[self._arm_act[arm]] = q_rad

    def set_gripper(self, arm: str, closed: bool) -> None:
        """Command one gripper open or closed."""
        grip = self.description.gripper
        self.data.ctrl[self._finger_act[arm]] = grip.closed_m if closed else grip.open_m

    def finger_positions_m(self, arm: str) -> Array:
        """Measured finger positions (2,) of one gripper (0 = closed)."""
        return self.data.qpos[self._finger_qadr[arm]].copy()

    def finger_speeds_m_s(self, arm: str) -> Array:
        """Measured finger speeds (2,)."""
        dof = [self.model.jnt_dofadr[self.model.joint(f"{arm}/finger_{s}").id] for s in ("a", "b")]
        return self.data.qvel[dof].copy()

    # --- cameras ----------------------------------------------------------------
    def _renderer(self, camera: str) -> tuple[OffscreenRenderer, int]:
        """The renderer of a camera's image size and the camera's model id."""
        cam = self.description.camera(camera)
        camera_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if camera_id == -1:
            raise ValueError(f'The camera "{camera}" does not exist.')
        key = (cam.width, cam.height)
        if key not in self._renderers:
            self._renderers[key] = OffscreenRenderer(self.model, cam.width, cam.height)
        return self._renderers[key], camera_id

    def render_rgb(self, camera: str) -> NDArray[np.uint8]:
        """RGB image (H, W, 3) of a named camera."""
        renderer, camera_id = self._renderer(camera)
        return renderer.rgb(self.data, camera_id)

    def render_depth(self, camera: str) -> NDArray[np.float32]:
        """Z-depth image (H, W) in metres."""
        renderer, camera_id = self._renderer(camera)
        return renderer.depth_m(self.data, camera_id)

    def render_body_ids(self, camera: str, parts: Collection[int] = ()) -> NDArray[np.int32]:
        """Per-pixel root-body id (H, W) (-1 for background) from the segmentation render.

        The geoms of the bodies in ``parts`` (ids of child bodies: a pen bag's zipper pull) show
        as those bodies, not as their root: a segmenter asked for a part of an object segments it.
        """
        renderer, camera_id = self._renderer(camera)
        seg = renderer.segmentation(self.data, camera_id)
        ids, obj_types = seg[..., 0], seg[..., 1]
        is_geom = (obj_types == int(mujoco.mjtObj.mjOBJ_GEOM)) & (ids >= 0)
        body_of_geom = self.model.body_rootid[self.model.geom_bodyid]
        if parts:
            own = np.isin(self.model.geom_bodyid, np.fromiter(parts, dtype=np.int64))
            body_of_geom = np.where(own, self.model.geom_bodyid, body_of_geom)
        out = np.where(is_geom, body_of_geom[np.clip(ids, 0, None)], -1).astype(np.int32)
        if self.model.nflex:  # a flex (a towel) shows as its own object type: its vertices' root body
            is_flex = (obj_types == int(mujoco.mjtObj.mjOBJ_FLEX)) & (ids >= 0)
            first_vertex_body = self.model.flex_vertbodyid[self.model.flex_vertadr]  # (nflex,)
            body_of_flex = self.model.body_rootid[first_vertex_body]
            out = np.where(is_flex, body_of_flex[np.clip(ids, 0, self.model.nflex - 1)], out).astype(np.int32)
        return out

    def observe(self, camera: str, with_rgb: bool = False) -> CameraObservation:
        """A calibrated camera observation (depth, optional RGB, intrinsics, extrinsics)."""
        cam = self.description.camera(camera)
        rgb = self.render_rgb(camera) if with_rgb else None
        return CameraObservation(
            depth_m=self.render_depth(camera),
            K=cam.intrinsics,
            T_world_cam=cam.T_world_cam,
            time_s=self.time_s,
            rgb=rgb,
        )

    def body_id(self, name: str) -> int:
        """Id of a named body (for the grounder's segmentation lookup)."""
        return int(self.model.body(name).id)

    # --- privileged object state --------------------------------------------------
    @contextmanager
    def privileged(self, role: str) -> Iterator[Simulation]:
        """Open object-state access for one of :data:`PRIVILEGED_ROLES`."""
        if role not in PRIVILEGED_ROLES:
            raise PrivilegedAccessError(f"role '{role}'")
        previous, self._role = self._role, role
        try:
            yield self
        finally:
            self._role = previous

    def _require_privilege(self, what: str) -> None:
        if self._role is None:
            raise PrivilegedAccessError(what)

    def object_pose(self, name: str) -> Array:
        """World pose (4, 4) of a free body (privileged); of a flex's static body (a towel), the
        mean of its vertices with the body's orientation."""
        self._require_privilege(f"object_pose('{name}')")
        body = self.data.body(name)
        position = body.xpos.copy()
        vertices = self._flex_vertices_of(name)
        if vertices is not None:
            position = vertices.mean(axis=0)
        return make_transform(position, body.xmat.reshape(3, 3).copy())

    def _flex_vertices_of(self, name: str) -> Array | None:
        """The world vertices (n, 3) of the flexes whose vertex bodies hang under body ``name``
        (None: it has none)."""
        root = self.model.body(name).id
        owners = self.model.body_rootid[self.model.flex_vertbodyid]  # (nflexvert,)
        mine = owners == root
        return self.data.flexvert_xpos[mine].copy() if mine.any() else None

    def body_positions(self, names: Sequence[str]) -> Array:
        """World positions (n, 3) of several bodies (privileged)."""
        self._require_privilege("body_positions")
        return np.array([self.data.body(n).xpos for n in names])

    def flex_vertices_m(self, name: str) -> Array:
        """World positions (n, 3) of a flex's vertices (a towel's), in MuJoCo's vertex order (privileged)."""
        self._require_privilege(f"flex_vertices_m('{name}')")
        flex = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_FLEX, name)
        start, count = int(self.model.flex_vertadr[flex]), int(self.model.flex_vertnum[flex])
        return self.data.flexvert_xpos[start : start + count].copy()

    def move_bodies(self, names: Sequence[str], offset_m: Array) -> None:
        """Translate free bodies by ``offset_m`` (3,) (privileged: declared interference only)."""
        self._require_privilege("move_bodies")
        for name in names:
            if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, f"{name}/free") < 0:
                self._slide_flex(name, offset_m)
                continue
            adr = self.model.joint(f"{name}/free").qposadr[0]
            self.data.qpos[adr : adr + 3] += offset_m
            dof = self.model.jnt_dofadr[self.model.joint(f"{name}/free").id]
            self.data.qvel[dof : dof + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def _slide_flex(self, name: str, offset_m: Array) -> None:
        """Translate a flex (a towel: vertex bodies on slide joints under the static body ``name``)
        by ``offset_m`` (3,), each slide joint by the offset's part along its world axis."""
        root = self.model.body(name).id
        for j in range(self.model.njnt):
            body = self.model.jnt_bodyid[j]
            if self.model.body_rootid[body] != root or self.model.jnt_type[j] != mujoco.mjtJoint.mjJNT_SLIDE:
                continue
            self.data.qpos[self.model.jnt_qposadr[j]] += float(np.dot(offset_m, self.data.xaxis[j]))
            self.data.qvel[self.model.jnt_dofadr[j]] = 0.0

    def place_objects(self, scene: SceneSpec) -> None:
        """Put every object joint (free, hinge, slide) at the pose ``scene`` builds it in, at rest
        (privileged: the between-trial put-back only).

        ``scene`` must hold the running scene's objects (the same bodies and joints) at other
        poses. The robot's joints, their commands and the clock are untouched; the scene's
        equalities are switched back to how ``scene`` starts them (a thread engaged again).

        Raises:
            SceneLayoutError: ``scene`` has other object joints than the running scene.
        """
        self._require_privilege("place_objects")
        model = mujoco.MjModel.from_xml_string(build_mjcf(self.description, scene))
        running, given = _object_joints(self.model, self.scene), _object_joints(model, scene)
        if [n for n, *_ in running] != [n for n, *_ in given]:
            raise SceneLayoutError([n for n, *_ in running], [n for n, *_ in given])
        for (_, qadr, dadr, nq, nv), (_, qadr0, _, _, _) in zip(running, given, strict=True):
            self.data.qpos[qadr : qadr + nq] = model.qpos0[qadr0 : qadr0 + nq]
            self.data.qvel[dadr : dadr + nv] = 0.0
        if model.neq == self.model.neq:
            self.data.eq_active[:] = model.eq_active0
        self.scene = scene
        mujoco.mj_forward(self.model, self.data)

    def clearance_to_robot_m(self, name: str, limit_m: float) -> float:
        """The least distance (m) from a free body's geoms to the robot's, capped at ``limit_m``
        (privileged); negative when they interpenetrate."""
        self._require_privilege(f"clearance_to_robot_m('{name}')")
        root = self.model.body_rootid[self.model.geom_bodyid]
        target = self.model.body(name).id
        robot_roots = {self.model.body(f"{arm}/base").id for arm in self.description.arms}
        mine = np.nonzero(root == target)[0]
        robot = np.nonzero(np.isin(root, list(robot_roots)))[0]
        best_m = limit_m
        for g1 in mine:
            for g2 in robot:
                best_m = min(best_m, mujoco.mj_geomDistance(self.model, self.data, g1, g2, limit_m, None))
        return float(best_m)

    def body_speed_m_s(self, name: str) -> float:
        """Linear speed of a body's centre of mass (privileged)."""
        self._require_privilege(f"body_speed_m_s('{name}')")
        return float(np.linalg.norm(self.data.body(name).cvel[3:]))

    def footprint_radius_m(self, name: str) -> float:
        """Radius (m) of a vertical cylinder about a body's origin that holds all its geoms (privileged).

        Each geom counts with the corners of its bounding box as it is oriented now.
        """
        self._require_privilege(f"footprint_radius_m('{name}')")
        body = self.model.body(name).id
        radius_m = 0.0
        vertices = self._flex_vertices_of(name)
        if vertices is not None:  # a towel: its vertices about their mean
            radius_m = float(np.max(np.linalg.norm(vertices[:, :2] - vertices[:, :2].mean(axis=0), axis=1)))
        corners = self._geom_corners_m(name)  # (8 n, 3)
        if len(corners):
            radius_m = max(
                radius_m, float(np.max(np.linalg.norm(corners[:, :2] - self.data.xpos[body, :2], axis=1)))
            )
        return radius_m

    def footprint_xy(self, name: str) -> tuple[Array, float]:
        """A body's footprint on the table (privileged): the convex hull (k, 2) in world xy of its
        geoms' oriented bounding boxes (and of a flex's vertices), and the height (m) of its top."""
        self._require_privilege(f"footprint_xy('{name}')")
        points = self._geom_corners_m(name)  # (n, 3)
        vertices = self._flex_vertices_of(name)
        if vertices is not None:
            points = np.concatenate([points, vertices])
        return convex_hull_xy(points[:, :2]), float(points[:, 2].max())

    def _geom_corners_m(self, name: str) -> Array:
        """World corners (8 n, 3) of the oriented bounding boxes of the n geoms under body ``name``."""
        body = self.model.body(name).id
        geoms = np.nonzero(self.model.body_rootid[self.model.geom_bodyid] == body)[0]
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])  # (8, 3)
        corners = [
            (self.model.geom_aabb[g, :3] + signs * self.model.geom_aabb[g, 3:])
            @ self.data.geom_xmat[g].reshape(3, 3).T
            + self.data.geom_xpos[g]
            for g in geoms
        ]
        return np.concatenate(corners) if corners else np.zeros((0, 3))

    def touching(self, name: str, prefix: str) -> bool:
        """Whether a free body touches a body named ``prefix...``, e.g. ``"left/"`` (privileged)."""
        self._require_privilege(f"touching('{name}')")
        target = self.model.body(name).id
        for contact in self.data.contact[: self.data.ncon]:
            b1, b2 = (int(self.model.geom_bodyid[g]) for g in (contact.geom1, contact.geom2))
            roots = self.model.body_rootid[b1], self.model.body_rootid[b2]
            if target in roots:
                other = b2 if roots[0] == target else b1
                if self.model.body(other).name.startswith(prefix):
                    return True
        return False

    def tcp_pose(self, arm: str) -> Array:
        """World pose (4, 4) of an arm's tool centre point as the simulator sees it (for FK cross-checks)."""
        site = self.data.site(f"{arm}/tcp")
        return make_transform(site.xpos.copy(), site.xmat.reshape(3, 3).copy())

    def close(self) -> None:
        """Release the renderers."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()


def _object_joints(model: mujoco.MjModel, scene: SceneSpec) -> list[tuple[str, int, int, int, int]]:
    """The joints of ``scene``'s bodies in ``model``: (name, qpos address, dof address, nq, nv) each."""
    sizes = {
        int(mujoco.mjtJoint.mjJNT_FREE): (7, 6),
        int(mujoco.mjtJoint.mjJNT_BALL): (4, 3),
        int(mujoco.mjtJoint.mjJNT_SLIDE): (1, 1),
        int(mujoco.mjtJoint.mjJNT_HINGE): (1, 1),
    }
    roots = {model.body(element.name).id for element in scene.bodies}
    joints = []
    for j in range(model.njnt):
        if model.body_rootid[model.jnt_bodyid[j]] in roots:
            nq, nv = sizes[int(model.jnt_type[j])]
            joints.append((model.joint(j).name, int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j]), nq, nv))
    return joints
