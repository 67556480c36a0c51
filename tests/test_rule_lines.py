"""Learner rule lines taken a whole line at a time (pcbl/lang/rule_lines.py) give
exactly what lark gives token by token: the same AST, spans included, and the same
errors."""
from __future__ import annotations

from dataclasses import fields, is_dataclass
from pathlib import Path

import pytest

from pcbl.core.source import PCBLError
from pcbl.experiments.compile_bench import learner_program
from pcbl.lang import parser
from pcbl.lang.rule_lines import RuleLines

LEARNED_GAIT = Path(__file__).resolve().parent.parent / "controllers" / "genghis" / "learned_gait.pcbl"

HEAD = "robot cart\nlearner L {\n  feature f[k in 1..3] = sensor.position > k\n" \
       "  motor m { action a; action b: motor.force <- 1.0 }\n  reward = 1.0\n"


def _with_spans(node):
    """The AST as nested tuples, spans included (they are left out of ``==``)."""
    if is_dataclass(node):
        return (type(node).__name__,) + tuple(_with_spans(getattr(node, f.name))
                                              for f in fields(node))
    if isinstance(node, tuple):
        return tuple(_with_spans(n) for n in node)
    return node


def _outcome(text: str):
    try:
        return _with_spans(parser.parse(text, "t.pcbl"))
    except PCBLError as exc:
        return exc.render()


def _both_ways(text: str, monkeypatch):
    whole = _outcome(text)
    with monkeypatch.context() as m:
        m.setattr(RuleLines, "node", lambda self, line: None)
        by_token = _outcome(text)
    return whole, by_token


@pytest.mark.parametrize("text", [
    learner_program(300),
    LEARNED_GAIT.read_text(encoding="utf-8"),
    HEAD + "  rule when f[1] and not f[2] do m = b q 1.5 e 0.25 i 3\n"
           "  rule when f[2] and not f[3] do m = a q -2.5 e 1e-05 i 4  # a comment\n"
           "  rule when true do true\n  rule when\tf[3] do m = b q 7 e 0.0 i 0\r\n"
           "  rule when f[1] and not f[3] do m = b q 2.5 e 0.5 i 9; frozen\n}\n",
    HEAD + "  rule when f[1] do m = a q 1 e 2 i 3\n  rule when f[2] do m = b x 1 y 2 z 3\n}\n",
    HEAD + "  rule when f[1] do m = a q 1 e 2 i 3\n  rule when if do m = b q 1 e 2 i 3\n}\n",
    HEAD + "  rule when f[1] do m = a q 1 e 2 i 3\n  rule when __f do m = b q 1 e 2 i 3\n}\n",
    HEAD + "  rule when f[1] == f[2] do m = a q 1 e 2 i 3\n"
           "  rule when f[1] = = f[2] do m = a q 1 e 2 i 3\n}\n",
    HEAD + "  rule when f[1] do m = a q 1 e 2 i 3 extra\n}\n",
    HEAD + "  rule when f[1] do m = a q 1 e 2 i 3\n  else\n}\n",
    HEAD + "  rule when f[1] do m = a q 1 e 2 i 3",
    HEAD + "  rule when " + " and ".join(["f[1]"] * 120) + " do m = a q 1 e 2 i 3\n}\n",
], ids=["generated", "learned_gait", "spacing", "statistics", "keyword", "reserved",
        "operators", "trailing", "else", "no end", "too deep"])
def test_whole_lines_parse_as_lark_does(text, monkeypatch):
    whole, by_token = _both_ways(text, monkeypatch)
    assert whole == by_token


def test_exported_rule_lines_are_taken_whole():
    """Each shape of rule line of a generated learner has a template (a grammar change
    that broke them would only make parsing slow; this says so)."""
    text = learner_program(300)
    driver = parser._Driver(text, "t.pcbl")
    assert driver.run() is not None and not driver.diagnostics
    shapes = driver.rule_lines._shapes
    assert shapes and all(s is not None and s.template is not None for s in shapes.values())
