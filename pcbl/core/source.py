"""Source text, spans and diagnostics: the one error model of PCBL.

Every phase (parser, checker, compiler, runtime) reports problems as
:class:`Diagnostic` objects pointing at a :class:`Span`.  A phase collects all
diagnostics of a file and raises one :class:`PCBLError` carrying them sorted,
as miniwdl's ``MultipleValidationErrors``; the CLI prints them gcc-style::

    path:line:col: error: message
        the source line
            ^
        hint: did you mean `Step`?
        note: included from main.pcbl:3:1

A diagnostic in an included file carries one ``note: included from PATH:LINE:COL``
per level of inclusion, innermost first (the ``include`` that brought the file in,
then the one that brought that file in, up to the file that was checked), as a C
compiler's "In file included from".
"""
from __future__ import annotations

import functools
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

from pcbl.core import limits
from pcbl.core.frozen import FrozenBase, frozen
from pcbl.core.values import printable


class NotASourceFile(OSError):
    """A path that cannot be a PCBL source file; ``strerror`` says why."""

    def __init__(self, reason: str):
        super().__init__(None, reason)


@dataclass(frozen=True)
class Source:
    """A file's text and its name as shown in diagnostics."""

    path: str
    text: str

    @classmethod
    def from_path(cls, path: str | Path) -> "Source":
        """The UTF-8 text of the file at ``path``.  Only a regular file of at most
        limits.MAX_SOURCE_BYTES is read: a device (``/dev/zero``), a FIFO or a terminal
        could block or never end, and the size is checked before reading.  Anything
        else raises :class:`NotASourceFile` (an OSError, with the reason as
        ``strerror``); bytes that are not UTF-8 raise UnicodeDecodeError."""
        name = str(path)
        if "\0" in name:
            raise NotASourceFile("the path holds a NUL byte")
        # Non-blocking, so that opening a FIFO returns at once; fstat then says what
        # the opened file is (no window between a check and the open).
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
        try:
            mode = os.fstat(fd)
            if stat.S_ISDIR(mode.st_mode):
                raise NotASourceFile("it is a directory")
            if not stat.S_ISREG(mode.st_mode):
                raise NotASourceFile("not a regular file (a device, FIFO or socket)")
            if mode.st_size > limits.MAX_SOURCE_BYTES:
                raise NotASourceFile(f"larger than {limits.MAX_SOURCE_BYTES} bytes "
                                     f"(limits.MAX_SOURCE_BYTES)")
            chunks, left = [], limits.MAX_SOURCE_BYTES + 1
            while left > 0:
                chunk = os.read(fd, min(left, 1 << 16))
                if not chunk:
                    break
                chunks.append(chunk)
                left -= len(chunk)
        finally:
            os.close(fd)
        data = b"".join(chunks)
        if len(data) > limits.MAX_SOURCE_BYTES:     # it grew while being read
            raise NotASourceFile(f"larger than {limits.MAX_SOURCE_BYTES} bytes "
                                 f"(limits.MAX_SOURCE_BYTES)")
        return cls(name, data.decode("utf-8"))

    @functools.cached_property
    def _lines(self) -> list[str]:
        # Split once (40,000 diagnostics must not split the file 40,000 times), on
        # "\n" only: lark counts lines that way (splitlines() also breaks on \f,
        # \x1c, \u2028, which would show the wrong line above the caret).
        return self.text.split("\n")

    def line(self, number: int) -> str:
        """The text of 1-based line ``number`` without its newline ('' if out of range)."""
        lines = self._lines
        return lines[number - 1].rstrip("\r") if 1 <= number <= len(lines) else ""


@frozen
class Span(FrozenBase):
    """A region of a source file; lines and columns are 1-based, ends inclusive."""

    path: str
    line: int
    column: int
    end_line: int | None = None
    end_column: int | None = None

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.column}"


NO_SPAN = Span("<builtin>", 0, 0)

ERROR = "error"
WARNING = "warning"


@dataclass(frozen=True, order=True)
class Diagnostic:
    """One problem found in a program.  Ordered by file, position, then message."""

    span: Span = field(compare=False)
    severity: str = field(compare=False)
    message: str = field(compare=False)
    hint: str | None = field(default=None, compare=False)
    notes: tuple[str, ...] = field(default=(), compare=False)
    """Lines rendered as ``note: ...`` after the hint (e.g. ``included from a.pcbl:3:1``)."""
    # Sort key, derived from the fields above (dataclass ordering compares this only).
    _key: tuple = field(default=(), init=False, repr=False, compare=True)

    def __post_init__(self) -> None:
        key = (self.span.path, self.span.line, self.span.column, self.severity != ERROR,
               self.message)
        object.__setattr__(self, "_key", key)

    @property
    def is_error(self) -> bool:
        return self.severity == ERROR

    def render(self, sources: dict[str, Source] | None = None) -> str:
        """gcc-style text: header line, the source line, a caret, the hint, the notes."""
        out = [f"{self.span}: {self.severity}: {self.message}"]
        source = (sources or {}).get(self.span.path)
        text = source.line(self.span.line) if source else ""
        if text:
            width = 1
            if self.span.end_line == self.span.line and self.span.end_column:
                width = max(1, self.span.end_column - self.span.column + 1)
            out.extend("    " + line for line in _echo(text, self.span.column, width))
        if self.hint:
            out.append(f"    hint: {self.hint}")
        out.extend(f"    note: {note}" for note in self.notes)
        return "\n".join(out)

    def with_notes(self, notes: tuple[str, ...]) -> "Diagnostic":
        """This diagnostic with ``notes`` added after its own."""
        if not notes:
            return self
        return Diagnostic(self.span, self.severity, self.message, self.hint,
                          self.notes + tuple(notes))


ECHO_WIDTH = 160
"""Most characters of a source line shown above a caret: a line of a megabyte (one
long literal) is shown around the caret, between ``...``."""


def _echo(text: str, column: int, width: int) -> tuple[str, str]:
    """The source line as shown and its caret line.  A character that a terminal would
    not show as itself (a control character, an escape sequence's ESC, a bidi override)
    is shown escaped, as ``log`` shows strings (pcbl.core.values.printable): a line of
    the program must not drive the terminal or reorder what it shows.  Tabs are kept,
    in the caret line too, so that the caret lines up."""
    start = max(0, min(column - 1 - ECHO_WIDTH // 2, len(text) - ECHO_WIDTH))
    end = min(len(text), start + ECHO_WIDTH)
    shown, under = ["..."] if start else [], ["   "] if start else []
    for i in range(start, end):
        ch = text[i]
        piece = ch if ch == "\t" else printable(ch)
        shown.append(piece)
        marks = "\t" if ch == "\t" else " " * len(piece)
        if column - 1 <= i < column - 1 + width:
            marks = ("^" if i == column - 1 else "~") + "~" * (len(marks) - 1)
        under.append(marks)
    if end < len(text):
        shown.append("...")
    if column - 1 >= end:                      # the span starts past the line's end
        under.append("^")
    return "".join(shown), "".join(under).rstrip()


def error(span: Span, message: str, hint: str | None = None) -> Diagnostic:
    return Diagnostic(span, ERROR, message, hint)


def warning(span: Span, message: str, hint: str | None = None) -> Diagnostic:
    return Diagnostic(span, WARNING, message, hint)


class PCBLError(Exception):
    """The root error of PCBL: one or more diagnostics, at least one an error.

    ``sources`` maps paths to their text so :meth:`render` can show the lines.
    """

    def __init__(self, diagnostics: list[Diagnostic], sources: dict[str, Source] | None = None):
        self.diagnostics = sorted(diagnostics)
        self.sources = dict(sources or {})
        super().__init__(self.render())

    def render(self) -> str:
        return render_diagnostics(self.diagnostics, self.sources)


SHOWN_DIAGNOSTICS = 100
"""Most diagnostics :func:`render_diagnostics` shows (errors first): a program with
40,000 mistakes gets the first hundred and a count of the rest."""


def render_diagnostics(diagnostics, sources: dict[str, Source] | None = None) -> str:
    """The text of sorted ``diagnostics``: the errors, then as many warnings as fit in
    SHOWN_DIAGNOSTICS, in order; a last line counts those not shown."""
    errors = [d for d in diagnostics if d.is_error][:SHOWN_DIAGNOSTICS]
    room = SHOWN_DIAGNOSTICS - len(errors)
    warnings = [d for d in diagnostics if not d.is_error][:room]
    shown = {id(d) for d in errors + warnings}
    text = [d.render(sources) for d in diagnostics if id(d) in shown]
    left = len(diagnostics) - len(shown)
    if left:
        text.append(f"... and {left} more diagnostic{'s' * (left != 1)} not shown")
    return "\n".join(text)


class RuntimeFault(Exception):
    """A rule raised while running (division by zero, NaN to a motor, bad index).

    Carries the ``.pcbl`` location of the statement or expression that failed.
    The scheduler stops only the faulting behavior instance unless strict.
    """

    def __init__(self, span: Span, message: str, instance: str | None = None):
        self.span = span
        self.message = message
        self.instance = instance
        super().__init__(f"{span}: runtime error: {message}")


HINT_CANDIDATES = 1000
"""Most names a 'did you mean' hint compares with: beyond, no hint (each comparison
is slow, and a program of 40,000 constants with as many unknown names would take
hours)."""


def nearest_name(name: str, candidates) -> str | None:
    """The candidate closest to ``name`` (for 'did you mean' hints), or None."""
    import difflib

    if hasattr(candidates, "__len__") and len(candidates) > HINT_CANDIDATES:
        return None
    names: set[str] = set()
    for candidate in candidates:         # stops early: a caller may pass a lazy chain
        names.add(candidate)
        if len(names) > HINT_CANDIDATES:
            return None
    found = difflib.get_close_matches(name, sorted(names), n=1, cutoff=0.6)
    return found[0] if found else None
