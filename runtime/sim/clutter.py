"""Clutter (``vlbc run|eval --clutter N``): seeded distractors set out on the table around a task.

N free bodies from the prop library join the scene before it is compiled, resting under
physics like every object (no welds). They come in roles, in this order of priority:

1. **look-alike**, one per target: the target's own prop (its instance in this trial) in another
   colour (a blue mug beside the red one, a green bottle, a red pen), labelled with the target's
   category words, so the grounder sees two detections of the category;
2. **occluder**: a wide block in front of a tall enough target along the camera's ray, hiding the
   lower part of it (low enough that the grasp height stays visible), clear of the open fingers'
   sweep;
3. **path**: a low prop (a spoon, a pen of another colour, a flat block) between a target and the
   base of the arm nearest it, under that arm's approach;
4. **filler**: other props (a bowl, a glass, a block, a spoon, a pen) anywhere else on the table.

Every distractor keeps :data:`TARGET_MARGIN_M` from every target's footprint (the occluder
:data:`OCCLUDER_GAP_M` from the one it hides) and :data:`GAP_M` from the other distractors;
a tall one also keeps :data:`TALL_CLEARANCE_M` from the arms' and the targets' meeting paths
(the segments from each target to its arm's base and between the targets). A colour is never
one that looks like a target of the same category.

The clutter's draws come from their own stream of the episode seed (:func:`clutter_rng`), so
``--clutter 0`` leaves every other draw of the episode as it was.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.geometry import Array, quat_to_matrix, rot_z
from vlbc.robots.description import RobotDescription
from vlbc.runtime.perception.attributes import COLOURS, colour_score
from vlbc.runtime.sim.mjcf import TABLE_HALF_XY_M
from vlbc.runtime.sim.props import bowls, containers, pens, spoons
from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.scene import BodySpec, GeomSpec, SceneElement, SceneSpec
from vlbc.runtime.sim.tasks.base import GroundingLabel, Placement, Task
from vlbc.runtime.sim.tasks.declaration import DeclaredTask

MAX_CLUTTER = 8
"""The most distractors ``--clutter`` sets out."""
CLUTTER_STREAM = 0xC1077E5
"""The clutter's generator is seeded with ``(episode seed, CLUTTER_STREAM)``."""
CAMERA = "scene"
TARGET_MARGIN_M = 0.04
GAP_M = 0.015
OCCLUDER_GAP_M = 0.01
TALL_CLEARANCE_M = 0.12
TALL_M = 0.055
"""A distractor higher than this counts as tall (kept out of the arms' and targets' paths)."""
OCCLUDER_HALF_M = (0.015, 0.055)
"""The occluder block's half depth (along the camera's ray) and half width."""
OCCLUDED_FRACTION = 0.3
"""The occluder is as high as it takes to hide this fraction of the target's height ..."""
OCCLUDER_MAX_FRACTION = 0.75
"""... but at most this fraction of the target's height."""
FINGER_CLEARANCE_M = 0.085
"""The occluder keeps this far from each target's approach corridor (its centre to its arm's base)."""
TABLE_EDGE_M = 0.03
TRIES = 300

PALETTE: dict[str, tuple[float, float, float, float]] = {
    "red": (0.85, 0.2, 0.2, 1.0),
    "blue": (0.2, 0.35, 0.85, 1.0),
    "green": (0.25, 0.7, 0.3, 1.0),
    "yellow": (0.95, 0.8, 0.15, 1.0),
    "purple": (0.55, 0.3, 0.75, 1.0),
    "white": (0.92, 0.92, 0.92, 1.0),
}
"""The distractors' colours (each one a word of :data:`~vlbc.runtime.perception.attributes.COLOURS`)."""
SIMILAR_COLOUR = 0.3
"""A palette colour scoring below this for a target's colour word counts as looking like it."""


class ClutterError(VlbcError):
    """``--clutter`` cannot be set out: a count out of range, a task or mode it cannot clutter, no room.

    Args:
        problem: what is wrong, with the offending data.
        choices: what would be accepted.
    """

    def __init__(self, problem: str, choices: str) -> None:
        self.problem = problem
        self.choices = choices
        super().__init__(f"--clutter: {problem} ({choices})")


def check_count(n: int) -> int:
    """``n`` if it is a valid ``--clutter`` count.

    Raises:
        ClutterError: ``n`` outside ``0..MAX_CLUTTER``.
    """
    if not 0 <= n <= MAX_CLUTTER:
        raise ClutterError(f"{n} distractors", f"give 0 to {MAX_CLUTTER}")
    return n


def clutter_rng(seed: int) -> np.random.Generator:
    """The clutter's own generator for an episode seed (it draws nothing from the episode's)."""
    return np.random.default_rng((seed, CLUTTER_STREAM))


@dataclass(frozen=True)
class Footprint:
    """Where a body stands: its centre on the table (m), the radius of its footprint and its top (m)."""

    xy_m: tuple[float, float]
    radius_m: float
    top_m: float


@dataclass(frozen=True)
class Distractor:
    """One distractor: its body, the grounder's label of it, its role and its colour word."""

    body: BodySpec
    label: GroundingLabel
    role: str
    colour: str
    footprint: Footprint


@dataclass(frozen=True)
class Clutter:
    """The distractors of one episode, and the seed of the grounder's draws among look-alikes
    the prompt cannot tell apart (drawn after the placement, from the clutter's stream)."""

    distractors: tuple[Distractor, ...] = ()
    pick_seed: int = 0

    @property
    def bodies(self) -> tuple[SceneElement, ...]:
        return tuple(d.body for d in self.distractors)

    @property
    def labels(self) -> tuple[GroundingLabel, ...]:
        return tuple(d.label for d in self.distractors)

    def scene(self, scene: SceneSpec) -> SceneSpec:
        """``scene`` with the distractors added after its own bodies."""
        return replace(scene, bodies=(*scene.bodies, *self.bodies))


# --- geometry of scene bodies ---------------------------------------------------------------


def _geom_corners(geom: GeomSpec) -> Array:
    """The corners (8, 3) of a geom's bounding box in its body's frame."""
    s = geom.size
    if geom.type == "box":
        half = np.array(s[:3])
    elif geom.type == "sphere":
        half = np.full(3, s[0])
    elif geom.type == "capsule":
        half = np.array([s[0], s[0], s[1] + s[0]])
    else:  # cylinder
        half = np.array([s[0], s[0], s[1]])
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    R = quat_to_matrix(np.array(geom.quat)) if geom.quat is not None else rot_z(geom.yaw_rad)
    corners: Array = (R @ (signs * half).T).T + np.array(geom.pos)
    return corners


def _body_points(body: BodySpec, T_world_parent: Array) -> Array:
    """The geoms' bounding-box corners (n, 3) of a body and its children, in the world."""
    R = quat_to_matrix(np.array(body.quat)) if body.quat is not None else rot_z(body.yaw_rad)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, body.pos
    T_world = T_world_parent @ T
    local = [_geom_corners(g) for g in body.geoms]
    points = [(T_world[:3, :3] @ c.T).T + T_world[:3, 3] for c in local]
    points += [_body_points(child, T_world) for child in body.children]
    return np.concatenate(points) if points else np.zeros((0, 3))


def footprint(body: BodySpec) -> Footprint:
    """The footprint of a body as built (its bounding boxes' corners about its origin)."""
    points = _body_points(body, np.eye(4))
    xy = (float(body.pos[0]), float(body.pos[1]))
    radius = float(np.max(np.linalg.norm(points[:, :2] - np.array(xy), axis=1)))
    return Footprint(xy, radius, float(points[:, 2].max()))


def _moved(body: BodySpec, xy_m: tuple[float, float]) -> BodySpec:
    return replace(body, pos=(xy_m[0], xy_m[1], body.pos[2]))


def _segment_distance_m(p: Array, a: Array, b: Array) -> float:
    """Distance from point ``p`` (2,) to the segment ``a``-``b`` (2,)."""
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


# --- the distractor library -----------------------------------------------------------------


def _dominant_rgba(body: BodySpec) -> tuple[float, float, float, float]:
    """The colour of the body's biggest geom (by bounding volume)."""

    def volume(g: GeomSpec) -> float:
        return float(np.prod(np.ptp(_geom_corners(g), axis=0)))

    return max(body.geoms, key=volume).rgba


def recoloured(body: BodySpec, rgba: tuple[float, float, float, float]) -> BodySpec:
    """The body with the geoms of its dominant colour (and its children's) painted ``rgba``."""
    old = _dominant_rgba(body)

    def paint(b: BodySpec) -> BodySpec:
        geoms = tuple(replace(g, rgba=rgba) if g.rgba == old else g for g in b.geoms)
        return replace(b, geoms=geoms, children=tuple(paint(c) for c in b.children))

    return paint(body)


def colour_word(rgba: tuple[float, float, float, float]) -> str:
    """The colour word that fits an RGBA best."""
    rgb = (rgba[0], rgba[1], rgba[2])
    return min((w for w in COLOURS if w != "gray"), key=lambda w: colour_score(rgb, w))


def _block(
    name: str, half_m: tuple[float, float, float], rgba: tuple[float, float, float, float]
) -> BodySpec:
    geom = GeomSpec("box", half_m, mass_kg=0.1, rgba=rgba)
    return BodySpec(name, (geom,), (0.0, 0.0, half_m[2] + SETTLE_GAP_M))


FILLERS = ("bowl", "glass", "block", "spoon", "pen")
PATH_PROPS = ("spoon", "pen", "flat_block")
WORDS = {
    "bowl": ("bowl",),
    "glass": ("glass", "cup"),
    "block": ("block", "box"),
    "flat_block": ("block", "box"),
    "spoon": ("spoon",),
    "pen": ("pen", "marker"),
}


def library_body(kind: str, name: str, rgba: tuple[float, float, float, float]) -> BodySpec:
    """A distractor of the library, at the origin, painted ``rgba``."""
    at = (0.0, 0.0)
    if kind == "bowl":
        return recoloured(bowls.target_bowl(name, at, 0.0, bowls.TARGET_BOWLS.demo), rgba)
    if kind == "glass":
        return recoloured(containers.glass(name, at, 0.0, containers.GLASSES.demo), rgba)
    if kind == "block":
        return _block(name, (0.035, 0.03, 0.025), rgba)
    if kind == "flat_block":
        return _block(name, (0.03, 0.03, 0.012), rgba)
    if kind == "spoon":
        return recoloured(spoons.spoon(name, at, 0.0, spoons.SPOONS.demo), rgba)
    if kind == "pen":
        return recoloured(pens.pen(name, at, 0.0, pens.PENS.demo), rgba)
    raise ClutterError(f"no distractor kind {kind!r}", f"one of {sorted(WORDS)}")


# --- setting the clutter out ----------------------------------------------------------------


@dataclass(frozen=True)
class _Target:
    name: str
    body: BodySpec
    label: GroundingLabel
    footprint: Footprint
    base_xy_m: Array


def outline_xy(body: BodySpec) -> Array:
    """Points (n, 2) along the edges of the body's geoms' bounding boxes, in the world's xy."""
    corners = _body_points(body, np.eye(4)).reshape(-1, 8, 3)  # (geoms, 8, 3)
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    t = np.linspace(0.0, 1.0, 7)[:, None]
    points = [c[i] + t * (c[j] - c[i]) for c in corners for i, j in edges]
    return np.concatenate(points)[:, :2]


class _Layout:
    """The footprints taken so far and the paths tall distractors stay off."""

    def __init__(self, targets: Sequence[_Target]) -> None:
        self.targets = list(targets)
        self.taken: list[Footprint] = []
        self.paths = [(np.array(t.footprint.xy_m), t.base_xy_m) for t in targets]
        self.paths += [
            (np.array(a.footprint.xy_m), np.array(b.footprint.xy_m))
            for i, a in enumerate(targets)
            for b in targets[i + 1 :]
        ]

    def off_corridors(self, outline: Array) -> bool:
        """Whether the points (n, 2) keep :data:`FINGER_CLEARANCE_M` from every target's approach."""
        return all(
            min(_segment_distance_m(p, np.array(t.footprint.xy_m), t.base_xy_m) for p in outline)
            >= FINGER_CLEARANCE_M
            for t in self.targets
        )

    def free(self, body: BodySpec, exempt: str | None = None, tall_ok: bool = False) -> bool:
        """Whether ``body`` stands on the table, off the targets (but ``exempt``), the other
        distractors and, if tall (and not ``tall_ok``), the paths."""
        xy = outline_xy(body)  # (n, 2)
        hx, hy = TABLE_HALF_XY_M
        if np.any(np.abs(xy[:, 0]) > hx - TABLE_EDGE_M) or np.any(np.abs(xy[:, 1]) > hy - TABLE_EDGE_M):
            return False
        for t in self.targets:
            if t.name != exempt and _apart(xy, t.footprint) < TARGET_MARGIN_M:
                return False
        if any(_apart(xy, other) < GAP_M for other in self.taken):
            return False
        if not tall_ok and footprint(body).top_m > TALL_M:
            return all(
                min(_segment_distance_m(p, a, b) for p in xy) >= TALL_CLEARANCE_M for a, b in self.paths
            )
        return True


def _apart(points_xy: Array, fp: Footprint) -> float:
    """How far the nearest of the points (n, 2) lies outside a footprint's circle (m)."""
    return float(np.min(np.linalg.norm(points_xy - np.array(fp.xy_m), axis=1))) - fp.radius_m


def _colour_for(rng: np.random.Generator, words: Sequence[str], targets: Sequence[_Target]) -> str:
    """A palette colour unlike that of every target sharing a category word with ``words``."""
    alike = [t for t in targets if set(words) & set(t.label.words)]
    names = [
        name
        for name, rgba in PALETTE.items()
        if all(colour_score(rgba[:3], colour_word(_dominant_rgba(t.body))) >= SIMILAR_COLOUR for t in alike)
    ]
    return names[int(rng.integers(len(names)))]


def _targets(task: DeclaredTask, placement: Placement, description: RobotDescription) -> list[_Target]:
    bases = [description.T_world_base(a)[:2, 3] for a in description.arms]
    out = []
    for prop in task.declaration.props:
        body = prop.element(placement)
        if not isinstance(body, BodySpec):
            raise ClutterError(f"task {task.name}'s {prop.name} is not a plain body", "a task of plain props")
        fp = footprint(body)
        base = min(bases, key=lambda b: float(np.linalg.norm(b - np.array(fp.xy_m))))
        out.append(_Target(prop.name, body, prop.label, fp, np.asarray(base, dtype=float)))
    return out


def place_clutter(
    task: Task, placement: Placement, description: RobotDescription, n: int, rng: np.random.Generator
) -> Clutter:
    """``n`` distractors for ``task``'s trial at ``placement`` (see the module docstring).

    Args:
        task: a declared task (its props are the targets).
        placement: where the targets stand this trial.
        description: the robot (its arms' bases and its camera).
        n: how many (0 to :data:`MAX_CLUTTER`).
        rng: the clutter's generator (:func:`clutter_rng`).

    Raises:
        ClutterError: a bad count, a task that is not declared, or no room left on the table.
    """
    check_count(n)
    if n == 0:
        return Clutter()
    if not isinstance(task, DeclaredTask):
        raise ClutterError(f"task {task.name} declares no props", "a declared task, e.g. pouring")
    targets = _targets(task, placement, description)
    layout = _Layout(targets)
    camera_m = description.camera(CAMERA).T_world_cam[:3, 3]
    roles = [("lookalike", t) for t in targets] + [("occluder", None)] + [("path", t) for t in targets]
    roles += [("filler", None)] * max(0, n - len(roles))
    out: list[Distractor] = []
    for i, (role, target) in enumerate(roles[:n]):
        name = f"clutter/{i}"
        if role == "lookalike" and target is not None:
            d = _lookalike(name, target, targets, layout, rng)
        elif role == "occluder":
            d = _occluder(name, targets, layout, camera_m, rng)
        elif role == "path" and target is not None:
            d = _on_path(name, target, targets, layout, rng)
        else:
            d = _filler(name, targets, layout, rng)
        layout.taken.append(d.footprint)
        out.append(d)
    return Clutter(tuple(out), int(rng.integers(2**32)))


def _random_spot(
    name: str, body: BodySpec, layout: _Layout, rng: np.random.Generator, role: str
) -> tuple[BodySpec, Footprint]:
    hx, hy = TABLE_HALF_XY_M
    for _ in range(TRIES):
        xy = (float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy)))
        yaw = float(rng.uniform(-np.pi, np.pi))
        moved = replace(_moved(body, xy), yaw_rad=yaw) if body.quat is None else _moved(body, xy)
        if layout.free(moved):
            return moved, footprint(moved)
    raise ClutterError(f"no room on the table for {name} ({role}) after {TRIES} tries", "fewer distractors")


def _lookalike(
    name: str, target: _Target, targets: Sequence[_Target], layout: _Layout, rng: np.random.Generator
) -> Distractor:
    colour = _colour_for(rng, target.label.words, targets)
    body = recoloured(replace(target.body, name=name, geom_prefix=None), PALETTE[colour])
    body = _renamed_children(body, name)
    moved, fp = _random_spot(name, body, layout, rng, "look-alike")
    return Distractor(moved, GroundingLabel(name, target.label.words), "lookalike", colour, fp)


def _renamed_children(body: BodySpec, name: str) -> BodySpec:
    children = tuple(
        replace(_renamed_children(c, f"{name}/{k}"), name=f"{name}/{k}", joints=None, geom_prefix=None)
        for k, c in enumerate(body.children)
    )
    return replace(body, joints=None, children=children)


def _filler(name: str, targets: Sequence[_Target], layout: _Layout, rng: np.random.Generator) -> Distractor:
    kind = FILLERS[int(rng.integers(len(FILLERS)))]
    colour = _colour_for(rng, WORDS[kind], targets)
    moved, fp = _random_spot(name, library_body(kind, name, PALETTE[colour]), layout, rng, "filler")
    return Distractor(moved, GroundingLabel(name, WORDS[kind]), "filler", colour, fp)


def _occluder(
    name: str,
    targets: Sequence[_Target],
    layout: _Layout,
    camera_m: Array,
    rng: np.random.Generator,
) -> Distractor:
    """A wide block in front of a tall target along the camera's ray, across the ray, hiding the
    target's lower :data:`OCCLUDED_FRACTION` (at most :data:`OCCLUDER_MAX_FRACTION` of its height,
    so the grasp height stays in view), and :data:`FINGER_CLEARANCE_M` off every target's approach
    corridor (the open fingers sweep it); turned off the ray where the corridor is in the way."""
    tallest = max(targets, key=lambda t: t.footprint.top_m)
    tall = [t for t in targets if t.footprint.top_m >= TALL_M] or [tallest]
    target = tall[int(rng.integers(len(tall)))]
    colour = _colour_for(rng, WORDS["block"], targets)
    centre = np.array(target.footprint.xy_m)
    ray = (camera_m[:2] - centre) / max(float(np.linalg.norm(camera_m[:2] - centre)), 1e-9)
    front = centre + ray * target.footprint.radius_m  # the target's side facing the camera
    to_camera_m = float(np.linalg.norm(camera_m[:2] - front))
    hidden_m = OCCLUDED_FRACTION * target.footprint.top_m
    for turn_deg in (0.0, 20.0, -20.0, 40.0, -40.0, 60.0, -60.0):
        towards = rot_z(np.deg2rad(turn_deg))[:2, :2] @ ray
        yaw = float(np.arctan2(towards[1], towards[0]))
        for gap_m in OCCLUDER_GAP_M + np.arange(0.0, 0.12, 0.01):
            xy = centre + towards * (target.footprint.radius_m + OCCLUDER_HALF_M[0] + gap_m)
            # the camera's ray to the hidden height passes the block's near face this high
            height_m = hidden_m + (camera_m[2] - hidden_m) * gap_m / to_camera_m + 0.005
            height_m = float(np.clip(height_m, 0.03, OCCLUDER_MAX_FRACTION * target.footprint.top_m))
            body = _block(name, (*OCCLUDER_HALF_M, height_m / 2), PALETTE[colour])
            moved = replace(_moved(body, (float(xy[0]), float(xy[1]))), yaw_rad=yaw)
            outline = outline_xy(moved)
            if (
                layout.free(moved, exempt=target.name, tall_ok=True)
                and _apart(outline, target.footprint) > 0.0
                and layout.off_corridors(outline)
            ):
                label = GroundingLabel(name, WORDS["block"])
                return Distractor(moved, label, "occluder", colour, footprint(moved))
    return _filler(name, targets, layout, rng)


def _on_path(
    name: str, target: _Target, targets: Sequence[_Target], layout: _Layout, rng: np.random.Generator
) -> Distractor:
    """A low prop between ``target`` and the base of the arm nearest it."""
    kind = PATH_PROPS[int(rng.integers(len(PATH_PROPS)))]
    colour = _colour_for(rng, WORDS[kind], targets)
    body = library_body(kind, name, PALETTE[colour])
    centre = np.array(target.footprint.xy_m)
    along = (target.base_xy_m - centre) / max(float(np.linalg.norm(target.base_xy_m - centre)), 1e-9)
    across = np.array([-along[1], along[0]])
    across_yaw = float(np.arctan2(across[1], across[0]))
    for _ in range(TRIES):
        s = float(rng.uniform(0.0, 0.2)) + target.footprint.radius_m + TARGET_MARGIN_M
        xy = centre + along * s + across * float(rng.uniform(-0.03, 0.03))
        yaw = across_yaw + float(rng.uniform(-0.5, 0.5))  # lying across the approach
        moved = replace(_moved(body, (float(xy[0]), float(xy[1]))), yaw_rad=yaw)
        if layout.free(moved):
            return Distractor(moved, GroundingLabel(name, WORDS[kind]), "path", colour, footprint(moved))
    return _filler(name, targets, layout, rng)
