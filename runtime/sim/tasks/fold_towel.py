"""Fold the towel (VLBiMan++ deformables, platform P2): a half fold with both arms.

A towel (:mod:`vlbc.runtime.sim.props.towels`, a MuJoCo flex: a 2-D cloth with stretching
and bending elasticity, colliding with itself) lies flat on the table in front of the robot,
its x side pointing away from the robot. Each arm pinches the near corner on its side (the
right arm the right one), lifts it 2 cm, carries it over the fold line (the towel's middle,
across x) along three chords of a half circle about that line, lowers it onto the far corner
on its side and lets go, then backs off along its approach. The pinch is a friction grasp:
the gripper leans 30 deg forward along the corner's diagonal, its pads close across that
diagonal, both starting outside the cloth, and squeeze the corner's triangle between them;
nothing attaches a vertex to a finger (the scene has no equality at all).

Trials jitter the towel +-5 cm and +-20 deg about a spot 7 cm nearer the robot than the
demo's (:data:`TRIAL_CENTRE_XY_M`: turned 20 deg, a towel 5 cm farther than the demo's put
its far corner where the arm's path to it crossed a joint flip, seed 100); OOD trials draw a
larger (+17 % sides), a smaller (-15 % sides) or a stiffer (5x Young's modulus) towel. Every
trial starts from its own state: a ridge across the towel (its height, width and place drawn
from a generator seeded by the trial's own jittered placement, so each seed starts differently
and reproducibly) that collapses into a wrinkle while the scene settles; the demo's towel lies
flat.

Success (:func:`judge_fold`, from the flex's vertex positions after the settle time):

- each grasped near corner lies within :data:`MAX_CORNER_GAP_M` (3 cm, in 3-D) of the far
  corner on its side (the corners are the flex's corner vertices, read by the evaluator);
- the towel's footprint (the convex hull of its vertices seen from above) covers between
  :data:`FOOTPRINT_RANGE` (40 % and 65 %) of its flat area: folded in half, not crumpled into
  a ball nor left open;
- no arm touches the towel (released).

Simplifications: the cloth is 6 mm thick for contacts (flex radius 3 mm: the fingers are
position-controlled, their squeeze is their gain times how far the cloth keeps them apart, so a
thinner cloth is held with a newton or two); its grid is coarse (9 x 11 vertices, 3 cm) so that
an episode costs about two wall seconds per simulated second on one core; its own
triangulation puts a triangle at each corner (:func:`~vlbc.runtime.sim.props.towels.
grid_triangles`; with MuJoCo's grid two corners were split by a diagonal and one arm's pinch
slipped); its contacts are the stiffest the 2 ms step integrates and win over the pads' own
(:data:`~vlbc.runtime.sim.props.towels.TOWEL_SOLREF`); a scene with a towel uses MuJoCo's
``discrete`` integrator (MuJoCo 4 integrates flex elasticity only so). The teacher's set-down
goes :data:`PLACE_BEYOND_M` beyond the far corner (the held corner trails behind the pinch), a
value found by trying (2.2 and 2.0 cm gaps at 6.5 cm; 4.9 and 5.1 cm at 5 cm): the cloth's
release is sensitive to it, and a corner the opening pads drag or lift is a failure the
predicate reports.

Measured (2-core machine shared with other jobs, one worker, realistic perception), seeds
100-104: ``vlbc eval specs/fold_towel.yaml --trials 5 --seed 100 --setting id,ood``: ID 1/5,
OOD 0/5, 12-72 s wall per episode (mean 40 s; 9-35 s simulated); ``--method replay``: ID
0/5, OOD 0/5, 23 s wall per episode. The teacher's demo: 14.8 s simulated, 35-48 s wall. The failures are the
cloth's: a pinch that closed on nothing (seeds 103 ID, 102 OOD), a corner caught on the
opening pads and lifted or dragged (100, 104 ID), corners laid 3-5 cm off their partners (OOD
100: 3.6 and 3.3 cm).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from vlbc.compiler.geometry import Array, make_transform, rot_z
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import towels
from vlbc.runtime.sim.props.towels import TOWELS, TowelShape
from vlbc.runtime.sim.scene import SceneElement, SceneSpec
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo
from vlbc.runtime.sim.tasks.predicates import flex_touching_arms

MAX_CORNER_GAP_M = 0.03
FOOTPRINT_RANGE = (0.40, 0.65)
SETTLE_S = 1.0
TIME_LIMIT_S = 45.0
DEMO_XY_M = (0.05, 0.0)
TRIAL_CENTRE_XY_M = (-0.02, 0.0)  # trials jitter about this spot, 7 cm nearer the robot than the demo

GRASP_TILT_RAD = float(np.deg2rad(30.0))  # the approach leans this far from vertical, forward
GRASP_INSET_M = 0.03  # the pinch's middle, this far in from the corner along its diagonal
PAD_CLEARANCE_M = 0.001  # the pads' lowest point above the table at the grasp
LIFT_M = 0.02
ARC_DEG = (50.0, 90.0, 130.0)  # the carry's waypoints on the half circle about the fold line
PLACE_BEYOND_M = 0.065  # the set-down goes this far beyond the far corner (the held corner trails)
PLACE_ABOVE_M = (0.03, 0.01)  # over the far corner, then down onto it
RETREAT_BACK_M = 0.08
RETREAT_UP_M = 0.0
RELEASE_HOLD_S = 0.0

CORNERS = {"near_right": "-x-y", "near_left": "-x+y", "far_right": "+x-y", "far_left": "+x+y"}
"""The towel's corners by role, as sign keys in its frame (its -x side faces the robot)."""
FOLDS = {"right": ("near_right", "far_right"), "left": ("near_left", "far_left")}
"""Per arm: the corner it grasps and the one it puts it on."""


# --------------------------------------------------------------------------- the start states


def start_state(xy_m: tuple[float, float], yaw_rad: float, shape: TowelShape) -> towels.Ridge | None:
    """A trial's starting ridge across the towel, drawn from its own placement (None: the demo's)."""
    if (xy_m, yaw_rad) == (DEMO_XY_M, 0.0):
        return None
    key = [round(abs(v) * 1e6) for v in (*xy_m, yaw_rad)]
    rng = np.random.default_rng(key)
    return towels.Ridge(
        x_fraction=float(rng.uniform(-0.25, 0.25)),
        height_m=float(rng.uniform(0.01, 0.03)),
        width_m=float(rng.uniform(0.02, 0.04)),
    )


def towel_with_start(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: TowelShape) -> SceneElement:
    """The towel at its placement, with the trial's start state (:func:`start_state`)."""
    return towels.towel(name, xy_m, yaw_rad, shape, start_state(xy_m, yaw_rad, shape))


TOWEL = Prop(
    "towel",
    towel_with_start,
    TOWELS,
    ("towel", "cloth"),
    ObjectPlacement(DEMO_XY_M, 0.0),
    start=ObjectPlacement(TRIAL_CENTRE_XY_M, 0.0),
    approached_by="right",
)


# --------------------------------------------------------------------------- the success predicate


@dataclass(frozen=True)
class FoldState:
    """What the evaluator reads of the towel at the end: its vertices (n, 3) and the touching arms."""

    vertices_m: Array
    touching: tuple[str, ...]


def judge_fold(state: FoldState, shape: TowelShape) -> Outcome:
    """The success predicate (see the module's docstring) on the towel's final vertices."""
    index = towels.corner_vertices(shape)
    checks: dict[str, bool] = {}
    metrics: dict[str, float] = {}
    for arm, (near, far) in FOLDS.items():
        gap = float(
            np.linalg.norm(state.vertices_m[index[CORNERS[near]]] - state.vertices_m[index[CORNERS[far]]])
        )
        checks[f"{near} corner {gap * 100:.1f} cm from {far} (max {MAX_CORNER_GAP_M * 100:.0f})"] = (
            gap <= MAX_CORNER_GAP_M
        )
        metrics[f"{arm}_corner_gap_m"] = gap
    ratio = footprint_ratio(state.vertices_m, shape)
    lo, hi = FOOTPRINT_RANGE
    checks[f"footprint {ratio * 100:.0f} % of the flat towel's ({lo * 100:.0f}-{hi * 100:.0f})"] = (
        lo <= ratio <= hi
    )
    metrics["footprint_ratio"] = ratio
    released = "released" if not state.touching else f"touched by the {' and '.join(state.touching)} arm"
    checks[f"towel {released}"] = not state.touching
    ok = all(checks.values())
    reason = "; ".join(checks) if ok else "; ".join(k for k, v in checks.items() if not v)
    return Outcome(ok, ("folded: " if ok else "not folded: ") + reason, metrics)


def footprint_ratio(vertices_m: Array, shape: TowelShape) -> float:
    """The area of the vertices' convex hull seen from above over the flat towel's area."""
    return float(ConvexHull(vertices_m[:, :2]).volume / shape.area_m2)


# --------------------------------------------------------------------------- the teacher


def pinch_rotation(inward_xy: Array) -> Array:
    """The pinch's tool orientation (3, 3): leaning :data:`GRASP_TILT_RAD` towards ``inward_xy``
    (the corner's diagonal into the towel), the fingers closing across it."""
    return steps.leaning_grasp_rotation(inward_xy, GRASP_TILT_RAD)


def arm_plan(T_world_towel: Array, shape: TowelShape, arm: str, pad_half_m: Array) -> dict[str, list[Array]]:
    """One arm's teacher poses (4, 4) for the flat towel at ``T_world_towel``: ``grasp`` (pregrasp,
    grasp, lifted), ``carry`` (the arc's waypoints, over the far corner, set down) and
    ``retreat``."""
    ex, ey = T_world_towel[:3, 0], T_world_towel[:3, 1]
    yaw = float(np.arctan2(ex[1], ex[0]))
    corners = towels.flat_corners_m((float(T_world_towel[0, 3]), float(T_world_towel[1, 3])), yaw, shape)
    near, far = (corners[CORNERS[c]] for c in FOLDS[arm])
    side = 1.0 if arm == "left" else -1.0
    inward = (ex - side * ey) / np.sqrt(2.0)  # from the near corner along its diagonal
    R = pinch_rotation(inward[:2])
    pinch = near + GRASP_INSET_M * inward
    tcp_offset = np.array([0.0, 0.0, steps.pad_depth_m(R, pad_half_m) + PAD_CLEARANCE_M - pinch[2]])
    T_grasp = make_transform(pinch + tcp_offset, R)
    centre = T_world_towel[:3, 3].copy()
    centre[2] = pinch[2]
    radius = float(np.dot(centre - pinch, ex))
    arc = [
        make_transform(
            pinch + radius * ((1 - np.cos(a)) * ex + np.sin(a) * np.array([0.0, 0.0, 1.0])) + tcp_offset, R
        )
        for a in np.deg2rad(ARC_DEG)
    ]
    far_inward = (-ex - side * ey) / np.sqrt(2.0)
    goal = far + GRASP_INSET_M * far_inward + tcp_offset + PLACE_BEYOND_M * ex
    up = np.array([0.0, 0.0, 1.0])
    set_down = make_transform(goal + PLACE_ABOVE_M[1] * up, R)
    return {
        "grasp": [
            steps.backed_off(T_grasp[:3, 3], R, 0.08),
            T_grasp,
            make_transform(T_grasp[:3, 3] + LIFT_M * up, R),
        ],
        "carry": [*arc, make_transform(goal + PLACE_ABOVE_M[0] * up, R), set_down],
        "retreat": [make_transform(set_down[:3, 3] - RETREAT_BACK_M * R[:, 2] + RETREAT_UP_M * up, R)],
    }


def fold_demo_script(T_world_towel: Array, shape: TowelShape, pad_half_m: Array) -> list[DemoStep]:
    """The teacher's steps: both arms pinch their near corners, carry them over and let go."""
    plans = {arm: arm_plan(T_world_towel, shape, arm, pad_half_m) for arm in FOLDS}

    def both(key: str, i: int) -> dict[str, Array]:
        return {arm: p[key][i] for arm, p in plans.items()}

    pregrasp, grasp, lifted = (both("grasp", i) for i in range(3))
    script: list[DemoStep] = [
        *steps.approach_and_grasp(pregrasp, grasp, 2.2, 1.4),
        *steps.move_and_hold(lifted, 0.6, 0.3),
    ]
    for i in range(len(ARC_DEG) + 2):  # the arc, over the far corners, down onto them
        script += [MoveTo(both("carry", i), 0.8), Hold(0.3)]
    script += [
        Grip({arm: False for arm in plans}, 0.8 + RELEASE_HOLD_S),
        *steps.move_and_hold(both("retreat", 0), 1.0, 1.0),
    ]
    return script


# --------------------------------------------------------------------------- the task


def _teacher(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's script for the demo's towel, laid flat where the demo placement puts it (its
    true pose, the mean of its vertices, differs by a fraction of a millimetre after the settle,
    and the fold's outcome turned on that: see the module's docstring)."""
    from vlbc.robots.description import load_robot

    del poses
    pad = np.asarray(load_robot("p2").gripper.pad.half_m, float)
    at = TOWEL.demo
    T_world_towel = make_transform(np.array([*at.xy_m, 0.0]), rot_z(at.yaw_rad))
    return fold_demo_script(T_world_towel, TOWEL.variants.demo, pad)


class FoldTowelTask(DeclaredTask):
    """Fold the towel in half with both arms (see the module's docstring)."""

    declaration = TaskDeclaration(
        "fold_towel",
        (TOWEL,),
        None,
        _teacher,
        time_limit_s=TIME_LIMIT_S,
        settle_s=SETTLE_S,
        jitter_m=0.05,
        jitter_yaw_rad=float(np.deg2rad(20.0)),
    )

    def build_scene(self, placement: Placement) -> SceneSpec:
        """The towel's scene, integrated with :data:`~vlbc.runtime.sim.props.towels.TOWEL_INTEGRATOR`."""
        return SceneSpec(bodies=(TOWEL.element(placement),), integrator=towels.TOWEL_INTEGRATOR)

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        """:func:`judge_fold` on the towel's vertices and contacts (read as the evaluator)."""
        with sim.privileged("evaluator"):
            state = FoldState(sim.flex_vertices_m("towel"), flex_touching_arms(sim, "towel"))
        return judge_fold(state, TOWEL.shape(placement))


TASK = FoldTowelTask
