"""Text view of a compiled tree (``vlbc show``), optionally with a run's last statuses.

Nodes are drawn with box characters; composites carry a mark of their kind, skill
subtrees their arms, reference object and demo span, and leaves their kind. Statuses
are keyed by the stable node ids of :func:`~vlbc.compiler.tree_ir.node_ids`, so a
trace of a run (whose repairs rebuild subtrees with the same ids) lines up with the IR.
"""

from __future__ import annotations

from collections.abc import Mapping

from vlbc.compiler.tree_ir import COMPOSITE_KINDS, DECORATOR_KINDS, NodeIR, TreeIR

MARKS = {"sequence": "→", "parallel": "⇉", "reobserve": "◎"}
STATUS_MARKS = {"SUCCESS": "✔", "FAILURE": "✘", "RUNNING": "▶", "INVALID": "○"}
STATUS_ANSI = {"SUCCESS": "\033[32m", "FAILURE": "\033[31m", "RUNNING": "\033[33m", "INVALID": "\033[90m"}
ANSI_RESET = "\033[0m"
KIND_WORDS = {"sequence": "sequence", "parallel": "parallel", "reobserve": "re-observe (closed loop)"}
SKILL_TYPE_WORDS = {"SC": "state-conditioned", "SI": "state-invariant"}


def legend(*, statuses: bool = False) -> str:
    """A one-line key to the marks of :func:`render_unicode`.

    Args:
        statuses: also explain the status marks (for a drawing with a run's statuses).

    Returns:
        ``legend: → sequence · ⇉ parallel · ... · (SC) state-conditioned · ...``, built
        from :data:`MARKS` and :data:`STATUS_MARKS` so it names every mark drawn.
    """
    keys = [f"{mark} {KIND_WORDS[kind]}" for kind, mark in MARKS.items()]
    keys.append("• leaf ‹kind›")
    keys += [f"({code}) {word} skill" for code, word in SKILL_TYPE_WORDS.items()]
    if statuses:
        keys += [f"{mark} {status}" for status, mark in STATUS_MARKS.items()]
    return "legend: " + " · ".join(keys)


def render_unicode(tree: TreeIR, statuses: Mapping[str, str] | None = None, *, color: bool = False) -> str:
    """The tree drawn with box characters, SI/SC marks on skills and optional statuses.

    Args:
        tree: the compiled tree.
        statuses: each node's last status (``SUCCESS``, ``FAILURE``, ``RUNNING``,
            ``INVALID``) keyed by its node id (``"0"``, ``"0.1"``, ...); nodes without
            an entry are drawn without a status.
        color: colour each status with ANSI escape codes (for terminals).

    Returns:
        The drawing, one node a line, headed by the task, the skill count and the hash.
    """
    known = statuses or {}
    lines = [f"{tree.task} ({tree.robot}) · {len(tree.skills)} skills · hash {tree.source_hash[:12]}"]
    if tree.either is not None:
        lines.append(
            f"arm: either · drawn for the demo's {tree.either.demo_arm} arm; at run time the arm on"
            f" {tree.either.object}'s side does it (the other arm mirrors the demo)"
        )
    lines.append(_label(tree.root, "0", tree, known, color))
    _walk(tree.root, "0", tree, known, color, "", lines)
    return "\n".join(lines)


def _label(node: NodeIR, node_id: str, tree: TreeIR, statuses: Mapping[str, str], color: bool) -> str:
    """One node's line: kind mark, name, details and status."""
    text = f"{MARKS.get(node.kind, '•')} {node.name}"
    if node.kind not in COMPOSITE_KINDS and node.kind not in DECORATOR_KINDS:
        text += f"  ‹{node.kind}›"
    elif node.skill is not None and node.kind == "sequence":
        skill = tree.skill(node.skill)
        text += f"  {'+'.join(skill.arms)} · {skill.object} · demo {skill.start_s:.1f}–{skill.end_s:.1f} s"
    status = statuses.get(node_id)
    if not status:
        return text
    badge = f"{STATUS_MARKS.get(status, '?')} {status}"
    if color and status in STATUS_ANSI:
        badge = f"{STATUS_ANSI[status]}{badge}{ANSI_RESET}"
    return f"{text}  ⟨{badge}⟩"


def _walk(
    node: NodeIR,
    node_id: str,
    tree: TreeIR,
    statuses: Mapping[str, str],
    color: bool,
    prefix: str,
    lines: list[str],
) -> None:
    """Append the lines of ``node``'s children (depth first) with their tree prefixes."""
    for i, child in enumerate(node.children):
        last = i == len(node.children) - 1
        child_id = f"{node_id}.{i}"
        lines.append(prefix + ("└── " if last else "├── ") + _label(child, child_id, tree, statuses, color))
        _walk(child, child_id, tree, statuses, color, prefix + ("    " if last else "│   "), lines)
