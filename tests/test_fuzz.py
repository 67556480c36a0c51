"""Fuzz tests: no input, however broken, makes the front end crash.

Random text and mutations of the golden fixtures (characters or tokens deleted,
duplicated or swapped) go to ``parse``; the only exception allowed is PCBLError, and
every diagnostic must point inside the text.  The second test runs the same inputs
through the whole checker (``pcbl.lang.checker.check_text``) once that exists.
"""
from __future__ import annotations

import re
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pcbl.lang.parser import parse
from pcbl.core.source import PCBLError

GOLDEN = Path(__file__).resolve().parent / "golden" / "parse"
FIXTURES = [p.read_text(encoding="utf-8") for p in sorted(GOLDEN.glob("**/*.pcbl"))]
TOKEN = re.compile(r'"[^"\n]*"|[A-Za-z_][A-Za-z0-9_]*|\d+(?:\.\d+)?|\.\.|<-|->|\S|\s+')
ALPHABET = st.sampled_from(list('{}()[];:,.=<>-+*/%"#\\ \n\t_aeiouxyz019') +
                           ["whenever", "if", "else", "for", "in", "behavior", "..", "<-",
                            "connect", "->", "input", "combine", "wait", "until", "\r",
                            "é", "\x00"])
SETTINGS = settings(max_examples=int(__import__("os").environ.get("PCBL_FUZZ_EXAMPLES", "200")), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@st.composite
def mutated_fixtures(draw) -> str:
    """A golden fixture with a few tokens or characters deleted, duplicated, swapped
    or inserted."""
    return _mutate(draw(st.sampled_from(FIXTURES)), draw)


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


@SETTINGS
@given(inputs)
def test_parser_raises_only_pcbl_errors(text):
    try:
        parse(text, "fuzz.pcbl")
    except PCBLError as exc:
        _assert_diagnostics_point_inside(exc, text, "fuzz.pcbl")


# ---- the whole front end ------------------------------------------------------------

def _check_text():
    from pcbl.lang import checker

    return checker.check_text


@SETTINGS
@given(inputs)
def test_checker_raises_only_pcbl_errors(text):
    check_text = _check_text()
    try:
        check_text(text, "fuzz.pcbl")
    except PCBLError as exc:
        assert exc.diagnostics
        exc.render()
