"""Output files of the commands: checked before any work, written atomically.

A command that writes files (``vlbc compile -o``, ``vlbc eval --json``, ``vlbc run --video``,
``vlbc view -o`` ...) calls :func:`check_output_path` on each of them before it starts, so
a typo in a path costs nothing, and writes each with :func:`write_atomic` (or
:func:`partial_path` and :func:`commit_partial`), so a crash or an interrupt never leaves
a half-written file or an older file that looks current under the final name.
"""

from __future__ import annotations

import os
from pathlib import Path

from vlbc.compiler.errors import OutputFileError

PARTIAL_MARK = ".partial"


def check_output_path(path: Path | str) -> Path:
    """Check that ``path`` can be written (its missing folders created) without writing anything.

    Raises:
        OutputFileError: ``path`` is a folder, a file stands where a folder is needed, or the
            nearest existing folder (or the file itself) is not writable.
    """
    out = Path(path)
    if out.is_dir():
        raise OutputFileError(str(out), "it is a folder; give a file name")
    ancestor = out.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputFileError(str(out), f"'{ancestor}' is a file, not a folder")
    if out.exists() and not os.access(out, os.W_OK):
        raise OutputFileError(str(out), "permission denied (the file is read-only)")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputFileError(str(out), f"permission denied (cannot write in '{ancestor}')")
    return out


def partial_path(path: Path) -> Path:
    """The temporary name ``path`` is written under first (same folder and suffix, hidden)."""
    return path.with_name(f".{path.stem}{PARTIAL_MARK}{path.suffix}")


def commit_partial(path: Path) -> None:
    """Rename :func:`partial_path` of ``path`` over ``path`` (atomic on one file system)."""
    try:
        partial_path(path).replace(path)
    except OSError as exc:
        raise OutputFileError(str(path), exc.strerror or str(exc)) from None


def write_atomic(path: Path | str, content: str | bytes) -> Path:
    """Write ``content`` to a temporary file beside ``path``, then rename it over ``path``.

    Missing folders are created. Readers never see a half-written file.

    Raises:
        OutputFileError: the file or its folder cannot be written.
    """
    out = check_output_path(path)
    tmp = partial_path(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            tmp.write_bytes(content)
        else:
            tmp.write_text(content, encoding="utf-8")
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputFileError(str(out), exc.strerror or str(exc)) from None
    commit_partial(out)
    return out
