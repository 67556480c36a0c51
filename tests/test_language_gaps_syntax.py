"""Language gaps of issue 9 (docs/language.md): the statement words `start`, `stop`,
`wait`, `log` and `trigger` are also names (contextual keywords, section 1), and list
comprehensions `[e for x in C if c]` (section 5), constant-folded and bounded at run
time."""
from __future__ import annotations

import pytest
from conftest import parse_body as body
from conftest import parse_expr as expr
from conftest import parse_members as members

import pcbl
from pcbl.compile import afsm
from pcbl.core import limits
from pcbl.core.source import PCBLError
from pcbl.lang import astdump
from pcbl.lang.ast import (Assign, Binary, Call, Comprehension, For, InputDecl, Let, Literal, Log,
                           MonostableDecl, Name, OutputDecl, Predicate, RangeLit,
                           RegisterDecl, Send, StartTimer, StopTimer, TimerDecl, Trigger, Wait,
                           WaitUntil)
from pcbl.lang.checker import check_text
from pcbl.lang.parser import NAME_KEYWORDS, keywords, parse


def syntax_error(text: str):
    with pytest.raises(PCBLError) as info:
        parse(text, "t.pcbl")
    return info.value.diagnostics[0]


def check_errors(text: str) -> list[str]:
    with pytest.raises(PCBLError) as info:
        check_text(text, path="t.pcbl")
    return [d.message for d in info.value.diagnostics if d.is_error]


def check_error(text: str):
    with pytest.raises(PCBLError) as info:
        check_text(text, path="t.pcbl")
    return next(d for d in info.value.diagnostics if d.is_error), info.value


def run(text: str, slices: int = 1):
    session = pcbl.loads(text, path="t.pcbl").bind(None, log=None)
    session.run(slices)
    return session


def n(name):
    return Name(name)


def lit(value):
    return Literal(value)


# ============================================================ statement words as names

def test_the_five_words_are_not_reserved():
    assert NAME_KEYWORDS == {"start", "stop", "wait", "log", "trigger"}
    assert not NAME_KEYWORDS & set(keywords())
    assert "whenever" in keywords() and "until" in keywords()


def test_members_may_be_called_like_statements():
    assert members("output start: bool\nregister log = 0\ninput wait: int\ntimer stop\n"
                   "monostable trigger for 3") == (
        OutputDecl("start", _type("bool")), RegisterDecl("log", None, lit(0)),
        InputDecl("wait", _type("int")), TimerDecl("stop"), MonostableDecl("trigger", lit(3)))


def _type(name):
    from pcbl.lang.ast import TypeRef
    return TypeRef(name)


@pytest.mark.parametrize("word", sorted(NAME_KEYWORDS))
def test_followed_by_a_send_or_a_write_the_word_is_a_name(word):
    assert body(f"{word} <- true\n{word} = {word} + 1") == (
        Send(word, lit(True)), Assign(word, Binary("+", n(word), lit(1))))


def test_the_next_token_decides_with_or_without_spaces():
    assert body("log=log+1\nwait<-2\nstart \\\n  <- true") == (
        Assign("log", Binary("+", n("log"), lit(1))), Send("wait", lit(2)),
        Send("start", lit(True)))
    # `==` is not `=`: `log == 1` is a log statement missing its value.
    d = syntax_error("behavior B {\n  on start { log == 1 }\n}\n")
    assert d.message == "expected an expression, found `==`" and "`log` begins" in d.hint


def test_followed_by_anything_else_the_word_begins_its_statement():
    assert body("start t 10\nstop t\ntrigger m\nwait 3\nwait until x\nlog x, 1") == (
        StartTimer("t", lit(10)), StopTimer("t"), Trigger("m"), Wait(lit(3)),
        WaitUntil(n("x")), Log((n("x"), lit(1))))


def test_statements_on_names_spelled_like_the_words():
    # A timer called `stop`, a monostable called `trigger`, logging a register `log`.
    assert body("start stop 5\nstop stop\ntrigger trigger\nlog log\nwait wait") == (
        StartTimer("stop", lit(5)), StopTimer("stop"), Trigger("trigger"), Log((n("log"),)),
        Wait(n("wait")))


def test_log_is_the_builtin_inside_an_expression():
    assert expr("1.0 + log(2.0)") == Binary("+", lit(1.0), Call("log", (lit(2.0),)))
    assert body("x = log(2.0, 10)") == (Assign("x", Call("log", (lit(2.0), lit(10)))),)
    # There are no expression statements: at the start of a statement, `log (...)` logs.
    assert body("log(2.0)") == (Log((lit(2.0),)),)
    assert body("log(2.0) + 1") == (Log((Binary("+", lit(2.0), lit(1)),)),)


def test_other_names_may_be_the_words():
    (decl,) = parse("def scale(log, start) = log * start").decls
    assert decl.params == ("log", "start")
    assert body("let wait = 1\nfor trigger in 1..2 { }") == (
        Let("wait", lit(1)), For("trigger", RangeLit(lit(1), lit(2)), ()))
    (const,) = parse("const stop = 3").decls
    assert const.name == "stop"
    assert expr("[start for start in 1..2]").var == "start"
    assert expr("running(stop) and active(trigger)") == Binary(
        "and", Predicate("running", "stop"), Predicate("active", "trigger"))


def test_the_words_still_work_after_a_dot():
    (con,) = parse("connect A.start -> Step[1].trigger").decls
    assert (con.source.port, con.target.port) == ("start", "trigger")


def test_a_program_using_the_words_as_names_runs():
    session = run("""
behavior Starter {
  output start: bool
  register log = 0
  register wait: int = 0
  timer stop
  on start { start stop 2 }
  whenever expired(stop) {
    start <- true
    log = log + 1
    wait = wait + 10
    log "count", log, "ln", log(1.0), "wait", wait
    start stop 2
  }
}
behavior Motor {
  input start: bool
  monostable trigger for 1
  whenever received(start) { trigger trigger }
  whenever active(trigger) { log "on" }
}
connect Starter.start -> Motor.start
""", 6)
    assert session.logs == ["t=2 Starter: count 1 ln 0.0 wait 10", "t=3 Motor: on",
                            "t=4 Starter: count 2 ln 0.0 wait 20", "t=5 Motor: on"]


@pytest.mark.parametrize("statement, hint", [
    ("start 10", "`start` begins `start TIMER N`"),
    ("stop 3", "`stop` begins `stop TIMER`"),
    ("trigger 3", "`trigger` begins `trigger MONOSTABLE`"),
    ("log", "`log` begins `log VALUE, ...`"),
    ("wait", "`wait` begins `wait N` or `wait until CONDITION`"),
    ("start[0] = 1", "it is a name only right before `<-` or `=`"),
    ("log[0] = 1", "it is a name only right before `<-` or `=`"),
])
def test_misused_words_are_located_syntax_errors_with_a_hint(statement, hint):
    d = syntax_error(f"behavior B {{\n  on start {{\n    {statement}\n  }}\n}}\n")
    assert d.span.line == 3 and d.span.column > 4
    assert hint in d.hint
    text = d.render({"t.pcbl": _source(f"behavior B {{\n  on start {{\n    {statement}\n  }}\n}}\n")})
    assert text.startswith(f"t.pcbl:3:{d.span.column}: error: ")
    assert "^" in text and "hint: " in text


def _source(text):
    from pcbl.core.source import Source
    return Source("t.pcbl", text)


def test_start_10_error_reads_as_documented():
    d = syntax_error("behavior Clock {\n  timer t\n  on start { start 10 }\n}\n")
    assert (d.span.line, d.span.column) == (3, 20)
    assert d.message == "expected a name, found number `10`"


def test_keywords_that_are_not_statement_words_stay_reserved():
    d = syntax_error("behavior B { register if: int = 0 }")
    assert d.message == "expected a name, found `if`"
    assert "reserved word" in d.hint


def test_a_send_instead_of_equals_after_let_still_says_so():
    d = syntax_error("behavior B {\n  on start { let x <- 1 }\n}\n")
    assert d.message == "expected `=`, found `<-`"
    assert d.hint == "`<-` sends on an output; here write `=`"


def test_calling_a_statement_word_says_it_is_a_statement():
    d, _ = check_error("behavior B {\n  register r: int = 0\n  on start { r = stop(1) }\n}\n")
    assert d.message == "unknown function `stop`"
    assert "`stop` is a statement, not a function" in d.hint


def test_sending_on_a_timer_called_start_is_a_checker_error():
    d, _ = check_error("behavior B {\n  timer start\n  on start { start <- 1 }\n}\n")
    assert "`<-` sends on an output of this behavior; `start` is a timer" in d.message


# ============================================================ list comprehensions: syntax

def test_comprehension_syntax():
    assert expr("[x * 2 for x in XS]") == Comprehension(Binary("*", n("x"), lit(2)), "x", n("XS"))
    assert expr("[x for x in 1..6 if x % 2 == 0]") == Comprehension(
        n("x"), "x", RangeLit(lit(1), lit(6)),
        Binary("==", Binary("%", n("x"), lit(2)), lit(0)))
    # The element may be a conditional; the collection and condition need parentheses.
    assert expr("[a if c else b for x in (P if q else R)]").element.cond == n("c")
    assert expr("[\n  x\n  for x in XS\n  if x > 0\n]").cond == Binary(">", n("x"), lit(0))
    assert expr("[[i * j for j in 1..3] for i in 1..2]").element.var == "j"
    assert expr("[1, 2]") != expr("[1 for x in 2..2]")


def test_comprehension_ast_dump():
    (decl,) = parse("const E = [i for i in 1..6 if i > 2]").decls
    assert astdump.dump(decl) == """ConstDecl name="E"  @1:1
  value: Comprehension var="i"
    element: Name i
    collection: RangeLit
      lo: Literal 1
      hi: Literal 6
    cond: Binary op=">"
      left: Name i
      right: Literal 2
"""


@pytest.mark.parametrize("text, message, hint", [
    ("[x for x in a if c else d]", "expected `]`, found `else`", "put that in parentheses"),
    ("[x for x [1]]", "expected `in`, found `[`", "write `for NAME in COLLECTION`"),
    ("[x for in a]", "expected a name, found `in`", "write `for NAME in COLLECTION`"),
    ("[x for x in a if]", "expected an expression, found `]`", None),
    ("[1 2, 3]", "expected `,` or `]`, found number `2`", None),
])
def test_comprehension_syntax_errors(text, message, hint):
    d = syntax_error(f"const X = {text}\n")
    assert d.message == message
    assert d.hint == hint or (hint and hint in d.hint)


# ============================================================ constants

def constants(text: str) -> dict:
    return check_text(text + "\nbehavior U { on start { log 1 } }\n", path="t.pcbl").constants


def test_constant_comprehensions_are_folded():
    values = constants("""
const LEGS_EVEN = [i for i in 1..6 if i % 2 == 0]
const SORTED = [x * 10 for x in {3, 1, 2}]
const KEYS = [k for k in {"b": 1, "a": 2}]
const NESTED = [[i * j for j in 1..3] for i in 1..2]
def double(x) = 2 * x
const DOUBLED = [double(x) for x in LEGS_EVEN]
const EMPTY = [x for x in 1..3 if x > 5]
const FIRST = [x * 0.5 for x in 1..3][0]
""")
    assert values["LEGS_EVEN"] == (2, 4, 6)
    assert values["SORTED"] == (10, 20, 30)               # sets iterate sorted
    assert values["KEYS"] == ("b", "a")                   # maps by key, as written
    assert values["NESTED"] == ((1, 2, 3), (2, 4, 6))
    assert values["DOUBLED"] == (4, 8, 12)
    assert values["EMPTY"] == ()
    assert values["FIRST"] == 0.5


def test_comprehension_order_is_that_of_for_and_replication():
    session = run("""
const S = {"b", "a", 3, 1}
behavior B {
  on start {
    let seen = [x for x in S]
    for x in S { log x }
    log seen
  }
}
""")
    assert session.logs == ["t=0 B: 1", "t=0 B: 3", "t=0 B: a", "t=0 B: b",
                            "t=0 B: [1, 3, a, b]"]


@pytest.mark.parametrize("decl, message, hint", [
    ("const N = 3\nconst A = [N for N in 1..3]",
     "`N` is already defined as a constant (first defined here: line 1)", "a name of its own"),
    ("const A = [[x for x in 1..2] for x in 1..3]",
     "`x` is already defined as a comprehension variable (first defined here: line 1)",
     "a name of its own"),
    ('const A = [x for x in "ab"]',
     "the collection of a comprehension must be a list, range, set or map, got str",
     "a range `a..b`"),
    ("const A = [x for x in 1..3 if x]",
     "the condition of a comprehension must be bool, got int", "write a comparison"),
    ("const A = [[i * j for j in 1..1000] for i in 1..101]",
     "evaluating this computes more than 100000 elements of comprehensions",
     "compute fewer elements"),
])
def test_constant_comprehension_errors(decl, message, hint):
    d, error = check_error(decl + "\nbehavior U { on start { log A } }\n")
    assert d.message == message
    assert hint in d.hint
    assert str(d.span).startswith("t.pcbl:")
    assert "^" in d.render(error.sources)


def test_a_def_parameter_may_not_be_hidden():
    d, _ = check_error("def f(xs) = [xs for xs in xs]\nbehavior U { on start { log f([1]) } }\n")
    assert d.message == "`xs` is already defined as a parameter (first defined here: line 1)"


# ============================================================ checking rules

def test_comprehension_variables_follow_the_rules_of_for():
    errors = check_errors("""
const K = 2
behavior B[leg in 1..2] {
  register r: list = []
  output o: int
  on start {
    let l = 1
    r = [leg for leg in 1..3]
    r = [r for r in 1..3]
    r = [l for l in 1..3]
    r = [K for K in 1..3]
    r = [x for x in 1..3]
    r = [x for x in 1..3]
  }
}
""")
    assert errors == [
        "`leg` is already defined as the replication variable (first defined here: line 3)",
        "`r` is already defined as register (first defined here: line 4)",
        "`l` is already defined as a let-binding (first defined here: line 7)",
        "`K` is already defined as a constant (first defined here: line 2)"]


def test_the_variable_is_scoped_to_the_comprehension():
    assert check_errors("""
behavior B {
  register r: int = 0
  on start { let a = [x for x in 1..3]; r = x }
}
""") == ["unknown name `x`"]


def test_comprehension_types():
    errors = check_errors("""
behavior B {
  register b: bool = false
  register f: float = 0.0
  register xs: list = [1, 2]
  on start {
    b = [x * 2 for x in 1..3][0]
    f = [x * 0.5 for x in xs][0]
    b = [x for x in xs if x > 0][0]
    f = [v for v in vec(1, 2)][0]
    b = [x for x in 1..3 if x + 1][0] == 1
    let s = [x for x in "abc"]
  }
}
""")
    assert errors == [
        "cannot assign int to register `b` of type bool",
        "the collection of a comprehension must be a list, range, set or map, got vec2",
        "the condition of a comprehension must be bool, got int",
        "the collection of a comprehension must be a list, range, set or map, got str"]


def test_element_types_come_from_the_element():
    # The element is a float: storing an element in a bool register is refused.
    errors = check_errors("""
behavior B {
  register b: bool = false
  register xs: list = [1, 2]
  on start { b = [float(x) for x in xs][0] }
}
""")
    assert errors == ["cannot assign float to register `b` of type bool"]


def test_the_work_of_a_constant_comprehension_is_bounded_when_checked():
    d, error = check_error("""
behavior B {
  register r: list = []
  on start { for i in 1..1000 { r = [x for x in 1..2000] } }
}
""")
    assert d.message == ("this comprehension would make 2000000 steps of work per slice: "
                         "2000 elements, 1000 times (enclosing loops) (the limit is 1000000)")
    assert (d.span.line, d.span.column) == (4, 49)
    assert "compute the list once" in d.hint


def test_def_calls_count_in_the_work_of_an_element():
    d, _ = check_error("""
def sq(x) = x * x
def f(x) = sq(x) + sq(x) + sq(x)
behavior B {
  register r: list = []
  on start { for i in 1..10 { r = [f(x) for x in 1..50000] } }
}
""")
    # One element calls f, and f calls sq three times: 4 calls, 5 steps.
    assert d.message.startswith("this comprehension would make 2500000 steps of work per "
                                "slice: 50000 elements, each calling defs 4 times, 10 times")


# ============================================================ run time

def test_comprehensions_over_run_time_lists():
    session = run("""
def scaled(xs, k) = [k * x for x in xs]
behavior B {
  register xs: list = [3, -1, 2]
  register n: int = 3
  every 1 {
    log [x for x in xs if x > 0], scaled(xs, 2)[0], [i * i for i in 0..n], [k for k in {2: 1, 1: 0}]
    xs = [x + 1 for x in xs]
    n = n - 1
  }
}
""", 2)
    assert session.logs == ["t=0 B: [3, 2] 6 [0, 1, 4, 9] [2, 1]",
                            "t=1 B: [4, 3] 8 [0, 1, 4] [2, 1]"]
    assert session.register("B", "xs") == (5, 1, 4)       # lists are tuples


def _fault(text: str, slices: int = 1):
    session = run(text + """
behavior Other {
  register n: int = 0
  whenever true { n = n + 1 }
}
""", slices)
    assert session.register("Other", "n") == slices      # the rest of the program runs on
    assert [f.instance for f in session.faults] == ["B"]
    return session.faults[0]


def test_a_comprehension_over_too_long_a_value_is_a_fault_before_it_runs():
    fault = _fault("""
behavior B {
  register n: int = 10
  every 1 { n = n * 100; log len([i for i in 1..n]) }
}
""", 3)
    assert fault.message == (f"a comprehension over 10000000 elements: more than "
                             f"{limits.MAX_VALUE_LENGTH}")
    assert (fault.span.line, fault.span.column) == (4, 26)


def test_the_comprehensions_of_a_slice_share_the_loop_work_budget():
    fault = _fault("""
behavior B {
  register xs: list = [x for x in 1..1000]
  whenever true { for i in 1..1001 { let y = [x + i for x in xs] } }
}
""")
    assert fault.message == ("the comprehensions and `for` loops of this slice would make "
                             "more than 1000000 steps of work (this one: 1000 elements)")
    # Under the budget, every slice gets it afresh.
    session = run("""
behavior B {
  register xs: list = [x for x in 1..1000]
  register k: int = 0
  whenever true { for i in 1..999 { let y = [x + i for x in xs] }; k = k + 1 }
}
""", 3)
    assert session.faults == [] and session.register("B", "k") == 3


def test_def_calls_count_at_run_time():
    fault = _fault("""
def sq(x) = x * x
def f(x) = sq(x) + sq(x)
behavior B {
  register xs: list = [x for x in 1..1000]
  whenever true { for i in 1..400 { let y = [f(x) for x in xs] } }
}
""")
    assert "(this one: 1000 elements, each calling defs 3 times)" in fault.message


def test_a_comprehension_over_a_value_that_is_not_a_collection_is_a_fault():
    fault = _fault("""
behavior B {
  input v: any
  on start { log [x for x in v] }
}
""")
    assert fault.message == ("a comprehension iterates over a list, a set or a map, not "
                             "nothing (no value yet)")


def test_a_fault_inside_a_def_comprehension_is_located_at_the_call():
    fault = _fault("""
def inverses(xs) = [1 / x for x in xs]
behavior B {
  register xs: list = [1, 0]
  on start {
    log inverses(xs)
  }
}
""")
    assert fault.message == "division by zero"
    assert (fault.span.line, fault.span.column) == (6, 5)


def test_generated_code_binds_pcbl_names_under_prefixes():
    text = """
def f(W, S) = [W * S for tuple in [1]]
behavior B {
  register r: list = []
  on start {
    let W = 2
    r = [W * t + f(1, 2)[0] for t in 1..3] + [_each for _each in [S for S in 1..2]]
  }
}
"""
    program = pcbl.loads(text, path="t.pcbl")
    source = program.compiled.python_source
    assert "tuple([" in source and "_each(W, " in source
    assert " for c0_tuple in " in source and " for c1_t in " in source
    assert " for t in " not in source and " for S in " not in source
    session = program.bind(None, log=None)
    session.run(1)
    assert session.faults == []
    assert session.register("B", "r") == (4, 6, 8, 1, 2)


def test_the_afsm_text_shows_comprehensions():
    linked = check_text("""
behavior B {
  register xs: list = [1, 2]
  on start { xs = [x * 2 for x in xs if not (x > 1 or x < 0)] }
}
""", path="t.pcbl")
    text = afsm.dump(afsm.lower(linked))
    assert "xs = [x * 2 for x in xs if not (x > 1 or x < 0)]  # line 4" in text


def test_a_word_used_as_a_name_does_not_confuse_other_messages():
    d = syntax_error("behavior B {\n  register start: bool\n  whenever start\n    x = 1\n  }\n}\n")
    assert d.message == ("expected `{` to open the body of `whenever`, found the end of "
                         "the line")
    d = syntax_error("behavior B {\n  timer t\n  start t 10\n}\n")
    assert d.hint.startswith("statements go inside a rule")
