"""``pcbl lsp`` end to end: an editor's client (pytest-lsp) talks to the server over
stdio, as an editor would: diagnostics while typing, hover, go to definition (into
an included file), completion, document symbols, and a server that survives bad input.

One server serves the module (starting one takes about a second); each test opens
files of its own, under its own names."""
from __future__ import annotations

import asyncio
import os
import sys
from pathlib import Path

import pytest
import pytest_lsp
from lsprotocol import types
from pygls import uris
from pytest_lsp import ClientServerConfig, LanguageClient

import pcbl

#: The server runs the pcbl that the tests import (a checkout or an installed wheel).
_PACKAGE_ROOT = str(Path(pcbl.__file__).resolve().parents[1])
_ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(
    [_PACKAGE_ROOT] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))

#: The tests that talk to the server, on the event loop of its (module) fixture.
on_the_server = pytest.mark.asyncio(loop_scope="module")

BUMPER = """\
robot cart
const GAIN = 0.8

layer cruise {
  behavior Cruise {
    output speed: float
    register ticks: int = 0
    whenever true { speed <- GAIN; ticks = ticks + 1 }
  }
  connect Cruise.speed -> motor.wheel[w].target for w in 1..2
}
"""


@pytest_lsp.fixture(scope="module", config=ClientServerConfig(
    server_command=[sys.executable, "-m", "pcbl", "lsp"], server_env=_ENV))
async def client(lsp_client: LanguageClient):
    await lsp_client.initialize_session(types.InitializeParams(
        capabilities=types.ClientCapabilities()))
    yield
    await lsp_client.shutdown_session()


async def open_file(client: LanguageClient, path: Path, text: str | None = None) -> str:
    """Open ``path`` (with ``text``, or its contents) and wait for its diagnostics."""
    uri = uris.from_fs_path(str(path))
    client.diagnostics.pop(uri, None)
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id="pcbl", version=1,
                                             text=path.read_text() if text is None else text)))
    await diagnostics_of(client, uri)
    return uri


async def diagnostics_of(client: LanguageClient, uri: str) -> list[types.Diagnostic]:
    """The diagnostics published for ``uri`` (waiting for them: at most 20 s, so that a
    server that publishes none fails the test instead of hanging it)."""
    async def published():
        while uri not in client.diagnostics:
            await client.wait_for_notification(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)

    await asyncio.wait_for(published(), 20)
    return list(client.diagnostics[uri])


async def change(client: LanguageClient, uri: str, text: str, version: int) -> list:
    client.diagnostics.pop(uri, None)
    client.text_document_did_change(types.DidChangeTextDocumentParams(
        text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=version),
        content_changes=[types.TextDocumentContentChangeWholeDocument(text=text)]))
    return await diagnostics_of(client, uri)


def at(text: str, needle: str, offset: int = 0) -> types.Position:
    """The position of ``needle``'s first occurrence in ``text``, plus ``offset``."""
    i = text.index(needle) + offset
    line = text.count("\n", 0, i)
    return types.Position(line=line, character=i - (text.rfind("\n", 0, i) + 1))


@on_the_server
async def test_an_error_is_published_with_the_checkers_message_and_range(client, tmp_path):
    text = BUMPER.replace("ticks + 1", "tikcs + 1")
    uri = await open_file(client, tmp_path / "typo.pcbl", text)
    [d] = client.diagnostics[uri]
    assert d.message == "unknown name `tikcs`\nhint: did you mean `ticks`?"
    assert d.severity == types.DiagnosticSeverity.Error
    assert d.range == types.Range(start=at(text, "tikcs"), end=at(text, "tikcs", 5))


@on_the_server
async def test_a_change_that_fixes_the_error_clears_the_diagnostics(client, tmp_path):
    uri = await open_file(client, tmp_path / "fixme.pcbl", BUMPER.replace("GAIN;", "GAIN +;"))
    assert [d.message for d in client.diagnostics[uri]][0].startswith("expected")
    assert await change(client, uri, BUMPER, version=2) == []


@on_the_server
async def test_an_error_in_an_included_file_goes_to_that_file(client, tmp_path):
    (tmp_path / "_gains.pcbl").write_text("const GAIN = 0.8 +\n")
    main = tmp_path / "main.pcbl"
    text = 'include "_gains.pcbl"\n' + BUMPER.replace("const GAIN = 0.8\n", "")
    uri = await open_file(client, main, text)
    included = uris.from_fs_path(str(tmp_path / "_gains.pcbl"))
    [d] = await diagnostics_of(client, included)
    assert d.range.start == types.Position(line=0, character=18)
    assert d.message.startswith("expected an expression")
    assert list(client.diagnostics[uri]) == []


@on_the_server
async def test_hover_shows_a_registers_type_and_a_behaviors_ports(client, tmp_path):
    uri = await open_file(client, tmp_path / "hover.pcbl", BUMPER)
    document = types.TextDocumentIdentifier(uri=uri)
    register = await client.text_document_hover_async(types.HoverParams(
        text_document=document, position=at(BUMPER, "ticks + 1")))
    assert "register ticks: int = 0" in register.contents.value
    assert "type `int`; initial value `0`" in register.contents.value
    behavior = await client.text_document_hover_async(types.HoverParams(
        text_document=document, position=at(BUMPER, "Cruise.speed")))
    assert "inputs: none" in behavior.contents.value
    assert "outputs: `speed: float`" in behavior.contents.value
    constant = await client.text_document_hover_async(types.HoverParams(
        text_document=document, position=at(BUMPER, "GAIN;")))
    assert "value `0.8`" in constant.contents.value


@on_the_server
async def test_definition_of_a_port_and_of_an_included_constant(client, tmp_path):
    (tmp_path / "_gains.pcbl").write_text("# gains\nconst GAIN = 0.8\n")
    text = 'include "_gains.pcbl"\n' + BUMPER.replace("const GAIN = 0.8\n", "")
    uri = await open_file(client, tmp_path / "defs.pcbl", text)
    document = types.TextDocumentIdentifier(uri=uri)
    port = await client.text_document_definition_async(types.DefinitionParams(
        text_document=document, position=at(text, "Cruise.speed", 8)))
    assert port.uri == uri
    assert port.range == types.Range(start=at(text, "speed: float"), end=at(text, ": float"))
    gain = await client.text_document_definition_async(types.DefinitionParams(
        text_document=document, position=at(text, "GAIN;")))
    assert gain.uri == uris.from_fs_path(str(tmp_path / "_gains.pcbl"))
    assert gain.range == types.Range(start=types.Position(line=1, character=6),
                                     end=types.Position(line=1, character=10))
    include = await client.text_document_definition_async(types.DefinitionParams(
        text_document=document, position=at(text, "_gains")))
    assert include.uri == gain.uri


@on_the_server
async def test_completion_after_connect_and_after_a_behavior(client, tmp_path):
    text = BUMPER + "connect \n"
    uri = await open_file(client, tmp_path / "complete.pcbl", text)
    assert client.diagnostics[uri]                  # the unfinished line is an error
    document = types.TextDocumentIdentifier(uri=uri)
    behaviors = await client.text_document_completion_async(types.CompletionParams(
        text_document=document, position=types.Position(line=11, character=8)))
    assert [item.label for item in behaviors.items] == ["Cruise"]
    await change(client, uri, BUMPER + "connect Cruise.\n", version=2)
    ports = await client.text_document_completion_async(types.CompletionParams(
        text_document=document, position=types.Position(line=11, character=15)))
    assert [(item.label, item.detail) for item in ports.items] == [("speed", "float")]
    await change(client, uri, BUMPER + "connect Cruise.speed -> motor.\n", version=3)
    motors = await client.text_document_completion_async(types.CompletionParams(
        text_document=document, position=types.Position(line=11, character=30)))
    assert "wheel" in [item.label for item in motors.items]


@on_the_server
async def test_document_symbols_nest_behaviors_in_their_layer(client, tmp_path):
    uri = await open_file(client, tmp_path / "symbols.pcbl", BUMPER)
    [layer] = await client.text_document_document_symbol_async(types.DocumentSymbolParams(
        text_document=types.TextDocumentIdentifier(uri=uri)))
    assert (layer.name, layer.kind) == ("cruise", types.SymbolKind.Namespace)
    [behavior] = layer.children
    assert (behavior.name, behavior.kind) == ("Cruise", types.SymbolKind.Class)
    assert behavior.range == types.Range(start=at(BUMPER, "behavior Cruise"),
                                         end=at(BUMPER, "  }\n  connect", 3))
    assert behavior.selection_range == types.Range(start=at(BUMPER, "Cruise {"),
                                                   end=at(BUMPER, " {\n    output"))


@on_the_server
async def test_hostile_text_is_a_diagnostic_and_the_server_stays_up(client, tmp_path):
    deep = "const X = " + "(" * 5000 + "1" + ")" * 5000 + "\n"
    uri = await open_file(client, tmp_path / "deep.pcbl", deep + "\x00 behavior {{{")
    assert any(d.severity == types.DiagnosticSeverity.Error for d in client.diagnostics[uri])
    hover = await client.text_document_hover_async(types.HoverParams(
        text_document=types.TextDocumentIdentifier(uri=uri),
        position=types.Position(line=0, character=7)))
    assert hover is None
    fine = await open_file(client, tmp_path / "after.pcbl", BUMPER)
    assert list(client.diagnostics[fine]) == []


def test_without_pygls_the_command_says_which_extra_to_install(monkeypatch, capsys):
    from pcbl.cli import main

    monkeypatch.setitem(sys.modules, "pygls", None)      # `import pygls` fails
    assert main(["lsp"]) == 2
    assert capsys.readouterr().err == \
        "pcbl: error: pcbl lsp needs pygls: pip install 'pcbl[lsp]'\n"


def test_the_help_says_what_the_command_is_for(capsys):
    from pcbl.cli import main

    assert main(["lsp", "--help"]) == 0
    assert "language server" in capsys.readouterr().out.replace("\n", " ")


def test_a_handler_that_fails_is_logged_and_answers_nothing(caplog):
    from pcbl.cli.lsp import guarded

    def hover(ls, params):
        raise KeyError("a bug")

    with caplog.at_level("ERROR", logger="pcbl.lsp"):
        assert guarded(hover)(None, None) is None
    assert "internal error in hover" in caplog.text and "KeyError: 'a bug'" in caplog.text


@on_the_server
async def test_an_included_file_open_in_the_editor_is_checked_with_its_text(client, tmp_path):
    """Editing an included file (unsaved) re-checks the open file that includes it; the
    included file, checked as part of it, shows only what that program finds there."""
    lib = tmp_path / "_consts.pcbl"
    lib.write_text("const GAIN = 0.8\n")
    text = 'include "_consts.pcbl"\n' + BUMPER.replace("const GAIN = 0.8\n", "")
    main = await open_file(client, tmp_path / "uses.pcbl", text)
    assert list(client.diagnostics[main]) == []
    client.diagnostics.pop(main)
    lib_uri = await open_file(client, lib, "const GAIN2 = 0.8\n")
    [d] = await diagnostics_of(client, main)
    assert d.message == "unknown name `GAIN`\nhint: did you mean `GAIN2`?"
    assert list(client.diagnostics[lib_uri]) == []      # not "no behaviors": part of uses.pcbl
    client.diagnostics.pop(main)                   # wait for main's own publication too
    assert await change(client, lib_uri, "const GAIN = 0.8\n", version=2) == []
    assert await diagnostics_of(client, main) == []


@on_the_server
async def test_positions_are_in_the_editors_utf16_units(client, tmp_path):
    text = BUMPER.replace("ticks + 1", 'ticks + 1; log "\U0001F600", nope')
    uri = await open_file(client, tmp_path / "emoji.pcbl", text)
    [d] = client.diagnostics[uri]
    column = at(text, "nope").character + 1               # the emoji is two UTF-16 units
    assert d.range.start == types.Position(line=at(text, "nope").line, character=column)
    assert d.range.end.character == column + 4
