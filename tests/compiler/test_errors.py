"""The error hierarchy: messages built from data, and errors that survive process pools."""

from __future__ import annotations

import pickle

import pytest

from vlbc.compiler import errors
from vlbc.compiler.errors import SourceLocation, SpecError, VlbcError
from vlbc.runtime.sim.tasks.registry import UnknownTaskError


def _subclasses(cls: type[VlbcError]) -> list[type[VlbcError]]:
    found = []
    for sub in cls.__subclasses__():
        found += [sub, *_subclasses(sub)]
    return found


@pytest.mark.parametrize(
    "error",
    [
        UnknownTaskError("box_lift", ("pouring", "handover")),
        SpecError(SourceLocation("task.yaml", 3, 5), "unknown anchor 'centre'", "an anchor", ["centroid"]),
    ],
)
def test_an_error_pickled_by_a_worker_comes_back_with_its_message_and_data(error: VlbcError) -> None:
    back = pickle.loads(pickle.dumps(error))

    assert type(back) is type(error)
    assert str(back) == str(error)
    assert back.__dict__ == error.__dict__


def test_every_error_class_derives_from_the_one_root() -> None:
    classes = [c for c in vars(errors).values() if isinstance(c, type) and issubclass(c, Exception)]

    assert all(issubclass(c, VlbcError) for c in classes)
    assert len(_subclasses(VlbcError)) >= 10
