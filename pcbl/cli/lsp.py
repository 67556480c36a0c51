"""``pcbl lsp``: the language server, over stdin/stdout, for editors (docs/editors.md).

pygls (the ``lsp`` extra) carries the protocol; what the answers say comes from
:mod:`pcbl.lang.ide`.  Each open file is checked as a program when it is opened and
on every change (full text sync), and the checker's diagnostics are published to the
file they point into: an error in an included file shows in that file.  An included
file that is open in the editor is read from the editor, not from the disk, and a
change to it re-checks the open files that include it.  A file's diagnostics are what
the programs of the open files found there, each once; an open file that another
open file includes is checked as part of that one, as ``pcbl check A B`` does.

The server never goes down on a program: a syntax error is a diagnostic, the
checker's limits bound hostile text, and an exception inside a handler (a bug of
PCBL) is logged on stderr and answered with nothing.
"""
from __future__ import annotations

import functools
import logging
import os
import sys

from lsprotocol import types
from pygls import uris
from pygls.lsp.server import LanguageServer
from pygls.workspace.position_codec import ServerTextPosition

from pcbl import __version__
from pcbl.core.source import Diagnostic, Source
from pcbl.lang import ide
from pcbl.lang.loader import file_identity

LOG = logging.getLogger("pcbl.lsp")

_SEVERITY = {"error": types.DiagnosticSeverity.Error,
             "warning": types.DiagnosticSeverity.Warning}
_COMPLETION_KIND = {
    "behavior": types.CompletionItemKind.Class, "layer": types.CompletionItemKind.Module,
    "input": types.CompletionItemKind.Field, "output": types.CompletionItemKind.Field,
    "register": types.CompletionItemKind.Variable, "timer": types.CompletionItemKind.Variable,
    "monostable": types.CompletionItemKind.Variable, "feature": types.CompletionItemKind.Variable,
    "variable": types.CompletionItemKind.Variable, "parameter": types.CompletionItemKind.Variable,
    "const": types.CompletionItemKind.Constant, "def": types.CompletionItemKind.Function,
    "shared": types.CompletionItemKind.Variable, "builtin": types.CompletionItemKind.Function,
    "sensor": types.CompletionItemKind.Property, "motor": types.CompletionItemKind.Property,
    "field": types.CompletionItemKind.Property, "keyword": types.CompletionItemKind.Keyword,
}
_SYMBOL_KIND = {"layer": types.SymbolKind.Namespace, "behavior": types.SymbolKind.Class}


class PcblServer(LanguageServer):
    """The server and what it knows: each open file's analysis (pcbl.lang.ide)."""

    def __init__(self):
        super().__init__("pcbl", __version__,
                         text_document_sync_kind=types.TextDocumentSyncKind.Full)
        self.analyses: dict[str, ide.Analysis] = {}
        """Open file's URI -> its analysis, in the order the files were opened."""
        self.published: set[str] = set()
        """The URIs whose last published diagnostics were not empty."""
        self.reads: dict[str, frozenset] = {}
        """Open file's URI -> the identities of the files its program reads (its analysis's)."""

    # -- paths ----------------------------------------------------------------------

    def path_of(self, uri: str) -> str:
        """The path a file is checked under: its file name, or ``<URI>`` for a buffer
        that is not a file (its includes then resolve against the current directory)."""
        path = uris.to_fs_path(uri) if uri.startswith("file:") else None
        return path or f"<{uri}>"

    def uri_of(self, path: str) -> str:
        for uri, analysis in self.analyses.items():
            if analysis.path == path:
                return uri
        return uris.from_fs_path(path) or path

    def read(self, path: str) -> Source:
        """An included file's text: the editor's when it is open there."""
        wanted = file_identity(path)
        for uri, document in list(self.workspace.text_documents.items()):
            if file_identity(self.path_of(uri)) == wanted:
                return Source(path, document.source)
        return Source.from_path(path)

    # -- checking -------------------------------------------------------------------

    def check(self, uri: str) -> None:
        """Check the file at ``uri`` and the open files whose programs read it, then
        publish the diagnostics."""
        changed = file_identity(self.path_of(uri))
        readers = [other for other in self.analyses if other != uri and changed in self.reads[other]]
        for one in [uri] + readers:
            text = self.workspace.get_text_document(one).source
            self.analyses[one] = analysis = ide.analyse(text, self.path_of(one), self.read)
            self.reads[one] = frozenset(file_identity(p) for p in analysis.files)
        self.publish_all()

    def forget(self, uri: str) -> None:
        self.analyses.pop(uri, None)
        self.reads.pop(uri, None)
        self.publish_all()

    def publish_all(self) -> None:
        """Publish the diagnostics of each open file and of each file that has or had
        some: what the programs of the open files found there, each once (those of
        an open file that is :meth:`part_of` another are that one's)."""
        found: dict[str, dict] = {}
        for uri, analysis in self.analyses.items():
            if self.part_of(uri) is None:
                for path, diagnostics in ide.by_file(analysis).items():
                    target = found.setdefault(self.uri_of(path), {})
                    for d in diagnostics:
                        target.setdefault((d.span, d.severity, d.message), d)
        for target in sorted(set(found) | self.published | set(self.analyses)):
            lines = self.lines(target)
            diagnostics = [self.diagnostic(lines, d) for d in found.get(target, {}).values()]
            self.text_document_publish_diagnostics(
                types.PublishDiagnosticsParams(uri=target, diagnostics=diagnostics))
        self.published = {target for target, diagnostics in found.items() if diagnostics}

    def part_of(self, uri: str) -> str | None:
        """The first open file (in opening order) whose program reads ``uri``'s file,
        unless ``uri``'s program reads it too and ``uri`` was opened first."""
        mine = file_identity(self.path_of(uri))
        order = list(self.analyses)
        for other in self.analyses:
            if other == uri or mine not in self.reads[other]:
                continue
            mutual = file_identity(self.path_of(other)) in self.reads[uri]
            if not mutual or order.index(other) < order.index(uri):
                return other
        return None

    def diagnostic(self, lines: list[str], d: Diagnostic) -> types.Diagnostic:
        return types.Diagnostic(range=self.to_client(lines, ide.span_range(d.span)),
                                message=ide.diagnostic_text(d), severity=_SEVERITY[d.severity],
                                source="pcbl")

    # -- positions ------------------------------------------------------------------

    def lines(self, uri: str) -> list[str]:
        """The text of ``uri`` as the parser splits it into lines."""
        path = self.path_of(uri)
        for analysis in self.analyses.values():
            if path in analysis.sources:
                return _lines(analysis.sources[path].text)
        try:
            return _lines(Source.from_path(path).text)
        except (OSError, UnicodeDecodeError):
            return []

    def asked(self, params) -> tuple[ide.Analysis, ide.Position] | None:
        """The analysis of the file a position request is about and the position in it,
        or None for a file that is not open."""
        uri = params.text_document.uri
        analysis = self.analyses.get(uri)
        return None if analysis is None else (analysis, self.from_client(uri, params.position))

    def from_client(self, uri: str, position: types.Position) -> ide.Position:
        codec = self.workspace.position_codec
        server = codec.position_from_client_units(self.lines(uri), position)
        return ide.Position(server.line, server.character)

    def to_client(self, lines: list[str], range_: ide.Range) -> types.Range:
        """``range_`` in the editor's units, in the file of ``lines`` (:meth:`lines`)."""
        codec = self.workspace.position_codec

        def convert(p: ide.Position) -> types.Position:
            if p.line >= len(lines):
                return types.Position(line=p.line, character=p.character)
            return codec.position_to_client_units(lines, ServerTextPosition(p.line, p.character))

        return types.Range(start=convert(range_.start), end=convert(range_.end))

    def location(self, location: ide.Location) -> types.Location:
        uri = self.uri_of(location.path)
        return types.Location(uri=uri, range=self.to_client(self.lines(uri), location.range))


def guarded(handler):
    """A handler that logs an exception (a bug of PCBL) and answers nothing, so that
    the server stays up."""
    @functools.wraps(handler)
    def safe(ls, params):
        try:
            return handler(ls, params)
        except Exception:
            LOG.exception("pcbl lsp: internal error in %s", handler.__name__)
            return None
    return safe


@functools.lru_cache(maxsize=32)
def _lines(text: str) -> list[str]:
    """``text`` split as the parser splits it (kept: every answer and publication of a
    file needs its lines; callers do not change the list)."""
    return text.split("\n")


def build_server() -> PcblServer:
    server = PcblServer()

    @server.feature(types.TEXT_DOCUMENT_DID_OPEN)
    @server.feature(types.TEXT_DOCUMENT_DID_CHANGE)   # pygls's feature() returns the function
    @guarded
    def did_open_or_change(ls: PcblServer, params):
        ls.check(params.text_document.uri)

    @server.feature(types.TEXT_DOCUMENT_DID_CLOSE)
    @guarded
    def did_close(ls: PcblServer, params: types.DidCloseTextDocumentParams):
        ls.forget(params.text_document.uri)

    @server.feature(types.TEXT_DOCUMENT_HOVER)
    @guarded
    def hover(ls: PcblServer, params: types.HoverParams):
        asked = ls.asked(params)
        text = ide.hover(*asked) if asked else None
        if text is None:
            return None
        return types.Hover(contents=types.MarkupContent(kind=types.MarkupKind.Markdown,
                                                        value=text))

    @server.feature(types.TEXT_DOCUMENT_DEFINITION)
    @guarded
    def definition(ls: PcblServer, params: types.DefinitionParams):
        asked = ls.asked(params)
        found = ide.definition(*asked) if asked else None
        return ls.location(found) if found is not None else None

    @server.feature(types.TEXT_DOCUMENT_COMPLETION,
                    types.CompletionOptions(trigger_characters=[".", " "]))
    @guarded
    def completion(ls: PcblServer, params: types.CompletionParams):
        asked = ls.asked(params)
        if asked is None:
            return None
        items = [types.CompletionItem(label=c.label, kind=_COMPLETION_KIND[c.kind],
                                      detail=c.detail or None, sort_text=f"{i:05d}")
                 for i, c in enumerate(ide.completions(*asked))]
        return types.CompletionList(is_incomplete=False, items=items)

    @server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    @guarded
    def document_symbol(ls: PcblServer, params: types.DocumentSymbolParams):
        uri = params.text_document.uri
        analysis = ls.analyses.get(uri)
        if analysis is None:
            return None

        lines = ls.lines(uri)

        def symbol(s: ide.Symbol) -> types.DocumentSymbol:
            return types.DocumentSymbol(name=s.name, kind=_SYMBOL_KIND[s.kind],
                                        range=ls.to_client(lines, s.range),
                                        selection_range=ls.to_client(lines, s.selection),
                                        children=[symbol(c) for c in s.children])

        return [symbol(s) for s in ide.outline(analysis)]

    return server


def serve() -> None:
    """Serve one editor on stdin/stdout until it says exit (or closes the pipe)."""
    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    # pygls closes its output when the editor says exit: give it a stream of its own,
    # so that sys.stdout stays open for the `pcbl` command's last flush.
    with os.fdopen(os.dup(sys.stdout.fileno()), "wb") as output:
        build_server().start_io(sys.stdin.buffer, output)
