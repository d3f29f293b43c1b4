"""Task spec models: what a person writes to teach vlbc a task from one demo.

A spec declares the objects (language prompt, kind, anchor), the demo's skills in
demo order (state-invariant SI or state-conditioned SC, arm, reference object,
segment boundary) and the re-observation tolerances. Files are parsed by
:mod:`vlbc.compiler.spec_loader`, which turns every validation failure into a
located :class:`~vlbc.compiler.errors.SpecError`.
"""

from __future__ import annotations

from enum import Enum
from typing import Final, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

SPEC_VERSION: Final = 1


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ObjectKind(str, Enum):
    """Physical category of a task object (decides which anchors apply)."""

    RIGID = "rigid"
    ARTICULATED = "articulated"
    DEFORMABLE = "deformable"


class AnchorType(str, Enum):
    """Representative point of an object (paper Sec. III-C)."""

    CENTROID = "centroid"
    CONTACT_POINT = "contact_point"


class Arm(str, Enum):
    """Which arm performs a skill."""

    LEFT = "left"
    RIGHT = "right"
    BOTH = "both"


ARMS: Final[tuple[str, ...]] = (Arm.LEFT.value, Arm.RIGHT.value)
"""The two arms of a bimanual robot, in the order demos, trees and robot descriptions list them."""


class SkillType(str, Enum):
    """State dependence of a skill (paper Eq. 5)."""

    STATE_INVARIANT = "state_invariant"
    STATE_CONDITIONED = "state_conditioned"

    @property
    def short(self) -> str:
        """``SI`` or ``SC``."""
        return "SI" if self is SkillType.STATE_INVARIANT else "SC"


class ObjectSpec(_Model):
    """One task-relevant object.

    Attributes:
        name: identifier used by skills.
        prompt: language prompt given to the grounder.
        kind: rigid, articulated or deformable.
        anchor: representative point used for the position change.
        orientation: estimate the principal-axis orientation (Alg. 1) and adapt yaw.
        part_of: the declared object this one is a part of (a bottle's cap): its demo anchor is
            carried along with that object's demo motion, as the object's own is.
    """

    name: str = Field(
        pattern=r"^[a-z][a-z0-9_]*$",
        description="identifier used by skills; must match an object mask in the demo",
    )
    prompt: str = Field(min_length=1, description="language prompt given to the grounder")
    kind: ObjectKind = Field(
        default=ObjectKind.RIGID, description="physical category (decides which anchors apply)"
    )
    anchor: AnchorType = Field(
        default=AnchorType.CENTROID, description="representative point whose change adapts the skills"
    )
    orientation: bool = Field(
        default=False, description="estimate the principal-axis orientation (Alg. 1) and adapt yaw with it"
    )
    part_of: str | None = Field(
        default=None,
        description="the declared object this one is part of: its demo anchor moves along with that one's",
    )


class SegmentOverride(_Model):
    """An explicit segment boundary in demo time (the paper's light human refinement)."""

    start_s: float = Field(ge=0.0, description="segment start in demo time, seconds")
    end_s: float = Field(gt=0.0, description="segment end in demo time, seconds; after start_s")

    @field_validator("end_s")
    @classmethod
    def _after_start(cls, end_s: float, info: ValidationInfo) -> float:
        # A field validator (not a model validator) so the error is located at ``end_s``.
        start_s = info.data.get("start_s")
        if start_s is not None and end_s <= start_s:
            raise ValueError(f"end_s ({end_s}) must be greater than start_s ({start_s})")
        return end_s


class SkillSpec(_Model):
    """One skill of the demo, in demo order.

    Attributes:
        name: identifier, also the subtree's name.
        arm: left, right or both (both: the two arms move together, timed together).
        type: state_invariant (replayed) or state_conditioned (adapted to the object).
        object: the reference object whose state conditions the skill.
        segment: ``auto`` (keypose detection) or an explicit ``{start_s, end_s}``.
    """

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$", description="identifier, also the subtree's name")
    arm: Arm = Field(description="the arm that moves; both: the two arms are planned and timed together")
    type: SkillType = Field(
        description="state_invariant: replayed as demonstrated; state_conditioned: adapted to the object"
    )
    object: str = Field(description="reference object (a declared object) whose state conditions the skill")
    segment: Literal["auto"] | SegmentOverride = Field(
        default="auto",
        description="auto: the next detected motion interval of the arm; or an explicit demo-time span",
    )


class Tolerances(_Model):
    """Re-observation and geometry tolerances.

    Attributes:
        reobserve_m: anchor deviation that triggers a repair (paper Eq. 10: 10 mm).
        geometry_m: size change under which an object counts as the demo's (epsilon_g).
    """

    reobserve_m: float = Field(
        default=0.010, gt=0.0, description="anchor deviation that triggers a repair (Eq. 10 epsilon), metres"
    )
    geometry_m: float = Field(
        default=0.010,
        gt=0.0,
        description="size change under which an object counts as the demo's (epsilon_g), metres",
    )


class Compensation(_Model):
    """Dynamic collision compensation of pre-grasp targets (paper Eq. 9)."""

    base_m: float = Field(default=0.02, ge=0.0, description="pre-grasp clearance (Eq. 9), metres")
    z_m: float = Field(default=0.01, ge=0.0, description="extra vertical pre-grasp clearance (Eq. 9), metres")


class TaskSpec(_Model):
    """A whole task spec.

    Attributes:
        version: spec format version.
        task: task name; also selects the simulated scene.
        description: the task in words (the paper's task description T).
        robot: robot description name (a file in ``robots/``).
        include: other specs by alias, whose objects and skills entries may reuse with
            ``use: alias.name`` (see :mod:`vlbc.compiler.spec_include`).
        demo: path of the demo file, relative to the spec file.
        objects: the task-relevant objects.
        skills: the demo's skills, in demo order.
        tolerances: re-observation and geometry tolerances.
        interpolation_n: progressive IK interpolation density n (Eq. 8).
        compensation: collision compensation offsets (Eq. 9).
    """

    version: Literal[1] = Field(default=SPEC_VERSION, description="spec format version")
    task: str = Field(
        pattern=r"^[a-z][a-z0-9_+\-]*$", description="task name; also selects the simulated scene"
    )
    description: str = Field(default="", description="the task in words (the paper's task description T)")
    robot: str = Field(default="p1", description="robot description name (a file in robots/)")
    include: dict[str, str] = Field(
        default_factory=dict,
        description="other specs by alias (paths relative to this spec), reused by `use: alias.name` entries",
    )
    demo: str = Field(min_length=1, description="the demo file, relative to the spec file")
    objects: list[ObjectSpec] = Field(min_length=1, description="the task-relevant objects")
    skills: list[SkillSpec] = Field(min_length=1, description="the demo's skills, in demo order")
    tolerances: Tolerances = Field(default=Tolerances(), description="re-observation and geometry tolerances")
    interpolation_n: int = Field(
        default=6, ge=1, le=50, description="progressive IK waypoints per approach, n (Eq. 8)"
    )
    compensation: Compensation = Field(
        default=Compensation(), description="collision compensation of pre-grasp targets (Eq. 9)"
    )

    @property
    def object_names(self) -> tuple[str, ...]:
        """Declared object names, in order."""
        return tuple(o.name for o in self.objects)

    def object(self, name: str) -> ObjectSpec:
        """The declared object called ``name`` (KeyError if none)."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(name)
