"""Task spec models: what a person writes to teach vlbc a task from one demo.

A spec declares the objects (language prompt, kind, anchor), the demo's skills in
demo order (state-invariant SI or state-conditioned SC, arm, reference object,
segment boundary) and the re-observation tolerances. Files are parsed by
:mod:`vlbc.compiler.spec_loader`, which turns every validation failure into a
located :class:`~vlbc.compiler.errors.SpecError`.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator, Mapping, Sequence
from enum import Enum
from typing import Annotated, Final, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    WithJsonSchema,
    field_validator,
    model_validator,
)
from pydantic_core import InitErrorDetails, PydanticCustomError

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
    CORNER = "corner"
    """A rectangular deformable object's corner (Alg. 2); each skill names its corner."""
    QUANTILE = "quantile"
    """A linear deformable object's point at an arc-length fraction (Alg. 2); each skill names its
    quantile."""


class Corner(str, Enum):
    """A rectangular deformable object's corner, seen from the robot (near: towards it)."""

    NEAR_LEFT = "near_left"
    NEAR_RIGHT = "near_right"
    FAR_LEFT = "far_left"
    FAR_RIGHT = "far_right"


class Arm(str, Enum):
    """Which arm performs a skill.

    ``either``: one arm, picked at run time from where the object lies (the arm on its side,
    or the other one where that arm cannot reach it); the demo's motion, recorded with one
    arm, is mirrored for the other (see :mod:`vlbc.runtime.tree.either`). A spec's skills are
    then all ``either``: one arm does the whole task.
    """

    LEFT = "left"
    RIGHT = "right"
    BOTH = "both"
    EITHER = "either"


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
            carried along with that object's demo motion, as the object's own is. A part with
            ``orientation: true`` takes its yaw from Alg. 1 on that object's mask (a pen bag's
            zipper pull moves along the bag's long side).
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
        description=(
            "the declared object this one is part of: its demo anchor moves along with that one's;"
            " with orientation: true, its yaw is that object's (Alg. 1 on the whole's mask)"
        ),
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


def _one_or_more(value: object) -> object:
    """A single skill name as a list of one (``after: lift_bottle``), anything else unchanged."""
    return [value] if isinstance(value, str) else value


SkillNames = Annotated[
    list[str],
    BeforeValidator(_one_or_more),
    WithJsonSchema(
        {
            "anyOf": [
                {"type": "string"},
                {"type": "array", "items": {"type": "string"}},
            ]
        }
    ),
]
"""One skill name or a list of them (read as a list)."""


class SkillSpec(_Model):
    """One skill of the demo, in demo order.

    Attributes:
        name: identifier, also the subtree's name.
        arm: left, right or both (both: the two arms move together, timed together), or
            either (the runtime picks one arm per episode and mirrors the demo for the other).
        type: state_invariant (replayed) or state_conditioned (adapted to the object).
        object: the reference object whose state conditions the skill.
        segment: ``auto`` (keypose detection) or an explicit ``{start_s, end_s}``.
        after: skills of the other arm, declared before this one, that must have finished
            before this skill starts (see :func:`after_problems`).
        pace: ``optimal`` (the default: TOPP-RA's fastest timing under the joint limits) or
            ``demonstrated`` (no faster than the demo segment: for a motion through contact,
            such as a scoop's lip pushed through a bead bed).
    """

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$", description="identifier, also the subtree's name")
    arm: Arm = Field(
        description="the arm that moves; both: the two arms are planned and timed together; either: the"
        " runtime picks the arm on the object's side and mirrors the demo for it (all skills `either`)"
    )
    type: SkillType = Field(
        description="state_invariant: replayed as demonstrated; state_conditioned: adapted to the object"
    )
    object: str = Field(description="reference object (a declared object) whose state conditions the skill")
    segment: Literal["auto"] | SegmentOverride = Field(
        default="auto",
        description="auto: the next detected motion interval of the arm; or an explicit demo-time span",
    )
    after: SkillNames = Field(
        default_factory=list,
        description="skills of the other arm, declared before this one, that must have finished before "
        "this skill starts: one name or a list",
    )
    pace: Literal["optimal", "demonstrated"] = Field(
        default="optimal",
        description="optimal: the fastest timing under the joint limits; demonstrated: no faster than the"
        " demo segment (a motion through contact)",
    )
    corner: Corner | None = Field(
        default=None,
        description="for an object anchored at `corner` (a towel): the corner whose change adapts the skill"
        " (grasp this corner, put it on that one)",
    )
    quantile: float | None = Field(
        default=None,
        ge=0.0,
        le=1.0,
        description="for an object anchored at `quantile` (a cable): the arc-length fraction, from the"
        " end on the robot's left (0) to the other (1), whose point's change adapts the skill",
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

    @field_validator("skills")
    @classmethod
    def _check_after(cls, skills: list[SkillSpec]) -> list[SkillSpec]:
        # Raised as a ValidationError located at the offending ``arm`` or ``after`` name, so
        # the loader points at it (file:line:col) like any other field error.
        problems = [
            InitErrorDetails(
                type=PydanticCustomError(kind, "{message}", {"message": message}),
                loc=loc,
                input=None,
            )
            for kind, found in (("either", either_problems(skills)), ("after", after_problems(skills)))
            for loc, message in found
        ]
        if problems:
            raise ValidationError.from_exception_data("TaskSpec", problems[:1])
        return skills

    @model_validator(mode="after")
    def _check_corners(self) -> TaskSpec:
        # Located at the skill's ``corner`` (or ``object``), as the loader reports field errors.
        anchors = {o.name: o.anchor for o in self.objects}
        found = (("corner", corner_problems), ("quantile", quantile_problems))
        for kind, loc, message in (
            (k, loc, m) for k, check in found for loc, m in check(self.skills, anchors)
        ):
            error = PydanticCustomError(kind, "{message}", {"message": message})
            raise ValidationError.from_exception_data(
                "TaskSpec", [InitErrorDetails(type=error, loc=("skills", *loc), input=None)]
            )
        return self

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


# --------------------------------------------------------------------------- corners


def corner_problems(
    skills: Sequence[SkillSpec], anchors: Mapping[str, AnchorType]
) -> Iterator[tuple[tuple[str | int, ...], str]]:
    """What is wrong with the skills' ``corner``: (location, message) of the first problem.

    A skill on an object anchored at ``corner`` names its corner; a skill on any other object
    names none (its anchor is one point already).
    """
    choices = ", ".join(c.value for c in Corner)
    for i, skill in enumerate(skills):
        anchor = anchors.get(skill.object)
        if anchor is AnchorType.CORNER and skill.corner is None:
            yield (
                (i, "object"),
                f"'{skill.name}' acts on {skill.object}, which is anchored at its corners, but names"
                f" no corner; expected `corner:` one of: {choices}",
            )
            return
        if anchor is not None and anchor is not AnchorType.CORNER and skill.corner is not None:
            yield (
                (i, "corner"),
                f"'{skill.name}' names corner {skill.corner.value} of {skill.object}, whose anchor is"
                f" {anchor.value}; a corner only applies to an object declared `anchor: corner`",
            )
            return


def quantile_problems(
    skills: Sequence[SkillSpec], anchors: Mapping[str, AnchorType]
) -> Iterator[tuple[tuple[str | int, ...], str]]:
    """What is wrong with the skills' ``quantile``: (location, message) of the first problem.

    A state-conditioned skill on an object anchored at ``quantile`` names its quantile (a
    fraction of the cable's length, 0 to 1; a state-invariant one, replayed, needs none); a
    skill on any other object names none.
    """
    for i, skill in enumerate(skills):
        anchor = anchors.get(skill.object)
        adapted = skill.type is SkillType.STATE_CONDITIONED
        if anchor is AnchorType.QUANTILE and skill.quantile is None and adapted:
            yield (
                (i, "object"),
                f"'{skill.name}' acts on {skill.object}, which is anchored at quantile points along"
                " it, but names no quantile; expected `quantile:` a number from 0.0 (the end on the"
                " robot's left) to 1.0 (the other end)",
            )
            return
        if anchor is not None and anchor is not AnchorType.QUANTILE and skill.quantile is not None:
            yield (
                (i, "quantile"),
                f"'{skill.name}' names quantile {skill.quantile:g} of {skill.object}, whose anchor is"
                f" {anchor.value}; a quantile only applies to an object declared `anchor: quantile`",
            )
            return


# --------------------------------------------------------------------------- arm: either


def either_problems(skills: Sequence[SkillSpec]) -> Iterator[tuple[tuple[str | int, ...], str]]:
    """What is wrong with the skills' ``arm: either``, in file order: (location, message).

    The runtime picks one arm for a task's ``either`` skills and mirrors the demo's motion for
    it; a skill that names an arm beside them could be given the same arm, or wait for a
    mirrored motion its own demo never saw. So once one skill is ``either`` every skill is.

    Args:
        skills: the spec's skills, in demo order.

    Yields:
        The location of the first skill that names an arm (``(2, "arm")``) and the problem,
        ending with what is valid there.
    """
    either = [s for s in skills if s.arm is Arm.EITHER]
    if not either:
        return
    for i, skill in enumerate(skills):
        if skill.arm is Arm.EITHER:
            continue
        same = [s.name for s in either if s.object == skill.object]
        shown = (same or [s.name for s in either])[:3]
        verb = "is" if len(shown) == 1 else "are"
        shared = f" on the same object ({skill.object})" if same else ""
        yield (
            (i, "arm"),
            f"'{skill.name}' names the {skill.arm.value} arm while {', '.join(map(repr, shown))} {verb}"
            f" `either`{shared}: the runtime picks one arm for a task's `either` skills and mirrors the"
            " demo for it, so no skill beside them can keep an arm fixed; expected `arm: either` on"
            " every skill of the spec (or on none); valid choices here: either",
        )
        return


# --------------------------------------------------------------------------- after: synchronisation


def after_problems(skills: Sequence[SkillSpec]) -> Iterator[tuple[tuple[str | int, ...], str]]:
    """What is wrong with the skills' ``after`` lists, in file order: (location, message).

    A skill may wait (``after``) only for single-arm skills of the *other* arm declared
    *before* it: its own arm's earlier skills and every ``both`` skill before it already
    precede it, and a skill that comes later could wait for it in turn (a deadlock).

    Args:
        skills: the spec's skills, in demo order.

    Yields:
        The location below the ``skills`` list (``(3, "after", 0)``) and the problem,
        ending with what is valid there.
    """
    index: dict[str, int] = {}
    for i, skill in enumerate(skills):
        index.setdefault(skill.name, i)
    for i, skill in enumerate(skills):
        if not skill.after:
            continue
        if skill.arm is Arm.BOTH:
            yield (
                (i, "after"),
                f"'{skill.name}' is a `both` skill: it already starts after every skill declared before"
                " it, on both arms; expected no `after` on a `both` skill (`after` is for single-arm"
                " skills)",
            )
            continue
        valid = [s.name for s in skills[:i] if s.arm not in (skill.arm, Arm.BOTH)]
        expected = f"expected a skill of the other arm declared before '{skill.name}'; valid choices: " + (
            ", ".join(valid) if valid else "none (no skill of the other arm comes before it)"
        )
        for j, target in enumerate(skill.after):
            loc: tuple[str | int, ...] = (i, "after", j)
            problem = _after_problem(skills, index, i, target)
            if problem is not None:
                yield loc, f"{problem}; {expected}"
            elif target in skill.after[:j]:
                yield loc, f"'{target}' is named twice; {expected}"


def _after_problem(skills: Sequence[SkillSpec], index: dict[str, int], i: int, target: str) -> str | None:
    """Why skill ``i`` cannot wait for ``target`` (None: it can)."""
    skill = skills[i]
    k = index.get(target)
    if k is None:
        close = difflib.get_close_matches(target, list(index), n=1, cutoff=0.6)
        return f"unknown skill '{target}'" + (f"; did you mean '{close[0]}'?" if close else "")
    other = skills[k]
    if k == i:
        return f"'{target}' is this skill itself: it would wait for itself (a deadlock)"
    if other.arm is Arm.BOTH:
        return (
            f"'{target}' is a `both` skill: every skill declared after it already waits for it,"
            " and none before it can"
        )
    if other.arm is skill.arm:
        return (
            f"'{target}' is a skill of the same arm ({skill.arm.value}): a skill already starts after"
            " its arm's earlier skills"
        )
    if k > i:
        cycle = _wait_chain(skills, index, k, i)
        if cycle is not None:
            chain = " -> ".join(skills[c].name for c in cycle)
            return (
                f"'{target}' comes later (skills[{k}]) and waits for '{skill.name}' in turn, a deadlock:"
                f" {skill.name} -> {chain}"
            )
        return f"'{target}' comes later (skills[{k}]); a skill may wait only for skills declared before it"
    return None


def _waits_for(skills: Sequence[SkillSpec], index: dict[str, int], k: int) -> list[int]:
    """The skills that skill ``k`` directly waits for: its arm's previous skill (or all earlier
    ones, for a ``both`` skill), the ``both`` skills before it, and its ``after`` skills."""
    skill = skills[k]
    out = [j for j in range(k) if skill.arm is Arm.BOTH or skills[j].arm in (skill.arm, Arm.BOTH)]
    out += [index[t] for t in skill.after if t in index and index[t] != k]
    return out


def _wait_chain(
    skills: Sequence[SkillSpec], index: dict[str, int], start: int, goal: int
) -> list[int] | None:
    """A chain of waits from skill ``start`` to skill ``goal`` (both included), or None."""
    parents: dict[int, int | None] = {start: None}
    frontier = [start]
    while frontier:
        current = frontier.pop()
        if current == goal:
            chain = [current]
            while (parent := parents[chain[-1]]) is not None:
                chain.append(parent)
            return chain[::-1]
        for nxt in _waits_for(skills, index, current):
            if nxt not in parents:
                parents[nxt] = current
                frontier.append(nxt)
    return None
