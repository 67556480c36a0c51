"""The grammar itself, and the messages and hints for common syntax mistakes."""
from __future__ import annotations

import pytest
from conftest import ROOT

from pcbl.core.source import PCBLError
from pcbl.lang import parse_messages
from pcbl.lang.parser import build_lark, grammar_text, parse


def test_grammar_builds_strictly_without_cache():
    parser = build_lark(cache=False)
    assert parser.options.strict and parser.options.parser == "lalr"
    assert parser.options.propagate_positions


def test_grammar_is_the_repository_file():
    repo = ROOT / "grammar" / "pcbl.lark"
    assert grammar_text() == repo.read_text(encoding="utf-8")


def _first(text: str):
    with pytest.raises(PCBLError) as caught:
        parse(text, "t.pcbl")
    return caught.value.diagnostics[0]


#: (source, words in the message, words in the hint or None for no hint)
MISTAKES = [
    ("behavior B {\n  whenever true\n    x = 1\n  }\n}\n",
     "expected `{` to open the body of `whenever`", "same line"),
    ("behavior B {\n  whenever x = 1 { }\n}\n", "expected `{`", "write `==`"),
    ("behavior B {\n  on start { let x <- 1 }\n}\n", "expected `=`", "here write `=`"),
    ("behavior B {\n  on start { for i [1, 2] { } }\n}\n", "expected `in`", "for NAME in"),
    ("behavior B {\n  on start {\n", "`{` is never closed", "line 2, column 12"),
    ("behavior B { }\n}\n", "unmatched `}`", "no `{` open"),
    ("const X = 1 < 2 < 3\n", "found `<`", "do not chain"),
    ("behavior B {\n  register if: int = 0\n}\n", "expected a name", "reserved word"),
    ("behavior B {\n  x = 1\n}\n", "behavior member", "inside a rule"),
    ("behavior B {\n  on start { if a { } else if b { } }\n}\n", "body of `else`", "`elif`"),
    ('const S = "abc\n', "unterminated string", 'close it'),
    ("const X = 1 $ 2\n", "unexpected character `$`", None),
    ("const X = (1 +\n2\nconst Y = 1", "`(` is not closed", "line 1, column 11"),
    ("const X = f(1]", "`]` does not close the `(`", None),
    ("connect A.o -> B.i for 2", "expected a name", "suppress for N"),
    ("behavior B { on start { for 1 in X { } } }", "expected a name", "for NAME in"),
    ("const X = if", "expected an expression, found `if`", None),
    ("inhibit A.o by B.o\n", "expected `for`", "number of slices"),
    ("behavior B {\n on start { while x { } }\n}", "expected `<-` or `=`", "no `while`"),
    ("const = 1", "expected a name, found `=`", None),
    ("const X = ", "expected an expression, found the end of the file", None),
    ("behavior B { input a combine average }", "unknown combine mode", "`any`"),
    ("behavior B { whenever active(1) { } }", "`active` takes the name",
     "write `active(name)` with the name of a monostable"),
    ('const S = "\\d"', "unknown escape", "write `\\\\` for a backslash"),
]


@pytest.mark.parametrize("text, message, hint", MISTAKES, ids=range(len(MISTAKES)))
def test_common_mistakes(text, message, hint):
    diagnostic = _first(text)
    assert message in diagnostic.message
    if hint is None:
        assert diagnostic.hint is None
    else:
        assert hint in (diagnostic.hint or ""), diagnostic.hint


#: The hint each documented common mistake gets (pcbl.lang.parse_messages.EXAMPLES).
EXAMPLE_HINTS = {
    "missing `{` after a condition": "put the `{` on the same line",
    "`=` instead of `==`": "to compare two values write `==`",
    "`<-` instead of `=`": "`<-` sends on an output; here write `=`",
    "`else if`": "write `elif` for another condition",
    "chained comparison": "comparisons do not chain: write `a < b and b < c`",
    "keyword as a name": "`if` is a reserved word; it cannot be used as a name",
    "missing `in`": "write `for NAME in COLLECTION`",
    "statement outside a rule": "statements go inside a rule: `whenever COND { ... }`",
    "unclosed `{`": "the `{` at line 2, column 12 is still open",
    "unmatched `}`": "there is no `{` open here",
}


def test_every_documented_example_has_its_hint_pinned():
    assert sorted(EXAMPLE_HINTS) == sorted(parse_messages.EXAMPLES)


@pytest.mark.parametrize("label", sorted(parse_messages.EXAMPLES))
def test_documented_examples_are_errors_with_their_hint(label):
    diagnostic = _first(parse_messages.EXAMPLES[label])
    assert diagnostic.is_error
    assert EXAMPLE_HINTS[label] in (diagnostic.hint or ""), diagnostic.hint


def test_errors_render_with_caret_and_hint():
    with pytest.raises(PCBLError) as caught:
        parse("behavior B {\n  whenever x = 1 { }\n}\n", "b.pcbl")
    assert caught.value.render() == (
        "b.pcbl:2:14: error: expected `{` to open the body of `whenever`, found `=`\n"
        "      whenever x = 1 { }\n"
        "                 ^\n"
        "    hint: `=` writes a register; to compare two values write `==`")


def test_recovery_stops_at_the_limit():
    text = "".join(f"const = {i}\n" for i in range(100))
    with pytest.raises(PCBLError) as caught:
        parse(text)
    assert 1 < len(caught.value.diagnostics) <= 25


def test_first_error_is_right_after_earlier_good_code():
    text = "behavior B {\n  output o: int\n  every 1 { o <- 1 }\n  every 2 { o <- * }\n}\n"
    diagnostic = _first(text)
    assert (diagnostic.span.line, diagnostic.span.column) == (4, 18)
