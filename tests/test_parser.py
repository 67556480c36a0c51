"""Value-equality tests of the parser: each construct and each precedence rule.

Spans are excluded from AST equality, so whole trees are compared; a few tests check
spans explicitly.
"""
from __future__ import annotations

import pytest
from conftest import GOLDEN
from conftest import parse_body as body
from conftest import parse_expr as expr
from conftest import parse_members as members

from pcbl.core import limits
from pcbl.core.source import PCBLError
from pcbl.lang import ast
from pcbl.lang.ast import (Assign, Behavior, Binary, Call, Conditional, Connect, ConstDecl, DefDecl,
                           Every, Field, For, ForClause, If, Include, Index, Inhibit, InputDecl,
                           Layer, Let, ListLit, Literal, Log, MapLit, MonostableDecl, MotorRef,
                           Name, OnStart, OutputDecl, PortRef, Predicate, RangeLit, RegisterDecl,
                           RobotDecl, Send, SensorRef, SetLit, SharedDecl, SliceNow, StartTimer,
                           StopTimer, TimerDecl, Trigger, TypeRef, Unary, Wait, WaitUntil, Whenever)
from pcbl.lang.parser import keywords, parse


def errors(text: str) -> list[str]:
    with pytest.raises(PCBLError) as caught:
        parse(text, "t.pcbl")
    return [d.message for d in caught.value.diagnostics]


def n(x):
    return Name(x)


def lit(v):
    return Literal(v)


def b(op, left, right):
    return Binary(op, left, right)


# ---------------------------------------------------------------- declarations

def test_top_level_declarations():
    src = """robot genghis
include "legs.pcbl"
const N = 6
def twice(x) = 2 * x
def zero() = 0
shared odometry: vec2 = vec(0, 0)
shared count = 0
"""
    assert parse(src).decls == (
        RobotDecl("genghis"),
        Include("legs.pcbl"),
        ConstDecl("N", lit(6)),
        DefDecl("twice", ("x",), b("*", lit(2), n("x"))),
        DefDecl("zero", (), lit(0)),
        SharedDecl("odometry", TypeRef("vec2"), Call("vec", (lit(0), lit(0)))),
        SharedDecl("count", None, lit(0)),
    )


def test_program_path_and_empty_program():
    program = parse("", "empty.pcbl")
    assert program.decls == () and program.path == "empty.pcbl"
    assert parse("\n\n# only a comment\n;;\n").decls == ()


def test_const_collections():
    assert expr("1..6") == RangeLit(lit(1), lit(6))
    assert expr("[]") == ListLit(())
    assert expr('[1, 2.5, "s", true, false,]') == ListLit(
        (lit(1), lit(2.5), lit("s"), lit(True), lit(False)))
    assert expr("{}") == MapLit(())
    assert expr("{1, 2}") == SetLit((lit(1), lit(2)))
    assert expr('{1: "a", 2: "b"}') == MapLit(((lit(1), lit("a")), (lit(2), lit("b"))))


def test_multi_line_collections_and_calls():
    src = "const CW = {\n  1: 2,   # first\n\n  2: 4\n}\nconst L = [\n 1,\n 2\n]\n" \
          "const M = max(\n 1,\n 2)\nconst S = {\n 1, 2\n}\n"
    assert [d.value for d in parse(src).decls] == [
        MapLit(((lit(1), lit(2)), (lit(2), lit(4)))),
        ListLit((lit(1), lit(2))),
        Call("max", (lit(1), lit(2))),
        SetLit((lit(1), lit(2))),
    ]


def test_layer_with_behaviors_wires_and_consts():
    src = """layer posture {
  const K = 2
  behavior A { }
  connect A.o -> B.i
  inhibit A.o by B.o for 1
}"""
    (layer,) = parse(src).decls
    assert layer == Layer("posture", (
        ConstDecl("K", lit(2)),
        Behavior("A", None, ()),
        Connect(PortRef("A", None, "o"), PortRef("B", None, "i")),
        Inhibit(PortRef("A", None, "o"), PortRef("B", None, "o"), lit(1)),
    ))


def test_replicated_behavior():
    (beh,) = parse("behavior Step[leg in LEGS] { }").decls
    assert beh == Behavior("Step", ForClause("leg", n("LEGS")), ())
    (beh,) = parse('behavior Bal[dof in ["x", "z"]] {}').decls
    assert beh.replicate == ForClause("dof", ListLit((lit("x"), lit("z"))))


# ---------------------------------------------------------------- members

def test_input_forms_in_order():
    assert members("""input a
input b: float
input c = 1
input d combine sum
input e: bool = false combine any""") == (
        InputDecl("a"),
        InputDecl("b", TypeRef("float")),
        InputDecl("c", None, lit(1)),
        InputDecl("d", None, None, "sum"),
        InputDecl("e", TypeRef("bool"), lit(False), "any"),
    )


@pytest.mark.parametrize("mode", ast.COMBINE_MODES)
def test_every_combine_mode(mode):
    assert members(f"input a: float combine {mode}")[0].combine == mode


def test_other_members():
    assert members("""output o: vec2
output p
register r: int = 0
register s: bool
timer settle
monostable kicked for 3
on start { }
whenever x { }
every 50 { }""") == (
        OutputDecl("o", TypeRef("vec2")),
        OutputDecl("p"),
        RegisterDecl("r", TypeRef("int"), lit(0)),
        RegisterDecl("s", TypeRef("bool")),
        TimerDecl("settle"),
        MonostableDecl("kicked", lit(3)),
        OnStart(()),
        Whenever(n("x"), ()),
        Every(lit(50), ()),
    )


def test_body_on_one_line_needs_no_separator_before_brace():
    (rule,) = members("whenever x { o <- 1 }")
    assert rule.body == (Send("o", lit(1)),)
    (rule,) = members("whenever x { o <- 1; p <- 2; }")
    assert rule.body == (Send("o", lit(1)), Send("p", lit(2)))


def test_members_separated_by_semicolons():
    assert members("timer t; timer u") == (TimerDecl("t"), TimerDecl("u"))


# ---------------------------------------------------------------- statements

def test_simple_statements():
    assert body("""o <- 1
r = 2
let x = 3
wait 1
wait until x > 2
start settle 10
stop settle
trigger kicked
log "a", x, 1""") == (
        Send("o", lit(1)),
        Assign("r", lit(2)),
        Let("x", lit(3)),
        Wait(lit(1)),
        WaitUntil(b(">", n("x"), lit(2))),
        StartTimer("settle", lit(10)),
        StopTimer("settle"),
        Trigger("kicked"),
        Log((lit("a"), n("x"), lit(1))),
    )


def test_send_versus_less_than_minus():
    assert body("o<-1") == (Send("o", lit(1)),)
    assert body("o <- x<-1") == (Send("o", b("<", n("x"), Unary("-", lit(1)))),)


def test_if_elif_else():
    assert body("""if a { o <- 1 }
elif b { o <- 2 }
else { o <- 3 }""") == (If(((n("a"), (Send("o", lit(1)),)), (n("b"), (Send("o", lit(2)),))),
                           (Send("o", lit(3)),)),)
    assert body("if a { } else { }") == (If(((n("a"), ()),), ()),)
    assert body("if a {\n}\n# comment\n\nelse {\n}") == (If(((n("a"), ()),), ()),)


def test_for_statement():
    assert body("for i in 1..3 { log i }") == (
        For("i", RangeLit(lit(1), lit(3)), (Log((n("i"),)),)),)
    assert body("for k in {1, 2} { }") == (For("k", SetLit((lit(1), lit(2))), ()),)


def test_trigger_is_also_a_name():
    (inp, rule) = members("input trigger: bool\nwhenever received(trigger) { trigger k }")
    assert inp == InputDecl("trigger", TypeRef("bool"))
    assert rule == Whenever(Predicate("received", "trigger"), (Trigger("k"),))


def test_keywords_are_reserved():
    assert "whenever" in keywords() and "trigger" not in keywords()
    assert errors("behavior B { register if: int = 0 }") == ["expected a name, found `if`"]


def test_dunder_names_are_errors():
    assert errors("const __x = 1") == ["`__x`: names starting with `__` are reserved"]


# ---------------------------------------------------------------- connect / inhibit

def test_connect_forms():
    src = """connect A.o -> B.i
connect A[1].o -> B[i + 1].i priority 2
connect A.o -> motor.led
connect A.o -> motor.leg[leg].target for leg in LEGS
connect A.o -> motor.arm.x
connect A.o -> B.i priority 3 suppress for 4 for leg in LEGS for k in 1..2
connect A.o -> B.i suppress for 4
"""
    assert parse(src).decls == (
        Connect(PortRef("A", None, "o"), PortRef("B", None, "i")),
        Connect(PortRef("A", lit(1), "o"), PortRef("B", b("+", n("i"), lit(1)), "i"), lit(2)),
        Connect(PortRef("A", None, "o"), MotorRef("led")),
        Connect(PortRef("A", None, "o"), MotorRef("leg", n("leg"), "target"),
                clauses=(ForClause("leg", n("LEGS")),)),
        Connect(PortRef("A", None, "o"), MotorRef("arm", None, "x")),
        Connect(PortRef("A", None, "o"), PortRef("B", None, "i"), lit(3), lit(4),
                (ForClause("leg", n("LEGS")), ForClause("k", RangeLit(lit(1), lit(2))))),
        Connect(PortRef("A", None, "o"), PortRef("B", None, "i"), None, lit(4)),
    )


def test_inhibit_duration_and_replication_are_told_apart():
    (inh,) = parse("inhibit Step[leg].target by Retract[leg].busy for 2 for leg in LEGS").decls
    assert inh == Inhibit(PortRef("Step", n("leg"), "target"),
                          PortRef("Retract", n("leg"), "busy"), lit(2),
                          (ForClause("leg", n("LEGS")),))
    (inh,) = parse("inhibit A.o by B.o for N + 1").decls
    assert inh.duration == b("+", n("N"), lit(1)) and inh.clauses == ()


def test_connect_replication_needs_name_in():
    assert errors("connect A.o -> B.i for 2") == ["expected a name, found number `2`"]


def test_port_names_may_be_keywords():
    (con,) = parse("connect A.input -> motor.x.timer").decls
    assert con == Connect(PortRef("A", None, "input"), MotorRef("x", None, "timer"))


# ---------------------------------------------------------------- expressions

def test_literals():
    assert expr("1") == lit(1) and isinstance(expr("1").value, int)
    assert expr("2.5") == lit(2.5)
    assert expr("1e-3") == lit(0.001) and expr("2E3") == lit(2000.0)
    assert expr("true") == lit(True) and expr("false") == lit(False)
    assert expr(r'"a\"b\\c\nd"') == lit('a"b\\c\nd')
    assert expr("slice") == SliceNow()


def test_predicates_sensors_and_postfix():
    assert expr("received(f)") == Predicate("received", "f")
    assert expr("expired(t) or running(t) or active(m)") == b(
        "or", b("or", Predicate("expired", "t"), Predicate("running", "t")),
        Predicate("active", "m"))
    assert expr("sensor.position") == SensorRef("position")
    assert expr("sensor.leg[2]") == SensorRef("leg", lit(2))
    assert expr("sensor.body.x") == SensorRef("body", None, "x")
    assert expr("sensor.leg[i].z") == SensorRef("leg", n("i"), "z")
    assert expr("sensor.leg[i].pos.x") == Field(SensorRef("leg", n("i"), "pos"), "x")
    assert expr("v.x") == Field(n("v"), "x")
    assert expr("xs[0][1]") == Index(Index(n("xs"), lit(0)), lit(1))
    assert expr("vec(1, 2).y") == Field(Call("vec", (lit(1), lit(2))), "y")
    assert expr("f()") == Call("f", ())


@pytest.mark.parametrize("text, tree", [
    ("1 + 2 * 3", b("+", lit(1), b("*", lit(2), lit(3)))),
    ("1 - 2 - 3", b("-", b("-", lit(1), lit(2)), lit(3))),
    ("8 / 4 % 3", b("%", b("/", lit(8), lit(4)), lit(3))),
    ("-2 ** 2", Unary("-", b("**", lit(2), lit(2)))),
    ("2 ** 3 ** 2", b("**", lit(2), b("**", lit(3), lit(2)))),
    ("2 ** -1", b("**", lit(2), Unary("-", lit(1)))),
    ("-a * b", b("*", Unary("-", n("a")), n("b"))),
    ("- - a", Unary("-", Unary("-", n("a")))),
    ("(1 + 2) * 3", b("*", b("+", lit(1), lit(2)), lit(3))),
    ("a < b + 1", b("<", n("a"), b("+", n("b"), lit(1)))),
    ("x in 1..n + 1", b("in", n("x"), RangeLit(lit(1), b("+", n("n"), lit(1))))),
    ("1..2 == r", b("==", RangeLit(lit(1), lit(2)), n("r"))),
    ("not a == b", Unary("not", b("==", n("a"), n("b")))),
    ("not a and b", b("and", Unary("not", n("a")), n("b"))),
    ("a or b and c", b("or", n("a"), b("and", n("b"), n("c")))),
    ("a and b or c", b("or", b("and", n("a"), n("b")), n("c"))),
    ("a if c else b", Conditional(n("c"), n("a"), n("b"))),
    ("a if c or d else b", Conditional(b("or", n("c"), n("d")), n("a"), n("b"))),
    ("a if c else b if d else e",
     Conditional(n("c"), n("a"), Conditional(n("d"), n("b"), n("e")))),
    ("x or y if c else z", Conditional(n("c"), b("or", n("x"), n("y")), n("z"))),
    ("a != b", b("!=", n("a"), n("b"))),
    ("a <= b", b("<=", n("a"), n("b"))),
    ("a >= -b", b(">=", n("a"), Unary("-", n("b")))),
    ("-x[1]", Unary("-", Index(n("x"), lit(1)))),
    ("-v.x ** 2", Unary("-", b("**", Field(n("v"), "x"), lit(2)))),
])
def test_precedence(text, tree):
    assert expr(text) == tree


@pytest.mark.parametrize("text", ["a < b < c", "a == b != c", "1..2..3", "a in b in c"])
def test_comparisons_and_ranges_do_not_chain(text):
    assert len(errors(f"const X = {text}")) == 1


# ---------------------------------------------------------------- spans

def test_spans():
    src = "behavior B {\n  whenever x > 1 {\n    o <- 1\n  }\n}\n"
    program = parse(src, "s.pcbl")
    (beh,) = program.decls
    rule = beh.members[0]
    assert (beh.span.path, beh.span.line, beh.span.column) == ("s.pcbl", 1, 1)
    assert (beh.span.end_line, beh.span.end_column) == (5, 1)
    assert (rule.span.line, rule.span.column, rule.span.end_line) == (2, 3, 4)
    cond = rule.cond
    assert (cond.span.line, cond.span.column, cond.span.end_column) == (2, 12, 16)
    assert (cond.right.span.column, cond.right.span.end_column) == (16, 16)
    send = rule.body[0]
    assert (send.span.line, send.span.column, send.span.end_column) == (3, 5, 10)


def test_every_node_has_a_span():
    from dataclasses import fields, is_dataclass

    text = (GOLDEN / "parse" / "pcbl_md_example.pcbl").read_text()
    todo = [parse(text, "x.pcbl")]
    while todo:
        node = todo.pop()
        if isinstance(node, tuple):
            todo.extend(node)
        elif is_dataclass(node):
            assert node.span.path == "x.pcbl" and node.span.line >= 1, node
            todo.extend(getattr(node, f.name) for f in fields(node) if f.name != "span")


# ---------------------------------------------------------------- limits and robustness

def test_deep_parentheses_give_a_clear_error():
    messages = errors("const X = " + "(" * 10_000 + "1" + ")" * 10_000)
    assert len(messages) == 1 and "too deeply nested" in messages[0]


def test_deep_ifs_give_a_clear_error():
    src = "behavior B { on start {\n" + "if a {\n" * 10_000 + "}\n" * 10_000 + "} }"
    messages = errors(src)
    assert len(messages) == 1 and "too deeply nested" in messages[0]


def test_nesting_up_to_the_limit_is_fine():
    depth = limits.MAX_NESTING - 1
    assert expr("(" * depth + "1" + ")" * depth) == lit(1)


@pytest.mark.parametrize("text", ["-" * 10_000 + "1", "not " * 10_000 + "x",
                                  "2" + " ** 2" * 10_000, " + ".join(["1"] * 10_000),
                                  "a if b else " * 5_000 + "c"])
def test_long_operator_chains_give_a_clear_error(text):
    messages = errors(f"const X = {text}")
    assert len(messages) == 1 and "too deeply nested" in messages[0]


def test_nested_calls_within_the_limits_are_fine():
    tree = expr("f(" * 60 + ")" * 60)
    assert isinstance(tree, Call)


def test_source_size_limit():
    messages = errors("#" * (limits.MAX_SOURCE_BYTES + 1))
    assert messages and "too large" in messages[0]


def test_several_errors_are_reported_sorted():
    src = "behavior B {\n every 1 { o <- }\n every 2 { o <- 1 + }\n}\nconst = 1\n"
    with pytest.raises(PCBLError) as caught:
        parse(src, "m.pcbl")
    lines = [d.span.line for d in caught.value.diagnostics]
    assert lines == [2, 3, 5]
    assert caught.value.sources["m.pcbl"].text == src


def test_crlf_line_endings_and_no_final_newline():
    src = "behavior B {\r\n  output o: int\r\n  every 1 { o <- 1 }\r\n}"
    (beh,) = parse(src).decls
    assert beh.members[1] == Every(lit(1), (Send("o", lit(1)),))


def test_many_comment_lines_and_blank_lines_are_cheap():
    import time
    src = "const A = 1\n" + "# comment\n\n" * 20_000 + "const B = 2\n"
    start = time.perf_counter()
    assert [d.name for d in parse(src).decls] == ["A", "B"]
    assert time.perf_counter() - start < 5


def test_conditional_may_continue_on_an_else_line():
    assert expr("a if c\n  else b") == Conditional(n("c"), n("a"), n("b"))


def test_blocks_nested_up_to_the_limit_are_fine():
    ifs = limits.MAX_NESTING - 2                 # the behavior and `on start` braces
    src = "behavior B { on start {\n" + "if a {\n" * ifs + "}\n" * ifs + "} }"
    (beh,) = parse(src).decls
    assert isinstance(beh.members[0].body[0], If)


def test_expression_depth_limit_is_exact():
    ok = limits.MAX_EXPR_DEPTH
    assert isinstance(expr("-" * ok + "1"), Unary)
    assert "too deeply nested" in errors("const X = " + "-" * (ok + 1) + "1")[0]


def test_backslash_continues_a_line():
    assert body("o <- 1 + \\\n  2") == (Send("o", b("+", lit(1), lit(2))),)


def test_motor_is_only_a_wire_target():
    assert "found `motor`" in errors("const X = motor.x")[0]
