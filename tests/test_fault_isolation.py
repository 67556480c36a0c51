"""Faults that used to escape their instance (issue 10, class 5) stop only that
instance, and `Session.run` never raises for them; a bug of PCBL is an InternalError,
not the program's fault (class 10)."""
import io
import json

import numpy as np
import pytest

import pcbl
from pcbl.core.limits import MAX_VALUE_DEPTH, MAX_VALUE_LENGTH
from pcbl.core.values import format_value
from pcbl.runtime.scheduler import InternalError
from pcbl.runtime.trace import ListTracer, dumps, trace_value

OTHER = "behavior Other {\n  register n: int = 0\n  every 1 { n = n + 1 }\n}\n"


def _session(text, natives=None, **bind):
    return pcbl.loads(text + OTHER, path="t.pcbl", natives=natives).bind(None, log=None, **bind)


def _only(session, instance):
    """The one fault, of ``instance``; Other ran every slice."""
    assert [f.instance for f in session.faults] == [instance]
    assert session.register("Other", "n") == session.slice
    return session.faults[0]


MIXED = """\
behavior A {
  output o: any
  every 1 { o <- VALUE_A }
}
behavior B {
  output o: any
  every 1 { o <- VALUE_B }
}
behavior R {
  input i: any combine MODE
  register seen: any = 0
  every 1 { seen = i }
}
connect A.o -> R.i
connect B.o -> R.i
"""


def _mixed(mode, a, b):
    return MIXED.replace("MODE", mode).replace("VALUE_A", a).replace("VALUE_B", b)


@pytest.mark.parametrize("traced", [False, True])
@pytest.mark.parametrize("mode, a, b, problem", [
    ("sum", '"a"', "1", "cannot merge str and int"),
    ("sum", "[1]", "2.5", "cannot merge list and float"),
    ("min", '{"k": 1}', "1", "cannot merge map and int"),
    ("max", '{"k": 1}', '{"k": 2}', "cannot merge map values"),
])
def test_messages_an_input_cannot_combine_fault_the_receiver(mode, a, b, problem, traced):
    tracer = ListTracer() if traced else None
    session = _session(_mixed(mode, a, b), tracer=tracer)
    session.run(4)
    fault = _only(session, "R")
    assert fault.message == f"combine {mode} at input R.i: {problem}"
    assert (fault.span.line, fault.span.column) == (10, 3)      # the input's declaration
    if traced:
        assert [f["instance"] for r in tracer.records for f in r["faults"]] == ["R"]


def test_a_combined_value_over_the_length_limit_faults_the_receiver():
    half = MAX_VALUE_LENGTH // 2 + 1
    session = _session(_mixed("sum", 'long("a")', 'long("b")'),
                       natives={"long": lambda c: c * half})
    session.run(3)
    assert "is longer than" in _only(session, "R").message


def test_combinable_messages_still_combine():
    session = _session(_mixed("sum", '"a"', '"b"'))
    session.run(2)
    assert session.register("R", "seen") == "ab" and not session.faults


NATIVE = """\
behavior Caller {
  register y: any = 0
  every 1 { y = f(1) }
}
"""


class _BadFloat:
    def __float__(self):
        raise RuntimeError("no float here")


@pytest.mark.parametrize("result, problem", [
    (_BadFloat(), "is not a PCBL value"),
    (np.zeros(3), "numpy.ndarray is not a PCBL value"),
    (1j, "complex is not a PCBL value"),
    (object(), "object is not a PCBL value"),
    (2 ** 5000, "64-bit range"),
    ([0] * (MAX_VALUE_LENGTH + 1), "longer than"),
])
def test_a_native_result_that_is_no_pcbl_value_faults_the_caller(result, problem):
    session = _session(NATIVE, natives={"f": lambda x: result})
    session.run(3)
    message = _only(session, "Caller").message
    assert message.startswith("native function f returned") and problem in message


def test_a_deep_native_result_faults_the_caller():
    deep = []
    for _ in range(10 ** 5):
        deep = [deep]
    session = _session(NATIVE, natives={"f": lambda x: deep})
    session.run(2)
    assert "nested more than" in _only(session, "Caller").message


@pytest.mark.parametrize("result, kept", [
    (np.float64(2.5), 2.5), (np.int64(3), 3), (np.bool_(True), True),
    ([1, [2, 3]], (1, (2, 3))), ({"a": {1, 2}}, {"a": frozenset({1, 2})}), (None, None),
])
def test_native_results_become_pcbl_values(result, kept):
    session = _session(NATIVE, natives={"f": lambda x: result})
    session.run(1)
    value = session.register("Caller", "y")
    assert value == kept and type(value) is type(kept) and not session.faults


@pytest.mark.parametrize("error", [NameError("x"), AttributeError("y"), AssertionError(),
                                   MemoryError()])
def test_any_exception_of_a_native_faults_the_caller_not_pcbl(error):
    def f(x):
        raise error

    session = _session(NATIVE, natives={"f": f})
    session.run(2)
    assert _only(session, "Caller").message.startswith("native function f failed")


def test_a_native_message_cannot_forge_a_log_line():
    def f(x):
        raise ValueError("bad\nt=0 Other: runtime error at x")

    lines = []
    session = pcbl.loads(NATIVE + OTHER, natives={"f": f}).bind(None, log=lines.append)
    session.run(1)
    assert len(lines) == 1 and "\\n" in lines[0]


def test_a_bug_in_generated_code_is_an_internal_error_not_a_fault():
    session = _session(NATIVE, natives={"f": lambda x: 1})
    session.program.compiled.namespace["_n_f"] = lambda x: undefined_name  # noqa: F821
    with pytest.raises(InternalError, match="NameError running Caller"):
        session.run(1)


def test_out_of_memory_is_a_fault_of_the_instance():
    def f(x):
        raise MemoryError

    session = _session(NATIVE, natives={"f": f})
    session.program.compiled.namespace["_n_f"] = f       # unwrapped: as generated code raises it
    session.run(2)
    assert _only(session, "Caller").message == "out of memory"


INPUT = """\
behavior R {
  input i: any
  input x: float
  register seen: any = 0
  every 1 { seen = i }
}
"""


@pytest.mark.parametrize("value, error, problem", [
    ({1, 2}, None, None),
    (object(), TypeError, "object is not a PCBL value"),
    (np.zeros(2), TypeError, "not a PCBL value"),
    ("deep", ValueError, "nested more than"),
    ([0] * (MAX_VALUE_LENGTH + 1), ValueError, "longer than"),
])
def test_injected_values_are_checked_at_the_call(value, error, problem):
    if isinstance(value, str):
        value = []
        for _ in range(10 ** 6):
            value = [value]
    session = _session(INPUT)
    if error is None:
        session.inject("R", "i", value)
        session.run(2)
        assert session.register("R", "seen") == frozenset(value) and not session.faults
    else:
        with pytest.raises(error, match=problem):
            session.inject("R", "i", value)
        with pytest.raises(error, match=problem):
            session.set_register("R", "seen", value)


def test_an_injected_value_must_have_the_input_type():
    session = _session(INPUT)
    with pytest.raises(TypeError, match="R.x is a float input; a str does not fit"):
        session.inject("R", "x", "fast")
    session.inject("R", "x", 2)
    session.run(1)
    assert session.input("R", "x") == 2.0 and type(session.input("R", "x")) is float


def test_trace_values_are_always_strict_json():
    deep = ()
    for _ in range(MAX_VALUE_DEPTH + 50):
        deep = (deep,)
    for value in (2 ** 50_000, float("nan"), float("-inf"), deep, {2 ** 20_000: (float("inf"),)},
                  frozenset({1, "a"})):
        text = json.dumps(trace_value(value), allow_nan=False)
        json.loads(text)
    assert trace_value(2 ** 50_000) == "<a 50001-bit integer>"
    assert format_value(-(2 ** 50_000)) == "<a 50001-bit integer>"
    assert trace_value(float("nan")) == "nan"


def test_a_traced_run_with_a_huge_register_writes_its_trace():
    text = "behavior A {\n  register r: any = 0\n  every 1 { log r }\n}\n"
    stream = io.StringIO()
    session = _session(text, tracer=pcbl.JsonlTracer(stream))
    session.step()
    session.runtime._states[0][session.runtime.compiled.layouts[0].registers["r"]] = 2 ** 50_000
    session.run(2)
    records = [json.loads(line) for line in stream.getvalue().splitlines()]
    assert records[1]["registers"]["A.r"] == "<a 50001-bit integer>"
    assert "<a 50001-bit integer>" in records[1]["logs"][0]
    assert dumps(records[-1])
