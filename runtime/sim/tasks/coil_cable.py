"""Coil the cable (VLBiMan++ deformables, platform P2): lay a cable in a coil with both arms.

A cable (:mod:`vlbc.runtime.sim.props.cables`, a MuJoCo 1-D flex: 22 vertices, 42 cm, 7 mm
radius) lies across the table in front of the robot, quantile 0 (its end on the robot's left,
+y) to quantile 1. Both arms pinch their ends (quantiles 0.04 and 0.96), leaning 30 deg
forward and inwards, the fingers closing horizontally, the pads just above the table. Then,
while the right arm holds its end on the table, the left arm lifts its end and lays its half
around a circle of :data:`COIL_RADIUS_M` (4.5 cm) that passes through the cable's middle,
tangent to it there, on the far side: four waypoints from the middle outwards, 50 to 220 deg
round (past the far point), each at :data:`HANG_FRACTION` of the cable still to lay above the
table, so that the hanging cable touches down on the circle; it lets go, backs off along its
approach and parks at home. Then the right arm lays its half the other way round (50 to 210
deg, past the far point), over the left half's end, lets go, backs off and parks. The coil
crosses itself. A pinch
is a friction grasp: nothing attaches a vertex to a finger.

Trials jitter the cable +-4 cm and +-15 deg about the demo's spot; OOD trials draw a longer
(53 cm), a shorter (31 cm), a thicker (9 mm radius) or a thinner (5 mm) cable. Every trial
starts from its own state: a bend (a constant curvature of up to +-2 rad/m plus an S-wave of
up to +-0.35 rad, drawn from a generator seeded by the trial's own jittered placement, so each
seed starts differently and reproducibly); the demo's cable lies straight. The cable may be
disturbed as the right arm approaches (``--interference``: its vertices slide, as a towel's).

Success (:func:`judge_coil`, from the flex's vertex positions after the settle time):

- the vertices, seen from above, wind at least :data:`MIN_WINDING_DEG` (300 deg) about the
  centre of the circle that best fits them (:func:`coil_centre_m`, Kasa's least squares;
  :func:`winding_deg`: the signed sum of the angles between successive vertices about it);
- every vertex lies within :data:`MAX_COIL_RADIUS_M` (12 cm) of that centre: one compact coil
  (a straight cable's fitted centre lies far away, a U winds about 180 deg);
- no vertex is higher than :data:`MAX_HEIGHT_M` (5 cm: the cable lies on the table or on
  itself where it crosses, nothing holds it up);
- no arm touches the cable (released).

The tangent's total turning (the sum of the angles between successive edges) is reported
(``tangent_turning_deg``), not judged: the limp chain's vertices kink (two edges folded back
on each other turn nearly 180 deg, either way), so that sum is noise on a laid cable.

Simplifications: MuJoCo 4's 1-D flex has stretching elasticity only, no bending
(``elastic2d``/``elastic3d`` are for 2-D and 3-D flexes; the composite cable and its plugin
are gone), so the cable is limp, a rope whose edges keep their length by the flex's own edge
constraint (``<edge equality="true"/>``, an equality between the flex's own vertices, the
scene's only one); it is thick (14 mm) so that the position-controlled pads squeeze it; its
contacts are a towel's (the stiffest the 2 ms step integrates, winning over the pads'); the
scene uses MuJoCo's ``discrete`` integrator (as a towel's). The teacher plans on the demo's
straight cable (the true one after the settle differs by a fraction of a millimetre). Its
parameters (radius, heights, arcs) were found by trying on the demo: with both halves laid
at once to 165 deg each the halves were pulled into chords (180-300 deg); laid one after the
other, the right arm holding its end meanwhile, 300-360 deg.

The right arm's half went to 180 deg until stop 28 (the teacher wound 324 deg, 24 deg over the
line, and the runtime's episodes missed by 4-10 deg on three seeds of five); laid to 210 deg
the teacher winds 365 deg. ``vlbc eval specs/coil_cable.yaml --trials 5 --setting id,ood``
(seeds 0-4, realistic, at stop 28's code): ID 5/5, OOD 4/5 against 3/5 and 1/5 with the 180
deg demo, 45-65 s wall per episode on the loaded 2-core machine (21-24 s simulated). See
docs/results.md ("This stop (stop 28)" and "Deformables: coil the cable").
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array, make_transform
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.props import cables
from vlbc.runtime.sim.props.cables import CABLES, CableShape
from vlbc.runtime.sim.scene import SceneElement, SceneSpec
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration
from vlbc.runtime.sim.tasks.demo_steps import DemoStep, Grip, Hold, MoveTo
from vlbc.runtime.sim.tasks.predicates import flex_touching_arms

MIN_WINDING_DEG = 300.0
MAX_COIL_RADIUS_M = 0.12
MAX_HEIGHT_M = 0.05
SETTLE_S = 1.0
TIME_LIMIT_S = 75.0  # over 3x the demo (23.8 s): room for repairs and retries
DEMO_XY_M = (0.0, 0.0)
DEMO_YAW_RAD = float(-np.pi / 2)  # quantile 0 on the robot's left (+y), quantile 1 on its right
TRIAL_CENTRE_XY_M = DEMO_XY_M

GRASP_TILT_RAD = float(np.deg2rad(30.0))
PAD_CLEARANCE_M = 0.001
LEAN_XY = {"left": (1.0, -1.0), "right": (1.0, 1.0)}  # forward and inwards, as a towel's pinches
GRASP_QUANTILE = {"left": 0.04, "right": 0.96}  # each arm pinches its end, this far along the cable
COIL_RADIUS_M = 0.045
ARC_DEG = {"left": (50.0, 100.0, 160.0, 220.0), "right": (50.0, 100.0, 150.0, 210.0)}
"""Each arm's waypoints on the coil, from the cable's middle (deg about its centre): the left arm
lays its half past the far point, the right one then lays its half over the left's end."""
HANG_FRACTION = 0.45  # each waypoint's height: this fraction of the cable still to lay
RETREAT_UP_M = 0.08
PARK_S = 1.5  # each arm, done, goes back to its home pose in this time


# --------------------------------------------------------------------------- the start states


def start_state(xy_m: tuple[float, float], yaw_rad: float) -> cables.Bend | None:
    """A trial's starting bend, drawn from its own placement (None: the demo's straight cable)."""
    if (xy_m, yaw_rad) == (DEMO_XY_M, DEMO_YAW_RAD):
        return None
    key = [round(abs(v) * 1e6) for v in (*xy_m, yaw_rad)]
    rng = np.random.default_rng(key)
    return cables.Bend(
        curvature_rad_m=float(rng.uniform(-2.0, 2.0)),
        wave_rad=float(rng.uniform(-0.35, 0.35)),
    )


def cable_with_start(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: CableShape) -> SceneElement:
    """The cable at its placement, with the trial's start state (:func:`start_state`)."""
    return cables.cable(name, xy_m, yaw_rad, shape, start_state(xy_m, yaw_rad))


CABLE = Prop(
    "cable",
    cable_with_start,
    CABLES,
    ("cable", "rope", "wire"),
    ObjectPlacement(DEMO_XY_M, DEMO_YAW_RAD),
    start=ObjectPlacement(TRIAL_CENTRE_XY_M, DEMO_YAW_RAD),
    approached_by="right",
)


# --------------------------------------------------------------------------- the success predicate


@dataclass(frozen=True)
class CoilState:
    """What the evaluator reads of the cable at the end: its vertices (n, 3) in order, the touching arms."""

    vertices_m: Array
    touching: tuple[str, ...]


def total_turning_deg(vertices_m: Array) -> float:
    """The signed total turning (deg) of the cable's tangent seen from above: the sum of the
    angles between its successive edges (a straight cable 0, a U 180, one loop 360). Reported,
    not judged: a limp cable's vertices kink (two edges folded back on each other turn nearly
    180 deg, either way), so the sum is noisy."""
    edges = np.diff(vertices_m[:, :2], axis=0)
    angles = np.arctan2(edges[:, 1], edges[:, 0])
    turns = (np.diff(angles) + np.pi) % (2.0 * np.pi) - np.pi
    return float(np.degrees(turns.sum()))


def coil_centre_m(vertices_m: Array) -> Array:
    """The centre (2,) of the circle that best fits the vertices seen from above (Kasa's linear
    least squares: x^2 + y^2 = 2 a x + 2 b y + c); far away for a straight cable."""
    x, y = vertices_m[:, 0], vertices_m[:, 1]
    A = np.column_stack([2.0 * x, 2.0 * y, np.ones_like(x)])
    solution, *_ = np.linalg.lstsq(A, x * x + y * y, rcond=None)
    return np.asarray(solution[:2])


def winding_deg(vertices_m: Array, centre_m: Array) -> float:
    """The signed angle (deg) the cable's vertices sweep about ``centre_m`` (2,), from its first
    to its last: 360 for one full coil around it."""
    d = vertices_m[:, :2] - centre_m
    angles = np.arctan2(d[:, 1], d[:, 0])
    steps_rad = (np.diff(angles) + np.pi) % (2.0 * np.pi) - np.pi
    return float(np.degrees(steps_rad.sum()))


def judge_coil(state: CoilState, shape: CableShape) -> Outcome:
    """The success predicate (see the module's docstring) on the cable's final vertices."""
    del shape  # the thresholds hold for every instance
    v = state.vertices_m
    centre = coil_centre_m(v)
    winding = abs(winding_deg(v, centre))
    radius = float(np.max(np.linalg.norm(v[:, :2] - centre, axis=1)))
    height = float(np.max(v[:, 2]))
    released = "released" if not state.touching else f"touched by the {' and '.join(state.touching)} arm"
    checks = {
        f"winds {winding:.0f} deg about its centre (min {MIN_WINDING_DEG:.0f})": winding >= MIN_WINDING_DEG,
        f"within {radius * 100:.1f} cm of it (max {MAX_COIL_RADIUS_M * 100:.0f})": radius
        <= MAX_COIL_RADIUS_M,
        f"highest vertex {height * 100:.1f} cm (max {MAX_HEIGHT_M * 100:.0f})": height <= MAX_HEIGHT_M,
        f"cable {released}": not state.touching,
    }
    ok = all(checks.values())
    reason = "; ".join(checks) if ok else "; ".join(k for k, v in checks.items() if not v)
    metrics = {
        "winding_deg": winding,
        "coil_radius_m": radius,
        "max_height_m": height,
        "tangent_turning_deg": abs(total_turning_deg(v)),
    }
    return Outcome(ok, ("coiled: " if ok else "not coiled: ") + reason, metrics)


# --------------------------------------------------------------------------- the teacher


def pad_depth_m(R: Array, pad_half_m: Array, open_half_m: float) -> float:
    """How far below the TCP the open pads' lowest corner lies for the tool orientation ``R``
    (3, 3), each pad ``open_half_m`` off the TCP along the closing direction."""
    hx, hy, hz = pad_half_m
    corners = [np.array([sx * hx, sy * (open_half_m + hy), hz]) for sx in (-1, 1) for sy in (-1, 1)]
    return float(-min((R @ c)[2] for c in corners))


def point_at(vertices_m: Array, quantile: float) -> tuple[Array, Array]:
    """The point (3,) at arc-length fraction ``quantile`` of a polyline (n, 3) and its unit tangent (2,)."""
    seg = np.linalg.norm(np.diff(vertices_m, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = quantile * s[-1]
    i = int(np.clip(np.searchsorted(s, target) - 1, 0, len(seg) - 1))
    t = (target - s[i]) / seg[i]
    point = (1 - t) * vertices_m[i] + t * vertices_m[i + 1]
    tangent = vertices_m[i + 1, :2] - vertices_m[i, :2]
    return point, tangent / np.linalg.norm(tangent)


def pinch_pose(point_m: Array, arm: str, pad_half_m: Array) -> Array:
    """A pinch (4, 4) of the cable at ``point_m`` by ``arm``: leaning :data:`GRASP_TILT_RAD`
    forward and inwards (:data:`LEAN_XY`), the fingers closing horizontally across the lean
    (the cable passes between the pads at a slant), the pads just above the table."""
    R = steps.leaning_grasp_rotation(np.asarray(LEAN_XY[arm]), GRASP_TILT_RAD)
    z = pad_depth_m(R, pad_half_m, 0.0) + PAD_CLEARANCE_M
    return make_transform(np.array([point_m[0], point_m[1], z]), R)


def coil_waypoints(
    middle_m: Array, tangent_xy: Array, arm: str, to_lay_m: float, z0_m: float, R: Array
) -> list[Array]:
    """One arm's carry (4, 4) poses: around its half of a circle of :data:`COIL_RADIUS_M` through
    the cable's middle ``middle_m``, tangent to it there, on the far side (+x) of it; each
    waypoint :data:`HANG_FRACTION` of the cable still to lay above the table (of ``to_lay_m``
    from the middle to the pinch), so that the hanging cable touches down on the circle."""
    normal = np.array([-tangent_xy[1], tangent_xy[0]])
    if normal[0] < 0:
        normal = -normal
    centre = middle_m[:2] + COIL_RADIUS_M * normal
    u0 = -normal  # from the centre to the middle
    side = 1.0 if arm == "left" else -1.0
    along = tangent_xy if float(np.dot(tangent_xy, [0.0, side])) > 0 else -tangent_xy  # towards the arm's end
    sense = 1.0 if (u0[0] * along[1] - u0[1] * along[0]) > 0 else -1.0
    poses = []
    for deg in ARC_DEG[arm]:
        phi = sense * np.deg2rad(deg)
        c, s = np.cos(phi), np.sin(phi)
        u = np.array([c * u0[0] - s * u0[1], s * u0[0] + c * u0[1]])
        hang = HANG_FRACTION * max(to_lay_m - COIL_RADIUS_M * np.deg2rad(deg), 0.0)
        poses.append(make_transform(np.array([*(centre + COIL_RADIUS_M * u), z0_m + hang]), R))
    return poses


def coil_demo_script(
    vertices_m: Array, pad_half_m: Array, park: Mapping[str, Array] | None = None
) -> list[DemoStep]:
    """The teacher's steps for the cable at ``vertices_m`` (n, 3), quantile 0 first: both arms
    pinch their ends; the left arm lifts its end and lays its half around a circle from the
    cable's middle outwards, past the far point, lets go and backs off, then the right arm lays
    its half over it. Each arm, done, goes to its ``park`` pose (4, 4) (if given: out of the head
    camera's view of the coil)."""
    middle, tangent = point_at(vertices_m, 0.5)
    length = float(np.sum(np.linalg.norm(np.diff(vertices_m, axis=0), axis=1)))
    grasp, carry = {}, {}
    for arm, q in GRASP_QUANTILE.items():
        p, _ = point_at(vertices_m, q)
        grasp[arm] = pinch_pose(p, arm, pad_half_m)
        R = grasp[arm][:3, :3]
        carry[arm] = coil_waypoints(middle, tangent, arm, abs(q - 0.5) * length, grasp[arm][2, 3], R)
    pregrasp = {arm: steps.backed_off(T[:3, 3], T[:3, :3], 0.08) for arm, T in grasp.items()}
    script: list[DemoStep] = [*steps.approach_and_grasp(pregrasp, grasp, 2.2, 1.4)]
    for arm in ("left", "right"):  # the other arm holds its end on the table meanwhile
        for i, T in enumerate(carry[arm]):
            script += [MoveTo({arm: T}, 1.2 if i == 0 else 0.8), Hold(0.3)]
        end = carry[arm][-1]
        script += [
            Grip({arm: False}, 0.8),
            *steps.move_and_hold({arm: steps.backed_off(end[:3, 3], end[:3, :3], RETREAT_UP_M)}, 1.0, 0.5),
        ]
        if park is not None:
            script += steps.move_and_hold({arm: park[arm]}, PARK_S, 0.5)
    return script


# --------------------------------------------------------------------------- the task


def _teacher(poses: Mapping[str, Array]) -> Sequence[DemoStep]:
    """The teacher's script for the demo's cable, straight where the demo placement puts it."""
    from vlbc.robots.description import load_robot
    from vlbc.runtime.motion.kinematics import ArmKinematics

    del poses
    robot = load_robot("p2")
    pad = np.asarray(robot.gripper.pad.half_m, float)
    park = {a: ArmKinematics(robot, a).fk(np.asarray(robot.arms[a].home_rad)) for a in robot.arms}
    at = CABLE.demo
    vertices = cables.flat_vertices_m(at.xy_m, at.yaw_rad, CABLE.variants.demo, None)
    return coil_demo_script(vertices, pad, park)


class CoilCableTask(DeclaredTask):
    """Lay the cable in a coil with both arms (see the module's docstring)."""

    declaration = TaskDeclaration(
        "coil_cable",
        (CABLE,),
        None,
        _teacher,
        time_limit_s=TIME_LIMIT_S,
        settle_s=SETTLE_S,
        jitter_m=0.04,
        jitter_yaw_rad=float(np.deg2rad(15.0)),
    )

    def build_scene(self, placement: Placement) -> SceneSpec:
        """The cable's scene, integrated with :data:`~vlbc.runtime.sim.props.cables.CABLE_INTEGRATOR`."""
        return SceneSpec(bodies=(CABLE.element(placement),), integrator=cables.CABLE_INTEGRATOR)

    def evaluate(self, sim: Simulation, placement: Placement) -> Outcome:
        """:func:`judge_coil` on the cable's vertices and contacts (read as the evaluator)."""
        with sim.privileged("evaluator"):
            state = CoilState(sim.flex_vertices_m("cable"), flex_touching_arms(sim, "cable"))
        return judge_coil(state, CABLE.shape(placement))


TASK = CoilCableTask
