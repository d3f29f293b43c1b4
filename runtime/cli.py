"""The ``vlbc`` command line: compile, run, eval, table, show, fmt, check, view, schema, demo.

Exit codes: 0 the task succeeded (eval: it ran; demo record: the teacher's run succeeded),
1 the task failed, 2 bad input.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import io
import json
import logging
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.outputs import check_output_path, write_atomic
from vlbc.compiler.tree_ir import LAST_TREE, STATE_DIR

if TYPE_CHECKING:
    from py_trees.behaviour import Behaviour

    from vlbc.compiler.tree_ir import TreeIR
    from vlbc.runtime.debug.anchor_images import AnchorImages
    from vlbc.runtime.debug.trace import TraceRecorder
    from vlbc.runtime.debug.video import VideoRecorder
    from vlbc.runtime.evaluation.episode import EpisodeConfig, EpisodeResult, EpisodeStart, TickReport
    from vlbc.runtime.perception.grounder import Grounder
    from vlbc.runtime.robot.protocol import Robot
    from vlbc.runtime.tree.context import ArmChoice, RunOptions

EXIT_OK, EXIT_TASK_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_INTERRUPTED = 130
DEFAULT_TRIALS = 25
"""``vlbc eval``'s episodes per cell without ``--trials``."""
"""Ctrl-C: the shell's 128 + SIGINT."""


class NoSpecsError(VlbcError):
    """``vlbc eval`` was given a folder without any ``*.yaml`` spec.

    Args:
        folder: the folder.
    """

    def __init__(self, folder: str) -> None:
        self.folder = folder
        super().__init__(
            f"{folder}: no task spec (*.yaml) in this folder; give spec files or a folder of specs"
        )


def _cmd_compile(args: argparse.Namespace) -> int:
    from vlbc.compiler.compile import compile_spec
    from vlbc.compiler.display import render_unicode
    from vlbc.compiler.spec_loader import load_spec
    from vlbc.compiler.tree_ir import save_tree

    if args.output:
        check_output_path(args.output)
    tree = compile_spec(load_spec(args.spec))
    out = Path(args.output) if args.output else STATE_DIR / f"{tree.task}.tree.json"
    save_tree(tree, out)
    write_atomic(LAST_TREE, str(out.resolve()))
    for warning in tree.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(render_unicode(tree))
    print(f"wrote {out}")
    return EXIT_OK


def _tree(arg: str | None) -> TreeIR:
    """The tree file ``arg`` (default: the last one compiled here), or a spec compiled on the fly."""
    from vlbc.compiler.tree_ir import SPEC_SUFFIXES, load_tree, resolve_tree_path

    path = resolve_tree_path(arg)
    if path.suffix not in SPEC_SUFFIXES:
        return load_tree(path)
    from vlbc.compiler.compile import compile_spec
    from vlbc.compiler.spec_loader import load_spec

    tree = compile_spec(load_spec(path))
    print(f"compiled {path} (not saved; `vlbc compile {path}` writes the tree)", flush=True)
    return tree


def _options(args: argparse.Namespace) -> RunOptions:
    from vlbc.runtime.tree.context import RunOptions

    return RunOptions(
        closed_loop=not args.no_closed_loop,
        repair=not args.no_repair,
        grasp_retries=0 if args.no_recovery else args.grasp_retries,
        interpolation_n=args.n,
        collision_compensation=not args.no_collision_compensation,
        state_aware=not args.no_state_aware,
        mask_noise_px=args.mask_noise,
    )


def _robot(args: argparse.Namespace) -> str | None:
    """The ``--robot`` of ``vlbc run|eval`` (None: the tree's own), checked to be a shipped robot.

    Raises:
        RobotDescriptionError: no such robot description (naming the shipped ones).
    """
    if args.robot is None:
        return None
    from vlbc.robots.description import load_robot

    return load_robot(args.robot).name


def _config(args: argparse.Namespace, seed: int) -> EpisodeConfig:
    from vlbc.runtime.evaluation.episode import EpisodeConfig

    return EpisodeConfig(
        seed=seed,
        setting=args.setting,
        interference=args.interference,
        method=args.method,
        options=_options(args),
        perception=args.perception,
        robot=_robot(args),
        fault=_fault(args),
        lighting=_lighting(args),
        grounder=_grounder(args),
        weights=str(Path(args.weights).resolve()) if args.weights else None,
        clutter=_clutter(args),
    )


def _lighting(args: argparse.Namespace) -> str:
    """The ``--lighting`` of ``vlbc run|eval``, checked to be a known condition.

    Raises:
        UnknownLightingError: not one of the lighting conditions (naming them).
    """
    from vlbc.runtime.sim.lighting import LIGHTINGS, UnknownLightingError

    if args.lighting not in LIGHTINGS:
        raise UnknownLightingError(args.lighting)
    return str(args.lighting)


def _grounder(args: argparse.Namespace) -> str:
    """The ``--grounder`` of ``vlbc run|eval``; for ``florence2-sam2`` its models, loaded now.

    A missing extra or weights folder is reported before any episode runs.

    Raises:
        UsageError: no such grounder.
        MissingToolError: the ``grounder`` extra is not installed (naming the pip command).
        GrounderWeightsError: no ``--weights`` folder, or one missing a file the models need.
    """
    from vlbc.compiler.errors import UsageError
    from vlbc.runtime.evaluation.episode import GROUNDERS

    name = str(args.grounder)
    if name not in GROUNDERS:
        raise UsageError("--grounder", name, GROUNDERS)
    if name == "sim":
        return name
    from vlbc.runtime.perception.florence_sam import (
        GrounderWeightsError,
        load_cached_grounder,
        require_grounder_extra,
    )

    require_grounder_extra()
    if args.weights is None:
        raise GrounderWeightsError("", "--grounder florence2-sam2 needs --weights DIR")
    load_cached_grounder(str(Path(args.weights).resolve()))
    return name


def _clutter(args: argparse.Namespace) -> int:
    """The ``--clutter`` of ``vlbc run|eval``, checked to be 0..8.

    Raises:
        ClutterError: out of range (naming the range).
    """
    from vlbc.runtime.sim.clutter import check_count

    return check_count(int(args.clutter))


def _fault(args: argparse.Namespace) -> str | None:
    """The ``--fault`` of ``vlbc run|eval``, checked to be a known fault (None: no fault).

    Raises:
        UnknownFaultError: not one of the faults (naming them).
    """
    if args.fault is None:
        return None
    from vlbc.runtime.sim.faults import FAULTS, UnknownFaultError

    if args.fault not in FAULTS:
        raise UnknownFaultError(args.fault)
    return str(args.fault)


def _cmd_run(args: argparse.Namespace) -> int:
    from vlbc.runtime.evaluation.episode import METHODS, PERCEPTION_MODES, EpisodeObserver, run_episode
    from vlbc.runtime.evaluation.evaluate import check_cell, run_record
    from vlbc.runtime.sim.tasks.base import SETTINGS

    if args.rerun:
        from vlbc.runtime.debug.rerun_log import require_rerun

        require_rerun()  # a missing extra is reported before anything is loaded
    for path in (args.video, args.trace, args.rerun, args.json):
        if path:
            check_output_path(path)
    if args.anchor_images:
        check_output_path(Path(args.anchor_images) / "picture.png")
    _choices(args.setting, SETTINGS, "--setting")
    _choices(args.method, METHODS, "--method")
    _choices(args.perception, PERCEPTION_MODES, "--perception")
    tree = _tree(args.tree)
    check_cell(tree.task, _config(args, args.seed))
    video, trace = _debug_observers(args)
    arms = _ArmChoiceWatcher()
    anchor_images = _anchor_images(args)
    observers: list[EpisodeObserver] = [o for o in (trace, video, arms, anchor_images) if o is not None]
    config = _config(args, args.seed)
    on_robot = f" on robot {config.robot}" if config.robot else ""
    on_robot += f", {config.lighting} lighting" if config.lighting != "normal" else ""
    print(
        f"running {tree.task}{on_robot} (seed {args.seed}, setting {args.setting}, method {args.method}) ...",
        flush=True,
    )
    result = run_episode(tree, config, observers=observers)
    if arms.choice is not None:
        print(f"arm: {arms.choice.describe()}")
    for event in result.interference_log:
        offset = [round(v, 3) for v in event.offset_m]
        print(f"interference at {event.time_s:.2f} s: {event.body} moved by {offset} m")
    for event in result.strikes_skipped:
        print(f"interference at {event.time_s:.2f} s on {event.body} skipped: {event.skipped}")
    for fault in result.fault_log:
        what = (
            "shoved once the {} gripper let it go"
            if fault.fault == "misplace"
            else "slipped in the {} gripper"
        )
        print(f"fault at {fault.t_s:.2f} s: {fault.body} {what.format(fault.arm)}")
    for rep in result.repair_log:
        moved = f"anchor moved {rep.deviation_m * 1000:.0f} mm"
        print(f"repair at {rep.time_s:.2f} s: {rep.skill} rebuilt ({rep.cause}), {moved}")
    if video is not None:
        print(f"wrote {video.path} ({video.write()} frames)")
    if trace is not None and trace.path is not None:
        print(f"wrote {trace.path} ({trace.n_records} records; `vlbc view {trace.path}` replays it)")
    if args.rerun:
        print(f"wrote {args.rerun} (a Rerun recording; `rerun {args.rerun}` opens it)")
    if anchor_images is not None:
        print(f"wrote {len(anchor_images.written)} anchor picture(s) into {anchor_images.folder}")
    _write(args.json, json.dumps(run_record(tree.task, config, result), indent=1))
    verdict = "SUCCESS" if result.success else "FAILURE"
    print(f"{verdict}: {result.reason} [{result.sim_time_s:.1f} s simulated, {result.wall_s:.1f} s wall]")
    return EXIT_OK if result.success else EXIT_TASK_FAILED


class _ArmChoiceWatcher:
    """Keeps the running tree, to read an ``arm: either`` tree's arm choice off it at the end."""

    def __init__(self) -> None:
        self.root: Behaviour | None = None

    def wrap_grounder(self, grounder: Grounder, tree_ir: TreeIR) -> Grounder:
        return grounder

    def begin(self, start: EpisodeStart) -> None:
        self.root = start.tree.root

    def on_sample(self, robot: Robot) -> None:
        pass

    def after_tick(self, tick: TickReport) -> None:
        pass

    def finish(self, result: EpisodeResult) -> None:
        pass

    def close(self) -> None:
        pass

    @property
    def choice(self) -> ArmChoice | None:
        """The arm the tree picked (None: it names its arms, or it stopped before choosing)."""
        from vlbc.runtime.tree.either import arm_choice_of

        return None if self.root is None else arm_choice_of(self.root)


def _anchor_images(args: argparse.Namespace) -> AnchorImages | None:
    """The anchor-picture writer ``vlbc run --anchor-images DIR`` asked for (its module loads only then)."""
    if not args.anchor_images:
        return None
    from vlbc.runtime.debug.anchor_images import AnchorImages

    return AnchorImages(Path(args.anchor_images))


def _debug_observers(args: argparse.Namespace) -> tuple[VideoRecorder | None, TraceRecorder | None]:
    """The video and trace recorders ``vlbc run`` was asked for; their modules load only when asked."""
    video = trace = None
    if args.video:
        from vlbc.runtime.debug.video import VideoRecorder

        video = VideoRecorder(Path(args.video))
    if args.trace or args.rerun:
        from vlbc.runtime.debug.trace import TraceRecorder, TraceSink

        sinks: list[TraceSink] = []
        if args.rerun:
            from vlbc.runtime.debug.rerun_log import RerunSink

            sinks.append(RerunSink(Path(args.rerun)))
        trace = TraceRecorder(Path(args.trace) if args.trace else None, sinks=sinks)
    return video, trace


def _spec_files(targets: Sequence[str]) -> list[Path]:
    files: list[Path] = []
    for target in targets:
        path = Path(target)
        if path.is_dir():
            found = sorted(path.glob("*.yaml"))
            if not found:
                raise NoSpecsError(target)
            files.extend(found)
        else:
            files.append(path)
    return files


def _stream_path(args: argparse.Namespace) -> Path:
    """Where ``vlbc eval`` streams its finished episodes (``--episodes``, else beside ``--json``)."""
    from vlbc.runtime.evaluation.evaluate import stream_path_for

    if args.episodes:
        return Path(args.episodes)
    return stream_path_for(Path(args.json) if args.json else STATE_DIR / "eval.json")


def _cmd_eval(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from vlbc.compiler.compile import compile_spec
    from vlbc.compiler.spec_loader import load_spec
    from vlbc.runtime.evaluation.episode import METHODS, PERCEPTION_MODES
    from vlbc.runtime.evaluation.evaluate import EvalInterruptedError, check_cell, eval_json, evaluate_many
    from vlbc.runtime.sim.tasks.base import SETTINGS

    stream = _stream_path(args)
    for path in (args.json, args.csv, args.markdown, stream):
        if path:
            check_output_path(path)
    perceptions = _choices(args.perception, PERCEPTION_MODES, "--perception")
    methods = _choices(args.method, METHODS, "--method")
    settings = _choices(args.setting, SETTINGS, "--setting")
    spec_files = _spec_files(args.spec)
    _check_cluster_arguments(args)
    if args.consecutive is not None:
        return _cmd_eval_consecutive(
            args, spec_files, len(perceptions) * len(methods) * len(settings), stream
        )
    if args.plot:
        from vlbc.runtime.evaluation.consecutive import PlotWithoutConsecutiveError

        raise PlotWithoutConsecutiveError(args.plot)
    trees = [compile_spec(load_spec(p)) for p in spec_files]
    base = _config(args, args.seed)
    groups = [
        (tree, replace(base, setting=setting, method=method, perception=perception))
        for tree in trees
        for perception in perceptions
        for method in methods
        for setting in settings
    ]
    for tree, config in groups:
        check_cell(tree.task, config)
    progress = "none" if args.quiet else "bar" if sys.stderr.isatty() else "lines"
    print(f"streaming each finished episode to {stream}", flush=True)
    t0 = time.perf_counter()
    try:
        reports = evaluate_many(
            groups,
            DEFAULT_TRIALS if args.trials is None else args.trials,
            workers=args.workers,
            progress=progress,
            stream=stream,
            resume=args.resume,
            cluster=args.cluster,
        )
    except EvalInterruptedError as exc:
        print(f"error: {exc}", file=sys.stderr)
        for path in (args.json, args.csv, args.markdown):
            if path and Path(path).exists():
                print(f"note: {path} is from an earlier run, not this one (left unchanged)", file=sys.stderr)
        return EXIT_INTERRUPTED
    elapsed_s = time.perf_counter() - t0
    if len(reports) == 1 and not args.quiet:
        for ep in reports[0].episodes:
            mark = "ok  " if ep.success else "FAIL"
            print(f"seed {ep.seed:4d} {mark} repairs={ep.repairs} {ep.wall_s:5.1f}s  {ep.reason}")
    for r in reports:
        print(
            f"{r.task} {r.config.setting} {r.config.method} interference={r.config.interference}"
            f"{f' clutter={r.config.clutter}' if r.config.clutter else ''}: "
            f"{r.successes}/{len(r.episodes)} succeeded"
        )
    records = [r.to_json() for r in reports]
    n_episodes = sum(len(r.episodes) for r in reports)
    cluster = reports[0].cluster if reports else None
    ran_on = f"{args.workers} worker(s)"
    if cluster is not None:
        ran_on = f"{cluster.workers} worker(s) of the cluster at {cluster.address}"
    print(f"{n_episodes} episodes in {elapsed_s:.0f} s wall with {ran_on}")
    _report(records, args, eval_json(records))
    return EXIT_OK


def _check_cluster_arguments(args: argparse.Namespace) -> None:
    """Refuse ``--cluster`` with ``--workers`` > 1 or ``--consecutive``, before any work."""
    if args.cluster is None:
        return
    from vlbc.runtime.evaluation.cluster import ClusterArgumentError

    if args.workers != 1:
        raise ClusterArgumentError(
            f"--workers {args.workers}",
            "the cluster's workers run the episodes; start more with `dask worker ... --nworkers N`",
        )
    if args.consecutive is not None:
        raise ClusterArgumentError(
            "--consecutive", "a long-duration deployment runs its trials in one scene, in this process"
        )


def _cmd_eval_consecutive(args: argparse.Namespace, spec_files: list[Path], cells: int, stream: Path) -> int:
    """``vlbc eval SPEC --consecutive N``: N trials in one scene (long-duration deployment)."""
    from vlbc.compiler.compile import compile_spec
    from vlbc.compiler.spec_loader import load_spec
    from vlbc.runtime.evaluation.consecutive import (
        check_consecutive_arguments,
        run_consecutive,
        soak_line,
        trial_line,
        trials_csv,
    )
    from vlbc.runtime.evaluation.evaluate import check_cell, eval_json

    check_consecutive_arguments([str(p) for p in spec_files], cells, args.workers, args.resume, args.trials)
    if args.clutter:
        from vlbc.runtime.sim.clutter import ClutterError

        raise ClutterError(
            f"{args.clutter} distractors with --consecutive", "no --clutter with --consecutive"
        )
    plot = Path(args.plot) if args.plot else Path(args.json).with_suffix(".png") if args.json else None
    plot = plot or STATE_DIR / "consecutive.png"
    check_output_path(str(plot))
    tree = compile_spec(load_spec(spec_files[0]))
    config = _config(args, args.seed)
    check_cell(tree.task, config)
    progress = "none" if args.quiet else "bar" if sys.stderr.isatty() else "lines"
    print(f"streaming each finished trial to {stream}", flush=True)
    t0 = time.perf_counter()
    report = run_consecutive(tree, config, args.consecutive, progress=progress, stream=stream)
    elapsed_s = time.perf_counter() - t0
    if not args.quiet:
        successes = 0
        for trial in report.trials:
            successes += trial.result.success
            print(trial_line(trial, successes))
    n = len(report.trials)
    rate = 100.0 * report.successes / n
    print(
        f"{report.task} {config.setting} {config.method} interference={config.interference}"
        f" consecutive={n}: {report.successes}/{n} succeeded ({rate:.1f} %)"
    )
    print(soak_line(report.soak()))
    print(f"{n} trials in {elapsed_s:.0f} s wall")
    cell = report.to_json()
    _report([cell], args, eval_json([cell]), csv_text=trials_csv(cell))
    from vlbc.runtime.evaluation.consecutive_plot import write_plot

    write_plot(plot, cell)
    print(f"wrote {plot}")
    return EXIT_OK


def _report(
    records: list[dict[str, object]],
    args: argparse.Namespace,
    document: dict[str, object] | None = None,
    csv_text: str | None = None,
) -> None:
    """Print the tables of ``records``; write ``document`` (the eval JSON) and the CSV/markdown asked
    for (the CSV ``csv_text``, else one row per episode)."""
    from vlbc.runtime.evaluation import report

    tables = f"{report.success_table(records)}\n\nFailures by class:\n\n{report.failure_table(records)}\n"
    print()
    print(tables)
    if document is not None:
        _write(args.json, json.dumps(document, indent=1))
    _write(args.csv, report.episodes_csv(records) if csv_text is None else csv_text)
    _write(args.markdown, tables)


def _cmd_table(args: argparse.Namespace) -> int:
    from vlbc.runtime.evaluation.report import latest_records, read_results

    for path in (args.csv, args.markdown):
        if path:
            check_output_path(path)
    records = [record for path in args.results for record in read_results(Path(path))]
    _report(latest_records(records), args)
    return EXIT_OK


def _choices(value: str, valid: Sequence[str], flag: str) -> list[str]:
    chosen = [v.strip() for v in value.split(",") if v.strip()]
    bad = [v for v in chosen if v not in valid]
    if bad or not chosen:
        from vlbc.compiler.errors import UsageError

        raise UsageError(flag, value, valid)
    return chosen


def _write(path: str | None, text: str) -> None:
    if path:
        write_atomic(path, text)
        print(f"wrote {path}")


def _cmd_schema(args: argparse.Namespace) -> int:
    from vlbc.compiler.spec_loader import spec_json_schema

    print(json.dumps(spec_json_schema(), indent=1))
    return EXIT_OK


def _cmd_demo_record(args: argparse.Namespace) -> int:
    from vlbc.compiler.demo import save_demo
    from vlbc.robots.description import load_robot
    from vlbc.runtime.sim.demo_recorder import record_judged_demo
    from vlbc.runtime.sim.tasks.registry import make_task

    check_output_path(args.output)
    task = make_task(args.task)
    judged = record_judged_demo(task, load_robot(args.robot), task.demo_script)
    demo, outcome = judged.demo, judged.outcome
    save_demo(Path(args.output), demo)
    print(f"teacher: {'SUCCESS' if outcome.success else 'FAILURE'}: {outcome.reason}")
    print(f"wrote {args.output}: {demo.n_frames} frames, {demo.duration_s:.1f} s at {demo.fps:g} FPS")
    if outcome.success:
        return EXIT_OK
    print(
        f"error: the teacher's own run fails {task.name}'s success predicate; the demo was written to"
        f" {args.output} all the same, but a tree compiled from it imitates a failure: fix the teacher's"
        " script",
        file=sys.stderr,
    )
    return EXIT_TASK_FAILED


def _int_at_least(minimum: int) -> Any:
    """An argparse type: an integer >= ``minimum`` (otherwise exit 2 naming the valid range)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} is out of range; valid: an integer >= {minimum}")
        return value

    return parse


def _add_episode_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="episode seed (eval: first seed)")
    p.add_argument(
        "--setting",
        default="id",
        help="id (demo objects, new placements) or ood (novel instances); eval takes a comma list",
    )
    p.add_argument(
        "--interference",
        type=_int_at_least(0),
        default=0,
        metavar="K",
        help="disturb each object K times mid-approach (K >= 0)",
    )
    p.add_argument(
        "--method", default="vlbiman", help="vlbiman or replay (open-loop demo replay); eval: a comma list"
    )
    p.add_argument(
        "--no-closed-loop", action="store_true", help="ablation: perceive each object once (no Eq. 10)"
    )
    p.add_argument(
        "--no-repair",
        action="store_true",
        help="ablation: ground at each skill but never rebuild a running subtree",
    )
    p.add_argument(
        "--grasp-retries",
        type=_int_at_least(0),
        default=4,
        metavar="N",
        help="retries of a grasp that closed on nothing or on an edge, whose object moved before it,"
        " or whose lift left the object behind (0: none, the no-recovery ablation)",
    )
    p.add_argument(
        "--no-recovery",
        action="store_true",
        help="ablation: no failure recovery (no grasp retries, no regrasp of a dropped object; as"
        " --grasp-retries 0)",
    )
    p.add_argument(
        "--fault",
        metavar="FAULT",
        help="inject an execution fault once per episode: slip (the carried object slips out of the gripper),"
        " misplace (a placed object is shoved 6 cm once the hand withdrew)",
    )
    p.add_argument(
        "--n", type=_int_at_least(1), default=None, help="override the interpolation density n (Eq. 8, >= 1)"
    )
    p.add_argument("--no-collision-compensation", action="store_true", help="ablation: no Eq. 9")
    p.add_argument("--no-state-aware", action="store_true", help="ablation: position-only rigid transform")
    p.add_argument(
        "--mask-noise", type=_int_at_least(0), default=0, metavar="PX", help="grounder mask noise in pixels"
    )
    p.add_argument(
        "--robot",
        metavar="NAME",
        help="run on this platform (a file in robots/, e.g. p2) with the tree's demo, recorded on the"
        " spec's robot (default: the spec's robot)",
    )
    p.add_argument(
        "--grounder",
        default="sim",
        help="sim (the default: the renderer's segmentation) or florence2-sam2 (Florence-2 + SAM2 on the"
        " camera's RGB, weights from --weights; needs pip install -c constraints.txt -e '.[grounder]')",
    )
    p.add_argument(
        "--weights",
        metavar="DIR",
        help="with --grounder florence2-sam2: the folder with florence2/ and sam2/ (docs/grounder.md)",
    )
    p.add_argument(
        "--clutter",
        type=int,
        default=0,
        metavar="N",
        help="set out N seeded distractors (0-8): a look-alike of each target in another colour, one"
        " partly hiding a target, some in the arms' paths, other props (default 0)",
    )
    p.add_argument(
        "--perception",
        default="realistic",
        help="realistic (the default: stereo SGBM depth, segmenter errors) or oracle (ablation: exact"
        " depth and masks); eval takes a comma list",
    )
    p.add_argument(
        "--lighting",
        default="normal",
        metavar="LIGHT",
        help="scene illumination, seeded per episode: normal (the default), uneven (spot lights with hard"
        " shadows, a colour temperature), dim (a quarter of the light, sensor noise) or bright (overexposed)",
    )


def _add_command_module(sub: Any, name: str, module: str, help_text: str, load: bool = True) -> None:
    """Register a subcommand implemented by ``module``.

    The module provides ``add_arguments(parser)`` and ``run_command(args) -> int``;
    it must import lazily whatever is heavy (MuJoCo, OpenCV). With ``load`` False the
    subcommand is registered by name and help only and its module is not imported (another
    subcommand is about to run).
    """
    p = sub.add_parser(name, help=help_text, description=help_text)
    if load:
        mod = importlib.import_module(module)
        mod.add_arguments(p)
        p.set_defaults(func=mod.run_command)


def _command_of(argv: Sequence[str]) -> str | None:
    """The subcommand named in ``argv`` (its first word that is no option), or None."""
    return next((word for word in argv if not word.startswith("-")), None)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of ``vlbc``.

    Args:
        command: the subcommand about to run: the only one whose module is imported to parse
            its arguments (``vlbc run`` does not pay for ``vlbc show``'s imports); None: all.
    """

    def load(name: str) -> bool:
        return command is None or name == command

    parser = argparse.ArgumentParser(prog="vlbc", description=__doc__)
    parser.add_argument("--version", action="version", version=f"vlbc {_version()}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log repairs and leaf activity")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("compile", help="spec + demo -> behaviour-tree JSON")
    p.add_argument("spec", help="the task spec (.yaml or .vlb); its demo is found from the spec")
    p.add_argument("-o", "--output", help="tree file (default .vlbc/<task>.tree.json)")
    p.set_defaults(func=_cmd_compile)
    p = sub.add_parser("run", help="run a compiled tree in simulation")
    p.add_argument(
        "tree",
        nargs="?",
        help="tree file, or a spec compiled on the fly (default: the last tree compiled here)",
    )
    p.add_argument("--video", help="write an MP4 of the scene camera")
    p.add_argument("--trace", help="write a JSON Lines trace of the episode (for `vlbc view`)")
    p.add_argument(
        "--rerun", metavar="FILE", help="write a Rerun .rrd recording (needs: pip install 'vlbc[rerun]')"
    )
    p.add_argument(
        "--json",
        metavar="FILE",
        help="write the episode's record as JSON: its config and the record an eval JSON holds for it",
    )
    p.add_argument(
        "--anchor-images",
        metavar="DIR",
        help="write a picture of each grounded object's anchor construction (Alg. 1 / Alg. 2 on its mask)"
        " into DIR, at most one per object per simulated second",
    )
    _add_episode_flags(p)
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("eval", help="evaluate specs over many seeded trials")
    p.add_argument("spec", nargs="+", help="spec files or folders of specs")
    p.add_argument(
        "--trials",
        type=_int_at_least(1),
        default=None,
        help=f"episodes per cell (>= 1, default {DEFAULT_TRIALS})",
    )
    p.add_argument(
        "--consecutive",
        type=_int_at_least(1),
        default=None,
        metavar="N",
        help="long-duration deployment: N trials of one spec in one scene without a reset (the objects put"
        " back between trials, the robot starting where it ended); with --workers 1, one setting, method"
        " and perception, no --trials or --resume",
    )
    p.add_argument(
        "--plot",
        metavar="PNG",
        help="with --consecutive: write the running success rate and memory/wall per trial"
        " (default: beside --json as NAME.png, else .vlbc/consecutive.png)",
    )
    p.add_argument(
        "--workers",
        type=_int_at_least(1),
        default=1,
        help="parallel processes, >= 1 (results do not depend on it)",
    )
    p.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help="run the episodes on the Dask cluster whose scheduler is at ADDRESS (tcp://HOST:8786;"
        " optional extra: pip install -c constraints.txt -e '.[cluster]'; docs/cluster.md); the same"
        " per-seed results, progress and outputs as the local pool",
    )
    p.add_argument("--json", help="write the per-episode results as JSON")
    p.add_argument(
        "--episodes",
        metavar="JSONL",
        help="stream each finished episode to this JSON Lines file"
        " (default: beside --json as NAME.episodes.jsonl, else .vlbc/eval.episodes.jsonl)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the episodes already in the stream and run only the seeds it lacks",
    )
    p.add_argument(
        "-q", "--quiet", action="store_true", help="no progress bar or per-episode lines, only the tables"
    )
    p.add_argument("--csv", help="write one CSV row per episode")
    p.add_argument("--markdown", help="write the success and failure tables as markdown")
    _add_episode_flags(p)
    p.set_defaults(func=_cmd_eval)
    p = sub.add_parser("table", help="rebuild the eval tables from saved eval JSON files")
    p.add_argument(
        "results", nargs="+", help="files written by `vlbc eval --json`; later files supersede earlier cells"
    )
    p.add_argument("--csv", help="write one CSV row per episode")
    p.add_argument("--markdown", help="write the tables as markdown")
    p.set_defaults(func=_cmd_table)
    _add_command_module(
        sub, "show", "vlbc.compiler.show", "draw a compiled tree (unicode, dot, svg, xml)", load("show")
    )
    _add_command_module(
        sub, "fmt", "vlbc.compiler.fmt", "convert a spec between YAML and the .vlb DSL", load("fmt")
    )
    _add_command_module(
        sub, "check", "vlbc.compiler.check", "validate spec + demo; print keyposes, segments", load("check")
    )
    _add_command_module(
        sub,
        "instances",
        "vlbc.runtime.sim.tasks.instances",
        "list every task's novel (OOD) instances",
        load("instances"),
    )
    _add_command_module(
        sub,
        "view",
        "vlbc.runtime.debug.viewer",
        "write a self-contained HTML replay of a trace",
        load("view"),
    )
    p = sub.add_parser("schema", help="print the spec JSON Schema")
    p.set_defaults(func=_cmd_schema)
    p = sub.add_parser("demo", help="demo tools")
    demo_sub = p.add_subparsers(dest="demo_command", required=True)
    p = demo_sub.add_parser("record", help="record the scripted teacher's demo of a simulated task")
    p.add_argument("task")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--robot", default="p1")
    p.set_defaults(func=_cmd_demo_record)
    _add_command_module(
        demo_sub, "plot", "vlbc.runtime.debug.demo_plot", "plot demo speeds, grippers, keyposes", load("demo")
    )
    return parser


def _version() -> str:
    try:
        return importlib.metadata.version("vlbc")
    except importlib.metadata.PackageNotFoundError:
        return "unknown (not installed)"


class PipeSafeStdout(io.TextIOBase):
    """Standard output that survives its reader going away (``vlbc eval ... | head -1``).

    The first write after the pipe closed points the file descriptor at ``/dev/null``,
    so the command goes on (its files are still written) and the interpreter's last
    flush does not fail either.

    Args:
        stream: the text stream to wrap (``sys.stdout``).
    """

    def __init__(self, stream: io.TextIOBase | Any) -> None:
        self.stream = stream
        self.broken = False

    def write(self, text: str) -> int:
        try:
            return int(self.stream.write(text))
        except BrokenPipeError:
            self._to_devnull()
            return len(text)

    def flush(self) -> None:
        try:
            self.stream.flush()
        except BrokenPipeError:
            self._to_devnull()

    def isatty(self) -> bool:
        return bool(self.stream.isatty())

    def fileno(self) -> int:
        return int(self.stream.fileno())

    def _to_devnull(self) -> None:
        self.broken = True
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, self.stream.fileno())
        os.close(devnull)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``vlbc`` console script."""
    if sys.stdout is sys.__stdout__ and sys.stdout is not None:
        sys.stdout = PipeSafeStdout(sys.stdout)
    words = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(_command_of(words)).parse_args(words)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(message)s"
    )
    try:
        return int(args.func(args))
    except VlbcError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
