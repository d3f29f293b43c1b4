"""``vlbc view run.jsonl``: one self-contained HTML replay of a run trace.

The page (inline CSS and JavaScript, camera frames as data URIs, no network, no
server) shows the tree coloured by each node's status at the scrubbed time, the
camera frame with the grounder's mask outlines and the perceived anchors, a
timeline of the skills with the repairs, interferences and the failure marked,
and plots of the TCP positions, speeds, joint angles and grippers with a cursor.
The script and style live in ``viewer_assets/`` and are inlined at build time.
"""

from __future__ import annotations

import argparse
import html
import json
from dataclasses import asdict
from importlib import resources
from pathlib import Path
from typing import Any

from vlbc.compiler.outputs import check_output_path, write_atomic
from vlbc.compiler.trace_format import FrameRecord, RobotRecord, Trace, read_trace
from vlbc.compiler.tree_ir import NodeIR, node_ids

PLAN_SUFFIX = ".plan"
ASSETS = "viewer_assets"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The command's arguments."""
    parser.add_argument("trace", help="a trace written by `vlbc run --trace FILE`")
    parser.add_argument("-o", "--output", help="HTML file to write (default: the trace's name with .html)")


def run_command(args: argparse.Namespace) -> int:
    """Write the HTML replay of a trace; exit 0."""
    out = check_output_path(Path(args.output) if args.output else Path(args.trace).with_suffix(".html"))
    trace = read_trace(args.trace)
    page = render_html(trace)
    write_atomic(out, page)
    print(
        f"wrote {out} ({len(page.encode()) / 1e6:.1f} MB: {len(trace.frames)} frames, "
        f"{len(trace.statuses)} status changes, {len(trace.repairs)} repair(s)); open it in a browser"
    )
    return 0


def render_html(trace: Trace) -> str:
    """The whole replay page of a trace, as one HTML document."""
    data = viewer_data(trace)
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    h = trace.header
    title = html.escape(f"vlbc replay: {h.task} seed {h.seed}")
    return _TEMPLATE.format(
        title=title,
        css=_asset("viewer.css"),
        js=_asset("viewer.js"),
        data=payload,
    )


def viewer_data(trace: Trace) -> dict[str, Any]:
    """The JSON the page's script reads: nodes in display order and per-node histories."""
    h = trace.header
    names = {r.node: r.name for r in trace.statuses}
    root = h.tree.get("root")
    if root is not None and names.get("0", root.get("name")) != root.get("name"):
        root = None  # the tree that ran was not built from the IR (the replay baseline)
    nodes = display_nodes(root, names)
    status: dict[str, list[Any]] = {}
    for s in trace.statuses:
        status.setdefault(s.node, []).append([s.t_s, s.tick, s.status, s.feedback])
    blackboard: dict[str, list[Any]] = {}
    for b in trace.blackboard:
        blackboard.setdefault(b.node, []).append([b.t_s, b.key, b.value])
    t_end = max(
        [0.0] + [f.t_s for f in trace.frames] + [r.t_s for r in trace.robot] + [s.t_s for s in trace.statuses]
    )
    return {
        "meta": {
            "task": h.task,
            "seed": h.seed,
            "setting": h.setting,
            "method": h.method,
            "description": h.tree.get("description", ""),
            "control_dt_s": h.control_dt_s,
            "camera": {"name": h.camera.name, "width": h.camera.width, "height": h.camera.height},
            "skills": [
                {"name": s["name"], "type": s["type"], "arms": s["arms"], "object": s["object"]}
                for s in h.tree.get("skills", [])
            ],
        },
        "result": asdict(trace.result) if trace.result else None,
        "nodes": nodes,
        "status": status,
        "blackboard": blackboard,
        "times": {n.node: {"ticks": n.ticks, "total_s": n.total_s} for n in trace.node_times},
        "repairs": [asdict(r) for r in trace.repairs],
        "interference": [asdict(e) for e in trace.interference],
        "frames": [_frame(f) for f in trace.frames],
        "robot": _robot(trace.robot),
        "failure": _failure_point(trace, {n["id"] for n in nodes if not n["children"]}),
        "t_end": t_end,
    }


def display_nodes(root: dict[str, Any] | None, runtime_names: dict[str, str]) -> list[dict[str, Any]]:
    """The tree's nodes in depth-first display order, each with its parent and children ids.

    The runtime-only holder of a ReObserve decorator (``<id>.plan``) sits between the
    decorator and the skill's subtree; ids seen only in the trace (a tree not built
    from the IR) hang under their dotted parent.
    """
    nodes: list[dict[str, Any]] = []
    if root is not None:
        ir = node_ids(NodeIR.model_validate(root))
        _add_ir(ir, "0", None, 0, nodes)
    known = {n["id"] for n in nodes}
    by_id = {n["id"]: n for n in nodes}
    for node_id in sorted(set(runtime_names) - known, key=_id_key):
        parent = node_id.rsplit(".", 1)[0] if "." in node_id else None
        parent_node = by_id.get(parent) if parent else None
        entry: dict[str, Any] = {
            "id": node_id,
            "name": runtime_names[node_id],
            "kind": "runtime",
            "skill": None,
            "arms": [],
            "parent": parent if parent_node else None,
            "children": [],
            "depth": parent_node["depth"] + 1 if parent_node else 0,
        }
        if parent_node:
            parent_node["children"].append(node_id)
        nodes.append(entry)
        by_id[node_id] = entry
    return nodes


def _add_ir(
    ir: dict[str, NodeIR], node_id: str, parent: str | None, depth: int, out: list[dict[str, Any]]
) -> None:
    node = ir[node_id]
    child_ids = [f"{node_id}.{i}" for i in range(len(node.children))]
    entry: dict[str, Any] = {
        "id": node_id,
        "name": node.name,
        "kind": node.kind,
        "skill": node.skill,
        "arms": list(node.arms),
        "parent": parent,
        "children": child_ids,
        "depth": depth,
    }
    out.append(entry)
    if node.kind == "reobserve" and child_ids:
        plan_id = node_id + PLAN_SUFFIX
        entry["children"] = [plan_id]
        out.append(
            {
                "id": plan_id,
                "name": f"current plan of {node.skill}",
                "kind": "plan",
                "skill": node.skill,
                "arms": list(node.arms),
                "parent": node_id,
                "children": child_ids,
                "depth": depth + 1,
            }
        )
        for child in child_ids:
            _add_ir(ir, child, plan_id, depth + 2, out)
        return
    for child in child_ids:
        _add_ir(ir, child, node_id, depth + 1, out)


def _id_key(node_id: str) -> tuple[Any, ...]:
    return tuple((0, int(p)) if p.isdigit() else (1, p) for p in node_id.split("."))


def _frame(f: FrameRecord) -> dict[str, Any]:
    return {
        "t": f.t_s,
        "img": "data:image/jpeg;base64," + f.jpeg_b64,
        "masks": f.masks,
        "anchors": f.anchors,
        "perceived": f.perceived_t_s,
    }


def _robot(samples: tuple[RobotRecord, ...]) -> dict[str, Any]:
    arms = sorted({a for r in samples for a in r.tcp_m})
    return {
        "arms": arms,
        "t": [r.t_s for r in samples],
        "tcp": {a: [r.tcp_m.get(a) for r in samples] for a in arms},
        "q": {a: [r.q_rad.get(a) for r in samples] for a in arms},
        "gripper": {a: [r.gripper.get(a) for r in samples] for a in arms},
    }


def _failure_point(trace: Trace, leaves: set[str]) -> dict[str, Any] | None:
    """Where the run failed: the first leaf FAILURE, else (failed run) its end."""
    for s in trace.statuses:
        if s.status == "FAILURE" and s.node in leaves:
            return {"t": s.t_s, "node": s.node, "name": s.name, "message": s.feedback}
    for s in trace.statuses:
        if s.status == "FAILURE":
            return {"t": s.t_s, "node": s.node, "name": s.name, "message": s.feedback}
    if trace.result is not None and not trace.result.success:
        t = trace.statuses[-1].t_s if trace.statuses else trace.result.sim_time_s
        return {"t": t, "node": None, "name": "goal missed", "message": trace.result.reason}
    return None


def _asset(name: str) -> str:
    return (resources.files("vlbc.runtime.debug") / ASSETS / name).read_text(encoding="utf-8")


_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>
{css}
</style>
</head>
<body>
<header id="header"></header>
<main id="main">
  <section id="tree-panel" class="panel">
    <div class="panel-title">Behaviour tree <span class="hint">click a node</span>
      <span class="tree-tools"><button id="expand-all" type="button">expand</button>
      <button id="collapse-all" type="button">collapse</button></span></div>
    <div id="tree"></div>
  </section>
  <section id="centre" class="panel">
    <div class="panel-title">Scene camera <span id="frame-time"></span></div>
    <div id="frame-wrap"><canvas id="frame-canvas"></canvas></div>
    <div id="active-line"></div>
    <div id="legend"></div>
  </section>
  <section id="details" class="panel">
    <div class="panel-title">Node details</div>
    <div id="details-body"><p class="muted">Click a node in the tree.</p></div>
  </section>
</main>
<section id="timeline-panel" class="panel">
  <div id="timeline-head">
    <button id="play" type="button" title="play / pause (space)">&#9654;</button>
    <input id="scrubber" type="range" min="0" max="1000" step="1" value="0" aria-label="time">
    <span id="time-label"></span>
  </div>
  <canvas id="timeline"></canvas>
  <div id="plots">
    <canvas id="plot-tcp" class="plot"></canvas>
    <canvas id="plot-speed" class="plot"></canvas>
    <canvas id="plot-joints" class="plot"></canvas>
    <canvas id="plot-gripper" class="plot"></canvas>
  </div>
</section>
<script id="trace-data" type="application/json">{data}</script>
<script>
{js}
</script>
</body>
</html>
"""
