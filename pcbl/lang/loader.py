"""Includes: parse a file and everything it includes, each file once.

``include "p"`` is resolved relative to the including file's directory (the
current directory for text without a file).  A file is identified by its real
path, so a second include of the same file, and an include cycle, are silently
ignored.  The included declarations take the place of the ``include``, so the
merged program reads as if the files had been pasted in.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Callable

from pcbl.lang import ast
from pcbl.core.limits import MAX_INCLUDES
from pcbl.core.source import Diagnostic, PCBLError, Source, error

Parse = Callable[[str, str], ast.Program]


@dataclass
class Loaded:
    """The merged top-level declarations (includes replaced), in order."""

    decls: list[ast.Decl] = field(default_factory=list)
    sources: dict[str, Source] = field(default_factory=dict)
    diagnostics: list[Diagnostic] = field(default_factory=list)
    parse_failed: bool = False
    """Some file did not parse: checking the rest would only add noise."""


def _identity(path: str) -> str:
    return path if path.startswith("<") else os.path.realpath(path)


class _Loader:
    def __init__(self, parse: Parse):
        self.parse = parse
        self.out = Loaded()
        self.seen: set[str] = set()

    def program(self, program: ast.Program, source: Source | None) -> None:
        """Merge an already parsed program (the root)."""
        if source is not None:
            self.out.sources[source.path] = source
        self.seen.add(_identity(program.path))
        self._merge(program)

    def _merge(self, program: ast.Program) -> None:
        for decl in program.decls:
            if isinstance(decl, ast.Include):
                self._include(decl, program.path)
            else:
                self.out.decls.append(decl)

    def _include(self, inc: ast.Include, including: str) -> None:
        base = "" if including.startswith("<") else os.path.dirname(including)
        path = os.path.normpath(os.path.join(base, inc.path))
        key = _identity(path)
        if key in self.seen:
            return
        if len(self.seen) > MAX_INCLUDES:
            self.out.diagnostics.append(error(
                inc.span, f"too many included files (the limit is {MAX_INCLUDES})"))
            return
        self.seen.add(key)
        try:
            source = Source.from_path(path)
        except (OSError, UnicodeDecodeError) as exc:
            reason = "no such file" if isinstance(exc, FileNotFoundError) else _reason(exc)
            self.out.diagnostics.append(error(
                inc.span, f'cannot include "{inc.path}": {reason}', f"looked for {path}"))
            return
        self.out.sources[source.path] = source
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


def load(program: ast.Program, source: Source | None, parse: Parse) -> Loaded:
    """The root ``program`` with its includes merged, parsing included files."""
    loader = _Loader(parse)
    loader.program(program, source)
    return loader.out
