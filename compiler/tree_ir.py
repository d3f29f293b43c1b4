"""The compiled tree: a versioned, self-contained JSON intermediate representation.

``vlbc compile`` writes it; ``vlbc run`` instantiates it as a py_trees tree and
``vlbc show`` draws it. The IR names every node (composites, decorators, leaves)
with its kind and parameters; the runtime maps each kind to a behaviour class.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Literal, get_args

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from vlbc.compiler.errors import TreeFileError
from vlbc.compiler.outputs import write_atomic
from vlbc.compiler.spec import ARMS

TREE_FORMAT = "vlbc-tree"
TREE_VERSION = 1

NodeKind = Literal[
    "sequence",
    "parallel",
    "reobserve",
    "ground",
    "adapt",
    "compensate",
    "plan_approach",
    "plan_replay",
    "time",
    "follow",
    "gripper",
    "wait",
    "signal",
]
COMPOSITE_KINDS = ("sequence", "parallel")
DECORATOR_KINDS = ("reobserve",)
LEAF_KINDS = tuple(k for k in get_args(NodeKind) if k not in COMPOSITE_KINDS + DECORATOR_KINDS)
SYNC_KINDS = ("wait", "signal")
"""Leaves of the spec's ``after:``: a ``signal`` after a skill marks it done, a ``wait`` in the
other arm's sequence holds that arm until then (its ``arms`` name the arm that waits)."""

LEAF_WRITES: dict[str, tuple[str, ...]] = {
    "ground": ("anchor",),
    "adapt": ("goal", "change"),
    "compensate": ("goal",),
    "plan_approach": ("waypoints",),
    "plan_replay": ("waypoints",),
    "time": ("trajectory",),
    "signal": ("done",),
}
"""The skill's blackboard entries each leaf kind writes (anchor -> goal -> plan -> trajectory; ``change``
is the object's state change of Eq. 7, for traces). The runtime's leaf classes declare the same
(``reads``/``writes`` of :mod:`vlbc.runtime.tree.leaves`)."""

LEAF_READS: dict[str, tuple[str, ...]] = {
    "adapt": ("anchor",),
    "compensate": ("goal",),
    "plan_approach": ("goal", "change"),
    "time": ("waypoints",),
    "follow": ("trajectory",),
    "wait": ("done",),
}
"""The skill's blackboard entries each leaf kind reads; an ``adapt`` of a skill that holds its object
reuses the change measured before the grasp instead of an anchor (see :func:`leaf_reads`); a
``plan_approach`` reads the change to place the skills ahead of a pre-grasp (its IK branch)."""

_CONSUMED_BY = {"goal": "plan_approach", "waypoints": "time", "trajectory": "follow"}
_CROSS_LANE = ("done",)
"""Entries written in one arm's sequence and read in the other's (not checked per sequence)."""
QUAT_NORM_TOL = 1e-3


def leaf_reads(kind: str, holds_object: bool) -> tuple[str, ...]:
    """The blackboard entries of its skill that a leaf of ``kind`` reads.

    Args:
        kind: the leaf's node kind.
        holds_object: whether the leaf's skill holds its object (:attr:`SkillIR.holds_object`).

    Returns:
        :data:`LEAF_READS` of the kind, less the ``anchor`` of an ``adapt`` whose skill holds its
        object: that one reuses the change measured before the grasp.
    """
    reads = LEAF_READS.get(kind, ())
    if kind == "adapt" and holds_object:
        return tuple(key for key in reads if key != "anchor")
    return reads


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PoseSample(_Model):
    """One demo frame of one arm: time, TCP position (m) and quaternion (w, x, y, z)."""

    t_s: float
    pos_m: tuple[float, float, float]
    quat_wxyz: tuple[float, float, float, float]


class ObjectIR(_Model):
    """A task object as the runtime needs it."""

    name: str
    prompt: str
    kind: str
    anchor: str
    orientation: bool
    part_of: str | None = None


class SkillIR(_Model):
    """One skill: its demo segment and how it is to be executed.

    Attributes:
        name: skill name.
        type: ``SI`` or ``SC``.
        arms: the arms that move.
        object: reference object.
        start_s: segment start in demo time.
        end_s: segment end in demo time.
        poses: per arm, the demo TCP poses of the segment (10 FPS).
        gripper_events: per arm, ``close``/``open`` at the end of the skill.
        grasp_opening_m: per arm that closes, how far apart the demo's fingers stood once they
            settled on the object (empty when the demo did not record it).
        bound_objects: per arm, the object held throughout the skill (bind = 1).
        pregrasp: whether collision compensation (Eq. 9) applies to its goal.
        monitored: whether the closed loop re-observes its object (Eq. 10).
        holds_object: whether its arm already holds the reference object; its
            state change is then the one measured before the grasp.
        min_duration_s: the shortest its timed motion may last (the demo segment's duration for
            a skill declared ``pace: demonstrated``; 0: as fast as the limits allow).
        corner: the corner of its object (anchored at ``corner``) whose change adapts it.
        quantile: the arc-length fraction of its object (anchored at ``quantile``, a cable)
            whose point's change adapts it.
    """

    name: str
    type: Literal["SI", "SC"]
    arms: tuple[str, ...]
    object: str
    start_s: float
    end_s: float
    poses: dict[str, list[PoseSample]]
    gripper_events: dict[str, Literal["close", "open"]] = Field(default_factory=dict)
    grasp_opening_m: dict[str, float] = Field(default_factory=dict)
    bound_objects: dict[str, str | None] = Field(default_factory=dict)
    pregrasp: bool = False
    monitored: bool = False
    holds_object: bool = False
    min_duration_s: float = 0.0
    corner: str | None = None
    quantile: float | None = None

    @property
    def part(self) -> str | None:
        """The part of its object whose anchor adapts it: its corner, or its quantile point
        (``q0_5``: no dot, a blackboard key's separator); None: the object's own anchor."""
        if self.corner is not None:
            return self.corner
        return None if self.quantile is None else quantile_part(self.quantile)


def quantile_part(quantile: float) -> str:
    """The name of a linear object's point at ``quantile`` (``q0_04``) among its parts."""
    return f"q{quantile:g}".replace(".", "_")


class EitherIR(_Model):
    """How a task whose skills are ``arm: either`` picks its arm (see :mod:`vlbc.runtime.tree.either`).

    Attributes:
        demo_arm: the arm that performed the skills in the demo; the skills, their poses and
            the tree name it, and the runtime mirrors them when it picks the other arm.
        object: the object whose observed side of the arms' mirror plane picks the arm (the
            first skill's).
    """

    demo_arm: str
    object: str


class NodeIR(_Model):
    """A tree node: composite, decorator or leaf."""

    kind: NodeKind
    name: str
    skill: str | None = None
    arms: tuple[str, ...] = ()
    children: list[NodeIR] = Field(default_factory=list)


class Settings(_Model):
    """Numbers from the spec that the leaves need."""

    reobserve_m: float
    geometry_m: float
    interpolation_n: int
    compensation_base_m: float
    compensation_z_m: float


class TreeIR(_Model):
    """A whole compiled tree.

    Attributes:
        format: always ``vlbc-tree``.
        version: IR version.
        source_hash: sha256 of the spec text and the demo bytes.
        task: task name (selects the simulated scene).
        description: the task in words.
        robot: robot description name.
        spec_path: the spec it was compiled from.
        demo_path: the demo it was compiled from (absolute).
        settings: tolerances and planner parameters.
        objects: the task objects.
        skills: the skills, in demo order.
        root: the tree.
        warnings: decomposition warnings.
        either: for a spec whose skills are ``arm: either``, how the runtime picks the arm;
            None when the spec names its arms.
    """

    format: Literal["vlbc-tree"] = "vlbc-tree"
    version: Literal[1] = 1
    source_hash: str
    task: str
    description: str
    robot: str
    spec_path: str
    demo_path: str
    settings: Settings
    objects: list[ObjectIR]
    skills: list[SkillIR]
    root: NodeIR
    warnings: list[str] = Field(default_factory=list)
    either: EitherIR | None = None

    def skill(self, name: str) -> SkillIR:
        """The skill called ``name``."""
        for skill in self.skills:
            if skill.name == name:
                return skill
        raise KeyError(name)

    def object(self, name: str) -> ObjectIR:
        """The object called ``name``."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(name)


STATE_DIR = Path(".vlbc")
LAST_TREE = STATE_DIR / "last_tree"


def resolve_tree_path(arg: str | None) -> Path:
    """``arg`` as a path, or the tree last compiled in this directory when ``arg`` is empty.

    Raises:
        TreeFileError: nothing was compiled here yet.
    """
    if arg:
        return Path(arg)
    if not LAST_TREE.is_file():
        raise TreeFileError(str(LAST_TREE), "nothing compiled here yet (run `vlbc compile SPEC`)")
    return Path(LAST_TREE.read_text().strip())


def node_ids(root: NodeIR) -> dict[str, NodeIR]:
    """Every node under ``root`` by its stable id, in depth-first order.

    The id is the path of child indices from the root, joined by dots (the root is
    ``"0"``, its second child ``"0.1"``). A subtree rebuilt by a repair keeps its ids,
    so traces, displays and exports can refer to nodes across repairs.
    """
    ids: dict[str, NodeIR] = {}
    _collect_ids(root, "0", ids)
    return ids


def _collect_ids(node: NodeIR, node_id: str, ids: dict[str, NodeIR]) -> None:
    ids[node_id] = node
    for i, child in enumerate(node.children):
        _collect_ids(child, f"{node_id}.{i}", ids)


def save_tree(tree: TreeIR, path: Path) -> None:
    """Write a tree as indented JSON, atomically (a temporary file renamed over ``path``).

    Raises:
        OutputFileError: ``path`` cannot be written.
    """
    write_atomic(path, tree.model_dump_json(indent=1))


SPEC_SUFFIXES = (".yaml", ".yml", ".vlb")


class SpecNotTreeError(TreeFileError):
    """A task spec was given where a compiled tree is expected.

    Args:
        path: the spec file.
    """

    def __init__(self, path: str) -> None:
        super().__init__(path, f"this is a spec, not a compiled tree: run `vlbc compile {path}` first")


class TreeVersionError(TreeFileError):
    """A tree file written by a vlbc with another tree IR version.

    Args:
        path: the tree file.
        version: the version the file declares.
        spec_path: the spec it was compiled from, when the file names it.
    """

    def __init__(self, path: str, version: object, spec_path: str | None) -> None:
        self.version = version
        self.spec_path = spec_path
        again = f"`vlbc compile {spec_path}`" if spec_path else "`vlbc compile SPEC`"
        super().__init__(
            path,
            f"tree version {version!r}, this vlbc reads version {TREE_VERSION}: recompile with this vlbc"
            f" ({again})",
        )


class TreeStructureError(TreeFileError):
    """A tree file that parses but cannot run: dangling references, bad structure, non-finite numbers.

    Args:
        path: the tree file.
        problems: every problem found, each naming where it is and what is valid there.
    """

    def __init__(self, path: str, problems: Sequence[str]) -> None:
        self.problems = tuple(problems)
        shown = "; ".join(self.problems[:5])
        more = f" (and {len(self.problems) - 5} more)" if len(self.problems) > 5 else ""
        super().__init__(path, f"{len(self.problems)} problem(s): {shown}{more}")


def load_tree(path: Path) -> TreeIR:
    """Read a tree file and check that it can run (:func:`tree_problems`).

    Raises:
        SpecNotTreeError: ``path`` is a task spec.
        TreeVersionError: the file has another tree IR version.
        TreeStructureError: the tree parses but references, structure or numbers are broken.
        TreeFileError: missing, unreadable, not JSON, not a tree, or not of the tree schema.
    """
    if path.suffix in SPEC_SUFFIXES:
        raise SpecNotTreeError(str(path))
    if not path.is_file():
        raise TreeFileError(str(path), "no such file (run `vlbc compile SPEC` first)")
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise TreeFileError(str(path), "not a text file") from None
    except OSError as exc:
        raise TreeFileError(str(path), f"cannot read: {exc.strerror}") from None
    _check_header(path, text)
    try:
        tree = TreeIR.model_validate_json(text)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "top level"
        raise TreeFileError(str(path), f"{where}: {first['msg']}") from None
    problems = tree_problems(tree)
    if problems:
        raise TreeStructureError(str(path), problems)
    return tree


def _check_header(path: Path, text: str) -> None:
    """Format and version before the schema, so an old tree says "recompile", not a schema message."""
    try:
        data = json.loads(text)
    except RecursionError:
        raise TreeFileError(str(path), "nested too deeply") from None
    except json.JSONDecodeError as exc:
        raise TreeFileError(str(path), f"Invalid JSON at {exc.lineno}:{exc.colno}: {exc.msg}") from None
    if not isinstance(data, dict):
        raise TreeFileError(str(path), f"not a vlbc tree: a JSON {type(data).__name__}, expected an object")
    if data.get("format") != TREE_FORMAT:
        if "skills" in data and "demo" in data:
            raise SpecNotTreeError(str(path))
        raise TreeFileError(
            str(path), f"not a vlbc tree: format {data.get('format')!r}, expected {TREE_FORMAT!r}"
        )
    if data.get("version") != TREE_VERSION:
        spec_path = data.get("spec_path")
        raise TreeVersionError(
            str(path), data.get("version"), spec_path if isinstance(spec_path, str) else None
        )


def tree_problems(tree: TreeIR) -> list[str]:
    """Everything that would stop ``tree`` from running as compiled, in words (empty: it can run).

    Checked: unique names; every number finite (poses, times, settings) and in range; each skill's
    arms, object, poses (at least two frames per arm, increasing times, unit quaternions), gripper
    events and bound objects; each node's kind-specific structure (composites have children, a
    re-observation exactly one, leaves none and a known skill, a gripper leaf one arm with an event),
    its arms among the skill's (a wait leaf: one arm, not the skill's); the data flow of each skill's
    leaves (what a leaf reads is written before it; a goal is planned, a plan timed, a trajectory
    followed); every skill followed, every gripper event performed and every waited-for skill
    signalled where the wait can see it (no deadlock between the arms' waits and signals).
    """
    problems = _settings_problems(tree.settings)
    objects = [o.name for o in tree.objects]
    problems += [f"object {name!r} is declared twice" for name in _duplicates(objects)]
    problems += [f"skill {name!r} is declared twice" for name in _duplicates([s.name for s in tree.skills])]
    for skill in tree.skills:
        problems += [f"skill {skill.name!r}: {p}" for p in _skill_problems(skill, objects)]
    skills = {s.name: s for s in tree.skills}
    ids = node_ids(tree.root)
    for node_id, node in ids.items():
        problems += [f"node {node_id} ({node.name!r}): {p}" for p in _node_problems(node, skills)]
    leaves = [n for n in ids.values() if n.kind in LEAF_KINDS and n.skill in skills]
    for skill in tree.skills:
        if not any(n.kind == "follow" and n.skill == skill.name for n in leaves):
            problems.append(f"skill {skill.name!r} is never executed: no `follow` leaf moves it")
        for arm, event in skill.gripper_events.items():
            if not any(n.kind == "gripper" and n.skill == skill.name and n.arms == (arm,) for n in leaves):
                problems.append(
                    f"skill {skill.name!r}: its {event} of the {arm} gripper has no `gripper` leaf"
                )
    if tree.either is not None:
        problems += _either_problems(tree.either, tree.skills, objects)
    signalled = {n.skill for n in leaves if n.kind == "signal"}
    for node_id, node in ids.items():
        if node.kind == "wait" and node.skill in skills and node.skill not in signalled:
            problems.append(
                f"node {node_id} ({node.name!r}) waits for skill {node.skill!r}, which no `signal`"
                " leaf marks done (it would wait forever)"
            )
    if signalled:
        problems += _deadlock_problems(tree.root, signalled)
    return problems


def _either_problems(either: EitherIR, skills: Sequence[SkillIR], objects: Sequence[str]) -> Iterator[str]:
    """An ``either`` task's demo arm is an arm, its object declared, and every skill that arm's alone."""
    if either.demo_arm not in ARMS:
        yield f"either.demo_arm {either.demo_arm!r} is not an arm; valid arms: {', '.join(ARMS)}"
    if either.object not in objects:
        yield f"either.object {either.object!r} is not declared; valid objects: {', '.join(objects)}"
    for skill in skills:
        if skill.arms != (either.demo_arm,):
            yield (
                f"skill {skill.name!r} moves {', '.join(skill.arms)}, but an `either` task's skills all move"
                f" its demo arm ({either.demo_arm}) alone"
            )


def _sync_leaves(node: NodeIR, node_id: str) -> list[tuple[str, NodeIR]]:
    """The wait and signal leaves under ``node`` with their ids, depth first (tick order in a sequence)."""
    if node.kind in SYNC_KINDS:
        return [(node_id, node)]
    return [leaf for i, c in enumerate(node.children) for leaf in _sync_leaves(c, f"{node_id}.{i}")]


def _deadlock_problems(root: NodeIR, signalled: set[str | None]) -> list[str]:
    """Waits that can never end: run the root's stages in order, each parallel's lanes side by side.

    A lane (a child of a parallel, or a whole stage) goes on past a signal, and past a wait once
    that skill has been signalled, in this stage or an earlier one; lanes stuck at a wait when
    no lane can go on are a deadlock (a nested parallel counts as its children one after another).
    """
    done: set[str | None] = set()
    if root.kind == "sequence":
        stages = [(f"0.{i}", stage) for i, stage in enumerate(root.children)]
    else:
        stages = [("0", root)]
    for stage_id, stage in stages:
        if stage.kind == "parallel":
            lanes = [_sync_leaves(lane, f"{stage_id}.{j}") for j, lane in enumerate(stage.children)]
        else:
            lanes = [_sync_leaves(stage, stage_id)]
        at = [0] * len(lanes)
        moved = True
        while moved:
            moved = False
            for k, lane in enumerate(lanes):
                while at[k] < len(lane) and (lane[at[k]][1].kind == "signal" or lane[at[k]][1].skill in done):
                    if lane[at[k]][1].kind == "signal":
                        done.add(lane[at[k]][1].skill)
                    at[k] += 1
                    moved = True
        stuck = [lane[at[k]] for k, lane in enumerate(lanes) if at[k] < len(lane)]
        stuck = [(node_id, node) for node_id, node in stuck if node.skill in signalled]
        if stuck:
            return [
                f"node {node_id} ({node.name!r}) waits for skill {node.skill!r}, whose `signal` can only run"
                " after this wait (a deadlock: the signal comes later in this arm's sequence, after a later"
                " stage, or behind another arm's wait for this arm)"
                for node_id, node in stuck
            ]
    return []


def _duplicates(names: Sequence[str]) -> list[str]:
    return sorted({n for n in names if names.count(n) > 1})


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _settings_problems(settings: Settings) -> list[str]:
    lengths_m = {
        "reobserve_m": (settings.reobserve_m, False),
        "geometry_m": (settings.geometry_m, False),
        "compensation_base_m": (settings.compensation_base_m, True),
        "compensation_z_m": (settings.compensation_z_m, True),
    }
    problems = [
        f"settings.{key} is {value}, expected a finite number {'>= 0' if zero_ok else '> 0'} (metres)"
        for key, (value, zero_ok) in lengths_m.items()
        if not _finite(value) or value < 0 or (value == 0 and not zero_ok)
    ]
    if settings.interpolation_n < 1:
        problems.append(f"settings.interpolation_n is {settings.interpolation_n}, expected an integer >= 1")
    return problems


def _skill_problems(skill: SkillIR, objects: Sequence[str]) -> Iterator[str]:
    if not skill.arms:
        yield f"has no arms; expected one or more of {', '.join(ARMS)}"
    for arm in skill.arms:
        if arm not in ARMS:
            yield f"arm {arm!r} is not an arm; valid arms: {', '.join(ARMS)}"
    if skill.object not in objects:
        yield f"object {skill.object!r} is not declared; valid objects: {', '.join(objects)}"
    if not _finite(skill.start_s, skill.end_s) or skill.end_s < skill.start_s:
        yield f"segment {skill.start_s}..{skill.end_s} s is not a finite interval"
    for arm in sorted(set(skill.poses) - set(skill.arms)):
        yield f"poses of arm {arm!r}, which the skill does not move; its arms: {', '.join(skill.arms)}"
    for arm in skill.arms:
        yield from _poses_problems(arm, skill.poses.get(arm, []))
    its_arms = ", ".join(skill.arms)
    for arm in sorted(set(skill.gripper_events) - set(skill.arms)):
        yield f"gripper event on arm {arm!r}, which the skill does not move; its arms: {its_arms}"
    for arm, held in skill.bound_objects.items():
        if arm not in skill.arms:
            yield f"bound object on arm {arm!r}, which the skill does not move; its arms: {its_arms}"
        if held is not None and held not in objects:
            yield f"arm {arm!r} holds {held!r}, which is not declared; valid objects: {', '.join(objects)}"


def _poses_problems(arm: str, poses: Sequence[PoseSample]) -> Iterator[str]:
    if len(poses) < 2:
        yield f"arm {arm!r} has {len(poses)} demo pose(s), expected at least 2 (segment start and end)"
        return
    for i, sample in enumerate(poses):
        if not _finite(sample.t_s, *sample.pos_m, *sample.quat_wxyz):
            yield (
                f"arm {arm!r} pose {i} has a non-finite number (t_s {sample.t_s}, pos_m {list(sample.pos_m)},"
                f" quat_wxyz {list(sample.quat_wxyz)})"
            )
            continue
        norm = math.sqrt(sum(q * q for q in sample.quat_wxyz))
        if abs(norm - 1.0) > QUAT_NORM_TOL:
            yield f"arm {arm!r} pose {i} quaternion has norm {norm:.4f}, expected 1 (within {QUAT_NORM_TOL})"
        if i and sample.t_s <= poses[i - 1].t_s:
            before_s = poses[i - 1].t_s
            yield f"arm {arm!r} pose {i} at {sample.t_s} s does not follow pose {i - 1} at {before_s} s"


def _node_problems(node: NodeIR, skills: dict[str, SkillIR]) -> Iterator[str]:
    skill = skills.get(node.skill) if node.skill is not None else None
    if node.skill is not None and skill is None:
        yield f"skill {node.skill!r} is not in the tree; valid skills: {', '.join(skills)}"
    for arm in node.arms:
        if arm not in ARMS:
            yield f"arm {arm!r} is not an arm; valid arms: {', '.join(ARMS)}"
        elif node.kind == "wait":
            if skill is not None and arm in skill.arms:
                its = ", ".join(skill.arms)
                yield f"a wait holds the other arm, not one of the arms of skill {skill.name!r} ({its})"
        elif skill is not None and arm not in skill.arms:
            yield f"arm {arm!r} is not one of skill {skill.name!r}'s arms ({', '.join(skill.arms)})"
    if node.kind in COMPOSITE_KINDS:
        if not node.children:
            yield f"a {node.kind} needs at least one child"
        if node.kind == "sequence":
            yield from _data_flow_problems(node, skills)
        return
    if node.kind in DECORATOR_KINDS:
        if len(node.children) != 1:
            yield f"a re-observation decorates exactly one child, it has {len(node.children)}"
        if node.skill is None:
            yield f"a re-observation needs a skill; valid skills: {', '.join(skills)}"
        return
    if node.children:
        yield f"a {node.kind} leaf has no children, it has {len(node.children)}"
    if node.skill is None:
        yield f"a {node.kind} leaf needs a skill; valid skills: {', '.join(skills)}"
    if node.kind == "wait" and len(node.arms) != 1:
        yield f"a wait holds exactly one arm, it names {len(node.arms)}; valid arms: {', '.join(ARMS)}"
    if node.kind == "gripper":
        if len(node.arms) != 1:
            n_arms = len(node.arms)
            yield f"a gripper leaf acts on exactly one arm, it names {n_arms}; valid arms: {', '.join(ARMS)}"
        elif skill is not None and node.arms[0] not in skill.gripper_events:
            events = ", ".join(skill.gripper_events) or "none"
            yield f"skill {skill.name!r} has no gripper event on arm {node.arms[0]!r} (events on: {events})"


def _data_flow_problems(sequence: NodeIR, skills: dict[str, SkillIR]) -> Iterator[str]:
    """What the leaves of one sequence read is written before them, and what they plan is executed."""
    written: dict[str, dict[str, str]] = {}  # skill -> entry -> writing leaf kind
    for child in sequence.children:
        if child.kind not in LEAF_KINDS or child.skill not in skills:
            continue
        mine = written.setdefault(child.skill, {})
        for key in leaf_reads(child.kind, skills[child.skill].holds_object):
            if key in _CROSS_LANE:
                continue
            if key not in mine:
                yield (
                    f"{child.kind} leaf {child.name!r} reads the {key} of skill {child.skill!r},"
                    " which no leaf before it writes"
                )
            if _CONSUMED_BY.get(key) == child.kind:
                mine.pop(key, None)
        for key in LEAF_WRITES.get(child.kind, ()):
            if key not in _CROSS_LANE:
                mine[key] = child.kind
    for skill, entries in written.items():
        for key, kind in entries.items():
            if key in _CONSUMED_BY:
                yield (
                    f"the {key} that {kind} writes for skill {skill!r} is never used:"
                    f" a `{_CONSUMED_BY[key]}` leaf must follow it"
                )
