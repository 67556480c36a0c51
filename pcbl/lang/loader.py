"""Includes: parse a file and everything it includes, each file once.

``include "p"`` is resolved relative to the including file's directory (the
current directory for text without a file).  A file is identified by its real
path, so a second include of the same file, and an include cycle, are silently
ignored.  The included declarations take the place of the ``include``, so the
merged program reads as if the files had been pasted in.

The loader remembers which ``include`` brought each file in
(:attr:`Loaded.included_from`), so that a diagnostic in an included file can say
where it was included from (:meth:`Loaded.annotate`), like a C compiler.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Callable

from pcbl.core.limits import MAX_INCLUDES, MAX_PROGRAM_BYTES
from pcbl.core.source import Diagnostic, PCBLError, Source, Span, error
from pcbl.lang import ast

Parse = Callable[[str, str], ast.Program]
Read = Callable[[str], Source]
"""How an included file's text is read: :meth:`Source.from_path` by default; an editor
(pcbl.lang.ide) reads the unsaved text of the files it has open."""


@dataclass
class Loaded:
    """The merged top-level declarations (includes replaced), in order."""

    decls: list[ast.Decl] = field(default_factory=list)
    sources: dict[str, Source] = field(default_factory=dict)
    diagnostics: list[Diagnostic] = field(default_factory=list)
    parse_failed: bool = False
    """Some file did not parse: checking the rest would only add noise."""
    root: str = ""
    """The path of the file that was checked (as its spans spell it)."""
    included_from: dict[str, Span] = field(default_factory=dict)
    """Each included file's path (as its spans spell it) -> the span of the
    ``include`` that brought it in (the first one; later ones are skipped)."""

    def include_chain(self, path: str) -> tuple[Span, ...]:
        """The ``include`` statements that brought ``path`` in, innermost first."""
        chain: list[Span] = []
        while path in self.included_from and len(chain) <= len(self.included_from):
            span = self.included_from[path]
            chain.append(span)
            path = span.path
        return tuple(chain)

    def annotate(self, diagnostic: Diagnostic) -> Diagnostic:
        """``diagnostic`` with a ``note: included from PATH:LINE:COL`` for each level
        of inclusion of the file it points into (none in the root file)."""
        chain = self.include_chain(diagnostic.span.path)
        notes = tuple(f"included from {span}" for span in chain)
        if not notes or diagnostic.notes[-len(notes):] == notes:
            return diagnostic                 # in the root file, or annotated already
        return diagnostic.with_notes(notes)


def file_identity(path: str) -> str:
    """What makes two paths one file: its real path (a ``<name>`` of text without a
    file is its own identity)."""
    return path if path.startswith("<") else os.path.realpath(path)


def included_path(including: str, path: str) -> str:
    """The file that ``include "path"`` in the file ``including`` reads."""
    base = "" if including.startswith("<") else os.path.dirname(including)
    return os.path.normpath(os.path.join(base, path))


class _Loader:
    def __init__(self, parse: Parse, read: Read):
        self.parse = parse
        self.read = read
        self.out = Loaded()
        self.seen: set[str] = set()
        self.bytes = 0
        """The size of the files read so far (limits.MAX_PROGRAM_BYTES)."""

    def program(self, program: ast.Program, source: Source | None) -> None:
        """Merge an already parsed program (the root)."""
        if source is not None:
            self.out.sources[source.path] = source
            self.bytes = len(source.text.encode("utf-8"))
        self.seen.add(file_identity(program.path))
        self.out.root = program.path
        self._merge(program)

    def _merge(self, program: ast.Program) -> None:
        for decl in program.decls:
            if isinstance(decl, ast.Include):
                self._include(decl, program.path)
            else:
                self.out.decls.append(decl)

    def _include(self, inc: ast.Include, including: str) -> None:
        if not inc.path.endswith(".pcbl"):
            # Only PCBL files: an include is never a way to read (and echo into
            # diagnostics) another file, such as /etc/passwd.
            self.out.diagnostics.append(error(
                inc.span, f'cannot include "{inc.path}": only `.pcbl` files can be included',
                "name a PCBL source file, e.g. `include \"lib.pcbl\"`"))
            return
        path = included_path(including, inc.path)
        key = file_identity(path)
        if key in self.seen or self.bytes > MAX_PROGRAM_BYTES:   # over: reported once
            return
        if len(self.seen) > MAX_INCLUDES:
            self.out.diagnostics.append(error(
                inc.span, f"too many included files (the limit is {MAX_INCLUDES})"))
            return
        self.seen.add(key)
        try:
            source = self.read(path)
        except (OSError, UnicodeDecodeError) as exc:
            reason = "no such file" if isinstance(exc, FileNotFoundError) else _reason(exc)
            self.out.diagnostics.append(error(
                inc.span, f'cannot include "{inc.path}": {reason}', f"looked for {path}"))
            return
        self.bytes += len(source.text.encode("utf-8"))
        if self.bytes > MAX_PROGRAM_BYTES:
            # Each file is at most MAX_SOURCE_BYTES; 256 of them would be too many to
            # parse in seconds.
            self.out.diagnostics.append(error(
                inc.span, f'cannot include "{inc.path}": the program\'s files would hold '
                          f"more than {MAX_PROGRAM_BYTES} bytes together "
                          f"({self.bytes} with this one)"))
            self.out.parse_failed = True
            return
        self.out.sources[source.path] = source
        self.out.included_from[source.path] = inc.span
        try:
            program = self.parse(source.text, source.path)
        except PCBLError as exc:
            self.out.diagnostics.extend(exc.diagnostics)
            self.out.sources.update(exc.sources)
            self.out.parse_failed = True
            return
        self._merge(program)


def _reason(exc: Exception) -> str:
    if isinstance(exc, UnicodeDecodeError):
        return "not UTF-8 text"
    if isinstance(exc, IsADirectoryError):
        return "it is a directory"
    return exc.strerror or type(exc).__name__


def load(program: ast.Program, source: Source | None, parse: Parse,
         read: Read = Source.from_path) -> Loaded:
    """The root ``program`` with its includes merged, parsing included files (their
    text from ``read``)."""
    loader = _Loader(parse, read)
    loader.program(program, source)
    return loader.out
