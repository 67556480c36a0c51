"""Run time agrees with the checker and the constant evaluator where Python would not
(issue 10, class 6): indexing from the end, truthiness, `and` on ints, complex powers,
`%` formatting, lenient int() and float(), values of the wrong type kept in typed slots
or sent to motors; and work is bounded before it is done (class 2): int `+` in a loop,
joins and ranges sized before they are built, one loop budget per slice."""
from __future__ import annotations

import time

import pytest
from conftest import compile_text

import pcbl
from pcbl.core.source import PCBLError

MEMBERS = """
  input a: any = 3
  input b: any = 4
  input t: any = true
  input neg: any = -8.0
  input text: any = "%d"
  input items: any = [1, 2, 3]
  input nums: any = {1, 2}
  register x: any = 0
  register l: list = [1, 2, 3]
  register s: str = "abc"
  register f: float = -8.0
  register n: int = 3
"""
SIBLING = """
behavior Sibling {
  register alive: int = 0
  whenever true { alive = alive + 1 }
}
"""


def run(body: str, members: str = MEMBERS, slices: int = 3, **options):
    text = f"behavior B {{\n{members}\n  on start {{ {body} }}\n}}\n{SIBLING}"
    session = pcbl.loads(text, path="s.pcbl", **options).bind(None, log=None)
    session.run(slices)
    return session


def fault_of(body: str, members: str = MEMBERS) -> str:
    """The message of the one fault ``body`` raises; the other behavior runs on."""
    session = run(body, members)
    assert [f.instance for f in session.faults] == ["B"], body
    assert session.register("Sibling", "alive") == 3
    return session.faults[0].message


def value_of(body: str, members: str = MEMBERS):
    session = run(body, members)
    assert not session.faults, session.faults[0].message
    return session.register("B", "x")


# -- class 6: Python semantics -------------------------------------------------------

@pytest.mark.parametrize("body", ["x = l[-1]", "x = s[-1]", "x = vec(1, 2)[-1]",
                                  "let i = -1; x = l[i]", "x = items[0 - 1]", "x = l[n]"])
def test_an_index_never_counts_from_the_end(body):
    assert "is out of range" in fault_of(body)


def test_an_index_in_range_reads_as_before():
    assert value_of("x = [l[n - 1], s[1], items[a - 1], {-1: 5}[-1]]") == (3, "b", 3, 5)


@pytest.mark.parametrize("body, message", [
    ("if a { x = 1 }", "the condition of `if` needs a bool, got an int"),
    ("x = not a", "`not` needs a bool, got an int"),
    ("x = a and b", "`and` needs a bool, got an int"),       # Python: 4
    ("x = t and b", "`and` needs a bool, got an int"),
    ("x = 1 if items else 2", "a conditional needs a bool, got a list"),
    ("x = [i for i in l if a]", "the condition of a comprehension needs a bool, got an int"),
])
def test_a_condition_must_be_a_bool(body, message):
    assert fault_of(body) == message


def test_and_or_still_short_circuit():
    assert value_of("x = [t or b, not t and b]") == (True, False)


def test_a_whenever_condition_of_type_any_must_be_a_bool():
    text = ("behavior B {\n  input a: any = 3\n  register n: int = 0\n"
            "  whenever a { n = 1 }\n}\n" + SIBLING)
    session = pcbl.loads(text, path="w.pcbl").bind(None, log=None)
    session.run(2)
    assert session.faults[0].message == "the condition of `whenever` needs a bool, got an int"


def test_typed_bool_conditions_and_float_arithmetic_get_no_helper_calls():
    source = compile_text("""
        behavior Fast {
          input go: bool = false
          input level: float = 0.0
          register r: float = 0.0
          whenever go and not (level > 1.5) { r = r * 0.5 + level * r - level / 2.0 }
        }
        """).python_source
    run_code = source[source.index("def run"):]
    for helper in ("_truth", "_mul", "_add", "_sub", "_div", "_gt", "_sized", "_typed"):
        assert helper + "(" not in run_code, helper


@pytest.mark.parametrize("body, message", [
    ("x = neg ** 0.5", "a negative number (-8.0) to a fractional power (0.5) has no real value"),
    ("x = f ** 0.5", "a negative number (-8.0) to a fractional power (0.5) has no real value"),
    ("x = 0.0 ** (0 - 1)", "division by zero"),
    ("x = 10.0 ** (a * 200)", "the result of `**` is too large for a float"),
])
def test_a_power_is_a_real_number_or_a_fault(body, message):
    assert fault_of(body) == message


def test_a_power_of_a_negative_number_to_a_whole_float_is_real():
    assert value_of("x = neg ** 2.0") == 64.0


@pytest.mark.parametrize("body, message", [
    ("x = text % a", "`%` cannot combine str and int"),           # no printf formatting
    ("x = text * a", "`*` cannot combine str and int"),           # no repetition
    ("x = items * a", "`*` cannot combine list and int"),
    ("x = t + 1", "arithmetic `+` on a bool"),                    # True + 1 is not 2
    ("x = items < items", "cannot compare list and list with `<`"),
    ("x = nums < nums", "cannot compare set and set with `<`"),  # not a subset test
    ("x = nums - nums", "`-` cannot combine set and set"),
    ("x = -text", "`-` cannot negate a str"),
    ("x = a in a", "`in` needs a list, set, map or str on the right, got int"),
    ("x = a in s", "`in` a str needs a str on the left, got int"),
    ("x = items + vec(1, 2)", "`+` cannot combine list and vec2"),
    ("x = a.x", "an int has no field `x`"),
    ("x = items.x", "a list has no field `x`"),
])
def test_operators_on_any_follow_the_checkers_rules(body, message):
    assert fault_of(body) == message


def test_operators_on_any_still_compute_what_pcbl_allows():
    assert value_of("x = [a + b, a - 0.5, a * b, b / a, b % a, a ** 2, a < b, "
                    "text + \"!\", items + [4], 2 in items, \"d\" in text, -a]") == \
        (7, 2.5, 12, 4 / 3, 1, 9, True, "%d!", (1, 2, 3, 4), True, True, -3)


@pytest.mark.parametrize("text", ["\u0661\u0662", "1_000", " 12 ", "12 ", "", "+", "0x10",
                                  "1.5", "\u00b2", "\uff11"])
def test_int_reads_only_ascii_digits_with_an_optional_sign(text):
    assert "is not a whole number" in fault_of(f'x = int("{text}")')


@pytest.mark.parametrize("text", ["nan", "inf", "-Infinity", "1_0.5", " 1.5", "\u0661.5",
                                  "1e", "."])
def test_float_reads_only_ascii_decimal_text(text):
    assert "is not a number" in fault_of(f'x = float("{text}")')


def test_int_and_float_of_good_text_and_their_limits():
    assert value_of('x = [int("+12"), int("-007"), float("1.5e3"), float(".5"), '
                    'float("-5."), float("2")]') == (12, -7, 1500.0, 0.5, -5.0, 2.0)
    assert fault_of('x = float("1e999")') == 'float: "1e999" is too large for a float'
    for body in ('x = int("9223372036854775808")', 'x = int("1' + "0" * 5000 + '")',
                 "x = int(1.0e300)", "x = floor(1.0e300)", "x = round(1.0e300)"):
        assert fault_of(body).startswith("integer overflow"), body


def test_the_constant_evaluator_reads_text_as_run_time_does():
    with pytest.raises(PCBLError, match="is not a whole number"):
        pcbl.loads('const N = int(" 12 ")\nbehavior B { register r: int = N }\n')


def test_min_max_and_clamp_are_floats_when_an_argument_is():
    assert value_of("x = [min(1, 2.5), max(3, 2.5), clamp(7, 0, 5.0), min(1, 2)]") == \
        (1.0, 3.0, 5.0, 1)
    assert [type(v) for v in value_of("x = [min(1, 2.5), clamp(7, 0, 5.0)]")] == [float, float]


def test_a_typed_register_never_holds_a_value_of_another_type():
    assert fault_of("flag = a", MEMBERS + "  register flag: bool = false\n") == \
        "cannot assign int to register `flag` of type bool"
    session = run("r = a; k = n", MEMBERS + "  register r: float = 1\n  register k: float = 0.0\n")
    assert not session.faults
    assert session.register("B", "r") == 3.0 and type(session.register("B", "r")) is float
    assert type(session.register("B", "k")) is float


def test_an_any_output_cannot_send_another_type_to_a_typed_input():
    text = """
behavior A {
  input v: any = "str"
  output o: any
  whenever true { o <- v }
}
behavior C {
  input i: bool = false
  register seen: int = 0
  whenever received(i) { seen = seen + 1 }
}
connect A.o -> C.i
""" + SIBLING
    session = pcbl.loads(text, path="send.pcbl").bind(None, log=None)
    session.run(3)
    assert [(f.instance, f.message) for f in session.faults] == \
        [("A", "cannot send a str to input `C.i` of type bool")]
    assert session.register("C", "seen") == 0


@pytest.mark.parametrize("value, sent", [('"no"', "a str"), ("3", "an int"), ("[true]", "a list")])
def test_a_value_of_a_known_type_on_an_any_output_is_checked_against_the_input(value, sent):
    """The value's type is known, but not the output's: `whenever i` would have taken
    "no" for true."""
    text = f"""
behavior A {{
  output o: any
  whenever true {{ o <- {value} }}
}}
behavior C {{
  input i: bool = false
  register seen: int = 0
  whenever i {{ seen = seen + 1 }}
}}
connect A.o -> C.i
""" + SIBLING
    session = pcbl.loads(text, path="send.pcbl").bind(None, log=None)
    session.run(3)
    assert [(f.instance, f.message) for f in session.faults] == \
        [("A", f"cannot send {sent} to input `C.i` of type bool")]
    assert session.register("C", "seen") == 0


def test_a_value_that_fits_is_sent_on_an_any_output_without_a_check():
    text = ("behavior A {\n  output o: any\n  output f: any\n"
            "  whenever true { o <- true; f <- 2 }\n}\n"
            "behavior C {\n  input i: bool\n  input x: float\n  whenever i { log x }\n}\n"
            "connect A.o -> C.i\nconnect A.f -> C.x\n")
    program = pcbl.loads(text)
    assert "_sent(" not in program.compiled.python_source
    session = program.bind(None, log=None)
    session.run(3)
    assert not session.faults


@pytest.mark.parametrize("value, message", [
    ('"fast"', "a float motor cannot take a str"),
    ("[1.0]", "a float motor cannot take a list"),
    ("none_yet", "a float motor cannot take nothing (no value yet)"),
    ("true", "a float motor cannot take a bool"),
    ("1.0e308 * 10.0", "non-finite value inf sent to a motor"),
])
def test_only_a_finite_number_reaches_a_float_motor(value, message):
    text = ("robot cart\nbehavior D {\n  input none_yet: any\n"
            f"  output o: any\n  whenever true {{ o <- {value} }}\n}}\n"
            "connect D.o -> motor.wheel[1].target\n" + SIBLING)
    session = pcbl.loads(text, path="m.pcbl").bind("cart", log=None)
    session.run(3)
    assert [f.instance for f in session.faults] == ["D"]
    assert session.faults[0].message.startswith(message)
    assert session.register("Sibling", "alive") == 3


def test_a_bool_motor_takes_only_a_bool():
    text = ("robot cart\nbehavior D {\n  output o: any\n  whenever true { o <- 1 }\n}\n"
            "connect D.o -> motor.led\n")
    session = pcbl.loads(text, path="led.pcbl").bind("cart", log=None)
    session.run(2)
    assert session.faults[0].message == "a bool motor cannot take an int"


# -- class 2: work bounded before it is done ------------------------------------------

def test_int_addition_in_a_loop_faults_at_the_bit_limit_at_once():
    start = time.perf_counter()
    message = fault_of("for i in 1..100000 { n = n + n }")
    assert message.startswith("integer overflow") and time.perf_counter() - start < 1.0
    assert fault_of("n = 9223372036854775807; n = n + 1").startswith("integer overflow")
    assert fault_of("let m = n - 9223372036854775807 - 9").startswith("integer overflow")


@pytest.mark.parametrize("body", [
    "x = " + "twice(" * 17 + "text" + ")" * 17,        # 2 * 2**17 characters
    "x = " + "twice(" * 17 + "items" + ")" * 17,       # 3 * 2**17 elements
])
def test_a_join_is_sized_before_it_is_built(body):
    members = MEMBERS
    text = f"def twice(v) = v + v\nbehavior B {{\n{members}\n  on start {{ {body} }}\n}}\n"
    session = pcbl.loads(text, path="j.pcbl").bind(None, log=None)
    session.run(1)
    assert "would be longer than 100000" in session.faults[0].message


def test_a_run_time_range_is_sized_before_it_is_built():
    start = time.perf_counter()
    message = fault_of("n = 100000000; x = 1..n")
    assert message == ("the range 1..100000000 has 100000000 elements: more than 100000")
    assert time.perf_counter() - start < 1.0
    assert fault_of("x = 1..t") == "range bounds must be ints, got int and bool"
    assert value_of("n = 4; x = 2..n") == (2, 3, 4)


def test_the_loop_budget_is_per_slice_not_per_loop():
    loops = "\n".join(f"    for i{k} in 1..100000 {{ n = n + 1 }}" for k in range(12))
    text = (f"behavior Many {{\n  register n: int = 0\n  whenever true {{\n{loops}\n  }}\n}}\n"
            + SIBLING)
    session = pcbl.loads(text, path="loops.pcbl").bind(None, log=None)
    start = time.perf_counter()
    session.run(2)
    assert time.perf_counter() - start < 2.0
    assert [f.instance for f in session.faults] == ["Many"]
    assert session.faults[0].message.startswith(
        "the comprehensions and `for` loops of this slice would make more than 1000000")
    assert session.register("Many", "n") == 1000000       # ten loops ran, the 11th did not
    assert session.register("Sibling", "alive") == 2


def test_loops_and_comprehensions_within_the_budget_run_every_slice():
    text = """
behavior Ok {
  register n: int = 0
  register l: list = []
  whenever true {
    for i in 1..1000 { n = n + 1 }
    l = [j * 2 for j in 1..1000]
  }
}
"""
    session = pcbl.loads(text, path="ok.pcbl").bind(None, log=None)
    session.run(5)
    assert not session.faults and session.register("Ok", "n") == 5000
