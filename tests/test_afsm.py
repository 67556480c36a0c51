"""The AFSM IR (docs/architecture.md): machines, states, transitions, channel tables.

Golden dumps: ``tests/golden/afsm/*.pcbl`` -> ``.afsm`` (regenerate with
``PCBL_UPDATE_GOLDEN=1`` and inspect the diff by eye; see ``conftest.check_golden``).
"""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
from conftest import GOLDEN as GOLDEN_ROOT
from conftest import check_golden

from pcbl.compile import afsm
from pcbl.lang import ast, checker

GOLDEN = GOLDEN_ROOT / "afsm"
FIXTURES = sorted(p for p in GOLDEN.glob("*.pcbl") if not p.name.startswith("_"))


def lower(text: str) -> afsm.AfsmProgram:
    return afsm.lower(checker.check_text(textwrap.dedent(text), "t.pcbl"))


@pytest.mark.parametrize("source", FIXTURES, ids=lambda p: p.stem)
def test_golden_dump(source: Path):
    linked = checker.check_file(str(source))
    got = afsm.dump(afsm.lower(linked)).replace(str(GOLDEN) + "/", "")
    check_golden(got, source.with_suffix(".afsm"))


def test_dump_is_stable():
    text = (GOLDEN / "branches.pcbl").read_text()
    first = afsm.dump(afsm.lower(checker.check_text(text, "b.pcbl")))
    assert first == afsm.dump(afsm.lower(checker.check_text(text, "b.pcbl")))


def test_rule_without_wait_has_test_and_body_states_only():
    prog = lower("""
        behavior A {
          register n: int = 0
          whenever n < 3 { n = n + 1 }
        }
        """)
    (m,) = prog.instances[0].machines
    assert [s.kind for s in m.states] == ["test", "body"] and not m.waits
    assert m.states[1].code[-1] == afsm.Goto(0)


def test_each_wait_starts_a_state():
    prog = lower("""
        behavior A {
          register n: int = 0
          whenever true { n = 1; wait 2; n = 2; wait until n > 1; n = 3 }
        }
        """)
    (m,) = prog.instances[0].machines
    assert [s.kind for s in m.states] == ["test", "body", "delay", "until"]
    body, delay, until = m.states[1:]
    assert body.code[-1].target == 2 and body.code[-1].delay == ast.Literal(2)
    assert delay.code[-1] == afsm.Goto(3)
    assert until.guard == ast.Binary(">", ast.Name("n"), ast.Literal(1))
    assert until.code[-1] == afsm.Goto(0)


def test_wait_in_if_copies_the_code_after_the_if_into_each_arm():
    prog = lower("""
        behavior A {
          register n: int = 0
          whenever true {
            if n > 0 { wait 1; n = 5 } else { n = 6 }
            n = n + 1
          }
        }
        """)
    (m,) = prog.instances[0].machines
    (branch,) = m.states[1].code
    assert isinstance(branch, afsm.Branch)
    after = ast.Assign("n", ast.Binary("+", ast.Name("n"), ast.Literal(1)))
    assert branch.otherwise == (ast.Assign("n", ast.Literal(6)), after, afsm.Goto(0))
    (delay,) = [s for s in m.states if s.kind == "delay"]
    assert delay.code == (ast.Assign("n", ast.Literal(5)), after, afsm.Goto(0))


def test_lets_are_renamed_uniquely_per_rule():
    prog = lower("""
        behavior A {
          register n: int = 0
          whenever true {
            if n > 0 { let k = 1; n = k } else { let k = 2; n = k }
            for k in [1, 2] { n = n + k }
          }
        }
        """)
    (m,) = prog.instances[0].machines
    assert m.locals == ("k", "k#2", "k#3")


def test_constants_and_replication_variables_are_folded():
    prog = lower("""
        const GAIN = 3
        behavior A[i in 1..2] {
          register n: int = 0
          whenever true { n = GAIN * i }
        }
        """)
    second = prog.instances[1].machines[0].states[1].code[0]
    assert second.value == ast.Binary("*", afsm.Const(3, "GAIN"), afsm.Const(2))


def test_on_start_machines_come_first_and_have_no_test_state():
    prog = lower("""
        behavior A {
          register n: int = 0
          every 4 { n = 1 }
          on start { n = 2 }
        }
        """)
    kinds = [(m.kind, m.states[0].kind) for m in prog.instances[0].machines]
    assert kinds == [("start", "start"), ("every", "every")]


def test_channel_tables_are_sorted_by_priority_then_declaration():
    prog = lower("""
        behavior A {
          output o: int
          whenever true { o <- 1 }
        }
        behavior B {
          input x: int
          whenever received(x) { log x }
        }
        connect A.o -> B.x priority 1
        connect A.o -> B.x priority 3 suppress for 2
        connect A.o -> B.x priority 1
        """)
    (table,) = prog.tables
    assert table.target == "B.x"
    assert [(c.priority, c.number, c.suppress) for c in table.channels] == \
        [(3, 1, 2), (1, 0, 0), (1, 2, 0)]
