"""Errors raised by the perception layer."""

from __future__ import annotations

from vlbc.compiler.errors import VlbcError


class ObjectLostError(VlbcError):
    """The grounder or an anchor extractor cannot find the object in the observation.

    Args:
        prompt: the language prompt that names the object ("" when unknown, e.g. a bare mask).
        reason: why the object counts as lost, in a few words.
    """

    def __init__(self, prompt: str, reason: str) -> None:
        self.prompt = prompt
        self.reason = reason
        subject = f"object '{prompt}'" if prompt else "object"
        super().__init__(f"{subject} lost: {reason}")
