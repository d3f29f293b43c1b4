"""Spec + demo -> behaviour-tree IR (the ``vlbc compile`` step).

The tree is a sequence of stages in demo order. Consecutive single-arm skills
form a stage run as a parallel of the two arms' sequences; a both-arm skill is
a stage of its own, so its two arms are planned and timed together. Each skill
expands into leaves: state-conditioned (SC) skills ground, adapt, compensate,
plan the progressive approach, time and follow; state-invariant (SI) skills
replay their demo segment bridged from the actual pose. SC skills whose arm
holds nothing are wrapped in a re-observation decorator (the closed loop).

A skill with ``after:`` (skills of the other arm in the same stage) is preceded in its
arm's sequence by one ``wait`` leaf per such skill, and each awaited skill is followed
in its own arm's sequence by a ``signal`` leaf that marks it done; a skill it names from
an earlier stage is already finished when it starts (a ``both`` skill lies between them),
so it gets no leaf. Without ``after:`` the tree is exactly as before.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence

import numpy as np

from vlbc.compiler.decompose import Decomposition, SkillSegment, decompose
from vlbc.compiler.demo import Demo, load_demo
from vlbc.compiler.errors import SourceLocation, SpecError
from vlbc.compiler.spec import ARMS, SkillType
from vlbc.compiler.spec_document import LoadedSpec
from vlbc.compiler.tree_ir import (
    EitherIR,
    NodeIR,
    ObjectIR,
    PoseSample,
    Settings,
    SkillIR,
    TreeIR,
    quantile_part,
)


def compile_spec(loaded: LoadedSpec) -> TreeIR:
    """Compile a loaded spec and its demo into a tree.

    Raises:
        DemoError: the demo file is missing or malformed.
        DecompositionError: the demo does not split into the declared skills.
        SpecError: the spec and the demo disagree (task or robot).
    """
    demo = load_demo(loaded.demo_path)
    check_demo_matches(loaded, demo)
    decomposition = decompose(loaded.spec, demo)
    skills = _skills(loaded, demo, decomposition)
    spec = loaded.spec
    return TreeIR(
        source_hash=source_hash(loaded),
        task=spec.task,
        description=spec.description,
        robot=spec.robot,
        spec_path=str(loaded.path),
        demo_path=str(loaded.demo_path.resolve()),
        settings=Settings(
            reobserve_m=spec.tolerances.reobserve_m,
            geometry_m=spec.tolerances.geometry_m,
            interpolation_n=spec.interpolation_n,
            compensation_base_m=spec.compensation.base_m,
            compensation_z_m=spec.compensation.z_m,
        ),
        objects=[ObjectIR(**o.model_dump(mode="json")) for o in spec.objects],
        skills=skills,
        root=build_root(
            spec.task,
            skills,
            spec.interpolation_n,
            spec.tolerances.reobserve_m,
            {s.name: tuple(s.after) for s in spec.skills if s.after},
        ),
        warnings=list(decomposition.warnings),
        either=_either(decomposition, skills),
    )


def _either(decomposition: Decomposition, skills: Sequence[SkillIR]) -> EitherIR | None:
    """How an ``arm: either`` task picks its arm: its demo arm and the first skill's object."""
    if decomposition.either_arm is None:
        return None
    return EitherIR(demo_arm=decomposition.either_arm, object=skills[0].object)


def source_hash(loaded: LoadedSpec) -> str:
    """sha256 over the spec file's bytes and the demo file's bytes."""
    digest = hashlib.sha256(loaded.path.read_bytes())
    digest.update(loaded.demo_path.read_bytes())
    return digest.hexdigest()


def check_demo_matches(loaded: LoadedSpec, demo: Demo) -> None:
    """Check that the demo was recorded for this spec's task and robot and shows its objects.

    Raises:
        SpecError: located at the spec field the demo disagrees with.
    """
    spec = loaded.spec
    if demo.robot != spec.robot:
        raise SpecError(
            _at(loaded, ("robot",)),
            f"the demo was recorded on robot '{demo.robot}'",
            f"robot: {demo.robot}",
            [demo.robot],
        )
    for i, obj in enumerate(spec.objects):
        if obj.name not in demo.frame0.masks:
            raise SpecError(
                _at(loaded, ("objects", i, "name")),
                f"the demo has no mask for object '{obj.name}'",
                "an object the demo's first frame shows",
                sorted(demo.frame0.masks),
            )
    if demo.task != spec.task:
        raise SpecError(
            _at(loaded, ("task",)), f"the demo records task '{demo.task}'", f"task: {demo.task}", [demo.task]
        )


def _at(loaded: LoadedSpec, loc: tuple[str | int, ...]) -> SourceLocation:
    return loaded.locate(loc)


def _poses(demo: Demo, arm: str, segment: SkillSegment) -> list[PoseSample]:
    idx = range(segment.start_index, segment.end_index + 1)
    return [
        PoseSample(
            t_s=float(demo.t_s[i]),
            pos_m=tuple(float(v) for v in demo.ee_pos_m[arm][i]),
            quat_wxyz=tuple(float(v) for v in demo.ee_quat_wxyz[arm][i]),
        )
        for i in idx
    ]


GRASP_SETTLE_S = 0.8
"""How long after a demo's close command its fingers count as settled on the object."""


def grasp_openings(demo: Demo, segment: SkillSegment) -> dict[str, float]:
    """Per arm that closes its gripper in ``segment``: the demo's finger opening once settled.

    A close belongs to the segment of its arm that starts at or before it, so the segment's
    close is the first close command at or after its first frame. The opening is read
    ``GRASP_SETTLE_S`` later (or at the last frame before the gripper opens again, if sooner).
    Empty when the demo did not record openings.
    """
    if demo.gripper_opening_m is None:
        return {}
    out = {}
    for arm in (a for a, event in segment.gripper_events.items() if event == "close"):
        closed = demo.gripper_closed[arm]  # (T,)
        closes = np.flatnonzero(closed[1:] & ~closed[:-1]) + 1  # frames where a close is commanded
        close_index = int(closes[closes >= segment.start_index][0])
        later_open = np.flatnonzero(~closed[close_index:])
        last_closed = close_index + int(later_open[0]) - 1 if later_open.size else demo.n_frames - 1
        settled = int(np.searchsorted(demo.t_s, demo.t_s[close_index] + GRASP_SETTLE_S))
        out[arm] = float(demo.gripper_opening_m[arm][min(settled, last_closed)])
    return out


def _skills(loaded: LoadedSpec, demo: Demo, decomposition: Decomposition) -> list[SkillIR]:
    segments = decomposition.segments
    paces = {skill.name: skill.pace for skill in loaded.spec.skills}
    corners = {skill.name: skill.corner.value for skill in loaded.spec.skills if skill.corner is not None}
    quantiles = {skill.name: skill.quantile for skill in loaded.spec.skills if skill.quantile is not None}
    seen: dict[str, set[str]] = {}  # per arm, the corners (or quantile points) measured since its last grasp
    out = []
    for i, seg in enumerate(segments):
        sc = seg.skill_type is SkillType.STATE_CONDITIONED
        holds_nothing = all(seg.bound_objects.get(a) is None for a in seg.arms)
        corner = corners.get(seg.skill)
        quantile = quantiles.get(seg.skill)
        part = corner if quantile is None else quantile_part(quantile)  # as SkillIR.part
        held = seg.object in seg.bound_objects.values()
        holders = [a for a in seg.arms if seg.bound_objects.get(a) == seg.object]
        if held and part is not None:  # a towel held by one corner: another corner is seen anew, once
            held = all(part in seen.get(a, set()) for a in holders)
        out.append(
            SkillIR(
                name=seg.skill,
                type="SC" if sc else "SI",
                arms=seg.arms,
                object=seg.object,
                start_s=seg.start_s,
                end_s=seg.end_s,
                poses={a: _poses(demo, a, seg) for a in seg.arms},
                gripper_events=dict(seg.gripper_events),
                grasp_opening_m=grasp_openings(demo, seg),
                bound_objects={a: seg.bound_objects.get(a) for a in seg.arms},
                pregrasp=sc and not seg.gripper_events and _next_grasps(segments, i),
                monitored=sc and holds_nothing,
                holds_object=held,
                min_duration_s=seg.end_s - seg.start_s if paces.get(seg.skill) == "demonstrated" else 0.0,
                corner=corner,
                quantile=quantile,
            )
        )
        for a in holders:
            seen.setdefault(a, set()).update({part} if part is not None else set())
        for a, event in seg.gripper_events.items():
            if event == "close":
                seen[a] = {part} if part is not None else set()
    return out


def _next_grasps(segments: Sequence[SkillSegment], index: int) -> bool:
    """Whether the next skill of the same single arm ends by closing its gripper."""
    seg = segments[index]
    if len(seg.arms) != 1:
        return False
    for later in segments[index + 1 :]:
        if seg.arms[0] in later.arms:
            return later.gripper_events.get(seg.arms[0]) == "close"
    return False


def build_root(
    task: str,
    skills: Sequence[SkillIR],
    n: int,
    epsilon_m: float,
    after: Mapping[str, Sequence[str]] | None = None,
) -> NodeIR:
    """The tree: a sequence of stages, each a skill or a parallel of the two arms.

    Args:
        task: the task name (names the root).
        skills: the skills in demo order.
        n: progressive-IK density (Eq. 8), for the leaf names.
        epsilon_m: re-observation tolerance (Eq. 10), for the decorator names.
        after: per skill, the skills of the other arm it starts after (the spec's
            ``after:``, validated by :func:`~vlbc.compiler.spec.after_problems`).
    """
    waits = after or {}
    stages: list[NodeIR] = []
    pending: list[SkillIR] = []
    for skill in skills:
        if len(skill.arms) == 1:
            pending.append(skill)
            continue
        stages.extend(_single_arm_stage(pending, n, epsilon_m, waits))
        pending = []
        stages.append(skill_node(skill, n, epsilon_m))
    stages.extend(_single_arm_stage(pending, n, epsilon_m, waits))
    return NodeIR(kind="sequence", name=f"perform {task}", children=stages)


def _single_arm_stage(
    skills: Sequence[SkillIR], n: int, epsilon_m: float, after: Mapping[str, Sequence[str]]
) -> list[NodeIR]:
    if not skills:
        return []
    in_stage = {s.name: s for s in skills}
    waits = {s.name: [in_stage[t] for t in after.get(s.name, ()) if t in in_stage] for s in skills}
    awaited = {t.name for targets in waits.values() for t in targets}
    lanes = [
        NodeIR(
            kind="sequence",
            name=f"{arm} arm",
            arms=(arm,),
            children=[
                node
                for s in mine
                for node in (
                    *(wait_node(target, arm) for target in waits[s.name]),
                    skill_node(s, n, epsilon_m),
                    *([signal_node(s)] if s.name in awaited else []),
                )
            ],
        )
        for arm in ARMS
        if (mine := [s for s in skills if s.arms == (arm,)])
    ]
    if len(lanes) == 1:
        return lanes
    names = " & ".join(s.name for s in skills[:2]) + (" ..." if len(skills) > 2 else "")
    return [NodeIR(kind="parallel", name=f"both arms: {names}", children=lanes)]


def wait_node(skill: SkillIR, arm: str) -> NodeIR:
    """The leaf that holds ``arm``'s sequence until ``skill`` (of the other arm) has signalled done."""
    return NodeIR(kind="wait", name=f"wait for {skill.name}", skill=skill.name, arms=(arm,))


def signal_node(skill: SkillIR) -> NodeIR:
    """The leaf after ``skill`` that marks it done for the other arm's ``wait`` leaves."""
    return NodeIR(kind="signal", name=f"signal {skill.name} done", skill=skill.name, arms=skill.arms)


def skill_node(skill: SkillIR, n: int, epsilon_m: float) -> NodeIR:
    """The subtree of one skill (wrapped in re-observation when monitored)."""
    leaves = _sc_leaves(skill, n) if skill.type == "SC" else _si_leaves(skill, n)
    leaves += [
        NodeIR(kind="gripper", name=f"{event} {arm} gripper", skill=skill.name, arms=(arm,))
        # receivers close before givers open (a handover never drops the object)
        for arm, event in sorted(skill.gripper_events.items(), key=lambda item: (item[1] != "close", item[0]))
    ]
    body = NodeIR(
        kind="sequence",
        name=f"{skill.name} ({skill.type})",
        skill=skill.name,
        arms=skill.arms,
        children=leaves,
    )
    if not skill.monitored:
        return body
    name = f"re-observe {skill.object} (eps {epsilon_m * 1000:.0f} mm)"
    return NodeIR(kind="reobserve", name=name, skill=skill.name, arms=skill.arms, children=[body])


def _sc_leaves(skill: SkillIR, n: int) -> list[NodeIR]:
    s, a = skill.name, skill.arms
    if skill.holds_object:
        leaves = [NodeIR(kind="adapt", name=f"adapt to {skill.object} as grasped", skill=s, arms=a)]
    else:
        leaves = [
            NodeIR(kind="ground", name=f"ground {skill.object}", skill=s, arms=a),
            NodeIR(kind="adapt", name=f"adapt to {skill.object}", skill=s, arms=a),
        ]
    if skill.pregrasp:
        leaves.append(NodeIR(kind="compensate", name="compensate pre-grasp clearance", skill=s, arms=a))
    return [
        *leaves,
        NodeIR(kind="plan_approach", name=f"plan approach (n={n})", skill=s, arms=a),
        NodeIR(kind="time", name="time with TOPP-RA", skill=s, arms=a),
        NodeIR(kind="follow", name="follow trajectory", skill=s, arms=a),
    ]


def _si_leaves(skill: SkillIR, n: int) -> list[NodeIR]:
    s, a = skill.name, skill.arms
    return [
        NodeIR(kind="plan_replay", name=f"plan demo replay (bridge n={n})", skill=s, arms=a),
        NodeIR(
            kind="time",
            name="time with TOPP-RA" + (" (arms together)" if len(a) > 1 else ""),
            skill=s,
            arms=a,
        ),
        NodeIR(kind="follow", name="follow trajectory", skill=s, arms=a),
    ]
