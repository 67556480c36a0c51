"""Fuzz tests: no input, however broken, makes the front end crash.

Random text and mutations of the golden fixtures (characters or tokens deleted,
duplicated or swapped) go to ``parse``; the only exception allowed is PCBLError, and
every diagnostic must point inside the text.  Nearly all of these inputs are syntax
errors, as they should be for the parser.  The second test gives the whole checker
(``pcbl.lang.checker.check_text``) generated programs (``conftest.programs``), which
check, and the same programs mutated, which mostly do not: more than half of its
inputs are accepted, and the rest exercise its diagnostics past the parser
(``--hypothesis-show-statistics`` shows the events).
"""
from __future__ import annotations

import os
import re

import pytest
from conftest import GOLDEN, programs
from hypothesis import event, given, settings
from hypothesis import strategies as st

from pcbl.core.source import PCBLError
from pcbl.lang.checker import check_text
from pcbl.lang.parser import parse

FIXTURES = [p.read_text(encoding="utf-8") for p in sorted((GOLDEN / "parse").glob("**/*.pcbl"))]
TOKEN = re.compile(r'"[^"\n]*"|[A-Za-z_][A-Za-z0-9_]*|\d+(?:\.\d+)?|\.\.|<-|->|\S|\s+')
ALPHABET = st.sampled_from(list('{}()[];:,.=<>-+*/%"#\\ \n\t_aeiouxyz019') +
                           ["whenever", "if", "else", "for", "in", "behavior", "..", "<-",
                            "connect", "->", "input", "combine", "wait", "until", "\r",
                            "é", "\x00"])
#: Examples of the parser test (PCBL_FUZZ_EXAMPLES=5000 for a long fuzzing session); the
#: checker test's inputs are whole programs, several times the parser's work each, and
#: it gets half as many.
EXAMPLES = int(os.environ.get("PCBL_FUZZ_EXAMPLES", "200"))


@st.composite
def mutated_fixtures(draw) -> str:
    """A golden fixture with a few tokens or characters deleted, duplicated, swapped
    or inserted."""
    return _mutate(draw(st.sampled_from(FIXTURES)), draw)


@st.composite
def mutated_programs(draw) -> str:
    """A generated program with a few tokens or characters deleted, duplicated,
    swapped or inserted."""
    return _mutate(draw(programs()), draw)


def _mutate(text: str, draw) -> str:
    """Delete, duplicate, swap or insert a few tokens or characters of ``text``."""
    pieces = TOKEN.findall(text) if draw(st.booleans()) else list(text)
    for _ in range(draw(st.integers(1, 4))):
        if not pieces:
            break
        i = draw(st.integers(0, len(pieces) - 1))
        j = draw(st.integers(0, len(pieces) - 1))
        action = draw(st.sampled_from(["delete", "duplicate", "swap", "insert"]))
        if action == "delete":
            del pieces[i]
        elif action == "duplicate":
            pieces.insert(i, pieces[i])
        elif action == "swap":
            pieces[i], pieces[j] = pieces[j], pieces[i]
        else:
            pieces.insert(i, draw(ALPHABET))
    return "".join(pieces)


inputs = st.one_of(
    st.text(max_size=200),
    st.lists(ALPHABET, max_size=60).map("".join),
    mutated_fixtures(),
)


def _assert_diagnostics_point_inside(exc: PCBLError, text: str, path: str) -> None:
    assert exc.diagnostics, "a PCBLError must carry a diagnostic"
    lines = text.split("\n")
    for d in exc.diagnostics:
        assert d.span.path == path
        assert 1 <= d.span.line <= max(1, len(lines)), d
        assert 1 <= d.span.column <= len(lines[d.span.line - 1]) + 2, d
    exc.render()


@settings(max_examples=EXAMPLES)
@given(inputs)
def test_parser_raises_only_pcbl_errors(text):
    try:
        parse(text, "fuzz.pcbl")
    except PCBLError as exc:
        event("a syntax error")
        _assert_diagnostics_point_inside(exc, text, "fuzz.pcbl")
        return
    event("parsed")


# ---- the whole front end ------------------------------------------------------------

@pytest.mark.slow
@settings(max_examples=EXAMPLES // 2)
@given(st.one_of(programs(), mutated_programs()))
def test_checker_raises_only_pcbl_errors(text):
    try:
        linked = check_text(text, "fuzz.pcbl")
    except PCBLError as exc:
        event("rejected by the checker")
        assert any(d.is_error for d in exc.diagnostics), exc.diagnostics
        assert "internal error" not in exc.render()
        return
    event("accepted by the checker")
    assert not [d for d in linked.diagnostics if d.is_error]
