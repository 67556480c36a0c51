"""Why each message won or lost: the trace's delivery records (docs/trace.md) and
``pcbl explain``."""
from __future__ import annotations

import json

import pytest
from conftest import ROOT

import pcbl
from pcbl import cli
from pcbl.runtime.trace import TRACE_SCHEMA, ListTracer

# Wires, as `pcbl compile --emit afsm` numbers them: #0 Low -> Sink.x, #1 High -> Sink.x,
# #2/#3 Pair[1]/[2] -> Sink.last, #4/#5 Pair[1]/[2] -> Sink.total.
PROGRAM = """\
behavior Low {
  output o: int
  whenever true { o <- slice }
}
behavior High {
  output o: int
  whenever slice == 3 { o <- 100 }
}
behavior Veto {
  output v: bool
  whenever slice == 7 { v <- true }
}
behavior Pair[i in 1..2] {
  output o: int
  whenever slice == 10 { o <- i }
}
behavior Sink {
  input x: int = -1
  input last: int = 0
  input total: int = 0 combine sum
}
connect Low.o -> Sink.x priority 1
connect High.o -> Sink.x priority 2 suppress for 3
inhibit Low.o by Veto.v for 2
connect Pair[i].o -> Sink.last for i in 1..2
connect Pair[i].o -> Sink.total for i in 1..2
"""


@pytest.fixture(scope="module")
def records():
    tracer = ListTracer()
    session = pcbl.loads(PROGRAM, path="why.pcbl").bind(None, log=None, tracer=tracer)
    session.run(12)
    session.inject("Sink", "x", 42)
    session.run(2)
    return tracer.records


def _to(records, t: int, target: str) -> list[dict]:
    return [d for d in records[t]["delivered"] if d["to"] == target]


def _wire(at_line: int, number: int, source: str, priority: int, target: str) -> dict:
    return {"at": f"why.pcbl:{at_line}", "wire": number, "from": source,
            "priority": priority, "to": target}


def test_every_record_names_its_schema(records):
    assert {r["schema"] for r in records} == {TRACE_SCHEMA}


def test_a_lower_priority_message_names_the_wire_that_won(records):
    assert _to(records, 4, "Sink.x") == [
        {**_wire(22, 0, "Low.o", 1, "Sink.x"), "value": 3, "won": False,
         "reason": "priority", "by": 1},
        {**_wire(23, 1, "High.o", 2, "Sink.x"), "value": 100, "won": True}]


def test_a_suppressed_message_names_the_suppressor_and_its_window(records):
    # High delivered in slice 4 and suppresses for 3 slices: 4, 5 and 6.
    for t in (5, 6):
        assert _to(records, t, "Sink.x") == [
            {**_wire(22, 0, "Low.o", 1, "Sink.x"), "value": t - 1, "won": False,
             "reason": "suppressed", "by": 1, "since": 4, "until": 6}]
    assert _to(records, 7, "Sink.x")[0]["won"] is True


def test_an_inhibited_message_names_the_inhibitor_and_its_window(records):
    # Veto sent in slice 7: Low's sends of slices 7 and 8 are dropped, each recorded
    # at the slice it would have been delivered in.
    for t in (8, 9):
        assert _to(records, t, "Sink.x") == [
            {**_wire(22, 0, "Low.o", 1, "Sink.x"), "value": t - 1, "won": False,
             "reason": "inhibited", "by": "Veto.v", "since": 7, "until": 8}]
    assert _to(records, 10, "Sink.x")[0]["won"] is True


def test_combine_last_keeps_the_later_wire_and_sum_merges_both(records):
    assert _to(records, 11, "Sink.last") == [
        {**_wire(25, 2, "Pair[1].o", 0, "Sink.last"), "value": 1, "won": False,
         "reason": "combined", "combine": "last", "by": 3},
        {**_wire(25, 3, "Pair[2].o", 0, "Sink.last"), "value": 2, "won": True,
         "combine": "last"}]
    assert [(d["wire"], d["won"], d["combine"]) for d in _to(records, 11, "Sink.total")] \
        == [(4, True, "sum"), (5, True, "sum")]


def test_an_injection_outranks_the_wires(records):
    assert _to(records, 12, "Sink.x") == [
        {"at": None, "wire": None, "from": "inject", "priority": None, "to": "Sink.x",
         "value": 42, "won": True},
        {**_wire(22, 0, "Low.o", 1, "Sink.x"), "value": 11, "won": False,
         "reason": "injected"}]


def test_survivors_that_cannot_be_merged_lose_as_a_fault():
    text = """\
behavior A {
  output o: str
  whenever true { o <- "a" }
}
behavior B {
  output o: int
  whenever true { o <- 1 }
}
behavior R {
  input i: any combine sum
}
connect A.o -> R.i
connect B.o -> R.i
"""
    tracer = ListTracer()
    pcbl.loads(text, path="f.pcbl").bind(None, log=None, tracer=tracer).run(2)
    assert [(d["from"], d["won"], d["reason"]) for d in tracer.records[1]["delivered"]] \
        == [("A.o", False, "fault"), ("B.o", False, "fault")]


def test_wire_numbers_are_those_emit_afsm_prints(tmp_path, capsys):
    path = tmp_path / "why.pcbl"
    path.write_text(PROGRAM)
    assert cli.main(["compile", str(path), "--emit", "afsm"]) == 0
    text = capsys.readouterr().out
    assert f"#1 High.o priority 2 suppress for 3  # {path}:23" in text
    assert f"#3 Pair[2].o priority 0  # {path}:25" in text
    assert f"inhibit Low.o by Veto.v for 2  # {path}:24" in text


# -- pcbl explain -------------------------------------------------------------

@pytest.fixture()
def trace(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "why.pcbl").write_text(PROGRAM)
    assert cli.main(["run", "why.pcbl", "--slices", "14", "--trace", "why.jsonl"]) == 0
    capsys.readouterr()
    return "why.jsonl"


def _explain(capsys, *args) -> tuple[int, str, str]:
    code = cli.main(["explain", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_explain_says_why_each_message_lost(trace, capsys):
    code, out, _ = _explain(capsys, trace, "--slice", "5")
    assert code == 0
    assert out.splitlines() == [
        "slice 5: inputs get what was sent in slice 4, motors what was sent in slice 5",
        "Sink.x: nothing delivered",
        "  Low.o = 4 lost: suppressed by #1 since slice 4, until 6 (#0, why.pcbl:22, "
        "priority 1)"]
    code, out, _ = _explain(capsys, trace, "--slice", "4..4", "--port", "Sink.x")
    assert out.splitlines()[1:] == [
        "Sink.x = 100 from High.o (#1, why.pcbl:23, priority 2)",
        "  Low.o = 3 lost: lower priority than #1 (#0, why.pcbl:22, priority 1)"]
    _, out, _ = _explain(capsys, trace, "--slice", "9", "--port", "Sink.x")
    assert "  Low.o = 8 lost: inhibited by Veto.v since slice 7, until 8 (#0, why.pcbl:22, " \
           "priority 1)" in out.splitlines()
    _, out, _ = _explain(capsys, trace, "--slice", "11", "--port", "Sink.last",
                         "--port", "Sink.total")
    assert out.splitlines()[1:] == [
        "Sink.last = 2 from Pair[2].o (#3, why.pcbl:25, priority 0)",
        "  Pair[1].o = 1 lost: combined: combine last keeps #3, declared later (#2, "
        "why.pcbl:25, priority 0)",
        "Sink.total: combine sum of Pair[1].o = 1 (#4, why.pcbl:26, priority 0), "
        "Pair[2].o = 2 (#5, why.pcbl:26, priority 0)"]


def test_explain_answers_a_silent_port_with_its_last_message(trace, capsys):
    code, out, _ = _explain(capsys, trace, "--slice", "13", "--port", "Sink")
    assert code == 0
    lines = out.splitlines()
    assert "Sink.last: no message in slice 13; the last one was in slice 11: 2 from " \
           "Pair[2].o (#3, why.pcbl:25, priority 0), delivered" in lines
    _, out, _ = _explain(capsys, trace, "--slice", "2", "--port", "Nothing.here")
    assert out.splitlines()[1:] == ["Nothing.here: no message in slice 2, nor before it "
                                    "in the trace"]


@pytest.mark.parametrize("content, message", [
    ('{"slice": 0}\n', "why.jsonl:1: no schema field"),
    ('{"slice": 0, "schema": 99, "delivered": []}\n', "why.jsonl:1: schema 99; this pcbl "
                                                       "reads schema 1"),
    ("not json\n", "why.jsonl:1: not a JSON line"),
    ('[1, 2]\n', "why.jsonl:1: not a slice record"),
    ('{"slice": 0, "schema": 1, "delivered": [1]}\n', "why.jsonl:1: \"delivered\" is not"),
    ("[" * 100_000 + "\n", "why.jsonl:1: not a JSON line"),
    ("", "no slice 0 in the trace: it is empty"),
])
def test_explain_reports_a_bad_trace_at_its_line(tmp_path, monkeypatch, capsys, content,
                                                 message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "why.jsonl").write_text(content)
    code, out, err = _explain(capsys, "why.jsonl", "--slice", "0")
    assert code == 2 and out == ""
    assert message in err and "Traceback" not in err


def test_explain_usage_errors(trace, capsys):
    code, _, err = _explain(capsys, trace, "--slice", "99")
    assert code == 2 and "no slice 99 in the trace: its last slice is 13" in err
    code, _, err = _explain(capsys, trace, "--slice", "5..3")
    assert code == 2 and "A..B needs A <= B" in err
    code, _, err = _explain(capsys, trace, "--slice", "-1")
    assert code == 2 and "--slice" in err
    code, _, err = _explain(capsys, "missing.jsonl", "--slice", "1")
    assert code == 2 and "no such file" in err


def test_explain_escapes_what_a_terminal_would_obey(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    record = {"schema": TRACE_SCHEMA, "slice": 0, "delivered": [
        {"at": "x.pcbl:1", "wire": 0, "from": "A.\x1b[2Jo", "priority": 0, "to": "B.i",
         "value": "\u202eevil", "won": True}], "registers": {}, "logs": [], "faults": []}
    (tmp_path / "t.jsonl").write_text(json.dumps(record) + "\n")
    code, out, _ = _explain(capsys, "t.jsonl", "--slice", "0")
    assert code == 0 and "\x1b" not in out and "\u202e" not in out
    assert 'B.i = "\\u202eevil" from A.\\x1b[2Jo' in out


# -- docs/trace.md and docs/trace.schema.json -----------------------------------

DOC = ROOT / "docs" / "trace.md"


def _doc_blocks(kind: str) -> list[str]:
    """The text of the doc's fenced blocks of language ``kind`` ("" for plain ones)."""
    blocks, current = [], None
    for line in DOC.read_text().splitlines():
        if line.startswith("```"):
            if current is None:
                current = (line[3:].strip(), [])
            else:
                if current[0] == kind:
                    blocks.append("\n".join(current[1]))
                current = None
        elif current is not None:
            current[1].append(line)
    return blocks


@pytest.fixture()
def bump_trace(monkeypatch, capsys, tmp_path):
    """The doc's example, run as the doc says, from the repository's root."""
    monkeypatch.chdir(ROOT)
    path = tmp_path / "bump.jsonl"
    assert cli.main(["run", "controllers/examples/cart_bumper.pcbl", "--slices", "142",
                     "--trace", str(path)]) == 0
    capsys.readouterr()
    return path


def test_the_doc_example_is_a_real_record(bump_trace):
    assert json.loads(_doc_blocks("json")[0]) == json.loads(bump_trace.read_text()
                                                            .splitlines()[-1])


def test_the_doc_explain_output_is_what_explain_prints(bump_trace, capsys):
    shown = next(b for b in _doc_blocks("") if b.startswith("$ pcbl explain"))
    command, *expected = shown.splitlines()
    args = command.split()[3:]          # after "$ pcbl explain"
    assert args[0] == "bump.jsonl"
    assert cli.main(["explain", str(bump_trace), *args[1:]]) == 0
    assert capsys.readouterr().out.splitlines() == expected


def test_traces_follow_the_json_schema(records, bump_trace):
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((ROOT / "docs" / "trace.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    real = [*records, *map(json.loads, bump_trace.read_text().splitlines())]
    reasons = set()
    for record in real:
        validator.validate(record)
        reasons |= {d.get("reason") for d in record["delivered"]}
    assert reasons >= {"priority", "suppressed", "inhibited", "combined", "injected"}
    lost_without_reason = {**real[4]["delivered"][0]}
    del lost_without_reason["reason"]
    assert not validator.is_valid({**real[4], "delivered": [lost_without_reason]})
