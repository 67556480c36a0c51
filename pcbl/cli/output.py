"""The files ``pcbl`` writes (``--trace``, ``--plot``, ``learn --out``): a file that
cannot be written -- a missing or unwritable directory, a path that is a directory,
a full disk -- is a :class:`~pcbl.cli.usage.UsageError` naming the path (exit code
2), whenever it shows: on opening, on a write in the middle of a run, or on closing.
Each file written is announced on stderr (:func:`wrote`)."""
from __future__ import annotations

import errno
import os
import sys

from pcbl.cli.usage import UsageError
from pcbl.core.values import printable


def cannot_write(path: str, exc: OSError) -> UsageError:
    return UsageError(f"cannot write {path!r}: {exc.strerror or exc}")


def _no_nul(path: str) -> None:
    if "\0" in path:              # the system cannot name such a file (Python: ValueError)
        raise UsageError(f"cannot write {path!r}: a file name has no NUL character")


def writable(path: str) -> None:
    """A usage error, before any work, if ``path`` could not be written for what it is
    (a directory, in a missing or unwritable directory); a full disk shows only later."""
    _no_nul(path)
    folder = os.path.dirname(path) or "."
    problem = (errno.EISDIR if os.path.isdir(path) else
               errno.ENOENT if not os.path.isdir(folder) else
               errno.EACCES if not os.access(path if os.path.exists(path) else folder, os.W_OK)
               else None)
    if problem is not None:
        raise cannot_write(path, OSError(problem, os.strerror(problem)))


class OutputFile:
    """A text file open for writing whose OSErrors (``ENOSPC`` on a full disk comes
    only when a buffer is flushed) are usage errors naming it; after one, closing
    reports nothing more."""

    def __init__(self, path: str):
        self.path = path
        _no_nul(path)
        try:
            self._file = open(path, "w", encoding="utf-8")
        except OSError as exc:
            raise cannot_write(path, exc) from None
        self._failed = False

    def write(self, text: str) -> int:
        try:
            return self._file.write(text)
        except OSError as exc:
            self._failed = True
            raise cannot_write(self.path, exc) from None

    def close(self) -> None:
        try:
            self._file.close()
        except OSError as exc:
            if not self._failed:
                raise cannot_write(self.path, exc) from None

    def __enter__(self) -> OutputFile:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def wrote(path: str) -> None:
    """Say that the file ``path`` was written: ``wrote PATH`` on stderr, whatever the
    options (the standard output may hold a ``--json`` object, and ``--quiet``
    silences only the progress line: this line says what the command did to the
    disk); the path escaped, so that a file name cannot forge an output line."""
    print(f"wrote {printable(path)}", file=sys.stderr)


def write_text(path: str, text: str) -> None:
    """Write ``text`` to the file ``path``."""
    with OutputFile(path) as f:
        f.write(text)


class StandardOutputError(Exception):
    """The standard output cannot be written (``pcbl ... > /dev/full``)."""


class StandardOutput:
    """``sys.stdout`` while a command runs: its OSErrors (a full disk) become
    :class:`StandardOutputError`, which ``pcbl`` reports as bad usage; a closed pipe
    stays a BrokenPipeError (``pcbl ... | head`` ends quietly)."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> int:
        try:
            return self.stream.write(text)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise StandardOutputError(exc.strerror or str(exc)) from None

    def flush(self) -> None:
        try:
            self.stream.flush()
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise StandardOutputError(exc.strerror or str(exc)) from None

    def __getattr__(self, name: str):
        return getattr(self.stream, name)
