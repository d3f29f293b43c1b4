"""The spec reference (``docs/spec_reference.md``), generated from the pydantic models.

Every model reachable from :class:`~vlbc.compiler.spec.TaskSpec` gets a table of its
fields (type, default, constraints, description) and every enumeration its valid
choices, so the reference cannot drift from what the loader accepts. Regenerate with::

    python -m vlbc.compiler.spec_reference > docs/spec_reference.md

``tests/test_spec_reference.py`` checks that the committed file equals this output.
"""

from __future__ import annotations

import enum
import inspect
import sys
import types
import typing
from typing import Any, Literal

from annotated_types import Ge, Gt, Le, Lt, MaxLen, MinLen
from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from vlbc.compiler.spec import SPEC_VERSION, TaskSpec

_SCALARS = {str: "string", int: "integer", float: "number", bool: "boolean"}

_INTRO = f"""\
# Spec reference

<!-- Generated from compiler/spec.py by `python -m vlbc.compiler.spec_reference`; do not edit. -->

Every field of a task spec (format version {SPEC_VERSION}), generated from the models in
`compiler/spec.py`. [spec.md](spec.md) explains how to write a spec, `vlbc schema`
prints the same as JSON Schema for editors, and `vlbc check SPEC` validates a spec
against its demo. A spec file is a [`TaskSpec`](#taskspec) mapping; unknown fields
are errors. An entry of `objects` or `skills` may instead be `use: alias.name` (plus
fields that override the reused ones), naming a declaration of a spec listed in
`include` (see spec.md, "Reusing skills").
"""


def _anchor(name: str) -> str:
    return f"[`{name}`](#{name.lower()})"


def _cell(text: str) -> str:
    """Text made safe for a Markdown table cell."""
    return text.replace("|", "\\|").replace("\n", " ")


def _is_model(tp: object) -> bool:
    return inspect.isclass(tp) and issubclass(tp, BaseModel)


def _is_enum(tp: object) -> bool:
    return inspect.isclass(tp) and issubclass(tp, enum.Enum)


def _union_members(tp: object) -> tuple[Any, ...] | None:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return typing.get_args(tp)
    return None


def type_text(tp: Any) -> str:
    """A readable Markdown rendering of a field's annotation (choices spelled out)."""
    members = _union_members(tp)
    if members is not None:
        return " or ".join(type_text(m) for m in members)
    origin = typing.get_origin(tp)
    if origin is Literal:
        return " \\| ".join(f"`{v}`" for v in typing.get_args(tp))
    if origin is list:
        return f"list of {type_text(typing.get_args(tp)[0])}"
    if origin is dict:
        key, value = typing.get_args(tp)
        return f"mapping of {type_text(key)} to {type_text(value)}"
    if _is_enum(tp):
        return " \\| ".join(f"`{m.value}`" for m in tp)
    if _is_model(tp):
        return _anchor(tp.__name__)
    return _SCALARS.get(tp, getattr(tp, "__name__", str(tp)))


def _yaml_value(value: Any) -> str:
    """A default value as it would be written in YAML."""
    if isinstance(value, enum.Enum):
        return str(value.value)
    if isinstance(value, BaseModel):
        inner = ", ".join(f"{k}: {_yaml_value(v)}" for k, v in value.model_dump(mode="json").items())
        return "{" + inner + "}"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value if value else '""'
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_yaml_value(v)}" for k, v in value.items()) + "}"
    return repr(value)


def default_text(info: FieldInfo) -> str:
    """``required`` or the default value in backticks."""
    if info.default_factory is not None:
        return f"`{_yaml_value(info.default_factory())}`"  # type: ignore[call-arg]
    if info.default is PydanticUndefined:
        return "required"
    return f"`{_yaml_value(info.default)}`"


def constraints_text(info: FieldInfo) -> str:
    """Bounds, lengths and patterns of a field, comma-separated."""
    out = []
    is_list = typing.get_origin(info.annotation) is list
    for meta in info.metadata:
        if isinstance(meta, Ge):
            out.append(f"≥ {meta.ge}")
        elif isinstance(meta, Gt):
            out.append(f"> {meta.gt}")
        elif isinstance(meta, Le):
            out.append(f"≤ {meta.le}")
        elif isinstance(meta, Lt):
            out.append(f"< {meta.lt}")
        elif isinstance(meta, MinLen):
            out.append(f"at least {meta.min_length} {'entry' if is_list else 'character'}")
        elif isinstance(meta, MaxLen):
            out.append(f"at most {meta.max_length}")
        elif getattr(meta, "pattern", None):
            out.append(f"matches `{meta.pattern}`")
    return ", ".join(out)


def _summary(cls: type) -> str:
    """The first paragraph of a class docstring."""
    doc = inspect.getdoc(cls) or ""
    return " ".join(doc.split("\n\n", 1)[0].split())


def _nested(tp: Any) -> list[Any]:
    """Models and enums mentioned in an annotation, in order."""
    if _is_model(tp) or _is_enum(tp):
        return [tp]
    return [t for arg in typing.get_args(tp) for t in _nested(arg)]


def reachable(root: type[BaseModel] = TaskSpec) -> tuple[list[type[BaseModel]], list[type[enum.Enum]]]:
    """The models and enums reachable from ``root``, depth first in field order."""
    models: list[type[BaseModel]] = []
    enums: list[type[enum.Enum]] = []

    def visit(cls: type[BaseModel]) -> None:
        models.append(cls)
        for info in cls.model_fields.values():
            for tp in _nested(info.annotation):
                if _is_enum(tp) and tp not in enums:
                    enums.append(tp)
                elif _is_model(tp) and tp not in models:
                    visit(tp)

    visit(root)
    return models, enums


def _model_section(cls: type[BaseModel]) -> list[str]:
    lines = [f"## {cls.__name__}", "", _summary(cls), ""]
    lines += ["| field | type | default | constraints | description |", "|---|---|---|---|---|"]
    for name, info in cls.model_fields.items():
        cells = (
            f"`{name}`",
            type_text(info.annotation),
            default_text(info),
            _cell(constraints_text(info)),
            _cell(info.description or ""),
        )
        lines.append("| " + " | ".join(cells) + " |")
    return [*lines, ""]


def _enum_section(cls: type[enum.Enum]) -> list[str]:
    choices = ", ".join(f"`{m.value}`" for m in cls)
    return [f"### {cls.__name__}", "", _summary(cls), "", f"Valid choices: {choices}.", ""]


def reference_markdown() -> str:
    """The whole reference document."""
    models, enums = reachable()
    lines = [_INTRO]
    for model in models:
        lines += _model_section(model)
    lines += ["## Choices", ""]
    for choices in enums:
        lines += _enum_section(choices)
    return "\n".join(lines).rstrip("\n") + "\n"


def main() -> int:
    """Print the reference to stdout."""
    sys.stdout.write(reference_markdown())
    return 0


if __name__ == "__main__":
    sys.exit(main())
