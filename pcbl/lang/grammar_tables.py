"""The LALR parser lark makes of ``grammar/pcbl.lark``, and its tables kept ahead of
time as JSON in ``grammar_tables.json`` beside this module.

Building the tables (lark's analysis of the grammar) takes about half a second, more
than all the rest of ``pcbl check`` on the Genghis controller; loading them takes a
few milliseconds.  The file holds what lark itself would save (``Lark.memo_serialize``,
the data its standalone generator embeds) and a key: a hash of the grammar's text,
the parser's options and lark's version.  :func:`build_lark` uses the tables only
when the key is that of the running grammar and lark; otherwise it builds the parser
from the grammar (right, only slower) and ``tests/test_grammar_tables.py`` fails
until the tables are regenerated::

    python -m pcbl.lang.grammar_tables

Not lark's own ``cache=True`` nor ``Lark.save``: they pickle, and ``cache=True``
unpickles a file from the shared temp directory that any local user could have
written.  JSON is read as data, whoever wrote it.  JSON has no tuples and no integer
keys, which lark's data has; they are written as ``{"()": [items]}`` and
``{"{}": [[key, value], ...]}``.
"""
from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

from lark import Lark
from lark import __version__ as LARK_VERSION
from lark import lexer as lark_lexer
from lark.grammar import Rule
from lark.lexer import TerminalDef

from pcbl.core.resources import grammar_text

PATH = Path(__file__).with_name("grammar_tables.json")
COMMAND = "python -m pcbl.lang.grammar_tables"

#: How the parser is built (part of the tables' key).
_OPTIONS = {"parser": "lalr", "lexer": "contextual", "propagate_positions": True,
            "maybe_placeholders": True}


class _AlwaysNewlines:
    """A lark post-lexer that changes nothing but makes the contextual lexer produce
    ``_NL`` in every state; the parser's driver decides whether a newline matters."""

    always_accept = ("_NL",)

    def process(self, stream):
        return stream


def build_lark(*, cache: bool = True) -> Lark:
    """A new LALR parser for the grammar (strict: no conflicts, no terminal collisions).

    With ``cache`` its tables are the stored ones when they are current (a few
    milliseconds); otherwise lark builds them from the grammar (about half a second).
    """
    if cache:
        stored = read(tables_key())
        if stored is not None:   # lark's own loader, the one its standalone parsers use
            return Lark._load_from_dict(stored["data"], stored["memo"],
                                        postlex=_AlwaysNewlines())
    try:
        import interegular  # (lark needs it for strict mode)
        strict = True
    except ImportError:  # pragma: no cover - tests build the grammar strictly
        strict = False
    if strict and not lark_lexer.has_interegular:
        # pcbl.lang.parser imports lark without it (see there): hand it over.
        lark_lexer.interegular, lark_lexer.has_interegular = interegular, True
    return Lark(grammar_text(), strict=strict, postlex=_AlwaysNewlines(), **_OPTIONS)


def tables_key() -> str:
    """What the tables depend on: the grammar, the options and lark's version, hashed."""
    digest = hashlib.sha256()
    for part in (grammar_text(), repr(sorted(_OPTIONS.items())), LARK_VERSION):
        digest.update(part.encode("utf-8") + b"\0")
    return digest.hexdigest()


def tables(parser: Lark) -> dict[str, Any]:
    """A built parser as plain data (what ``Lark.save`` would pickle)."""
    data, memo = parser.memo_serialize([TerminalDef, Rule])
    del data["options"]["postlex"]       # an object, given again when loading
    return {"data": data, "memo": memo}


def read(expected_key: str) -> dict[str, Any] | None:
    """The stored tables if they were built for ``expected_key``, else None."""
    try:
        stored = json.loads(PATH.read_text(encoding="utf-8"), object_hook=_decode)
    except (OSError, ValueError):
        return None
    if not isinstance(stored, dict) or stored.get("key") != expected_key:
        return None
    return stored["tables"]


def write(key: str, data: dict[str, Any]) -> None:
    """Store the tables ``data`` under ``key`` (checking that they read back equal)."""
    text = json.dumps({"key": key, "tables": _encode(data)}, separators=(",", ":"))
    if json.loads(text, object_hook=_decode)["tables"] != data:
        raise ValueError("lark's tables do not survive JSON: extend _encode")
    PATH.write_text(text + "\n", encoding="utf-8")


def _encode(value: Any) -> Any:
    if isinstance(value, tuple):
        return {"()": [_encode(v) for v in value]}
    if isinstance(value, list):
        return [_encode(v) for v in value]
    if isinstance(value, dict):
        if all(isinstance(k, str) for k in value):
            return {k: _encode(v) for k, v in value.items()}
        return {"{}": [[k, _encode(v)] for k, v in value.items()]}
    return value


def _decode(obj: dict) -> Any:
    if len(obj) == 1:
        if "()" in obj:
            return tuple(obj["()"])
        if "{}" in obj:
            return {k: v for k, v in obj["{}"]}
    return obj


def main() -> int:
    """Rebuild the tables from the grammar and store them."""
    write(tables_key(), tables(build_lark(cache=False)))
    print(f"wrote {PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
