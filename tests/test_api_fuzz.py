"""Generated programs never crash PCBL.  The generator (``conftest.programs``) writes
type-correct programs of every kind of member, rule, statement, wire and expression:
each one checks, compiles and runs, where a failing rule (a division by zero, an index
out of range) is a located run-time fault of its instance, never a Python exception
out of the session.  The same programs ending with a wiring mistake fail to check,
with diagnostics on that line, never an "internal error".
(``--hypothesis-show-statistics`` shows how many runs fault.)"""
from __future__ import annotations

import pytest
from conftest import programs
from hypothesis import event, given, settings
from hypothesis import strategies as st

import pcbl

#: Wires the checker must reject, whatever the rest of the program.
MISTAKES = ("connect A.p -> B.a", "connect A.o -> B.nope", "connect Nobody.o -> B.a",
            "connect A.o -> B.c")


@pytest.mark.slow
@settings(max_examples=100)
@given(programs())
def test_generated_programs_check_compile_and_run(text):
    program = pcbl.loads(text + "\n", path="gen.pcbl")
    session = program.bind(log=None)
    session.run(8)
    event("a run-time fault" if session.faults else "no run-time fault")
    assert session.slice == 8
    assert all(f.span.path == "gen.pcbl" and f.span.line > 0 and f.instance in ("A", "B")
               for f in session.faults)


@settings(max_examples=30)
@given(programs(), st.sampled_from(MISTAKES))
def test_a_wiring_mistake_is_reported_on_its_line(text, mistake):
    text = f"{text}\n{mistake}\n"
    with pytest.raises(pcbl.PCBLError) as caught:
        pcbl.loads(text, path="gen.pcbl")
    rendered = caught.value.render()
    assert "internal error" not in rendered
    errors = [d for d in caught.value.diagnostics if d.is_error]
    assert errors and {(d.span.path, d.span.line) for d in errors} == {
        ("gen.pcbl", text.count("\n"))}, rendered


@pytest.mark.parametrize("rule_text", ["whenever true { }", "on start { }", "every 2 { }"])
def test_empty_rule_bodies_compile(rule_text):
    session = pcbl.loads(f"behavior B {{\n  {rule_text}\n}}\n").bind(None, log=None)
    session.run(3)
    assert session.slice == 3
