"""Text views of a compiled tree (``vlbc show``)."""

from __future__ import annotations

from collections.abc import Mapping

from vlbc.compiler.tree_ir import COMPOSITE_KINDS, DECORATOR_KINDS, NodeIR, TreeIR

MARKS = {"sequence": "→", "parallel": "⇉", "reobserve": "◎"}


def _label(node: NodeIR, tree: TreeIR, statuses: Mapping[str, str]) -> str:
    mark = MARKS.get(node.kind, "•")
    text = f"{mark} {node.name}"
    if node.kind not in COMPOSITE_KINDS and node.kind not in DECORATOR_KINDS:
        text += f"  ‹{node.kind}›"
    elif node.skill is not None and node.kind == "sequence":
        skill = tree.skill(node.skill)
        text += f"  {'+'.join(skill.arms)} · {skill.object} · demo {skill.start_s:.1f}–{skill.end_s:.1f} s"
    status = statuses.get(node.name)
    return f"{text}  ⟨{status}⟩" if status else text


def render_unicode(tree: TreeIR, statuses: Mapping[str, str] | None = None) -> str:
    """The tree drawn with box characters, SI/SC marks on skills, optional last statuses by node name."""
    lines = [f"{tree.task} ({tree.robot}) · {len(tree.skills)} skills · hash {tree.source_hash[:12]}"]
    lines.append(_label(tree.root, tree, statuses or {}))
    _walk(tree.root, tree, statuses or {}, "", lines)
    return "\n".join(lines)


def _walk(node: NodeIR, tree: TreeIR, statuses: Mapping[str, str], prefix: str, lines: list[str]) -> None:
    for i, child in enumerate(node.children):
        last = i == len(node.children) - 1
        lines.append(prefix + ("└── " if last else "├── ") + _label(child, tree, statuses))
        _walk(child, tree, statuses, prefix + ("    " if last else "│   "), lines)
