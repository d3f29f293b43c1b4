"""The demo recorder: a scripted teacher performs a task once and records it.

It stands in for the human demonstrator, so it may read object poses (the
``demo_recorder`` privilege) to script its motions. What it records is what a
real rig records: both TCP poses from the robot's own joint state, both gripper
states and finger openings at 10 FPS, and the first camera frame with the grounder's masks. Nothing
in ``vlbc run`` or ``vlbc eval`` calls it.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from vlbc.compiler.demo import Demo, DemoObservation
from vlbc.compiler.geometry import Array, make_transform, matrix_to_quat, quat_slerp, quat_to_matrix
from vlbc.robots.description import RobotDescription
from vlbc.runtime.motion.kinematics import ArmKinematics
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import Outcome, Task
from vlbc.runtime.sim.tasks.demo_steps import DemoScript, DemoStep, Grip, MoveTo

DEMO_FPS = 10.0


def min_jerk(s: float) -> float:
    """Min-jerk time scaling of ``s`` in [0, 1]."""
    return s**3 * (10 - 15 * s + 6 * s * s)


def interpolate_pose(T_a: Array, T_b: Array, s: float) -> Array:
    """Pose between ``T_a`` and ``T_b`` at fraction ``s`` (linear position, slerp rotation)."""
    q = quat_slerp(matrix_to_quat(T_a[:3, :3]), matrix_to_quat(T_b[:3, :3]), s)
    return make_transform((1 - s) * T_a[:3, 3] + s * T_b[:3, 3], quat_to_matrix(q))


@dataclass
class _Recorder:
    sim: Simulation
    task: Task
    kinematics: Mapping[str, ArmKinematics]
    period_s: float
    frames: list[tuple[float, dict[str, Array], dict[str, bool], dict[str, float]]] = field(
        default_factory=list
    )
    closed: dict[str, bool] = field(default_factory=lambda: {"left": False, "right": False})
    q_cmd: dict[str, Array] = field(default_factory=dict)
    next_frame_s: float = 0.0

    def tick(self) -> None:
        self.task.physics_hook(self.sim)
        self.sim.step(self.period_s)
        if self.sim.time_s + 1e-9 >= self.next_frame_s:
            poses = {a: k.fk(self.sim.arm_q(a)) for a, k in self.kinematics.items()}
            openings = {a: self._opening_m(a) for a in self.kinematics}
            self.frames.append((self.sim.time_s, poses, dict(self.closed), openings))
            self.next_frame_s += 1.0 / DEMO_FPS

    def _opening_m(self, arm: str) -> float:
        """How far apart the fingers stand (the sum of both strokes; never below 0)."""
        return max(0.0, float(np.sum(self.sim.finger_positions_m(arm))))

    def run(self, step: DemoStep) -> None:
        if isinstance(step, MoveTo):
            self._move(step)
        elif isinstance(step, Grip):
            for arm, closed in step.closed.items():
                self.sim.set_gripper(arm, closed)
                self.closed[arm] = closed
            self._hold(step.duration_s)
        else:
            self._hold(step.duration_s)

    def _hold(self, duration_s: float) -> None:
        for _ in range(round(duration_s / self.period_s)):
            self.tick()

    def _move(self, step: MoveTo) -> None:
        starts = {a: self.kinematics[a].fk(self.q_cmd[a]) for a in step.goals}
        n = max(1, round(step.duration_s / self.period_s))
        for i in range(1, n + 1):
            s = min_jerk(i / n)
            for arm, goal in step.goals.items():
                T = interpolate_pose(starts[arm], goal, s)
                self.q_cmd[arm] = self.kinematics[arm].ik(T, self.q_cmd[arm], restarts=0).q_rad
                self.sim.command_arm(arm, self.q_cmd[arm])
            self.tick()


@dataclass(frozen=True)
class JudgedDemo:
    """A recorded demo and the task's verdict on the teacher's own run.

    Attributes:
        demo: the recorded demonstration.
        outcome: the task's success predicate on the demo scene once the teacher finished
            and the scene settled, as an episode is judged.
    """

    demo: Demo
    outcome: Outcome


def record_demo(task: Task, description: RobotDescription, script: DemoScript, camera: str = "scene") -> Demo:
    """Perform ``script`` in the task's canonical scene and record it.

    Args:
        task: the simulated task (its demo placement is used).
        description: the robot.
        script: builds the teacher's steps from the objects' true poses.
        camera: the camera whose first frame is stored.

    Returns:
        The recorded demonstration.
    """
    with _demo_scene(task, description) as sim:
        return _perform(sim, task, description, script, camera)


def record_judged_demo(
    task: Task, description: RobotDescription, script: DemoScript, camera: str = "scene"
) -> JudgedDemo:
    """:func:`record_demo`, then judge the teacher's run with the task's success predicate.

    After the script the scene settles for the task's ``settle_s`` (its physics hook running,
    the arms holding their last command), then ``task.evaluate`` judges the demo placement,
    as an episode is judged. The recorded demo is the one :func:`record_demo` records.

    Args:
        task: the simulated task (its demo placement is used).
        description: the robot.
        script: builds the teacher's steps from the objects' true poses.
        camera: the camera whose first frame is stored.

    Returns:
        The demonstration and the verdict on it.
    """
    with _demo_scene(task, description) as sim:
        demo = _perform(sim, task, description, script, camera)
        _settle(sim, task, description.control_period_s)
        return JudgedDemo(demo, task.evaluate(sim, task.demo_placement()))


@contextmanager
def _demo_scene(task: Task, description: RobotDescription) -> Iterator[Simulation]:
    """The task's canonical demo scene, closed on leaving."""
    sim = Simulation(description, task.build_scene(task.demo_placement()))
    try:
        yield sim
    finally:
        sim.close()


def _perform(
    sim: Simulation, task: Task, description: RobotDescription, script: DemoScript, camera: str
) -> Demo:
    """The teacher performs ``script`` in ``sim`` (the task's demo scene, just built) and is recorded."""
    sim.step(0.5)  # let the scene settle before the demo starts
    kin = {a: ArmKinematics(description, a) for a in description.arms}
    frame0 = _first_frame(sim, task, camera)
    with sim.privileged("demo_recorder"):
        poses = {label.body: sim.object_pose(label.body) for label in task.labels}
    rec = _Recorder(sim, task, kin, description.control_period_s, next_frame_s=sim.time_s)
    rec.q_cmd = {a: sim.arm_q(a) for a in kin}
    for step in script(poses):
        rec.run(step)
    return _to_demo(task, description, rec, frame0)


def _settle(sim: Simulation, task: Task, period_s: float) -> None:
    """Let the scene settle for the task's ``settle_s`` before it is judged (no frames recorded)."""
    for _ in range(round(task.settle_s / period_s)):
        task.physics_hook(sim)
        sim.step(period_s)


def _first_frame(sim: Simulation, task: Task, camera: str) -> DemoObservation:
    """The camera's first frame, its masks, and its stereo partner's image when it has one."""
    obs = sim.observe(camera, with_rgb=True)
    grounder = SimGrounder(sim, task.labels, camera)
    masks = {lab.body: grounder.ground(lab.words[0], obs) for lab in task.labels}
    assert obs.rgb is not None
    pair = sim.description.stereo_partner(camera)
    return DemoObservation(
        rgb=obs.rgb,
        depth_m=obs.depth_m,
        masks=masks,
        K=obs.K,
        T_world_cam=obs.T_world_cam,
        right_rgb=None if pair is None else sim.render_rgb(pair[0].name),
        stereo_baseline_m=None if pair is None else pair[1],
    )


def _to_demo(task: Task, description: RobotDescription, rec: _Recorder, frame0: DemoObservation) -> Demo:
    t0 = rec.frames[0][0]
    arms = tuple(description.arms)
    return Demo(
        task=task.name,
        robot=description.name,
        fps=DEMO_FPS,
        t_s=np.array([f[0] - t0 for f in rec.frames]),
        ee_pos_m={a: np.array([f[1][a][:3, 3] for f in rec.frames]) for a in arms},
        ee_quat_wxyz={a: np.array([matrix_to_quat(f[1][a][:3, :3]) for f in rec.frames]) for a in arms},
        gripper_closed={a: np.array([f[2][a] for f in rec.frames]) for a in arms},
        frame0=frame0,
        gripper_opening_m={a: np.array([f[3][a] for f in rec.frames]) for a in arms},
    )
