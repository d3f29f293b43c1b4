"""Tree exports: Graphviz DOT / SVG and BehaviorTree.CPP v4 XML."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.errors import MissingToolError
from vlbc.compiler.export import NODE_TYPES, STATUS_FILL, to_btcpp_xml, to_dot, to_svg
from vlbc.compiler.spec_loader import parse_spec_text
from vlbc.compiler.tree_ir import TreeIR, node_ids

NODE_STATEMENT = re.compile(r'^\s*"?([0-9.]+)"? \[(.*)\]$', re.MULTILINE)
EDGE_STATEMENT = re.compile(r'^\s*"?([0-9.]+)"? -> "?([0-9.]+)"?$', re.MULTILINE)


def test_dot_has_one_node_per_ir_node_and_one_edge_per_link(pouring_tree: TreeIR) -> None:
    dot = to_dot(pouring_tree)
    ids = node_ids(pouring_tree.root)
    assert dot.startswith("digraph pouring {") and dot.rstrip().endswith("}")
    assert dot.count("{") == dot.count("}")
    assert [m.group(1) for m in NODE_STATEMENT.finditer(dot)] == list(ids)
    edges = [(m.group(1), m.group(2)) for m in EDGE_STATEMENT.finditer(dot)]
    assert edges == [(i.rsplit(".", 1)[0], i) for i in ids if i != "0"]


def test_dot_puts_every_skill_in_a_cluster_coloured_by_si_sc(pouring_tree: TreeIR) -> None:
    dot = to_dot(pouring_tree)
    for skill in pouring_tree.skills:
        block = dot.split(f"subgraph cluster_{skill.name} {{", 1)[1].split("}", 1)[0]
        assert f"· {skill.type} ·" in block
        assert ("#e3effb" if skill.type == "SC" else "#e5f4e0") in block


@pytest.mark.filterwarnings("ignore")
def test_dot_parses_with_pydot_when_available(pouring_tree: TreeIR) -> None:
    pydot = pytest.importorskip("pydot")
    graphs = pydot.graph_from_dot_data(to_dot(pouring_tree))
    assert graphs is not None and len(graphs) == 1

    def cluster_names(graph: object) -> list[str]:
        subgraphs = graph.get_subgraphs()  # type: ignore[attr-defined]
        return [n for g in subgraphs for n in (g.get_name().strip('"'), *cluster_names(g))]

    skill_clusters = [n for n in cluster_names(graphs[0]) if not n.startswith("cluster_layout_")]
    assert sorted(skill_clusters) == sorted(f"cluster_{skill.name}" for skill in pouring_tree.skills)


def test_dot_fills_nodes_with_their_status_colour(pouring_tree: TreeIR) -> None:
    dot = to_dot(pouring_tree, {"0": "RUNNING", "0.1": "FAILURE"})
    attrs = {m.group(1): m.group(2) for m in NODE_STATEMENT.finditer(dot)}
    assert STATUS_FILL["RUNNING"] in attrs["0"] and "[RUNNING]" in attrs["0"]
    assert STATUS_FILL["FAILURE"] in attrs["0.1"]
    assert not any(colour in attrs["0.2"] for colour in STATUS_FILL.values())


def test_dot_escapes_quotes_in_names(pouring_tree: TreeIR) -> None:
    root = pouring_tree.root.model_copy(update={"name": 'say "hi" \\ now'})
    dot = to_dot(pouring_tree.model_copy(update={"root": root}))
    assert '0 [label="→ say \\"hi\\" \\\\ now"' in dot


def test_svg_without_graphviz_names_the_missing_program(
    pouring_tree: TreeIR, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # no `dot` there
    with pytest.raises(MissingToolError, match=r"install graphviz.*--format dot"):
        to_svg(pouring_tree)


def test_svg_pipes_the_dot_text_through_graphviz(
    pouring_tree: TreeIR, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fake_dot = tmp_path / "dot"
    fake_dot.write_text('#!/bin/sh\necho "<svg>$(wc -l)</svg>"\n')
    fake_dot.chmod(0o755)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    svg = to_svg(pouring_tree)
    assert svg.strip() == f"<svg>{to_dot(pouring_tree).count(chr(10))}</svg>"


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz is not installed")
def test_svg_renders_with_graphviz(pouring_tree: TreeIR) -> None:
    svg = to_svg(pouring_tree)
    assert "<svg" in svg and "approach_bottle" in svg


def _children(tree: TreeIR) -> dict[str, list[str]]:
    """Each node id's child ids in execution order, from the IR."""
    ids = node_ids(tree.root)
    return {i: [c for c in ids if c != "0" and c.rsplit(".", 1)[0] == i] for i in ids}


def test_dot_lays_children_out_in_execution_order(pouring_tree: TreeIR) -> None:
    dot = to_dot(pouring_tree)
    graph_attrs = re.search(r"^\s*graph \[(.*)\]$", dot, re.MULTILINE)
    assert graph_attrs is not None and " ordering=out " in f" {graph_attrs.group(1)} "
    edges = [(m.group(1), m.group(2)) for m in EDGE_STATEMENT.finditer(dot)]
    for parent, kids in _children(pouring_tree).items():
        assert [child for p, child in edges if p == parent] == kids
    assert [child for p, child in edges if p == "0"] == [
        "0.0",
        "0.1",
        "0.2",
    ]  # parallel, bring_together, pour
    # the arms' parallel and each arm's sequence sit in borderless clusters beside the skill clusters
    for node_id in ("0.0", "0.0.0", "0.0.1"):
        block = dot.split(f"subgraph cluster_layout_{node_id.replace('.', '_')} {{", 1)[1]
        assert 'graph [label="" peripheries=0]' in block.split("\n", 2)[1]
        assert re.search(rf'^\s*"?{re.escape(node_id)}"? \[', block, re.MULTILINE)


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz is not installed")
def test_graphviz_places_every_nodes_children_left_to_right_inside_their_clusters(
    pouring_tree: TreeIR,
) -> None:
    dot = to_dot(pouring_tree)
    layout = json.loads(subprocess.run(["dot", "-Tjson"], input=dot, capture_output=True, text=True).stdout)
    x_pt = {o["name"]: float(o["pos"].split(",")[0]) for o in layout["objects"] if "pos" in o}
    for kids in _children(pouring_tree).values():
        assert [x_pt[k] for k in kids] == sorted(x_pt[k] for k in kids), kids
        assert len({x_pt[k] for k in kids}) == len(kids)
    names = [o["name"] for o in layout["objects"]]
    members = {o["name"]: {names[i] for i in o.get("nodes", ())} for o in layout["objects"]}
    for skill in pouring_tree.skills:
        skill_nodes = {i for i, n in node_ids(pouring_tree.root).items() if n.skill == skill.name}
        assert skill_nodes <= members[f"cluster_{skill.name}"], skill.name


def _xml(tree: TreeIR) -> ET.Element:
    return ET.fromstring(to_btcpp_xml(tree))


def test_xml_has_the_behaviortree_cpp_v4_structure(pouring_tree: TreeIR) -> None:
    root = _xml(pouring_tree)
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    trees = root.findall("BehaviorTree")
    assert len(trees) == 1 and trees[0].get("ID") == root.get("main_tree_to_execute") == "pouring"
    assert len(trees[0]) == 1 and trees[0][0].tag == "Sequence"
    assert root.find("TreeNodesModel") is not None


def test_xml_has_one_element_per_ir_node_in_the_same_order(pouring_tree: TreeIR) -> None:
    tree_elem = _xml(pouring_tree).find("BehaviorTree")
    assert tree_elem is not None
    elements = list(tree_elem.iter())[1:]
    ir_nodes = list(node_ids(pouring_tree.root).values())
    assert len(elements) == len(ir_nodes)
    assert [e.get("name") for e in elements] == [n.name for n in ir_nodes]


def test_xml_declares_every_custom_node_with_the_ports_it_uses(pouring_tree: TreeIR) -> None:
    root = _xml(pouring_tree)
    model = root.find("TreeNodesModel")
    assert model is not None
    declared = {d.get("ID"): (d.tag, [p.get("name") for p in d]) for d in model}  # every port kind
    builtin = {"Sequence", "Parallel"}
    tree_elem = root.find("BehaviorTree")
    assert tree_elem is not None
    used = [e for e in tree_elem.iter() if e.tag not in builtin and e.tag != "BehaviorTree"]
    assert used and {e.tag for e in used} == set(declared)
    for elem in used:
        category, ports = declared[elem.tag]
        unconnected = ["anchor"] if elem.get("as_grasped") == "true" else []  # it reuses the change
        assert sorted(elem.keys()) == sorted(["name", *(p for p in ports if p not in unconnected)])
        assert category == ("Decorator" if elem.tag == "ReObserve" else "Action")
    assert {t.id for t in NODE_TYPES.values()} >= set(declared)


def test_xml_parallels_succeed_on_all_children_and_fail_on_one(pouring_tree: TreeIR) -> None:
    parallels = list(_xml(pouring_tree).iter("Parallel"))
    assert parallels
    for par in parallels:
        assert par.get("success_count") == str(len(par)) and par.get("failure_count") == "1"


def test_xml_ports_carry_the_skill_parameters(pouring_tree: TreeIR) -> None:
    root = _xml(pouring_tree)
    reobserve = next(root.iter("ReObserve"))
    assert reobserve.get("epsilon_m") == "0.01" and reobserve.get("object") in ("mug", "bottle")
    grippers = {(g.get("skill"), g.get("arms"), g.get("event")) for g in root.iter("Gripper")}
    assert ("grasp_bottle", "right", "close") in grippers
    replay = next(e for e in root.iter("PlanReplay") if e.get("skill") == "pour")
    assert replay.get("arms") == "left;right"
    assert float(replay.get("demo_end_s", "nan")) == pytest.approx(pouring_tree.skill("pour").end_s, abs=1e-3)


def _blackboard_ports(elem: ET.Element, model: ET.Element) -> dict[str, tuple[str, str]]:
    """Port name -> (direction, ``{key}`` value) of the blackboard ports of one node."""
    decl = next(d for d in model if d.get("ID") == elem.tag)
    directions = {p.get("name"): p.tag.removesuffix("_port") for p in decl}
    return {
        name: (directions[name], value)
        for name, value in elem.items()
        if value.startswith("{") and value.endswith("}")
    }


def test_xml_hands_each_blackboard_entry_from_its_writer_to_its_readers(pouring_tree: TreeIR) -> None:
    root = _xml(pouring_tree)
    model = root.find("TreeNodesModel")
    tree_elem = root.find("BehaviorTree")
    assert model is not None and tree_elem is not None
    written: dict[str, str] = {}  # {key} -> the tag of the node that last wrote it
    handoffs: list[tuple[str, str, str]] = []
    for elem in tree_elem.iter():  # document order = tick order within each skill
        ports = _blackboard_ports(elem, model) if elem.tag in {t.id for t in NODE_TYPES.values()} else {}
        for direction, key in ports.values():
            if direction in ("input", "inout"):
                assert key in written, (
                    f"{elem.tag} {elem.get('name')!r} reads {key}, which no node before writes"
                )
                handoffs.append((written[key], elem.tag, key))
        for direction, key in ports.values():
            if direction in ("output", "inout"):
                written[key] = elem.tag

    approach = [(w, r) for w, r, key in handoffs if key.startswith("{approach_mug.")]
    assert approach == [
        ("Ground", "Adapt"),  # anchor
        ("Adapt", "Compensate"),  # goal
        ("Compensate", "PlanApproach"),  # goal, after the clearance
        ("Adapt", "PlanApproach"),  # change (the skills ahead of the pre-grasp)
        ("PlanApproach", "TimeTrajectory"),  # waypoints
        ("TimeTrajectory", "Follow"),  # trajectory
    ]
    pour = [(w, r, key) for w, r, key in handoffs if key.startswith("{pour.")]
    assert pour == [
        ("PlanReplay", "TimeTrajectory", "{pour.waypoints}"),
        ("TimeTrajectory", "Follow", "{pour.trajectory}"),
    ]


def test_xml_blackboard_keys_are_scoped_by_skill(pouring_tree: TreeIR) -> None:
    root = _xml(pouring_tree)
    model = root.find("TreeNodesModel")
    assert model is not None
    leaves = {"Ground", "Adapt", "Compensate", "PlanApproach", "PlanReplay", "TimeTrajectory", "Follow"}
    for elem in (e for e in root.iter() if e.tag in leaves):
        ports = _blackboard_ports(elem, model)
        assert ports, f"{elem.tag} {elem.get('name')!r} has no blackboard port"
        assert all(key == f"{{{elem.get('skill')}.{name}}}" for name, (_, key) in ports.items())
    goals = {e.get("goal") for e in root.iter("PlanApproach")}
    assert len(goals) == sum(1 for s in pouring_tree.skills if s.type == "SC")  # one goal per SC skill


def test_xml_declares_the_blackboard_ports_with_their_direction(pouring_tree: TreeIR) -> None:
    model = _xml(pouring_tree).find("TreeNodesModel")
    assert model is not None
    ports = {(d.get("ID"), p.get("name")): p.tag for d in model for p in d}
    assert ports[("Ground", "anchor")] == "output_port"
    assert ports[("Adapt", "anchor")] == "input_port" and ports[("Adapt", "goal")] == "output_port"
    assert ports[("Compensate", "goal")] == "inout_port"
    assert ports[("PlanApproach", "goal")] == "input_port"
    assert ports[("PlanApproach", "waypoints")] == ports[("PlanReplay", "waypoints")] == "output_port"
    assert ports[("TimeTrajectory", "waypoints")] == "input_port"
    assert ports[("TimeTrajectory", "trajectory")] == "output_port"
    assert ports[("Follow", "trajectory")] == "input_port"
    assert ports[("Ground", "prompt")] == ports[("PlanApproach", "n")] == "input_port"  # literals stay


def test_xml_an_adapt_as_grasped_reads_no_anchor(pouring_tree: TreeIR) -> None:
    root = _xml(pouring_tree)
    lift = next(e for e in root.iter("Adapt") if e.get("skill") == "lift_mug")
    assert lift.get("as_grasped") == "true"
    assert lift.get("anchor") is None and lift.get("goal") == "{lift_mug.goal}"


def test_xml_hands_an_after_from_the_signal_to_the_other_arms_wait(pouring_spec_path: Path) -> None:
    text = pouring_spec_path.read_text().replace(
        "{name: lift_mug, arm: left, type: state_conditioned, object: mug}",
        "{name: lift_mug, arm: left, type: state_conditioned, object: mug, after: grasp_bottle}",
    )
    tree = compile_spec(parse_spec_text(text, str(pouring_spec_path)))

    root = _xml(tree)

    wait = root.find(".//WaitFor")
    signal = root.find(".//SignalDone")
    assert wait is not None and signal is not None
    assert (wait.get("arms"), wait.get("done")) == ("left", "{grasp_bottle.done}")
    assert (signal.get("arms"), signal.get("done")) == ("right", "{grasp_bottle.done}")
    model = root.find("TreeNodesModel")
    assert model is not None
    ports = {
        decl.get("ID"): [(p.tag, p.get("name"), p.get("type")) for p in decl if p.get("name") == "done"]
        for decl in model
    }
    assert ports["WaitFor"] == [("input_port", "done", "bool")]
    assert ports["SignalDone"] == [("output_port", "done", "bool")]


def test_dot_joins_an_after_signal_to_its_wait_by_a_dashed_edge(pouring_spec_path: Path) -> None:
    text = pouring_spec_path.read_text().replace(
        "{name: lift_mug, arm: left, type: state_conditioned, object: mug}",
        "{name: lift_mug, arm: left, type: state_conditioned, object: mug, after: grasp_bottle}",
    )
    tree = compile_spec(parse_spec_text(text, str(pouring_spec_path)))
    ids = node_ids(tree.root)
    (wait,) = [i for i, n in ids.items() if n.kind == "wait"]
    (signal,) = [i for i, n in ids.items() if n.kind == "signal"]

    dot = to_dot(tree)

    assert re.search(rf'"?{re.escape(signal)}"? -> "?{re.escape(wait)}"? \[.*style=dashed', dot)
    plain = [(m.group(1), m.group(2)) for m in EDGE_STATEMENT.finditer(dot)]
    assert plain == [(i.rsplit(".", 1)[0], i) for i in ids if i != "0"]  # the tree's links stay as they are
