"""The parser's precomputed tables (pcbl/lang/grammar_tables.json) are those of the
grammar, and the parser made from them parses as the one lark builds from the
grammar."""
from __future__ import annotations

from pathlib import Path

import pytest

from pcbl.lang import grammar_tables, parser

CONTROLLERS = sorted((Path(__file__).resolve().parent.parent / "controllers").rglob("*.pcbl"))


def test_the_stored_tables_are_those_of_the_grammar():
    assert grammar_tables.read(grammar_tables.tables_key()) is not None, (
        f"grammar/pcbl.lark (or lark) changed: regenerate the tables with "
        f"`{grammar_tables.COMMAND}`")


@pytest.fixture(scope="module")
def built():
    return parser.build_lark(cache=False)


@pytest.mark.parametrize("path", CONTROLLERS, ids=lambda p: p.name)
def test_the_tables_parse_as_the_grammar_built_by_lark(path, built, monkeypatch):
    text = path.read_text(encoding="utf-8")
    trees = []
    for lark in (parser.build_lark(), built):
        monkeypatch.setattr(parser, "_lark", lambda lark=lark: lark)
        driver = parser._Driver(text, str(path), rule_lines=False)
        trees.append((driver.run(), [d.message for d in driver.diagnostics]))
    assert trees[0] == trees[1]


def test_tuples_and_integer_keys_survive_json(tmp_path, monkeypatch):
    monkeypatch.setattr(grammar_tables, "PATH", tmp_path / "tables.json")
    tables = {"states": {0: {3: (0, 7)}, 1: {}}, "flags": ("a", "b"), "names": ["x"]}
    grammar_tables.write("key", tables)
    assert grammar_tables.read("key") == tables
    assert grammar_tables.read("another key") is None
