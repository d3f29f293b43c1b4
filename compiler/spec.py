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
    """

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    prompt: str = Field(min_length=1)
    kind: ObjectKind = ObjectKind.RIGID
    anchor: AnchorType = AnchorType.CENTROID
    orientation: bool = False


class SegmentOverride(_Model):
    """An explicit segment boundary in demo time (the paper's light human refinement)."""

    start_s: float = Field(ge=0.0)
    end_s: float = Field(gt=0.0)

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

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    arm: Arm
    type: SkillType
    object: str
    segment: Literal["auto"] | SegmentOverride = "auto"


class Tolerances(_Model):
    """Re-observation and geometry tolerances.

    Attributes:
        reobserve_m: anchor deviation that triggers a repair (paper Eq. 10: 10 mm).
        geometry_m: size change under which an object counts as the demo's (epsilon_g).
    """

    reobserve_m: float = Field(default=0.010, gt=0.0)
    geometry_m: float = Field(default=0.010, gt=0.0)


class Compensation(_Model):
    """Dynamic collision compensation of pre-grasp targets (paper Eq. 9)."""

    base_m: float = Field(default=0.02, ge=0.0)
    z_m: float = Field(default=0.01, ge=0.0)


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

    version: Literal[1] = SPEC_VERSION
    task: str = Field(pattern=r"^[a-z][a-z0-9_+\-]*$")
    description: str = ""
    robot: str = "p1"
    include: dict[str, str] = Field(default_factory=dict)
    demo: str = Field(min_length=1)
    objects: list[ObjectSpec] = Field(min_length=1)
    skills: list[SkillSpec] = Field(min_length=1)
    tolerances: Tolerances = Tolerances()
    interpolation_n: int = Field(default=6, ge=1, le=50)
    compensation: Compensation = Compensation()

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
