"""``vlbc show``: draw a compiled tree, optionally with the statuses of a run.

Formats: ``unicode`` (box characters, the default), ``dot`` (Graphviz source),
``svg`` (rendered by Graphviz's ``dot`` when it is installed) and ``xml``
(BehaviorTree.CPP v4, for Groot2). With ``--trace run.jsonl`` the tree is the one
recorded in the trace's header and each node shows its final status of that run
(unicode marks and colours, DOT fill colours; the XML export carries no statuses).
A unicode drawing ends with a one-line legend of its marks (``--no-legend`` leaves it out).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from pathlib import Path

from pydantic import ValidationError

from vlbc.compiler.display import legend, render_unicode
from vlbc.compiler.errors import OutputFileError, TraceFileError
from vlbc.compiler.export import to_btcpp_xml, to_dot, to_svg
from vlbc.compiler.trace_format import read_trace
from vlbc.compiler.tree_ir import SpecNotTreeError, TreeIR, load_tree, resolve_tree_path

FORMATS: tuple[str, ...] = ("unicode", "dot", "svg", "xml")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``vlbc show``."""
    parser.add_argument("tree", nargs="?", help="tree file (default: the last one compiled here)")
    parser.add_argument("--format", choices=FORMATS, default="unicode", help="output format")
    parser.add_argument("-o", "--output", help="write to this file instead of the terminal")
    parser.add_argument(
        "--trace", help="a run trace (vlbc run --trace): draw its tree with each node's final status"
    )
    parser.add_argument(
        "--no-legend", action="store_true", help="unicode format: no key to the marks under the tree"
    )


def tree_and_statuses(tree_arg: str | None, trace_arg: str | None) -> tuple[TreeIR, dict[str, str]]:
    """The tree to draw and the statuses to draw on it.

    Args:
        tree_arg: a tree file, or None for the last one compiled here.
        trace_arg: a trace file, or None.

    Returns:
        Without a trace: the tree file's tree and no statuses. With a trace: the
        trace's tree (or ``tree_arg``'s, which must be the same compiled tree) and the
        final status of every node id the run ticked.

    Raises:
        TreeFileError: the tree file is missing or malformed.
        TraceFileError: the trace is malformed, its header's tree is not a valid
            tree, or it was recorded with a different tree than ``tree_arg``.
    """
    if trace_arg is None:
        return _tree_or_compiled_spec(resolve_tree_path(tree_arg)), {}
    trace = read_trace(trace_arg)
    try:
        recorded = TreeIR.model_validate(trace.header.tree)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "top level"
        raise TraceFileError(trace_arg, 1, f"header tree: {where}: {first['msg']}") from None
    if tree_arg is None:
        return recorded, dict(trace.final_statuses)
    tree = load_tree(Path(tree_arg))
    if tree.source_hash != recorded.source_hash:
        raise TraceFileError(
            trace_arg,
            1,
            f"recorded with tree hash {recorded.source_hash[:12]}, but {tree_arg} has hash "
            f"{tree.source_hash[:12]}; leave out the tree file to draw the trace's own tree",
        )
    return tree, dict(trace.final_statuses)


def _tree_or_compiled_spec(path: Path) -> TreeIR:
    """A tree file, or a spec compiled on the fly (not saved)."""
    try:
        return load_tree(path)
    except SpecNotTreeError:
        from vlbc.compiler.compile import compile_spec
        from vlbc.compiler.spec_loader import load_spec

        return compile_spec(load_spec(path))


def render(
    tree: TreeIR, fmt: str, statuses: Mapping[str, str], *, color: bool = False, with_legend: bool = True
) -> str:
    """The tree in format ``fmt`` (one of :data:`FORMATS`).

    Args:
        tree: the compiled tree.
        fmt: one of :data:`FORMATS`.
        statuses: each node's final status by node id (may be empty).
        color: colour unicode statuses with ANSI escape codes.
        with_legend: end a unicode drawing with the one-line :func:`~vlbc.compiler.display.legend`
            of its marks (status marks only when there are statuses).

    Raises:
        MissingToolError: ``svg`` without Graphviz installed.
    """
    if fmt == "dot":
        return to_dot(tree, statuses)
    if fmt == "svg":
        return to_svg(tree, statuses)
    if fmt == "xml":
        return to_btcpp_xml(tree)
    text = render_unicode(tree, statuses, color=color) + "\n"
    return (text + legend(statuses=bool(statuses)) + "\n") if with_legend else text


def run_command(args: argparse.Namespace) -> int:
    """Draw the tree to the terminal or ``--output``; exit code 0."""
    tree, statuses = tree_and_statuses(args.tree, args.trace)
    if args.output is None:
        color = sys.stdout.isatty()
        sys.stdout.write(render(tree, args.format, statuses, color=color, with_legend=not args.no_legend))
        return 0
    text = render(tree, args.format, statuses, with_legend=not args.no_legend)
    try:
        Path(args.output).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise OutputFileError(args.output, exc.strerror or str(exc)) from None
    print(f"wrote {args.output}")
    return 0
