"""Placeholder: being implemented."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The command's arguments."""


def run_command(args: argparse.Namespace) -> int:
    """Not implemented yet."""
    raise NotImplementedError
