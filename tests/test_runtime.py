"""The runtime's API, tracing, code generation and golden traces.

Golden traces: ``tests/golden/trace/*.pcbl`` -> ``.jsonl``, the first 20 slices with no
robot (regenerate with ``PCBL_UPDATE_GOLDEN=1`` and inspect by eye; see
``conftest.check_golden``).
"""
from __future__ import annotations

import io
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import GOLDEN as GOLDEN_ROOT
from conftest import ROOT, check_golden
from conftest import compile_text as build

from pcbl.experiments import benchmarks as bench
from pcbl.runtime.scheduler import Runtime
from pcbl.runtime.trace import JsonlTracer, ListTracer

GOLDEN = GOLDEN_ROOT / "trace"


@pytest.mark.parametrize("source", sorted(GOLDEN.glob("*.pcbl")), ids=lambda p: p.stem)
def test_golden_trace(source: Path):
    buf = io.StringIO()
    rt = Runtime(build(source.read_text(), source.name), tracer=JsonlTracer(buf),
                 log=lambda line: None)
    rt.run(20)
    check_golden(buf.getvalue(), source.with_suffix(".jsonl"))


def _observe(compiled, slices: int, tracer):
    lines: list[str] = []
    rt = Runtime(compiled, tracer=tracer, log=lines.append)
    rt.run(slices)
    inputs = {(lay.name, p): rt.input(lay.name, p) for lay in compiled.layouts
              for p in lay.inputs}
    registers = {(lay.name, r): rt.register(lay.name, r) for lay in compiled.layouts
                 for r in lay.registers}
    return lines, registers, inputs, [str(f) for f in rt.faults]


@pytest.mark.parametrize("name", ["arbitration", "machines", "bench"])
def test_tracing_does_not_change_the_run(name: str):
    text = bench.program_text(3) if name == "bench" else (GOLDEN / f"{name}.pcbl").read_text()
    compiled = build(text, f"{name}.pcbl")
    assert _observe(compiled, 60, None) == _observe(compiled, 60, ListTracer())


SIMPLE = """
    behavior A {
      output o: int
      register n: int = 0
      whenever true { n = n + 1; o <- n }
    }
    behavior B {
      input x: int = 0
      register got: int = 0
      whenever received(x) { got = x }
    }
    connect A.o -> B.x priority 5
    """


def test_api_registers_inputs_and_slice():
    rt = Runtime(build(SIMPLE), log=lambda line: None)
    assert rt.slice == 0 and rt.input("B", "x") == 0
    rt.run(3)
    assert rt.slice == 3
    assert rt.register("A", "n") == 3 and rt.register("B", "got") == 2
    assert rt.input("B", "x") == 2
    rt.set_register("A", "n", 100)
    rt.step()
    assert rt.register("A", "n") == 101 and rt.input("B", "x") == 3
    assert rt.commands == {} and rt.sensors == {} and rt.stopped == set()


def test_inject_is_delivered_next_slice_above_all_priorities():
    tracer = ListTracer()
    rt = Runtime(build(SIMPLE), tracer=tracer, log=lambda line: None)
    rt.run(2)
    rt.inject("B", "x", 77)
    rt.step()
    assert rt.register("B", "got") == 77
    assert tracer.records[2]["delivered"] == [
        {"from": "inject", "to": "B.x", "priority": None, "won": True, "value": 77,
         "wire": None, "at": None},
        {"from": "A.o", "to": "B.x", "priority": 5, "won": False, "value": 2, "wire": 0,
         "at": "t.pcbl:12", "reason": "injected"}]
    fast = Runtime(build(SIMPLE), log=lambda line: None)
    fast.run(2)
    fast.inject("B", "x", 77)
    fast.step()
    assert fast.register("B", "got") == 77


def test_trace_record_shape_and_jsonl_file(tmp_path):
    path = tmp_path / "out.jsonl"
    tracer = JsonlTracer(path)
    rt = Runtime(build(SIMPLE), tracer=tracer, log=lambda line: None)
    rt.run(3)
    tracer.close()
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert [r["slice"] for r in records] == [0, 1, 2]
    assert records[1] == {"schema": 1, "slice": 1, "delivered": [
        {"from": "A.o", "to": "B.x", "priority": 5, "won": True, "value": 1, "wire": 0,
         "at": "t.pcbl:12"}],
        "registers": {"A.n": 2, "B.got": 1}, "shared": {}, "logs": [], "faults": []}
    assert path.read_text().splitlines()[0] == ('{"delivered":[],"faults":[],"logs":[],'
                                                '"registers":{"A.n":1},"schema":1,'
                                                '"shared":{},"slice":0}')


def test_generated_python_never_uses_user_names_as_python_names():
    compiled = build("""
        def eval(x) = x + 1
        behavior Exec {
          register open: int = 0
          register print: int = 0
          whenever true { let exec = eval(open); open = exec; print = len([exec]) }
        }
        """)
    src = compiled.python_source
    assert "_f_eval(" in src and "_b_len(" in src and "l0_exec" in src
    for line in src.splitlines():
        code = line.split("#")[0]              # a comment may quote the PCBL source
        assert not re.search(r"(?<![\w.])(eval|exec|open|print)\b", code), line
    assert compiled.namespace["__builtins__"] == {}
    assert "# t.pcbl:6" in src
    rt = Runtime(compiled, log=lambda line: None)
    rt.run(3)
    assert rt.register("Exec", "open") == 3 and rt.register("Exec", "print") == 1


def test_replication_and_sensor_keys_are_specialized_per_instance():
    compiled = build("""
        robot cart
        behavior W[i in 1..2] {
          output t: float
          whenever true { t <- sensor.wheel[i].speed * i }
        }
        connect W[i].t -> motor.wheel[i].target for i in 1..2
        """, "w.pcbl")
    src = compiled.python_source
    # a float sensor times an int cannot overflow: plain Python `*`, no helper
    assert "(sensors['wheel[1].speed'] * 1)" in src and "(sensors['wheel[2].speed'] * 2)" in src


def test_fault_in_a_def_is_reported_at_the_calling_statement():
    rt = Runtime(build("""
        def inv(x) = 1 / x
        behavior A {
          register d: float = 0.0
          whenever true {
            d = d
            log inv(d)
          }
        }
        """), log=lambda line: None)
    rt.step()
    (fault,) = rt.faults
    assert (fault.span.line, fault.span.column) == (7, 5) and fault.instance == "A"


def test_missing_sensor_without_a_robot_is_a_fault():
    compiled = build("robot cart\nbehavior A {\n  whenever sensor.bumper { log 1 }\n}\n",
                     "s.pcbl")
    lines: list[str] = []
    rt = Runtime(compiled, log=lines.append)
    rt.run(2)
    assert rt.stopped == {"A"}
    assert lines == ["t=0 A: runtime error at s.pcbl:3:12: no entry 'bumper'; behavior stopped"]


HASHY = """
    const NAMES = {"pitch", "roll", "yaw", "x", "z"}
    const GAINS = {"yaw": 3, "x": 1, "pitch": 2}
    behavior H {
      register acc: str = ""
      whenever slice < 2 {
        for n in NAMES { acc = acc + n }
        for k in GAINS { acc = acc + k }
        log acc, NAMES, GAINS
      }
    }
    """

_SCRIPT = """
import io, sys, textwrap
from pcbl.compile import afsm
from pcbl.lang import checker
from pcbl.compile import codegen
from pcbl.runtime.scheduler import Runtime
from pcbl.runtime.trace import JsonlTracer
buf = io.StringIO()
compiled = codegen.generate(afsm.lower(checker.check_text(textwrap.dedent(sys.argv[1]), "h.pcbl")))
Runtime(compiled, tracer=JsonlTracer(buf), log=lambda line: None).run(3)
sys.stdout.write(buf.getvalue())
"""


@pytest.mark.slow
def test_traces_do_not_depend_on_the_hash_seed():
    def trace(seed: str) -> str:
        env = dict(os.environ, PYTHONHASHSEED=seed, PYTHONPATH=str(ROOT))
        return subprocess.run([sys.executable, "-c", _SCRIPT, HASHY], env=env, check=True,
                              capture_output=True, text=True, cwd=ROOT, timeout=120).stdout

    first = trace("1")
    assert '"logs":["t=0 H: pitchrollxyawzyawxpitch {pitch, roll, x, yaw, z}' in first
    assert first == trace("2") == trace("3")


def test_an_injection_beats_a_suppressor_which_then_does_not_suppress():
    text = """
        behavior S {
          output o: int
          whenever slice == 0 { o <- 9 }
        }
        behavior L {
          output o: int
          whenever true { o <- slice }
        }
        behavior C {
          input x: int = 100
          whenever true { log x }
        }
        connect S.o -> C.x priority 2 suppress for 3
        connect L.o -> C.x priority 1
        """
    for tracer in (None, ListTracer()):
        lines: list[str] = []
        rt = Runtime(build(text), tracer=tracer, log=lines.append)
        rt.step()
        rt.inject("C", "x", 50)
        rt.run(3)
        assert lines == ["t=0 C: 100", "t=1 C: 50", "t=2 C: 1", "t=3 C: 2"]


def test_native_functions_are_called_through_the_table_and_can_fault():
    def gain(x):
        if x > 2:
            raise ValueError("gain saturated")
        return 10 * x

    compiled = build("""
        behavior A {
          register n: int = 0
          register g: int = 0
          whenever true { n = n + 1; g = gain(n) }
        }
        """, "n.pcbl", natives={"gain": gain})
    assert "_n_gain(" in compiled.python_source
    lines: list[str] = []
    rt = Runtime(compiled, log=lines.append)
    rt.run(4)
    assert rt.register("A", "g") == 20
    assert lines == ["t=2 A: runtime error at n.pcbl:5:30: gain saturated; behavior stopped"]


def test_without_a_tracer_the_plain_step_and_router_run():
    from pcbl.runtime.channels import Router, TracedRouter

    plain = Runtime(build(SIMPLE), log=lambda line: None)
    traced = Runtime(build(SIMPLE), tracer=ListTracer(), log=lambda line: None)
    assert type(plain._router) is Router and plain.step == plain._step_fast
    assert type(traced._router) is TracedRouter and traced.step == traced._step_traced
