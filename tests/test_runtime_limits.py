"""Run-time value limits: growth that would exhaust memory or time, or crash the process,
is a fault of the instance that caused it (limits.MAX_INT_BITS, MAX_VALUE_LENGTH,
MAX_VALUE_DEPTH, MAX_VALUE_ELEMENTS), not a hang or a crash."""
from __future__ import annotations

import pytest

import pcbl


def faults_after(text: str, slices: int):
    session = pcbl.loads(text, path="grow.pcbl").bind(None, log=None)
    session.run(slices)
    return session


@pytest.mark.parametrize("body, message", [
    ("r = r * r", "integer overflow"),
    ("r = r ** r ** r ** r", "integer overflow"),
    ("s = s + s", "longer than 100000"),
    ("let a = l + l; let b = a + a; let c = b + b; l = c", "longer than 100000"),
    ("l = [l]", "nested more than 100 deep"),                    # issue 10, class 1
    ("l = [{1: l}]", "nested more than 100 deep"),
    ("l = [l, l]", "more than 1000000 elements in all its levels"),
])
def test_runaway_growth_is_a_fault_not_a_hang(body, message):
    session = faults_after(f"""
behavior Grow {{
  register r: int = 3
  register s: str = "ab"
  register l: list = [1, 2]
  whenever true {{ {body} }}
}}
behavior Other {{
  register n: int = 0
  whenever true {{ n = n + 1 }}
}}
""", 120)
    assert [f.instance for f in session.faults] == ["Grow"]
    assert message in session.faults[0].message
    assert session.register("Other", "n") == 120     # the rest of the program runs on


def test_ordinary_arithmetic_is_unaffected():
    session = faults_after("""
behavior Calc {
  register r: int = 0
  register x: float = 1.5
  whenever true { r = (r + 7) * 3 % 1000; x = x * 2.0 ** 0.5 / 1.4142135623730951 }
}
""", 50)
    assert not session.faults
    assert session.register("Calc", "x") == pytest.approx(1.5)


def test_a_value_at_the_depth_limit_can_still_be_hashed_and_printed():
    session = faults_after("""
behavior Nest {
  register l: list = []
  register n: int = 0
  whenever n < 99 { l = [l]; n = n + 1 }
  whenever n == 99 { log {l}, {l: 1}; n = 100 }
}
""", 102)
    assert not session.faults


def test_wide_shallow_values_are_not_nesting():
    session = faults_after("""
behavior Wide {
  register l: list = [[i, i + 1] for i in 0..20000]
  register n: int = 0
  whenever true { l = l; n = n + 1 }
}
""", 3)
    assert not session.faults and len(session.register("Wide", "l")) == 20001


@pytest.mark.parametrize("n", [0, -3])
def test_a_timer_started_for_less_than_a_slice_is_a_fault(n):
    """Issue 10, class 9: at run time as at check time (where `start t 0` is an error),
    a timer runs for at least 1 slice; before, 0 expired at once and -3 never ran."""
    session = faults_after(f"""
behavior Clock {{
  timer t
  register n: int = {n}
  on start {{ start t n }}
}}
behavior Other {{
  register k: int = 0
  whenever true {{ k = k + 1 }}
}}
""", 5)
    assert [(f.instance, f.span.line) for f in session.faults] == [("Clock", 5)]
    assert f"the duration of `start` must be at least 1 slice, got {n}" in session.faults[0].message
    assert session.register("Other", "k") == 5


@pytest.mark.parametrize("value, message", [
    ("true", "the duration of `start` must be a number of slices, got a bool"),
    ('"3"', "the duration of `start` must be a number of slices, got a str"),
    ("[2]", "the duration of `start` must be a number of slices, got a list")])
def test_a_timer_duration_that_is_not_a_number_is_a_fault(value, message):
    """`true` would have run a timer of 1 slice (Python's bool is an int), `"3"` faulted
    with Python's words."""
    session = faults_after(f"""
behavior Clock {{
  timer t
  register n: any = {value}
  on start {{ start t n }}
}}
""", 3)
    assert [f.message for f in session.faults] == [message]


def test_a_constant_timer_duration_is_not_checked_again_at_run_time():
    program = pcbl.loads("behavior C {\n  timer t\n  on start { start t 5 }\n}\n")
    assert "_duration(" not in program.compiled.python_source
    assert "_duration(" in pcbl.loads("behavior C {\n  timer t\n  register n: int = 5\n"
                                      "  on start { start t n }\n}\n").compiled.python_source


@pytest.mark.parametrize("power, value", [("2 ** n", 2 ** 33), ("(0 - 2) ** (n + 30)", -(2 ** 63)),
                                          ("3 ** (n + 6)", 3 ** 39)])
def test_powers_within_64_bits_are_computed(power, value):
    """Issue 10, class 9: the overflow test of `**` is exact (it refused 2 ** 33)."""
    session = faults_after(f"""
behavior P {{
  register n: int = 33
  register r: int = 0
  on start {{ r = {power} }}
}}
""", 1)
    assert not session.faults and session.register("P", "r") == value


@pytest.mark.parametrize("power", ["2 ** (n + 30)", "3 ** (n + 7)", "2 ** (n * 1000000000)"])
def test_powers_beyond_64_bits_are_a_fault(power):
    session = faults_after(f"""
behavior P {{
  register n: int = 33
  register r: int = 0
  on start {{ r = {power} }}
}}
""", 1)
    assert "outside the 64-bit range" in session.faults[0].message
