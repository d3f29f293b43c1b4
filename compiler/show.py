"""``vlbc show``: draw a compiled tree."""

from __future__ import annotations

import argparse

from vlbc.compiler.display import render_unicode
from vlbc.compiler.tree_ir import load_tree, resolve_tree_path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``vlbc show``."""
    parser.add_argument("tree", nargs="?", help="tree file (default: the last one compiled here)")


def run_command(args: argparse.Namespace) -> int:
    """Print the tree; exit code 0."""
    print(render_unicode(load_tree(resolve_tree_path(args.tree))))
    return 0
