"""``vlbc check SPEC``: validate a spec and its demo without compiling a tree.

It loads the spec (located errors), the demo (format checks), checks that they
belong together (task, robot, object masks) and runs the keypose decomposition,
then prints what a person needs to refine the segment boundaries: a spec and demo
summary, every detected keypose with its cause, the segment table (skill, demo
span, arms, gripper events, SI/SC, bound and reference objects) and the
decomposition warnings. ``--json`` prints the same as one JSON object. Exit code 0
when the spec is valid, 2 (with the located error) otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from vlbc.compiler.compile import check_demo_matches
from vlbc.compiler.decompose import Decomposition, Keypose, SkillSegment, decompose
from vlbc.compiler.demo import Demo, load_demo
from vlbc.compiler.errors import VlbcError
from vlbc.compiler.spec_document import LoadedSpec
from vlbc.compiler.spec_loader import load_spec

EXIT_OK = 0
EXIT_INVALID = 2

KEYPOSE_CAUSES: dict[str, str] = {
    "motion_start": "rest (motion starts)",
    "motion_end": "rest (motion ends)",
    "velocity_minimum": "velocity valley",
    "acceleration_discontinuity": "acceleration",
    "gripper_close": "gripper closes",
    "gripper_open": "gripper opens",
}


@dataclass(frozen=True)
class CheckReport:
    """What ``vlbc check`` found for a valid spec.

    Attributes:
        loaded: the validated spec.
        demo: its demo.
        decomposition: the skills mapped onto the demo, with keyposes and warnings.
    """

    loaded: LoadedSpec
    demo: Demo
    decomposition: Decomposition


def check_spec(path: str) -> CheckReport:
    """Validate a spec file and its demo and decompose the demo into the spec's skills.

    Args:
        path: the spec YAML file.

    Returns:
        The spec, the demo and the decomposition.

    Raises:
        SpecError: the spec is invalid or disagrees with the demo (task, robot, masks).
        DemoError: the demo file is missing or malformed.
        DecompositionError: the demo does not split into the declared skills.
    """
    loaded = load_spec(path)
    demo = load_demo(loaded.demo_path)
    check_demo_matches(loaded, demo)
    return CheckReport(loaded, demo, decompose(loaded.spec, demo))


def all_keyposes(decomposition: Decomposition) -> list[Keypose]:
    """The keyposes of both arms, by frame, then arm (left first)."""
    merged = [k for arm_keyposes in decomposition.keyposes.values() for k in arm_keyposes]
    return sorted(merged, key=lambda k: (k.index, k.arm))


def _boundaries(keypose: Keypose, segments: Sequence[SkillSegment]) -> str:
    """The skills of ``keypose``'s arm that start or end at its frame (``start pour, end lift``)."""
    marks = [
        f"{word} {seg.skill}"
        for seg in segments
        if keypose.arm in seg.arms
        for word, index in (("end", seg.end_index), ("start", seg.start_index))
        if index == keypose.index
    ]
    return ", ".join(marks)


def _table(headers: Sequence[str], rows: Sequence[Sequence[str]], indent: str = "  ") -> list[str]:
    """Left-aligned columns separated by two spaces."""
    widths = [max(len(str(c)) for c in column) for column in zip(headers, *rows, strict=True)]
    return [
        (indent + "  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True))).rstrip()
        for row in (headers, *rows)
    ]


def _events_text(segment: SkillSegment) -> str:
    return ", ".join(f"{arm} {event}" for arm, event in segment.gripper_events.items()) or "-"


def _bound_text(segment: SkillSegment) -> str:
    return ", ".join(f"{arm}: {segment.bound_objects.get(arm) or '-'}" for arm in segment.arms)


def report_text(report: CheckReport) -> str:
    """The human-readable report: summaries, keyposes, segment table and warnings."""
    spec, demo, dec = report.loaded.spec, report.demo, report.decomposition
    n_sc = sum(s.type.short == "SC" for s in spec.skills)
    objects = ", ".join(
        f"{o.name} ({o.kind.value}, {o.anchor.value}{', orientation' if o.orientation else ''})"
        for o in spec.objects
    )
    lines = [
        f"spec      {report.loaded.path}: task {spec.task} on robot {spec.robot}",
        *([f"          {spec.description}"] if spec.description else []),
        f"objects   {objects}",
        f"skills    {len(spec.skills)} ({n_sc} SC, {len(spec.skills) - n_sc} SI)",
        f"demo      {report.loaded.demo_path}: {demo.n_frames} frames at {demo.fps:g} FPS, "
        f"{demo.duration_s:.2f} s; masks: {', '.join(sorted(demo.frame0.masks))}",
        "",
    ]
    keyposes = all_keyposes(dec)
    lines.append(f"keyposes ({len(keyposes)})")
    lines += _table(
        ("frame", "time_s", "arm", "cause", "skill boundary"),
        [
            (str(k.index), f"{k.time_s:.2f}", k.arm, KEYPOSE_CAUSES[k.reason], _boundaries(k, dec.segments))
            for k in keyposes
        ],
    )
    lines += ["", f"segments ({len(dec.segments)})"]
    lines += _table(
        ("#", "skill", "start_s", "end_s", "frames", "arm", "gripper", "type", "bound", "object"),
        [
            (
                str(i),
                seg.skill,
                f"{seg.start_s:.2f}",
                f"{seg.end_s:.2f}",
                f"{seg.start_index}-{seg.end_index}",
                "+".join(seg.arms),
                _events_text(seg),
                seg.skill_type.short,
                _bound_text(seg),
                seg.object,
            )
            for i, seg in enumerate(dec.segments)
        ],
    )
    lines += ["", f"warnings ({len(dec.warnings)})" if dec.warnings else "warnings: none"]
    lines += [f"  - {w}" for w in dec.warnings]
    lines += ["", f"ok: {spec.task}: {len(spec.skills)} skills on {demo.n_frames} demo frames"]
    return "\n".join(lines)


def report_json(report: CheckReport) -> dict[str, Any]:
    """The report as a JSON-ready dict (``valid`` is True)."""
    spec, demo, dec = report.loaded.spec, report.demo, report.decomposition
    return {
        "valid": True,
        "spec": {
            "path": str(report.loaded.path),
            "task": spec.task,
            "robot": spec.robot,
            "description": spec.description,
            "objects": [o.model_dump(mode="json") for o in spec.objects],
            "skills": len(spec.skills),
        },
        "demo": {
            "path": str(report.loaded.demo_path),
            "frames": demo.n_frames,
            "fps": demo.fps,
            "duration_s": round(demo.duration_s, 6),
            "masks": sorted(demo.frame0.masks),
        },
        "keyposes": [
            {
                "index": k.index,
                "time_s": round(k.time_s, 6),
                "arm": k.arm,
                "reason": k.reason,
                "cause": KEYPOSE_CAUSES[k.reason],
            }
            for k in all_keyposes(dec)
        ],
        "segments": [
            {
                "index": i,
                "skill": seg.skill,
                "start_s": round(seg.start_s, 6),
                "end_s": round(seg.end_s, 6),
                "start_index": seg.start_index,
                "end_index": seg.end_index,
                "arms": list(seg.arms),
                "gripper_events": dict(seg.gripper_events),
                "type": seg.skill_type.short,
                "bound_objects": {arm: seg.bound_objects.get(arm) for arm in seg.arms},
                "object": seg.object,
            }
            for i, seg in enumerate(dec.segments)
        ],
        "warnings": list(dec.warnings),
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``vlbc check``."""
    parser.add_argument("spec", help="the task spec YAML file")
    parser.add_argument("--json", action="store_true", help="print the report as one JSON object")


def run_command(args: argparse.Namespace) -> int:
    """Print the report; exit code 0 when valid, 2 otherwise.

    Raises:
        VlbcError: the spec or demo is invalid (without ``--json``; the CLI prints it).
    """
    if not args.json:
        print(report_text(check_spec(args.spec)))
        return EXIT_OK
    try:
        report = check_spec(args.spec)
    except VlbcError as exc:
        print(json.dumps({"valid": False, "error": str(exc), "error_type": type(exc).__name__}, indent=2))
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    print(json.dumps(report_json(report), indent=2))
    return EXIT_OK
