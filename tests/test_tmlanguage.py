"""grammar/pcbl.tmLanguage.json, the TextMate grammar editors highlight PCBL with: valid
JSON, regexes that compile, every keyword of grammar/pcbl.lark highlighted as one.

Editors run these regexes with Oniguruma; Python's ``re`` reads the constructs they
use (``\\b``, classes, alternations, a lookahead) the same way, so the tests scan
lines with ``re`` and the TextMate rule of choice: at each point, the pattern whose
match starts first, the first listed on a tie."""
from __future__ import annotations

import json
import re

import pytest
from conftest import ROOT

GRAMMAR = json.loads((ROOT / "grammar" / "pcbl.tmLanguage.json").read_text(encoding="utf-8"))
KEYWORDS = sorted(set(re.findall(r'"([A-Za-z_]+)"',
                                 (ROOT / "grammar" / "pcbl.lark").read_text(encoding="utf-8"))))


def _rules(patterns: list) -> list[dict]:
    """The patterns in order, includes of the repository replaced by what they name."""
    out = []
    for pattern in patterns:
        if "include" in pattern:
            out += _rules([GRAMMAR["repository"][pattern["include"].lstrip("#")]])
        elif "patterns" in pattern and "begin" not in pattern:
            out += _rules(pattern["patterns"])
        else:
            out.append(pattern)
    return out


RULES = _rules(GRAMMAR["patterns"])


def _end_of(rule: dict, line: str, at: int) -> int:
    """Where a begin/end rule ends: its inner patterns (escapes) go first when they
    match before the end does."""
    while True:
        end = re.compile(rule["end"]).search(line, at)
        inner = [m for m in (re.compile(p["match"]).search(line, at)
                             for p in rule.get("patterns", ())) if m]
        first = min(inner, key=lambda m: m.start(), default=None)
        if first is None or first.start() >= end.start():
            return end.end()
        at = first.end()


def scan(line: str) -> list[tuple[str, str]]:
    """(text, scope) of each highlighted piece of ``line``."""
    out, at = [], 0
    while at < len(line):
        found = []
        for order, rule in enumerate(RULES):
            match = re.compile(rule.get("match") or rule["begin"]).search(line, at)
            if match and match.end() > match.start():
                found.append((match.start(), order, rule, match))
        if not found:
            break
        _, _, rule, match = min(found, key=lambda f: f[:2])
        end = match.end()
        if "begin" in rule:
            end = _end_of(rule, line, end)
            out.append((line[match.start():end], rule["name"]))
        elif "captures" in rule:
            out += [(match.group(int(group)), capture["name"])
                    for group, capture in rule["captures"].items() if match.group(int(group))]
        else:
            out.append((match.group(), rule["name"]))
        at = end
    return out


def test_the_grammar_names_its_scope_and_every_regex_compiles():
    assert GRAMMAR["scopeName"] == "source.pcbl"
    assert GRAMMAR["fileTypes"] == ["pcbl"]
    regexes = re.findall(r'"(?:match|begin|end)": ("(?:[^"\\]|\\.)*")',
                         (ROOT / "grammar" / "pcbl.tmLanguage.json").read_text(encoding="utf-8"))
    assert len(regexes) > 20
    for text in regexes:
        re.compile(json.loads(text))


def test_the_lark_grammar_has_the_keywords_the_docs_list():
    assert {"behavior", "connect", "whenever", "monostable", "suppress", "inhibit",
            "trigger", "start", "learner", "slice"} <= set(KEYWORDS)


@pytest.mark.parametrize("keyword", KEYWORDS)
def test_every_keyword_is_highlighted(keyword):
    [(text, scope)] = scan(keyword)
    assert text == keyword
    assert scope.split(".")[0] in ("keyword", "constant", "variable"), scope


@pytest.mark.parametrize("line, expected", [
    ("connect Avoid.speed -> motor.wheel[w].target priority 1 suppress for 5  # why",
     [("->", "keyword.operator.wire.pcbl"), ("motor", "variable.language.pcbl"),
      ("wheel", "variable.other.property.signal.pcbl"),
      ("priority", "keyword.other.wiring.pcbl"), ("5", "constant.numeric.integer.pcbl"),
      ("# why", "comment.line.number-sign.pcbl")]),
    ("  whenever sensor.bumper and not active(b) { speed <- -0.6 }",
     [("whenever", "keyword.control.pcbl"), ("sensor", "variable.language.pcbl"),
      ("bumper", "variable.other.property.signal.pcbl"),
      ("not", "keyword.operator.logical.pcbl"), ("active", "entity.name.function.call.pcbl"),
      ("<-", "keyword.operator.send.pcbl"), ("0.6", "constant.numeric.float.pcbl")]),
    ('  log "say \\"hi\\" # not a comment", x',
     [("log", "keyword.control.pcbl"),
      ('"say \\"hi\\" # not a comment"', "string.quoted.double.pcbl")]),
    ("  input speed: float = 0.5 combine max",
     [("input", "keyword.other.declaration.pcbl"), ("float", "storage.type.pcbl"),
      ("combine", "keyword.other.wiring.pcbl")]),
    ("behavior Walk[leg in 1..6] {",
     [("Walk", "entity.name.type.behavior.pcbl"), ("..", "keyword.operator.range.pcbl")]),
    ("const GAIN = 2.5e-3", [("GAIN", "variable.other.constant.pcbl"),
                             ("2.5e-3", "constant.numeric.float.pcbl")]),
])
def test_lines_are_highlighted(line, expected):
    pieces = scan(line)
    for piece in expected:
        assert piece in pieces, pieces
