"""One episode: a scene for a seed, the tree ticking at the control rate, a judged outcome.

The episode is the world's side of the robot boundary: it owns the
:class:`~vlbc.runtime.sim.physics.Simulation` (physics steps, the task's physics hook, the
interference injector, the success evaluator) and hands the tree only a
:class:`~vlbc.runtime.robot.io.RobotIO` over a
:class:`~vlbc.runtime.sim.robot.MujocoRobot`. Debugging tools watch it as
:class:`EpisodeObserver` s, called uniformly at its begin, every control sample, every
tick and its end.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Protocol

import numpy as np
import py_trees
from py_trees.common import Status

from vlbc.compiler.demo import Demo, load_demo
from vlbc.compiler.geometry import Array
from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import RobotDescription, RobotDescriptionError, load_robot
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.perception.demo_view import demo_observation
from vlbc.runtime.perception.grounder import Grounder
from vlbc.runtime.perception.stereo import StereoParams
from vlbc.runtime.robot.io import RobotIO
from vlbc.runtime.robot.protocol import CameraCalibration, Robot
from vlbc.runtime.sim.clutter import Clutter, clutter_rng, place_clutter
from vlbc.runtime.sim.faults import Fault, FaultEvent, make_fault
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.interference import Injector, InterferenceEvent, NoInterferenceError, Workspace
from vlbc.runtime.sim.lighting import lighting_for, noise_rng
from vlbc.runtime.sim.mask_errors import MaskErrorModel
from vlbc.runtime.sim.physics import Simulation, SimulationUnstableError
from vlbc.runtime.sim.robot import MujocoRobot
from vlbc.runtime.sim.tasks.base import Placement, Task
from vlbc.runtime.sim.tasks.registry import make_task, task_names
from vlbc.runtime.tree.builder import build_tree
from vlbc.runtime.tree.context import (
    ArmChoice,
    ClearanceTurn,
    Repair,
    RunOptions,
    RuntimeContext,
    demo_anchors,
    demo_footprint_modes,
    views_differ,
)
from vlbc.runtime.tree.leaves import EMPTY_GRASP_M
from vlbc.runtime.tree.replay import ReplayDemo

METHODS = ("vlbiman", "replay")
PERCEPTION_MODES = ("oracle", "realistic")
"""``oracle``: the renderer's exact depth and segmentation; ``realistic``: depth by stereo
matching of the rig's pair and masks degraded by a real segmenter's error model."""
GROUNDERS = ("sim", "florence2-sam2")
"""``sim``: the renderer's segmentation (with ``realistic`` perception's error model);
``florence2-sam2``: Florence-2 + SAM2 on the scene camera's RGB, weights from ``weights``."""
CAMERA = "scene"
ASIDE_STREAM = 0xA51DE
"""The stream of the simulated segmenter's errors on the objects a plan looks at besides its
skill's own (:meth:`~vlbc.runtime.sim.grounder.SimGrounder.aside`): drawn from the episode seed,
nothing from the episode's generator."""
SETTLE_BEFORE_S = 0.3


@dataclass(frozen=True)
class EpisodeConfig:
    """Everything that decides an episode besides the tree.

    ``robot`` names the platform the episode runs on (a file in ``robots/``); None runs it on
    the tree's own (the spec's) robot. Another robot runs the same tree and demo (``vlbc run
    --robot``): the demo's TCP poses are in the table frame both platforms share.
    """

    seed: int = 0
    setting: str = "id"
    interference: int = 0
    method: str = "vlbiman"
    options: RunOptions = field(default_factory=RunOptions)
    perception: str = "realistic"
    robot: str | None = None
    fault: str | None = None
    lighting: str = "normal"
    """The scene's illumination (:data:`~vlbc.runtime.sim.lighting.LIGHTINGS`), drawn from the seed."""
    grounder: str = "sim"
    weights: str | None = None
    """The ``florence2-sam2`` grounder's weights folder (a path: the config stays picklable)."""
    clutter: int = 0
    """Distractors set out around the task (``--clutter N``, :mod:`vlbc.runtime.sim.clutter`)."""


@dataclass(frozen=True)
class EpisodeResult:
    """The judged outcome of one episode.

    ``metrics`` are the quantities the task's success predicate measured
    (:attr:`~vlbc.runtime.sim.tasks.base.Outcome.metrics`, e.g. ``fraction_in_mug``); empty
    when nothing was judged (the physics diverged).
    """

    seed: int
    success: bool
    reason: str
    failure_class: str | None
    repairs: int
    wall_s: float
    sim_time_s: float
    tree_status: str
    failure: str | None
    repair_log: tuple[Repair, ...]
    interference_log: tuple[InterferenceEvent, ...]
    mask_errors: Mapping[str, int] = field(default_factory=dict)
    strikes_skipped: tuple[InterferenceEvent, ...] = ()
    metrics: Mapping[str, float] = field(default_factory=dict)
    fault_log: tuple[FaultEvent, ...] = ()
    arm_choice: ArmChoice | None = None
    clearance_turns: tuple[ClearanceTurn, ...] = ()
    diverged: bool = False
    """The physics diverged and MuJoCo reset the state: the scene is no longer the episode's."""

    @property
    def strikes(self) -> int:
        """Disturbances delivered (an object moved)."""
        return len(self.interference_log)

    def summary(self) -> dict[str, object]:
        """The JSON record of ``vlbc eval``."""
        return {
            "seed": self.seed,
            "success": bool(self.success),
            "reason": self.reason,
            "failure_class": self.failure_class,
            "repairs": self.repairs,
            "wall_s": round(self.wall_s, 2),
            "sim_time_s": round(self.sim_time_s, 2),
            "tree_status": self.tree_status,
            "failure": self.failure,
            "repair_log": [asdict(r) for r in self.repair_log],
            "strikes": self.strikes,
            "interference_log": [asdict(e) for e in self.interference_log],
            "strikes_skipped": [asdict(e) for e in self.strikes_skipped],
            "faults": [asdict(e) for e in self.fault_log],
            "clearance_turns": [asdict(t) for t in self.clearance_turns],
            **({"arm_choice": asdict(self.arm_choice)} if self.arm_choice is not None else {}),
            "mask_errors": dict(self.mask_errors),
            "metrics": {name: float(value) for name, value in self.metrics.items()},
        }


@dataclass(frozen=True)
class EpisodeStart:
    """What an observer learns when an episode begins (before the first tick).

    Attributes:
        tree_ir: the compiled tree.
        tree: the running behaviour tree (repairs swap subtrees inside it).
        config: seed, setting, interference, method and options.
        camera: the calibration of the camera the tree observes with.
        control_dt_s: the control period.
        kinematics: each arm's kinematic model (forward kinematics of the joint state).
    """

    tree_ir: TreeIR
    tree: py_trees.trees.BehaviourTree
    config: EpisodeConfig
    camera: CameraCalibration
    control_dt_s: float
    kinematics: Mapping[str, ArmKinematics]


@dataclass(frozen=True)
class TickReport:
    """What one tree tick left behind: the tree's statuses, and the episode's logs so far.

    Attributes:
        tree: the behaviour tree just ticked.
        t_s: the robot's clock at the tick.
        repairs: every repair so far.
        interference: every interference event so far.
    """

    tree: py_trees.trees.BehaviourTree
    t_s: float
    repairs: Sequence[Repair]
    interference: Sequence[InterferenceEvent]


class EpisodeObserver(Protocol):
    """Something that watches an episode (the trace, the video, their sinks).

    An observer sees what the robot perceives: the robot through the
    :class:`~vlbc.runtime.robot.protocol.Robot` protocol, the grounder's masks (it may wrap
    the grounder) and the tree; never the simulator. Subclass it to inherit no-op hooks.
    """

    def wrap_grounder(self, grounder: Grounder, tree_ir: TreeIR) -> Grounder:
        """The grounder the episode should use instead (to see every mask); the same one by default."""
        return grounder

    def begin(self, start: EpisodeStart) -> None:
        """The episode is set up; the tree is about to tick for the first time."""

    def on_sample(self, robot: Robot) -> None:
        """A control sample: the robot at a control instant, before the tree acts on it."""

    def after_tick(self, tick: TickReport) -> None:
        """The tree has ticked once."""

    def finish(self, result: EpisodeResult) -> None:
        """The episode ended and was judged (the last call on a finished episode)."""

    def close(self) -> None:
        """The episode was cut off by an exception: release what is held, without a result."""


@dataclass
class _Episode:
    tree_ir: TreeIR
    demo: Demo
    task: Task
    description: RobotDescription
    config: EpisodeConfig
    sim: Simulation
    robot: Robot
    ctx: RuntimeContext
    tree: py_trees.trees.BehaviourTree
    injector: Injector | None
    placement: Placement
    observers: tuple[EpisodeObserver, ...]
    grounder: SimGrounder
    fault: Fault | None = None
    t0_s: float = 0.0


def _setup(
    tree_ir: TreeIR, config: EpisodeConfig, demo: Demo | None, observers: tuple[EpisodeObserver, ...]
) -> _Episode:
    task = make_task(tree_ir.task)
    description = load_robot(config.robot or tree_ir.robot)
    check_arms(tree_ir, description)
    demo = demo if demo is not None else load_demo(Path(tree_ir.demo_path))
    rng = np.random.default_rng(config.seed)
    placement = task.sample_placement(rng, config.setting)
    clutter = (
        place_clutter(task, placement, description, config.clutter, clutter_rng(config.seed))
        if config.clutter
        else Clutter()
    )  # its own stream: the episode's draws stay those of an uncluttered episode
    scene = clutter.scene(task.build_scene(placement))
    sim = Simulation(description, scene, lighting_for(config.lighting, config.seed))
    return bind_episode(tree_ir, config, demo, observers, task, sim, placement, rng, clutter=clutter)


def bind_episode(
    tree_ir: TreeIR,
    config: EpisodeConfig,
    demo: Demo,
    observers: tuple[EpisodeObserver, ...],
    task: Task,
    sim: Simulation,
    placement: Placement,
    rng: np.random.Generator,
    approach_from_m: Mapping[str, Array] | None = None,
    clutter: Clutter | None = None,
) -> _Episode:
    """An episode on a built simulation: the robot, the grounder, a fresh tree, the injector.

    The episode's clock (its time limit, its simulated time) starts at the simulation's time
    now, so a consecutive evaluation binds each trial to the one simulation its trials share.

    Args:
        tree_ir: the compiled tree (a fresh behaviour tree is built from it).
        config: the episode's config.
        demo: the tree's demo.
        observers: watch the episode.
        task: the task (its predicate judges ``placement``).
        sim: the simulation, its objects at ``placement``.
        placement: where the objects were set out.
        rng: the episode's randomness, after the placement's draws (the grounder's and the
            injector's generators are its next draws).
        approach_from_m: per arm, the TCP position (3,) the injector counts its approach from
            (:class:`~vlbc.runtime.sim.interference.Injector`); None: the TCP at the start.
        clutter: the distractors in ``sim`` (the grounder's look-alike candidates); None: none.
    """
    description = sim.description
    stereo = StereoParams() if config.perception == "realistic" else None
    robot = MujocoRobot(sim, stereo=stereo, noise=sim.lighting.noise, noise_rng=noise_rng(config.seed))
    sim_grounder = SimGrounder(
        sim,
        task.labels,
        CAMERA,
        config.options.mask_noise_px,
        np.random.default_rng(rng.integers(2**32)),
        errors=MaskErrorModel() if stereo is not None else None,
        distractors=clutter.labels if clutter is not None else (),
        pick_rng=np.random.default_rng(clutter.pick_seed) if clutter is not None else None,
    )
    grounder: Grounder = sim_grounder if config.grounder == "sim" else _model_grounder(config)
    aside = (
        sim_grounder.aside(np.random.default_rng((config.seed, ASIDE_STREAM)))
        if config.grounder == "sim"
        else grounder
    )
    for observer in observers:
        grounder = observer.wrap_grounder(grounder, tree_ir)
    demo_view = demo_observation(demo.frame0, stereo, tree_ir.demo_path)
    footprint_from = demo_footprint_modes(tree_ir, demo, demo_view)
    other_view = views_differ(demo_view.T_world_cam, robot.calibration(CAMERA).T_world_cam)
    ctx = RuntimeContext(
        # a model grounder, and the sim grounder judging look-alikes, look at the frame's colours
        io=RobotIO(
            robot,
            grounder,
            CAMERA,
            with_rgb=config.grounder != "sim" or config.clutter > 0,
            aside_grounder=aside,
        ),
        tree=tree_ir,
        description=description,
        kinematics={a: ArmKinematics(description, a) for a in description.arms},
        demo_anchors=demo_anchors(tree_ir, demo, demo_view, footprint_from, other_view),
        options=config.options,
        footprint_from=footprint_from,
        view_independent=other_view,
    )
    if config.method == "replay":
        py_trees.blackboard.Blackboard.clear()
        tree = py_trees.trees.BehaviourTree(ReplayDemo(ctx, demo))
    else:
        tree = build_tree(ctx)
    injector = _injector(task, config, placement, rng, approach_from_m) if config.interference > 0 else None
    fault = (
        _fault(task, config, description, rng) if config.fault else None
    )  # drawn last: no fault, same seeds
    return _Episode(
        tree_ir,
        demo,
        task,
        description,
        config,
        sim,
        robot,
        ctx,
        tree,
        injector,
        placement,
        observers,
        sim_grounder,
        fault,
        sim.time_s,
    )


def _model_grounder(config: EpisodeConfig) -> Grounder:
    """The ``florence2-sam2`` grounder of ``config.weights`` (loaded once per process and folder).

    Raises:
        MissingToolError: the ``grounder`` extra is not installed.
        GrounderWeightsError: no weights folder, or one the models cannot load.
    """
    from vlbc.runtime.perception.florence_sam import GrounderWeightsError, load_cached_grounder

    if config.weights is None:
        raise GrounderWeightsError("", "--grounder florence2-sam2 needs --weights DIR")
    return load_cached_grounder(config.weights)


def check_arms(tree_ir: TreeIR, description: RobotDescription) -> None:
    """Refuse a platform that lacks an arm the tree moves (a tree run on another robot).

    Raises:
        RobotDescriptionError: naming the first skill that moves a missing arm, and the arms there are.
    """
    for skill in tree_ir.skills:
        missing = [arm for arm in skill.arms if arm not in description.arms]
        if missing:
            raise RobotDescriptionError(
                description.name,
                f"has no {missing[0]} arm, which skill '{skill.name}' of task {tree_ir.task} moves",
                sorted(description.arms),
            )


def _injector(
    task: Task,
    config: EpisodeConfig,
    placement: Placement,
    rng: np.random.Generator,
    approach_from_m: Mapping[str, Array] | None = None,
) -> Injector:
    """The interference of ``config`` for ``task``'s trial at ``placement``; its generator is the
    episode's next draw."""
    if not task.interference:
        capable = [name for name in task_names() if make_task(name).interference]
        raise NoInterferenceError(task.name, capable)
    specs, centres = task.interference_at(placement)
    workspaces = {s.body: Workspace.around(centres[s.body], task.jitter_m) for s in specs}
    return Injector(
        specs, np.random.default_rng(rng.integers(2**32)), config.interference, workspaces, approach_from_m
    )


def _fault(
    task: Task, config: EpisodeConfig, description: RobotDescription, rng: np.random.Generator
) -> Fault:
    """The fault of ``config`` (``--fault``); its generator is the episode's next draw."""
    assert config.fault is not None
    bodies = [label.body for label in task.labels]
    return make_fault(config.fault, bodies, description.arms, np.random.default_rng(rng.integers(2**32)))


def run_episode(
    tree_ir: TreeIR,
    config: EpisodeConfig,
    demo: Demo | None = None,
    observers: Sequence[EpisodeObserver] = (),
) -> EpisodeResult:
    """Run one episode in simulation and judge it from the final sim state.

    Args:
        tree_ir: the compiled tree.
        config: seed, setting, interference, method and options.
        demo: the demo (loaded from the tree's demo path when None).
        observers: watch the episode (``vlbc run --trace/--video/--rerun``), called in order.
    """
    wall0 = time.perf_counter()
    ep = _setup(tree_ir, config, demo, tuple(observers))
    try:
        start = EpisodeStart(
            tree_ir,
            ep.tree,
            config,
            ep.robot.calibration(CAMERA),
            ep.description.control_period_s,
            ep.ctx.kinematics,
        )
        for observer in ep.observers:
            observer.begin(start)
        result = play_episode(ep, wall0)
    except BaseException:
        for observer in ep.observers:
            observer.close()  # what was recorded stays readable, without a result line
        raise
    finally:
        ep.sim.close()
    for observer in ep.observers:
        observer.finish(result)
    return result


def play_episode(ep: _Episode, wall0: float) -> EpisodeResult:
    """Tick the tree to its end, let the scene settle, judge; a diverged simulation is a failure.

    Args:
        ep: the bound episode (:func:`bind_episode`).
        wall0: the wall clock (``time.perf_counter``) its wall time counts from.
    """
    try:
        ep.sim.step(SETTLE_BEFORE_S)
        status = _tick_until_done(ep)
        _settle(ep)
    except SimulationUnstableError as exc:
        return _diverged(ep, exc, wall0)
    return _judge(ep, status, wall0)


def _diverged(ep: _Episode, exc: SimulationUnstableError, wall0: float) -> EpisodeResult:
    """An episode whose physics diverged: failed as ``simulation/instability``, nothing judged."""
    failure = str(ep.ctx.failures[0]) if ep.ctx.failures else None
    reason = str(exc) if failure is None else f"{failure}; {exc}"
    status = ep.tree.root.status.name
    result = _result(
        ep, False, reason, "simulation/instability", status, str(exc), exc.time_s - ep.t0_s, wall0
    )
    return replace(result, diverged=True)


def _judge(ep: _Episode, status: Status, wall0: float) -> EpisodeResult:
    outcome = ep.task.evaluate(ep.sim, ep.placement)
    failure = str(ep.ctx.failures[0]) if ep.ctx.failures else None
    if status == Status.RUNNING:
        failure = failure or f"time limit: the tree was still running after {ep.task.time_limit_s:.0f} s"
    reason = outcome.reason if failure is None else f"{failure}; {outcome.reason}"
    failure_class = None if outcome.success else classify_failure(ep, status)
    success = bool(outcome.success)
    sim_time_s = ep.sim.time_s - ep.t0_s
    result = _result(ep, success, reason, failure_class, status.name, failure, sim_time_s, wall0)
    return replace(result, metrics={name: float(value) for name, value in outcome.metrics.items()})


def _result(
    ep: _Episode,
    success: bool,
    reason: str,
    failure_class: str | None,
    tree_status: str,
    failure: str | None,
    sim_time_s: float,
    wall0: float,
) -> EpisodeResult:
    return EpisodeResult(
        seed=ep.config.seed,
        success=success,
        reason=reason,
        failure_class=failure_class,
        repairs=len(ep.ctx.repairs),
        wall_s=time.perf_counter() - wall0,
        sim_time_s=sim_time_s,
        tree_status=tree_status,
        failure=failure,
        repair_log=tuple(ep.ctx.repairs),
        interference_log=tuple(ep.injector.events) if ep.injector else (),
        strikes_skipped=tuple(ep.injector.skipped) if ep.injector else (),
        fault_log=tuple(ep.fault.events) if ep.fault else (),
        arm_choice=ep.ctx.arm_choice,
        clearance_turns=tuple(ep.ctx.clearance_turns),
        mask_errors={k: v for k, v in sorted(ep.grounder.events.items()) if k != "boundary"},
    )


def classify_failure(ep: _Episode, status: Status) -> str:
    """One of :data:`~vlbc.runtime.tree.context.FAILURE_CLASSES` for a failed episode.

    A leaf failure gives its own class (a both-arm skill's execution failure counts as
    dual-arm coordination); after an interference or a fault the failure is one of recovery; a
    tree that ran to the end but missed the goal failed in execution (coordination when
    its last skill moves both arms). A failed episode in which the grounder returned a
    look-alike's segment (``wrong_pick``, ``--clutter``) failed in perception.
    """
    if ep.grounder.events.get("wrong_pick", 0) > 0:
        return "perception"  # the grounder returned a look-alike's segment (``--clutter``)
    disturbed = (ep.injector is not None and bool(ep.injector.events)) or (
        ep.fault is not None and bool(ep.fault.events)
    )
    if ep.ctx.failures:
        first = ep.ctx.failures[0]
        if disturbed and first.failure_class != "planning/IK":
            return "recovery"
        if first.failure_class.startswith("execution") and len(first.arms) > 1:
            return "dual-arm coordination"
        return first.failure_class
    if disturbed:
        return "recovery"
    empty_hand = any(
        float(np.sum(ep.robot.finger_positions_m(a))) < EMPTY_GRASP_M for a in ep.description.arms
    )
    if status == Status.RUNNING or empty_hand:
        return "execution/grasp"
    last = ep.tree_ir.skills[-1]
    return "dual-arm coordination" if len(last.arms) > 1 else "execution/grasp"


def _tick_until_done(ep: _Episode) -> Status:
    period = ep.description.control_period_s
    while ep.sim.time_s - ep.t0_s < ep.task.time_limit_s:
        _sample(ep)
        ep.tree.tick()
        status = ep.tree.root.status
        events = ep.injector.events if ep.injector else ()
        report = TickReport(ep.tree, ep.sim.time_s, ep.ctx.repairs, events)
        for observer in ep.observers:
            observer.after_tick(report)
        if status in (Status.SUCCESS, Status.FAILURE):
            return status
        if ep.injector is not None:
            ep.injector.update(ep.sim)
        if ep.fault is not None:
            ep.fault.update(ep.sim)
        ep.task.physics_hook(ep.sim)
        ep.sim.step(period)
    return Status.RUNNING


def _settle(ep: _Episode) -> None:
    period = ep.description.control_period_s
    for _ in range(round(ep.task.settle_s / period)):
        ep.task.physics_hook(ep.sim)
        _sample(ep)
        ep.sim.step(period)


def _sample(ep: _Episode) -> None:
    for observer in ep.observers:
        observer.on_sample(ep.robot)
