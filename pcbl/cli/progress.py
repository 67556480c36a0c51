"""The progress line of a long command (``pcbl run``, the seeds of a scenario, ``pcbl
learn``, an experiment): one line on stderr, rewritten in place (``\\r``), drawn only
when stderr is a terminal and ``--quiet`` is not given.  Nothing is drawn in a run's
first second, then at most a few times a second, and the line is erased when the
command ends (or before a ``log`` line is printed), so a short run, a pipe or a log
file never sees it, and what a command prints is the same with or without it.

The run loop pays nothing for it when it is off (:meth:`Progress.chunks` gives the
whole run as one chunk); when on, it runs in chunks of about :data:`INTERVAL` each.
"""
from __future__ import annotations

import shutil
import sys
import time
from typing import Iterator

DELAY = 1.0
"""Seconds before the first draw: a run shorter than this shows nothing."""
INTERVAL = 0.25
"""Seconds between two draws (and the length the run loop aims at for a chunk)."""
LONGEST_CHUNK = 100_000
"""Most slices run between two looks at the clock."""

clock = time.monotonic
"""The clock of the progress line (seconds)."""


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):       # no isatty, or closed
        return False


class Progress:
    """``done/total unit (rate unit/s)`` (:meth:`advance`) or a line of text
    (:meth:`text`) on ``stream`` (default: stderr), when it is a terminal and not
    ``quiet``; a context manager that erases the line at the end."""

    def __init__(self, total: int = 0, unit: str = "slices", *, quiet: bool = False,
                 stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = not quiet and _is_terminal(self.stream)
        self.total, self.unit, self.done = total, unit, 0
        self._start = clock()
        self._next = self._start + DELAY
        self._width = 0                        # characters of the line shown; 0: none

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc_info) -> None:
        self.clear()

    def advance(self, n: int = 1) -> None:
        """``n`` more of the ``total`` units are done."""
        self.done += n
        if self.enabled and self._due():
            elapsed = clock() - self._start
            rate = f" ({self.done / elapsed:,.0f} {self.unit}/s)" if elapsed > 0 else ""
            self._draw(f"{self.done:,}/{self.total:,} {self.unit}{rate}")

    def text(self, line: str) -> None:
        """Show ``line`` (an experiment's own progress text)."""
        if self.enabled and self._due():
            self._draw(line)

    def chunks(self, total: int) -> Iterator[int]:
        """Sizes adding up to ``total``, to run one after the other, counted in
        :meth:`advance` as each is done: the whole ``total`` at once when the line
        is off; else chunks that take about :data:`INTERVAL` each (doubled while
        shorter, halved while longer)."""
        if not self.enabled:
            if total > 0:
                yield total
            self.done += max(total, 0)
            return
        left, size = total, 1
        while left > 0:
            n = min(size, left)
            began = clock()
            yield n
            left -= n
            self.advance(n)
            took = clock() - began
            if took < INTERVAL / 2:
                size = min(2 * size, LONGEST_CHUNK)
            elif took > 2 * INTERVAL:
                size = max(size // 2, 1)

    def clear(self) -> None:
        """Erase the line, if one is shown (before other output, and at the end)."""
        if self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self.stream.flush()
            self._width = 0

    def _due(self) -> bool:
        now = clock()
        if now < self._next:
            return False
        self._next = now + INTERVAL
        return True

    def _draw(self, line: str) -> None:
        columns = shutil.get_terminal_size().columns
        line = line[:max(columns - 1, 1)]      # a wrapped line would not be rewritten
        self.stream.write("\r" + line + " " * max(self._width - len(line), 0))
        self.stream.flush()
        self._width = max(len(line), 1)
