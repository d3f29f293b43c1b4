"""``vlbc fmt``: convert a spec between YAML and the ``.vlb`` DSL, or check its canonical form.

Both directions go through one canonical document: the fields the file writes
(``use:`` entries stay references, defaults stay unwritten) with their validated
values, in the order of the spec models. Writing it as YAML or as DSL and reading it
back gives an equal :class:`~vlbc.compiler.spec.TaskSpec` and the same canonical
text again. Comments are not kept.
"""

from __future__ import annotations

import argparse
import difflib
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Final

import yaml

from .dsl import DSL_SUFFIX, format_dsl, is_printable, number_text, quote
from .errors import OutputFileError, UsageError
from .spec import TaskSpec
from .spec_document import SpecDocument
from .spec_loader import SpecSyntax, read_document, spec_syntax, validate_document

YAML_SUFFIX: Final = ".yaml"

_TOP_LEVEL: Final = (
    "version",
    "task",
    "description",
    "robot",
    "demo",
    "include",
    "objects",
    "skills",
    "tolerances",
    "interpolation_n",
    "compensation",
)
_ENTRY_FIELDS: Final = {
    "objects": ("use", "name", "prompt", "kind", "anchor", "orientation", "part_of"),
    "skills": ("use", "name", "arm", "type", "object", "segment", "after", "pace", "corner", "quantile"),
}
_SETTING_FIELDS: Final = {
    "tolerances": ("reobserve_m", "geometry_m"),
    "compensation": ("base_m", "z_m"),
}


# --------------------------------------------------------------------------- canonical form


def canonical_document(document: SpecDocument, spec: TaskSpec) -> dict[str, Any]:
    """The fields ``document`` writes, with the validated values of ``spec``, in canonical order.

    Args:
        document: the spec as parsed (before ``use:`` expansion).
        spec: the same spec validated (``validate_document(document).spec``).

    Returns:
        Plain data for :func:`format_yaml` and :func:`vlbc.compiler.dsl.format_dsl`.
        An empty ``include`` is left out.
    """
    root = document.root
    assert isinstance(root, Mapping), "a validated document is a mapping"
    values = spec.model_dump(mode="json")
    out: dict[str, Any] = {}
    for key in _TOP_LEVEL:
        if key not in root:
            continue
        if key in _ENTRY_FIELDS:
            out[key] = [
                _entry(written, value, _ENTRY_FIELDS[key])
                for written, value in zip(root[key], values[key], strict=True)
            ]
        elif key in _SETTING_FIELDS:
            out[key] = {k: values[key][k] for k in _SETTING_FIELDS[key] if k in root[key]}
        elif key != "include" or values["include"]:
            out[key] = values[key]
    return out


def _entry(written: Mapping[str, Any], value: Mapping[str, Any], fields: tuple[str, ...]) -> dict[str, Any]:
    return {k: (str(written["use"]) if k == "use" else value[k]) for k in fields if k in written}


def format_spec(path: str | Path, syntax: SpecSyntax) -> str:
    """The canonical text of a spec file in ``syntax``.

    Args:
        path: a YAML or DSL spec file.
        syntax: ``yaml`` or ``dsl``.

    Returns:
        The spec written in canonical form.

    Raises:
        SpecError: the file is not a valid spec.
    """
    document = read_document(path)
    canonical = canonical_document(document, validate_document(document).spec)
    return format_dsl(canonical) if syntax == "dsl" else format_yaml(canonical)


# --------------------------------------------------------------------------- YAML writing


def format_yaml(document: Mapping[str, Any]) -> str:
    """Canonical YAML text of a plain spec document (see :func:`canonical_document`).

    Objects are block mappings, skills one flow mapping a line (``- use: x`` when
    only reused), settings block mappings.
    """
    lines: list[str] = []
    for key, value in document.items():
        if key == "objects":
            lines.append("objects:")
            for entry in value:
                fields = [f"{k}: {_yaml_value(v, flow=False)}" for k, v in entry.items()]
                lines.append("  - " + fields[0])
                lines.extend("    " + f for f in fields[1:])
        elif key == "skills":
            lines.append("skills:")
            lines.extend("  - " + _yaml_skill(entry) for entry in value)
        elif isinstance(value, Mapping):
            if not value:
                lines.append(f"{key}: {{}}")
                continue
            lines.append(f"{key}:")
            lines.extend(f"  {_yaml_key(k)}: {_yaml_value(v, flow=False)}" for k, v in value.items())
        else:
            lines.append(f"{key}: {_yaml_value(value, flow=False)}")
    return "\n".join(lines) + "\n"


def _yaml_skill(entry: Mapping[str, Any]) -> str:
    if list(entry) == ["use"]:
        return f"use: {_yaml_value(entry['use'], flow=False)}"
    return _yaml_flow(entry)


def _yaml_flow(mapping: Mapping[str, Any]) -> str:
    return "{" + ", ".join(f"{k}: {_yaml_value(v, flow=True)}" for k, v in mapping.items()) + "}"


def _yaml_value(value: object, flow: bool) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return number_text(value)
    if isinstance(value, Mapping):
        return _yaml_flow(value)
    if isinstance(value, list):
        return "[" + ", ".join(_yaml_value(v, flow=True) for v in value) + "]"
    text = str(value)
    return text if _is_plain(text, "{k: %s}" if flow else "k: %s") else quote(text)


def _yaml_key(key: str) -> str:
    return key if _is_plain(key, "%s: k") else quote(key)


def _is_plain(text: str, template: str) -> bool:
    """Whether ``text`` reads back as this very string when written without quotes."""
    if not text or text != text.strip() or not all(is_printable(c) for c in text):
        return False
    try:
        parsed = yaml.safe_load(template % text)
    except yaml.YAMLError:
        return False
    expected = {text: "k"} if template.startswith("%s") else {"k": text}
    return bool(parsed == expected)


# --------------------------------------------------------------------------- command


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``vlbc fmt``."""
    parser.add_argument("spec", help="a spec file: .yaml or .vlb")
    parser.add_argument(
        "--to",
        choices=("yaml", "dsl"),
        help="output syntax (default: the other one; with --check: the file's own)",
    )
    parser.add_argument(
        "-o",
        "--output",
        help="output file, '-' for stdout (default: the spec's stem with the output syntax's suffix)",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 (and print a diff) if the file is not in canonical form",
    )


def run_command(args: argparse.Namespace) -> int:
    """Convert or check one spec file; 0: done or canonical, 1: not canonical (``--check``)."""
    source = Path(args.spec)
    own = spec_syntax(source)
    if args.check:
        if args.to not in (None, own):
            raise UsageError("--to", args.to, (own,))  # a file is canonical in its own syntax
        return _check(source, own)
    syntax: SpecSyntax = args.to or ("yaml" if own == "dsl" else "dsl")
    text = format_spec(source, syntax)
    if args.output == "-":
        sys.stdout.write(text)
        return 0
    target = Path(args.output) if args.output else source.with_suffix(_suffix(syntax, source, own))
    if not args.output and syntax != own and target.exists() and _read(target) != text:
        raise OutputFileError(
            str(target),
            f"it exists and differs (its comments would be lost); -o {target} overwrites it",
        )
    try:
        target.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise OutputFileError(str(target), str(exc.strerror or exc)) from None
    print(f"wrote {target} ({syntax})")
    return 0


def _suffix(syntax: SpecSyntax, source: Path, own: SpecSyntax) -> str:
    if syntax == own:
        return source.suffix  # same syntax: rewrite the file in canonical form
    return DSL_SUFFIX if syntax == "dsl" else YAML_SUFFIX


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError):
        return ""


def _check(source: Path, syntax: SpecSyntax) -> int:
    canonical = format_spec(source, syntax)
    current = _read(source)
    if current == canonical:
        print(f"{source}: canonical")
        return 0
    diff = difflib.unified_diff(
        current.splitlines(keepends=True),
        canonical.splitlines(keepends=True),
        f"{source}",
        f"{source} (canonical)",
    )
    sys.stdout.writelines(diff)
    print(f"{source}: not in canonical form; `vlbc fmt {source} --to {syntax}` rewrites it")
    return 1
