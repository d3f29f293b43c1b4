"""What every leaf of a running tree shares: robot I/O, models, demo anchors, options, logs."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from vlbc.compiler.demo import Demo
from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array, invert_transform, pose_to_transform, wrap_angle_rad
from vlbc.compiler.tree_ir import ObjectIR, SkillIR, TreeIR
from vlbc.robots.description import RobotDescription
from vlbc.runtime.motion.clearance import Obstacle, obstacle_from_anchor
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.perception.anchors import (
    ObjectAnchor,
    ObjectPoints,
    compute_anchor,
    footprint_mode,
    implausible_height_m,
    object_point_sets,
    resting_anchor,
    resting_plane_anchor,
    rests_on_table,
)
from vlbc.runtime.perception.demo_view import demo_observation
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.robot.io import RobotIO


@dataclass(frozen=True)
class RunOptions:
    """Method switches (the full method by default; ablations turn parts off).

    Attributes:
        closed_loop: ground each SC skill's object when the skill starts, re-observe it during the
            approach and repair on deviation (Eq. 10); False: perceive each object once (ablation).
        repair: with the closed loop, rebuild a running SC subtree when its object moved past the
            tolerance; False: ground at each skill but never rebuild (ablation ``--no-repair``).
        interpolation_n: override of the spec's n (Eq. 8); None keeps the spec's.
        collision_compensation: apply Eq. 9 to pre-grasp goals.
        state_aware: adapt with orientation and size (Eq. 7); False: position-only rigid transform.
        speed_scale: fraction of the robot's joint velocity/acceleration limits used for timing.
        camera_period_s: re-observation period (camera rate).
        monitor_min_distance_m: re-observation pauses once the TCP is this close to the anchor
            (the gripper then occludes the object).
        mask_noise_px: simulated segmentation noise of the grounder.
        grasp_retries: with the repair, how many times a grasp skill is tried again (open, retreat,
            re-approach, grasp) after its gripper closed on nothing or its object moved past the
            pre-grasp clearance before the grasp.
        retreat_m: how far the TCP lifts straight up before a grasp is tried again.
    """

    closed_loop: bool = True
    repair: bool = True
    interpolation_n: int | None = None
    collision_compensation: bool = True
    state_aware: bool = True
    speed_scale: float = 0.5
    camera_period_s: float = 0.2
    monitor_min_distance_m: float = 0.09
    mask_noise_px: int = 0
    grasp_retries: int = 4
    retreat_m: float = 0.06

    def retries_left(self, attempts: int) -> bool:
        """Whether a recovery that has tried ``attempts`` times may try again: the closed loop
        with its repair on, and fewer than ``grasp_retries`` attempts (``--no-recovery``: none)."""
        return self.closed_loop and self.repair and attempts < self.grasp_retries


REPAIR_CAUSES = (
    "moved",
    "empty grasp",
    "edge grasp",
    "no grasp path",
    "moved before the grasp",
    "slipped",
    "dropped",
    "other arm",
    "misplaced",
)
"""Why a subtree was rebuilt: the object moved past ε during the approach (Eq. 10); the gripper
closed on nothing; it closed on the object's edge (far narrower than the demo's grasp); no grasp
path from where the approach left the gripper; the object moved past the pre-grasp clearance
before the grasp; the lift left the object behind (the grasp is taken again); a carrying
gripper's fingers closed on nothing (the object is taken again and the skill run anew); an
``arm: either`` task's arm failed to take its object (retries spent, or no path) and the other
arm takes over (:mod:`vlbc.runtime.tree.armswitch`); a placed object does not rest where the
place put it, seen once the tree succeeded (it is taken again, carried and placed again:
:mod:`~vlbc.runtime.tree.placecheck`)."""


def xyz(v: Array) -> tuple[float, float, float]:
    """A point (3,) as a tuple of floats (as :class:`Repair` stores it)."""
    return (float(v[0]), float(v[1]), float(v[2]))


@dataclass(frozen=True)
class Repair:
    """One re-composition: which SC subtree was rebuilt, when, and why (one of :data:`REPAIR_CAUSES`)."""

    skill: str
    time_s: float
    deviation_m: float
    planned_m: tuple[float, float, float]
    observed_m: tuple[float, float, float]
    cause: str = "moved"


@dataclass(frozen=True)
class ClearanceTurn:
    """A round object's grasp turned about its axis so that the arm's links clear the other
    objects (:func:`~vlbc.runtime.motion.clearance.clear_approach`), or the approach planned
    without a turn that clears them (``turn_deg`` 0, ``clear`` false), or a grasp with the hand
    turned half a turn (``half_turn``) so that the demo's held motion keeps within the joint
    limits (``closest`` None: no other object was checked)."""

    skill: str
    time_s: float
    turn_deg: float
    clear: bool
    closest: str | None
    distance_mm: float | None
    half_turn: bool = False


@dataclass(frozen=True)
class ArmChoice:
    """The arm an ``arm: either`` tree runs on this episode, and why (:mod:`vlbc.runtime.tree.either`).

    Attributes:
        arm: the arm picked.
        half_turn: None when it is the demo's arm (the demo as recorded); else how the demo was
            mirrored for it: with the fingers' half turn (True) or without (False).
        side: the arm on whose side of the arms' mirror plane the object was seen.
        distance_m: how far from the plane it was seen (positive: the left arm's side).
        reason: why this arm, in words (the side's arm reaches it, or why it was passed over).
    """

    arm: str
    half_turn: bool | None
    side: str
    distance_m: float
    reason: str

    @property
    def mirrored(self) -> bool:
        """Whether the arm is the other one than the demo's (it performs the demo mirrored)."""
        return self.half_turn is not None

    def describe(self) -> str:
        """The choice in words, as the trace and the log give it."""
        how = "the demo as recorded"
        if self.half_turn is not None:
            how = "the demo mirrored" + (", fingers turned half a turn" if self.half_turn else "")
        where = f"{abs(self.distance_m) * 100:.1f} cm on the {self.side} arm's side of the mirror plane"
        return f"{self.arm} arm ({how}): the object lies {where}; {self.reason}"


FAILURE_CLASSES = (
    "perception",
    "planning/IK",
    "execution/grasp",
    "dual-arm coordination",
    "recovery",
    "simulation/instability",
)
"""Why an episode failed (the rows of the failure table of ``vlbc eval``); ``simulation/instability``:
MuJoCo reset a NaN or huge state (``data.warning``), so the episode ends without a verdict on the
task."""


@dataclass(frozen=True)
class LeafFailure:
    """A leaf that returned FAILURE: where, which class of failure, and what happened."""

    skill: str
    node: str
    failure_class: str
    message: str
    arms: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.skill} / {self.node}: {self.failure_class}: {self.message}"


@dataclass
class RuntimeContext:
    """Shared state of one episode's tree."""

    io: RobotIO
    tree: TreeIR
    description: RobotDescription
    kinematics: Mapping[str, ArmKinematics]
    demo_anchors: Mapping[str, ObjectAnchor]  # per skill: its object's anchor at the skill's demo start
    options: RunOptions
    footprint_from: Mapping[str, str] = field(default_factory=dict)  # per object, see demo_footprint_modes
    view_independent: bool = False
    """Round objects' centroids independent of the view (see :func:`views_differ`): the demo was
    seen by another camera than the one this run observes with (``--robot``)."""
    repairs: list[Repair] = field(default_factory=list)
    clearance_turns: list[ClearanceTurn] = field(default_factory=list)
    failures: list[LeafFailure] = field(default_factory=list)
    arm_choice: ArmChoice | None = None  # an `either` tree's arm, once picked (runtime.tree.either)

    def perceive(
        self, object_name: str, corner: str | None = None, quantile: float | None = None
    ) -> ObjectAnchor:
        """Observe, ground the object by its prompt and extract its anchor (its footprint made as
        :attr:`footprint_from` says; for an object anchored at its corners, ``corner``'s; for one
        anchored at quantile points, the point at ``quantile``).

        Raises:
            ObjectLostError: when the object is not seen.
        """
        mask, obs, obj = self._ground(object_name)
        return self._anchor(mask, obs, obj, corner, quantile)

    def perceive_for(self, skill: SkillIR) -> ObjectAnchor:
        """:meth:`perceive` a skill's object (its corner or quantile point, where it names one);
        where the object should rest on the table (:func:`resting_height_m`), its stereo anchor is
        checked against its mask on a plane (:func:`~vlbc.runtime.perception.anchors.resting_anchor`).

        Raises:
            ObjectLostError: when the object is not seen.
        """
        mask, obs, obj = self._ground(skill.object)
        seen = self._anchor(mask, obs, obj, skill.corner, skill.quantile)
        expected = expected_heights_m(self.tree, self.demo_anchors, skill)
        if expected is None or obs.stereo_errors is None or obj.anchor != "centroid":
            return seen
        bottom_m, height_m = expected
        # where the demo was seen by another camera (not measured yet on one camera's runs)
        max_top_m = (
            implausible_height_m(self.demo_anchors.get(skill.name)) if self.view_independent else np.inf
        )
        return resting_anchor(seen, mask, obs, height_m, obj.orientation, bottom_m, obj.prompt, max_top_m)

    def obstacles_for(self, skill: SkillIR) -> list[Obstacle]:
        """The objects besides a skill's own (and its parts and whole) as boxes seen in the
        current frame (:mod:`~vlbc.runtime.motion.clearance`); one that is not seen, or whose
        anchor cannot be made, is left out. Parts are covered by their wholes' boxes."""
        own = {skill.object, self.tree.object(skill.object).part_of} - {None}
        obs = self.io.observe()
        obstacles = []
        for obj in self.tree.objects:
            if obj.name in own or obj.part_of is not None:
                continue
            try:
                mask = self.io.ground_aside(obj.prompt, obs)
                anchor = compute_anchor(mask, obs, "centroid", False, prompt=obj.prompt)
            except VlbcError:
                continue
            obstacles.append(obstacle_from_anchor(obj.name, anchor))
        return obstacles

    def _anchor(
        self, mask: Array, obs: CameraObservation, obj: ObjectIR, corner: str | None, quantile: float | None
    ) -> ObjectAnchor:
        whole = part_whole(self.tree, obj)
        if whole is not None:
            return self._part_anchor(mask, obs, obj, whole)
        return compute_anchor(
            mask,
            obs,
            obj.anchor,
            obj.orientation,
            prompt=obj.prompt,
            footprint_from=self.footprint_from.get(obj.name),
            corner=corner,
            quantile=quantile,
            view_independent=self.view_independent and is_round(obj),
        )

    def _part_anchor(
        self, mask: Array, obs: CameraObservation, obj: ObjectIR, whole: ObjectIR
    ) -> ObjectAnchor:
        """A part's anchor (its own mask's point, its whole's yaw: :func:`part_whole`), the whole
        grounded in the same frame.

        Raises:
            ObjectLostError: the part's segment is its whole's (:data:`PART_MAX_AREA_FRACTION`).
        """
        whole_mask = self.io.ground(whole.prompt, obs)
        if mask.sum() > PART_MAX_AREA_FRACTION * whole_mask.sum():
            raise ObjectLostError(obj.prompt, f"its segment is as large as {whole.prompt!r}'s: merged")
        anchor = compute_anchor(
            mask,
            obs,
            obj.anchor,
            False,
            prompt=obj.prompt,
            footprint_from=self.footprint_from.get(obj.name),
            view_independent=self.view_independent and is_round(obj),
        )
        seen = compute_anchor(
            whole_mask,
            obs,
            whole.anchor,
            True,
            prompt=whole.prompt,
            footprint_from=self.footprint_from.get(whole.name),
        )
        return with_yaw_of(anchor, seen)

    def perceive_points(self, object_name: str) -> ObjectPoints:
        """Observe and ground the object by its prompt; its world points (no anchor made).

        Raises:
            ObjectLostError: when the object is not seen.
        """
        mask, obs, obj = self._ground(object_name)
        footprint_from = self.footprint_from.get(obj.name)
        return object_point_sets(mask, obs, prompt=obj.prompt, footprint_from=footprint_from)

    def _ground(self, object_name: str) -> tuple[Array, CameraObservation, ObjectIR]:
        """The current frame, the object's mask in it, and the object."""
        obj = self.tree.object(object_name)
        obs = self.io.observe()
        return self.io.ground(obj.prompt, obs), obs, obj

    @property
    def interpolation_n(self) -> int:
        """Progressive-IK density n in force."""
        return self.options.interpolation_n or self.tree.settings.interpolation_n

    def velocity_limits(self, arms: tuple[str, ...]) -> Array:
        """Scaled joint velocity limits over the given arms' joints."""
        return np.tile(self.description.velocity_limits_rad_s, len(arms)) * self.options.speed_scale

    def accel_limits(self, arms: tuple[str, ...]) -> Array:
        """Scaled joint acceleration limits over the given arms' joints."""
        return np.tile(self.description.accel_limits_rad_s2, len(arms)) * self.options.speed_scale


def times_held_before(tree: TreeIR, skill: SkillIR) -> int:
    """How many skills before ``skill`` held its object (or the object it is part of) in a gripper.

    A gripper may turn what it holds (a lying bottle set upright), so the object's size along
    the world axes is measured anew once it was held.
    """
    obj = tree.object(skill.object)
    holders = {obj.name, obj.part_of} - {None}
    index = [s.name for s in tree.skills].index(skill.name)
    return sum(1 for s in tree.skills[:index] if holders & set(s.bound_objects.values()))


def resting_height_m(tree: TreeIR, demo_anchors: Mapping[str, ObjectAnchor], skill: SkillIR) -> float | None:
    """The height of a skill's object where it should rest on the table: its demo anchor's, for
    an object no gripper has held yet in the episode, not a part of another, whose demo anchor at
    the skill's start rests on the table; None for any other."""
    obj = tree.object(skill.object)
    demo = demo_anchors.get(skill.name)
    if demo is None or obj.part_of is not None or skill.part is not None:
        return None
    if times_held_before(tree, skill) or not rests_on_table(demo):
        return None
    return float(demo.extent_m[2])


def expected_heights_m(
    tree: TreeIR, demo_anchors: Mapping[str, ObjectAnchor], skill: SkillIR
) -> tuple[float, float] | None:
    """Where a skill's object should stand in height, as (bottom, height) in m: on the table where
    it rests (:func:`resting_height_m`); for a part of another (a bottle's cap), where its demo
    anchor at the skill's start stands, its whole brought to the demo's pose by the skills
    before; None for any other.

    A part on a held whole can be half hidden from the right lens of P2's head camera by the
    arm that comes for it: stereo gave unscrew's cap the arm's depth, 5 cm towards the camera
    and 2.5 cm high (cross-embodiment seed 0), while its mask carried onto the plane of its
    demo height put it within millimetres (:func:`~vlbc.runtime.perception.anchors.resting_anchor`).
    """
    height_m = resting_height_m(tree, demo_anchors, skill)
    if height_m is not None:
        return 0.0, height_m
    demo = demo_anchors.get(skill.name)
    if demo is None or tree.object(skill.object).part_of is None or skill.part is not None:
        return None
    size_m = float(demo.extent_m[2])
    return float(demo.position_m[2]) - 0.5 * size_m, size_m


def skill_pose(skill: SkillIR, arm: str, index: int) -> Array:
    """Demo TCP pose (4, 4) of a skill's segment frame (negative index from the end)."""
    sample = skill.poses[arm][index]
    return pose_to_transform(np.array(sample.pos_m), np.array(sample.quat_wxyz))


def demo_footprint_modes(tree: TreeIR, demo: Demo, observation: CameraObservation) -> dict[str, str]:
    """Per object, how its stereo footprint is made, decided on the demo's first frame.

    :func:`~vlbc.runtime.perception.anchors.footprint_mode` of each object's mask in
    ``observation`` (the demo's first frame as the run perceives it); empty for exact depth,
    whose footprints are always their points.
    """
    if observation.stereo_errors is None:
        return {}
    masks = demo.frame0.masks
    return {
        o.name: footprint_mode(object_point_sets(masks[o.name], observation, prompt=o.prompt), masks[o.name])
        for o in tree.objects
    }


VIEW_SAME_M = 0.05
"""Two camera positions closer than this (m) are one view point (:func:`views_differ`)."""


def views_differ(T_world_cam_a: Array, T_world_cam_b: Array) -> bool:
    """Whether two cameras (poses (4, 4)) see the table from different places.

    A centroid lies towards the camera that sees it (:func:`~vlbc.runtime.perception.anchors.
    round_centre_xy`); where the demo and the run share a camera the pull cancels in the change
    (Eq. 7), where they do not (a P1 demo run on P2) it does not: 3 cm on unscrew's bottle.
    """
    return float(np.linalg.norm(T_world_cam_a[:3, 3] - T_world_cam_b[:3, 3])) > VIEW_SAME_M


def is_round(obj: ObjectIR) -> bool:
    """Whether an object is taken to be round: a centroid anchor without a direction (the spec
    declares it ``orientation: false``, position only)."""
    return obj.anchor == "centroid" and not obj.orientation


def demo_anchors(
    tree: TreeIR,
    demo: Demo,
    observation: CameraObservation | None = None,
    footprint_from: Mapping[str, str] | None = None,
    view_independent: bool = False,
) -> dict[str, ObjectAnchor]:
    """Per skill, the demo anchor of its reference object at the skill's start.

    ``observation`` is the demo's first frame as the run perceives it
    (:func:`~vlbc.runtime.perception.demo_view.demo_observation`); by default its recorded
    depth image. ``footprint_from`` gives, per object, how a stereo footprint is made (see
    :func:`demo_footprint_modes`); by default each frame decides. ``view_independent``: round
    objects' centroids independent of the view (:attr:`RuntimeContext.view_independent`).

    The demo's first frame shows every object once. An object that a gripper carried
    in an earlier skill (bind = 1 throughout it) has moved rigidly with that gripper
    since, so its first-frame anchor is carried along the gripper's demo motion; so are
    the anchors of its parts (objects declared ``part_of`` it, a bottle's cap).
    """
    f0 = demo.frame0
    obs = observation if observation is not None else demo_observation(f0, None)
    modes = footprint_from or {}
    anchors: dict[str, ObjectAnchor] = {}

    def first_anchor(o: ObjectIR, orientation: bool) -> ObjectAnchor:
        return compute_anchor(
            f0.masks[o.name],
            obs,
            o.anchor,
            orientation,
            prompt=o.prompt,
            footprint_from=modes.get(o.name),
            view_independent=view_independent and is_round(o),
        )

    first = {}
    for o in tree.objects:
        if o.anchor in ("corner", "quantile"):
            continue
        whole = part_whole(tree, o)
        first[o.name] = first_anchor(o, o.orientation and whole is None)
        if whole is not None:
            first[o.name] = with_yaw_of(first[o.name], first_anchor(whole, True))
    moved = {o.name: np.eye(4) for o in tree.objects}  # (4, 4) demo motion of each object so far
    for skill in tree.skills:
        if skill.part is not None:  # a deformable object's corner (or quantile point): as first seen
            obj = tree.object(skill.object)
            anchors[skill.name] = compute_anchor(
                f0.masks[obj.name],
                obs,
                obj.anchor,
                obj.orientation,
                prompt=obj.prompt,
                corner=skill.corner,
                quantile=skill.quantile,
            )
            continue
        if skill.object not in first:  # on a towel or a cable, naming no part of it: replayed
            continue
        anchors[skill.name] = carry_anchor(first[skill.object], moved[skill.object])
        for arm in skill.arms:
            held = skill.bound_objects.get(arm)
            if held is not None:
                T_delta = skill_pose(skill, arm, -1) @ invert_transform(skill_pose(skill, arm, 0))
                for name in (held, *(o.name for o in tree.objects if o.part_of == held and o.name != held)):
                    moved[name] = T_delta @ moved[name]
    return {name: with_mask_view(tree, anchors, tree.skill(name), demo, obs) for name in anchors}


def with_mask_view(
    tree: TreeIR, anchors: Mapping[str, ObjectAnchor], skill: SkillIR, demo: Demo, obs: CameraObservation
) -> ObjectAnchor:
    """A skill's demo anchor, with its view from the mask alone where the run may make one (see
    :meth:`RuntimeContext.perceive_for`): an object resting on the table, seen by stereo."""
    anchor = anchors[skill.name]
    obj = tree.object(skill.object)
    height_m = resting_height_m(tree, anchors, skill)
    if height_m is None or obs.stereo_errors is None or obj.anchor != "centroid":
        return anchor
    mask = demo.frame0.masks[obj.name]
    view = resting_plane_anchor(mask, obs, height_m, obj.orientation, prompt=obj.prompt)
    return replace(anchor, mask_view=view)


PART_MAX_AREA_FRACTION = 0.5
"""A part's segment (of a part that takes its whole's yaw, :func:`part_whole`) larger than this share
of its whole's is the whole's, merged with it (a segmenter asked for a zipper pull returned the
whole bag: in zip_penbag, seed 100, 13 merged frames moved the pull's anchor 3 cm onto the bag's
centre); it is not the part, and the part counts as not seen in that frame."""


def part_whole(tree: TreeIR, obj: ObjectIR) -> ObjectIR | None:
    """The object whose yaw a part's anchor takes: for an object declared ``part_of`` another and
    ``orientation: true``, that other (a zipper pull's direction is its track's, the long side of
    the bag's mask, not the small pull's own outline); None for any other object."""
    if not obj.orientation or obj.part_of is None:
        return None
    return tree.object(obj.part_of)


def with_yaw_of(anchor: ObjectAnchor, whole: ObjectAnchor) -> ObjectAnchor:
    """A part's anchor with its whole's yaw (Alg. 1 on the whole's mask) and front decision."""
    return replace(anchor, yaw_rad=whole.yaw_rad, front_decided=whole.front_decided)


def carry_anchor(anchor: ObjectAnchor, T_motion: Array) -> ObjectAnchor:
    """An anchor moved rigidly by ``T_motion`` (4, 4): position, yaw (if the motion keeps z up), extent."""
    R = T_motion[:3, :3]
    position = R @ anchor.position_m + T_motion[:3, 3]
    keeps_up = R[2, 2] > 0.999
    yaw = None
    if anchor.yaw_rad is not None and keeps_up:
        yaw = wrap_angle_rad(anchor.yaw_rad + float(np.arctan2(R[1, 0], R[0, 0])))
    extent = np.abs(R) @ anchor.extent_m  # (3,) the box around the turned extents
    view = None if anchor.mask_view is None else carry_anchor(anchor.mask_view, T_motion)
    return ObjectAnchor(position, yaw, extent, anchor.n_points, anchor.front_decided, anchor.from_mask, view)
