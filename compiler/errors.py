"""The one exception hierarchy of vlbc.

Every failure a user can cause or meet (a bad spec, a bad demo file, an unreachable
pose, a lost object) is a subclass of :class:`VlbcError`. Each exception builds its
own message from the data it carries, so callers never format error text.

This module holds the root, the compiler's errors and the few that the compiler's and
the runtime's commands both raise (:class:`UsageError`, :class:`MissingToolError`,
:class:`OutputFileError`). An error only a later stage raises lives with that stage's
code, e.g. ``ObjectLostError`` in :mod:`vlbc.runtime.perception.errors` and
``UnknownTaskError`` in :mod:`vlbc.runtime.sim.tasks.registry`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


class VlbcError(Exception):
    """Root of all vlbc errors.

    Subclasses take their data as constructor arguments and build the message from it;
    pickling (an eval worker sending an error back to the parent process) restores the
    data and the message without calling the constructor again.
    """

    def __reduce__(self) -> tuple[object, ...]:
        return (_rebuild_error, (type(self), self.args, dict(self.__dict__)))


def _rebuild_error(cls: type[VlbcError], args: tuple[object, ...], state: dict[str, object]) -> VlbcError:
    error = cls.__new__(cls)
    error.args = args
    error.__dict__.update(state)
    return error


@dataclass(frozen=True)
class SourceLocation:
    """A position in a text file (1-based line and column)."""

    path: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.column}"


class SpecError(VlbcError):
    """A task spec is invalid.

    Args:
        location: where in the spec file the problem is.
        problem: what is wrong, in a few words.
        expected: what was expected there.
        choices: the valid alternatives, when there is a closed set of them.
    """

    def __init__(
        self,
        location: SourceLocation,
        problem: str,
        expected: str = "",
        choices: Sequence[str] = (),
    ) -> None:
        self.location = location
        self.problem = problem
        self.expected = expected
        self.choices = tuple(choices)
        parts = [f"{location}: {problem}"]
        if expected:
            parts.append(f"expected {expected}")
        if self.choices:
            parts.append("valid choices: " + ", ".join(self.choices))
        super().__init__("; ".join(parts))


class DemoError(VlbcError):
    """A demonstration file is missing, malformed or of an unknown version."""

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"{path}: bad demo file: {problem}")


class DecompositionError(VlbcError):
    """The demo cannot be split into the skills the spec declares."""

    def __init__(self, arm: str, detected: int, declared: Sequence[str], detail: str = "") -> None:
        self.arm = arm
        self.detected = detected
        self.declared = tuple(declared)
        msg = (
            f"the demo has {detected} motion segment(s) for arm '{arm}' but the spec declares "
            f"{len(self.declared)} skill(s) for it ({', '.join(self.declared) or 'none'})"
        )
        if detail:
            msg += f"; {detail}"
        msg += "; give explicit `segment: {start_s, end_s}` overrides in the spec to refine the boundaries"
        super().__init__(msg)


class TreeFileError(VlbcError):
    """A compiled tree file is missing, malformed or of an unknown version."""

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"{path}: bad tree file: {problem}")


class TraceFileError(VlbcError):
    """A run trace (JSON Lines) is missing, malformed or of an unknown version.

    Args:
        path: the trace file.
        line: 1-based line number of the bad record (0 when the file as a whole is bad).
        problem: what is wrong, in a few words.
        choices: the valid alternatives, when there is a closed set of them.
    """

    def __init__(self, path: str, line: int, problem: str, choices: Sequence[str] = ()) -> None:
        self.path = path
        self.line = line
        self.problem = problem
        self.choices = tuple(choices)
        where = f"{path}:{line}" if line else path
        msg = f"{where}: bad trace file: {problem}"
        if self.choices:
            msg += "; valid choices: " + ", ".join(self.choices)
        super().__init__(msg)


class UsageError(VlbcError):
    """A command-line option has a value outside its choices (``vlbc run``, ``vlbc fmt``, ...)."""

    def __init__(self, option: str, value: str, choices: Sequence[str]) -> None:
        self.option = option
        self.value = value
        self.choices = tuple(choices)
        super().__init__(
            f"{option} {value!r}: valid choices: {', '.join(self.choices)} (comma-separated in eval)"
        )


class MissingToolError(VlbcError):
    """An external program or optional package a command needs is not installed.

    Raised by the compiler (``dot`` for ``vlbc show --format svg``) and the runtime
    (``rerun-sdk`` for ``vlbc run --rerun``).

    Args:
        tool: the program's or package's name (e.g. ``dot``, ``rerun-sdk``).
        purpose: what it was needed for.
        alternatives: what the user can do instead (install hints, other options).
    """

    def __init__(self, tool: str, purpose: str, alternatives: Sequence[str] = ()) -> None:
        self.tool = tool
        self.purpose = purpose
        self.alternatives = tuple(alternatives)
        msg = f"{purpose} needs '{tool}', which is not installed"
        if self.alternatives:
            msg += "; " + " or ".join(self.alternatives)
        super().__init__(msg)


class OutputFileError(VlbcError):
    """An output file cannot be written (missing folder, no permission, bad image format)."""

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"{path}: cannot write: {problem}")
