"""The compiled tree: a versioned, self-contained JSON intermediate representation.

``vlbc compile`` writes it; ``vlbc run`` instantiates it as a py_trees tree and
``vlbc show`` draws it. The IR names every node (composites, decorators, leaves)
with its kind and parameters; the runtime maps each kind to a behaviour class.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from vlbc.compiler.errors import TreeFileError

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
]
COMPOSITE_KINDS = ("sequence", "parallel")
DECORATOR_KINDS = ("reobserve",)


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
        bound_objects: per arm, the object held throughout the skill (bind = 1).
        pregrasp: whether collision compensation (Eq. 9) applies to its goal.
        monitored: whether the closed loop re-observes its object (Eq. 10).
        holds_object: whether its arm already holds the reference object; its
            state change is then the one measured before the grasp.
    """

    name: str
    type: Literal["SI", "SC"]
    arms: tuple[str, ...]
    object: str
    start_s: float
    end_s: float
    poses: dict[str, list[PoseSample]]
    gripper_events: dict[str, Literal["close", "open"]] = Field(default_factory=dict)
    bound_objects: dict[str, str | None] = Field(default_factory=dict)
    pregrasp: bool = False
    monitored: bool = False
    holds_object: bool = False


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
    """Write a tree as indented JSON."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(tree.model_dump_json(indent=1))


def load_tree(path: Path) -> TreeIR:
    """Read a tree file.

    Raises:
        TreeFileError: missing, not JSON, wrong format or version.
    """
    if not path.is_file():
        raise TreeFileError(str(path), "no such file (run `vlbc compile SPEC` first)")
    try:
        return TreeIR.model_validate_json(path.read_text())
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "top level"
        raise TreeFileError(str(path), f"{where}: {first['msg']}") from None
    except UnicodeDecodeError:
        raise TreeFileError(str(path), "not a text file") from None
