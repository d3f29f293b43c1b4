"""IR leaf kinds map onto the runtime leaf classes, which read and write what the tree IR declares."""

from __future__ import annotations

import pytest

from vlbc.compiler.tree_ir import LEAF_KINDS, LEAF_READS, LEAF_WRITES
from vlbc.runtime.tree.builder import LEAF_CLASSES, LEAF_FACTORIES


def test_every_ir_leaf_kind_has_a_leaf_class_and_a_factory() -> None:
    assert set(LEAF_CLASSES) == set(LEAF_FACTORIES) == set(LEAF_KINDS)


@pytest.mark.parametrize("kind", LEAF_KINDS)
def test_each_leaf_class_reads_and_writes_the_blackboard_entries_the_ir_declares(kind: str) -> None:
    cls = LEAF_CLASSES[kind]

    assert cls.reads == LEAF_READS.get(kind, ())
    assert cls.writes == LEAF_WRITES.get(kind, ())
