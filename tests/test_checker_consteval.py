"""Unit tests of the built-in library and of compile-time constant evaluation."""
from __future__ import annotations

import math
import re

import pytest

from pcbl.core.builtins import BUILTINS, ArgTypeError, Transform, builtin_names
from pcbl.core.limits import MAX_COLLECTION
from pcbl.core.values import Vec
from pcbl.lang import ast
from pcbl.lang.consteval import ConstEnv, ConstError, NotConstant

B = {name: b.impl for name, b in BUILTINS.items()}


def L(v):
    return ast.Literal(v)


def N(name):
    return ast.Name(name)


def bin_(op, a, b):
    return ast.Binary(op, a, b)


def call(f, *args):
    return ast.Call(f, tuple(args))


def env(**consts):
    return ConstEnv({k: ast.ConstDecl(k, v) for k, v in consts.items()}, {})


def close(a, b, tol=1e-12):
    return all(abs(x - y) <= tol for x, y in zip(a, b)) and len(a) == len(b)


# -- transforms ------------------------------------------------------------------

def test_rz_quarter_turn_maps_x_to_y():
    p = B["apply"](B["Rz"](math.pi / 2), Vec(1, 0, 0))
    assert close(p, (0.0, 1.0, 0.0))


def test_rx_and_ry_are_right_handed():
    assert close(B["apply"](B["Rx"](math.pi / 2), Vec(0, 1, 0)), (0, 0, 1))
    assert close(B["apply"](B["Ry"](math.pi / 2), Vec(0, 0, 1)), (1, 0, 0))


def test_translations():
    assert B["apply"](B["Tx"](2.0), Vec(1, 1, 1)) == Vec(3, 1, 1)
    assert B["apply"](B["Ty"](2.0), Vec(1, 1, 1)) == Vec(1, 3, 1)
    assert B["apply"](B["Tz"](-1), Vec(1, 1, 1)) == Vec(1, 1, 0)


def test_compose_applies_the_last_transform_first():
    """compose(A, B) = A @ B: B acts first, as in a chain of link transforms."""
    a, b = B["Tx"](1.0), B["Rz"](math.pi / 2)
    p = Vec(1, 0, 0)
    assert close(B["apply"](B["compose"](a, b), p), B["apply"](a, B["apply"](b, p)))
    assert close(B["apply"](B["compose"](a, b), p), (1.0, 1.0, 0.0))
    assert close(B["apply"](B["compose"](b, a), p), (0.0, 2.0, 0.0))


def test_compose_of_three_and_inverse():
    chain = B["compose"](B["Tz"](1), B["Rx"](0.3), B["Ty"](2))
    p = Vec(0.5, -1, 2)
    back = B["apply"](B["inverse"](chain), B["apply"](chain, p))
    assert close(back, p)


def test_apply_takes_vec2_as_z_zero():
    assert close(B["apply"](B["Rz"](math.pi), Vec(1, 0)), (-1, 0, 0))


def test_transform_is_immutable_value():
    t = B["Tx"](1)
    assert t == B["Tx"](1.0) and hash(t) == hash(B["Tx"](1.0))
    with pytest.raises(AttributeError):
        t.m = ()
    assert repr(Transform.identity()).startswith("transform([1.0, 0.0")


# -- other built-ins -------------------------------------------------------------

@pytest.mark.parametrize("expr, expected", [
    (lambda: B["clamp"](5, 0, 3), 3),
    (lambda: B["sign"](-2.5), -1.0),
    (lambda: B["sign"](0), 0),
    (lambda: B["min"](3, 1, 2), 1),
    (lambda: B["max"]((3, 7, 2)), 7),
    (lambda: B["round"](2.5), 2),
    (lambda: B["floor"](-0.5), -1),
    (lambda: B["len"]((1, 2, 3)), 3),
    (lambda: B["sum"]((1, 2, 3.5)), 6.5),
    (lambda: B["sum"](()), 0),
    (lambda: B["sum"]((Vec(1, 2), Vec(3, 4))), Vec(4, 6)),
    (lambda: B["mean"]((1, 2, 3, 4)), 2.5),
    (lambda: B["any"]((False, True)), True),
    (lambda: B["all"](()), True),
    (lambda: B["dot"](Vec(1, 2), Vec(3, 4)), 11.0),
    (lambda: B["cross"](Vec(1, 0, 0), Vec(0, 1, 0)), Vec(0, 0, 1)),
    (lambda: B["cross"](Vec(1, 0), Vec(0, 1)), 1.0),
    (lambda: B["norm"](Vec(3, 4)), 5.0),
    (lambda: B["dist"](Vec(1, 1), Vec(4, 5)), 5.0),
    (lambda: B["normalize"](Vec(0, 2)), Vec(0, 1)),
    (lambda: B["str"](1.0), "1.0"),
    (lambda: B["int"](2.9), 2),
    (lambda: B["atan2"](1, 0), math.pi / 2),
])
def test_builtin_values(expr, expected):
    assert expr() == expected


@pytest.mark.parametrize("expr, exc", [
    (lambda: B["sqrt"](-1), ValueError),
    (lambda: B["log"](0), ValueError),
    (lambda: B["mean"](()), ValueError),
    (lambda: B["normalize"](Vec(0, 0)), ZeroDivisionError),
    (lambda: B["clamp"](1, 3, 0), ValueError),
    (lambda: B["abs"](True), TypeError),
    (lambda: B["apply"](1, Vec(1, 0)), TypeError),
    (lambda: B["min"](()), ValueError),
])
def test_builtin_errors_are_plain_python_exceptions(expr, exc):
    with pytest.raises(exc):
        expr()


def test_result_types():
    assert BUILTINS["abs"].result_type(["int"]) == "int"
    assert BUILTINS["clamp"].result_type(["int", "float", "int"]) == "float"
    assert BUILTINS["vec"].result_type(["int", "float", "int"]) == "vec3"
    assert BUILTINS["Rz"].result_type(["float"]) == "transform"
    assert BUILTINS["apply"].result_type(["transform", "vec3"]) == "vec3"
    with pytest.raises(ArgTypeError):
        BUILTINS["dot"].result_type(["vec2", "vec3"])
    with pytest.raises(ArgTypeError):
        BUILTINS["sqrt"].result_type(["bool"])


def test_builtin_names_sorted_and_complete():
    names = builtin_names()
    assert names == sorted(names)
    for n in "abs min max sqrt sin cos atan2 sign clamp Tx Ty Tz Rx Ry Rz compose apply sum mean".split():
        assert n in names


# -- constant evaluation ------------------------------------------------------------

def test_consts_in_any_order():
    e = env(A=bin_("+", N("B"), L(1)), B=bin_("*", L(2), L(3)))
    assert e.const("A", None) == 7


def test_cycle_is_an_error_naming_the_chain():
    e = env(A=bin_("+", N("B"), L(1)), B=N("A"))
    with pytest.raises(ConstError, match=r"A -> B -> A"):
        e.const("A", None)


def test_collections():
    e = env()
    assert e.eval(ast.RangeLit(L(1), L(4))) == (1, 2, 3, 4)
    assert e.eval(ast.ListLit((L(1), L("a")))) == (1, "a")
    assert e.eval(ast.SetLit((L(2), L(1), L(2)))) == frozenset({1, 2})
    assert e.eval(ast.MapLit(((L(1), L(2)),))) == {1: 2}
    assert e.eval(ast.Index(ast.MapLit(((L(1), L(2)),)), L(1))) == 2
    assert e.eval(ast.Index(ast.ListLit((L(5), L(6))), L(1))) == 6


def test_python_semantics_and_vectors():
    e = env()
    assert e.eval(bin_("/", L(7), L(2))) == 3.5
    assert e.eval(bin_("%", L(-7), L(3))) == 2
    assert e.eval(bin_("+", call("vec", L(1), L(2)), call("vec", L(3), L(4)))) == Vec(4, 6)
    assert e.eval(ast.Field(call("vec", L(1), L(2)), "y")) == 2.0
    assert e.eval(ast.Conditional(L(True), L(1), L(2))) == 1
    assert e.eval(bin_("in", L(3), ast.RangeLit(L(1), L(6)))) is True


def test_user_defs_are_evaluated():
    d = ast.DefDecl("twice", ("x",), bin_("*", N("x"), L(2)))
    e = ConstEnv({"A": ast.ConstDecl("A", call("twice", L(21)))}, {"twice": d})
    assert e.const("A", None) == 42


def test_bindings_are_constants():
    assert env().eval(bin_("+", N("leg"), L(1)), {"leg": 3}) == 4


@pytest.mark.parametrize("expr, message", [
    (bin_("/", L(1), L(0)), "division by zero"),
    (bin_("+", L(True), L(1)), "arithmetic `+` on a bool"),
    (ast.Index(ast.ListLit((L(1),)), L(3)), "out of range"),
    (ast.Index(ast.MapLit(()), L(3)), "not in the map"),
    (ast.RangeLit(L(1), L(MAX_COLLECTION + 1)), "more than"),
    (ast.RangeLit(L(1.5), L(3)), "range bounds must be ints"),
    (bin_("**", L(10), L(10 ** 9)), "integer overflow"),
    (call("sqrt", L(-1)), "sqrt of a negative number"),
    (call("sqrt", L(1), L(2)), "takes 1 argument"),
    (bin_("and", L(1), L(True)), "needs a bool"),
])
def test_const_errors(expr, message):
    with pytest.raises(ConstError, match=re.escape(message)):
        env().eval(expr)


def test_not_constant_names_what_is_missing():
    with pytest.raises(NotConstant) as info:
        env().eval(bin_("+", N("reg"), L(1)))
    assert info.value.name == "reg"
    with pytest.raises(NotConstant):
        env().eval(ast.SliceNow())
