"""Compile-time evaluation of constant expressions.

Constants may refer to each other in any order (they are evaluated on demand, and
a cycle is an error), to user ``def`` s and to built-ins.  Operators have Python
semantics on PCBL values (:mod:`pcbl.core.values`), the same the generated code uses,
so a constant means the same thing at compile time and at run time.  Lists
become tuples, maps dicts, sets frozensets, ranges ``a..b`` tuples of ints.

Problems are raised as :class:`ConstError` (with a span and a user message);
:class:`NotConstant` says that an expression depends on something known only at
run time, and :class:`Poisoned` that it depends on a constant already reported
as broken (so one mistake gives one diagnostic).
"""
from __future__ import annotations

import operator
from typing import Any

from pcbl.core.builtins import BUILTINS, arity_text
from pcbl.core.limits import (MAX_COLLECTION, MAX_CONST_WORK, MAX_DEF_CALLS, MAX_DEF_DEPTH,
                              MAX_INT_BITS)
from pcbl.core.source import Span
from pcbl.core.values import (INT_MAX, INT_MIN, OVERFLOW, Vec, format_value, hashable, power,
                              type_name)
from pcbl.lang import ast
from pcbl.lang.typecheck import (COLLECTION_HINT, COMPREHENSION_COLLECTION, COMPREHENSION_CONDITION,
                                 CONDITION_HINT, SHADOW_HINT, already_defined, binary_type,
                                 collection_error, unary_type, value_type)
from pcbl.lang.visitor import Visitor


class ConstError(Exception):
    def __init__(self, span: Span, message: str, hint: str | None = None):
        super().__init__(message)
        self.span, self.message, self.hint = span, message, hint


class NotConstant(ConstError):
    """The expression needs ``what`` (a name, ``slice``, a sensor...), not a constant."""

    def __init__(self, span: Span, what: str, name: str | None = None):
        super().__init__(span, f"{what} is not a compile-time constant")
        self.what, self.name = what, name


class SensorRead(NotConstant):
    """A sensor is read (``ref``, a :class:`pcbl.lang.ast.SensorRef`)."""

    def __init__(self, ref):
        super().__init__(ref.span, f"`sensor.{ref.name}`")
        self.ref = ref


class SensorInDef(SensorRead):
    """A call of a def that reads a sensor where a constant is needed: ``span`` is the
    call, ``func`` the def called there, ``ref`` the sensor read and ``reader`` the def
    whose body reads it (``func`` itself, or a def it calls)."""

    def __init__(self, span: Span, func: str, ref, reader: str):
        super().__init__(ref)
        self.span, self.what = span, f"`{func}(...)`"
        self.message = "a def that reads a sensor is not constant"
        self.func, self.reader = func, reader


class Poisoned(Exception):
    """Depends on a constant whose own error was already reported."""


_FAILED = object()

_ARITH = {"+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv,
          "%": operator.mod, "**": power}
_COMPARE = {"==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
            ">": operator.gt, ">=": operator.ge}
_PY_ERRORS = (ZeroDivisionError, ValueError, IndexError, TypeError, KeyError,
              OverflowError, AttributeError, ArithmeticError)


class _OverBudget(Exception):
    """limits.MAX_DEF_CALLS was reached; reported at the whole expression."""


class _OverWork(Exception):
    """Comprehensions computed more than limits.MAX_COLLECTION elements (the most a
    constant collection holds); reported at the whole expression."""


class ConstEnv:
    """The constants and defs of a program, evaluated lazily and memoised."""

    def __init__(self, consts: dict[str, ast.ConstDecl], defs: dict[str, ast.DefDecl]):
        self.consts = consts
        self.defs = defs
        self.values: dict[str, Any] = {}
        self.failures: dict[str, ConstError] = {}
        """The error that made each broken constant fail (one object per root cause)."""
        self.failed: set[str] = set()
        self.used: set[str] = set()
        """Constants some expression refers to (for the unused-constant warning)."""
        self._stack: list[str] = []
        self.def_calls = 0
        """Def calls made by the evaluation under way (limits.MAX_DEF_CALLS)."""
        self.steps = 0
        """Comprehension elements computed by the evaluation under way
        (limits.MAX_COLLECTION)."""
        self.all_steps = 0
        """Comprehension elements computed by all evaluations of the program
        (limits.MAX_CONST_WORK): each `for` site and instance evaluates its own."""

    def const(self, name: str, span: Span) -> Any:
        """The value of constant ``name``, evaluating it (and what it needs) first."""
        if name in self.values:
            if self.values[name] is _FAILED:
                raise Poisoned(name)
            return self.values[name]
        if name in self._stack:
            chain = " -> ".join(self._stack[self._stack.index(name):] + [name])
            raise ConstError(span, f"constant `{name}` is defined in terms of itself ({chain})")
        self._stack.append(name)
        try:
            value = self.eval(self.consts[name].value)
        except ConstError as exc:
            self._fail(name, exc)
            raise
        except (Poisoned, RecursionError):
            self._fail(name, None)
            raise
        finally:
            self._stack.pop()
        self.values[name] = value
        return value

    def mark_failed(self, name: str) -> None:
        """Treat ``name`` as broken (its error is reported elsewhere)."""
        self._fail(name, None)

    def _fail(self, name: str, exc: ConstError | None) -> None:
        self.values[name] = _FAILED
        self.failed.add(name)
        if exc is not None:
            self.failures[name] = exc

    def good_values(self) -> dict[str, Any]:
        """The constants that evaluated, in declaration order."""
        return {n: self.values[n] for n in self.consts if n in self.values and n not in self.failed}

    def eval(self, expr: ast.Expr, bindings: dict[str, Any] | None = None) -> Any:
        """The value of ``expr``; ``bindings`` are replication/for-clause variables."""
        self.def_calls = 0
        self.steps = 0
        try:
            return _Evaluator(self, dict(bindings or {}), 0).eval(expr)
        except _OverBudget:
            raise ConstError(expr.span, f"evaluating this makes more than {MAX_DEF_CALLS} "
                                        "calls of defs") from None
        except _OverWork:
            if self.all_steps > MAX_CONST_WORK:
                raise ConstError(expr.span, "the program's constant comprehensions compute more "
                                            f"than {MAX_CONST_WORK} elements in all with this "
                                            "one", "name the collection once as a `const` and "
                                            "use the name") from None
            raise ConstError(expr.span, f"evaluating this computes more than {MAX_COLLECTION} "
                                        "elements of comprehensions",
                             "compute fewer elements (as many as the largest constant "
                             "collection holds)") from None

    def try_eval(self, expr: ast.Expr, bindings: dict[str, Any] | None = None):
        """(True, value) when constant, (False, None) otherwise; never raises."""
        # Plain literals, as most constants are (a learner's rules hold thousands of
        # statistics and indices), without the evaluator: the same values; anything
        # else, a negated bool or string included, takes the evaluator and its errors.
        kind = type(expr)
        if kind is ast.Literal:
            return True, expr.value
        if kind is ast.Unary and expr.op == "-" and type(expr.operand) is ast.Literal \
                and type(expr.operand.value) in (int, float):
            return True, -expr.operand.value
        try:
            return True, self.eval(expr, bindings)
        except (ConstError, Poisoned, RecursionError):
            return False, None


class _Evaluator(Visitor):
    def __init__(self, env: ConstEnv, bindings: dict[str, Any], depth: int):
        self.env, self.bindings, self.depth = env, bindings, depth
        self.comprehension_vars: dict[str, Span] = {}
        """The variables of the comprehensions being evaluated -> their spans."""

    def eval(self, e: ast.Expr) -> Any:
        return self.visit(e)

    def _Literal(self, e: ast.Literal):
        return e.value

    def _Name(self, e: ast.Name):
        if e.id in self.bindings:
            return self.bindings[e.id]
        if e.id in self.env.consts:
            self.env.used.add(e.id)
            return self.env.const(e.id, e.span)
        raise NotConstant(e.span, f"`{e.id}`", e.id)

    def _SliceNow(self, e):
        raise NotConstant(e.span, "`slice`")

    def _SensorRef(self, e):
        raise SensorRead(e)

    def _Predicate(self, e):
        raise NotConstant(e.span, f"`{e.kind}({e.target})`")

    def _Unary(self, e: ast.Unary):
        v = self.eval(e.operand)
        if e.op == "not":
            return not self._bool(v, e.operand, "`not`")
        self._check(e, *unary_type("-", value_type(v)))
        return self._bounded(e, self._py(e, operator.neg, v))

    def _Binary(self, e: ast.Binary):
        if e.op in ("and", "or"):
            left = self._bool(self.eval(e.left), e.left, f"`{e.op}`")
            if left == (e.op == "or"):
                return left
            return self._bool(self.eval(e.right), e.right, f"`{e.op}`")
        left, right = self.eval(e.left), self.eval(e.right)
        self._check(e, *binary_type(e.op, value_type(left), value_type(right)))
        if e.op in _COMPARE:
            return self._py(e, _COMPARE[e.op], left, right)
        if e.op == "in":
            return self._py(e, lambda a, b: a in b, left, right)
        if e.op == "*" and _int_pair(left, right) and \
                left.bit_length() + right.bit_length() > 2 * MAX_INT_BITS:
            raise ConstError(e.span, OVERFLOW)      # refused before it is computed
        return self._sized(e, self._bounded(e, self._py(e, _ARITH[e.op], left, right)))

    def _Conditional(self, e: ast.Conditional):
        cond = self._bool(self.eval(e.cond), e.cond, "a conditional")
        return self.eval(e.then if cond else e.otherwise)

    def _Call(self, e: ast.Call):
        if e.func in self.env.defs:
            return self._call_def(e, self.env.defs[e.func])
        builtin = BUILTINS.get(e.func)
        if builtin is None:
            raise NotConstant(e.span, f"function `{e.func}`", e.func)
        n = len(e.args)
        if n < builtin.min_args or (builtin.max_args is not None and n > builtin.max_args):
            raise ConstError(e.span, f"`{e.func}` takes {arity_text(builtin)}, got {n}")
        args = [self.eval(a) for a in e.args]
        return self._sized(e, self._bounded(e, self._py(e, builtin.impl, *args)))

    def _call_def(self, e: ast.Call, d: ast.DefDecl):
        if len(e.args) != len(d.params):
            raise ConstError(e.span, f"`{d.name}` takes {len(d.params)} arguments, got {len(e.args)}")
        if self.depth >= MAX_DEF_DEPTH:
            raise ConstError(e.span, f"calls of defs nest deeper than {MAX_DEF_DEPTH}")
        self.env.def_calls += 1
        if self.env.def_calls > MAX_DEF_CALLS:
            raise _OverBudget()
        args = dict(zip(d.params, (self.eval(a) for a in e.args)))
        try:
            return _Evaluator(self.env, args, self.depth + 1).eval(d.body)
        except SensorRead as exc:   # reported at the outermost call, naming the read
            reader = exc.reader if isinstance(exc, SensorInDef) else d.name
            raise SensorInDef(e.span, d.name, exc.ref, reader) from None

    def _Index(self, e: ast.Index):
        obj, key = self.eval(e.obj), self.eval(e.index)
        if isinstance(obj, dict):
            if not hashable(key) or key not in obj:
                raise ConstError(e.index.span, f"key {format_value(key)} is not in the map")
            return obj[key]
        if isinstance(obj, (tuple, str)) and not isinstance(obj, frozenset):
            if isinstance(key, bool) or not isinstance(key, int):
                raise ConstError(e.index.span, f"an index must be an int, got {value_type(key)}")
            if not 0 <= key < len(obj):
                raise ConstError(e.index.span,
                                 f"index {key} is out of range (0..{len(obj) - 1}; lists are 0-based)")
            return obj[key]
        raise ConstError(e.span, f"cannot index a {value_type(obj)}")

    def _Field(self, e: ast.Field):
        obj = self.eval(e.obj)
        if isinstance(obj, Vec) and e.name in ("x", "y", "z")[: len(obj)]:
            return getattr(obj, e.name)
        raise ConstError(e.span, f"a {value_type(obj)} has no field `{e.name}`")

    def _ListLit(self, e: ast.ListLit):
        return self._sized(e, tuple(self.eval(i) for i in e.items))

    def _SetLit(self, e: ast.SetLit):
        return self._sized(e, self._py(e, frozenset, [self.eval(i) for i in e.items]))

    def _MapLit(self, e: ast.MapLit):
        out = {}
        for k, v in e.items:
            key = self.eval(k)
            if not hashable(key):
                raise ConstError(k.span, f"a {value_type(key)} cannot be a map key")
            out[key] = self.eval(v)
        return self._sized(e, out)

    def _RangeLit(self, e: ast.RangeLit):
        lo, hi = self.eval(e.lo), self.eval(e.hi)
        for end, node in ((lo, e.lo), (hi, e.hi)):
            if isinstance(end, bool) or not isinstance(end, int):
                raise ConstError(node.span, f"range bounds must be ints, got {value_type(end)}")
        if hi - lo + 1 > MAX_COLLECTION:
            raise ConstError(e.span, f"range {lo}..{hi} has more than {MAX_COLLECTION} elements")
        return tuple(range(lo, hi + 1))

    def _Comprehension(self, e: ast.Comprehension):
        """The list, elements in the collection's iteration order (that of `for`: sets
        sorted by type then value, maps by key in insertion order)."""
        items = iteration_items(self.eval(e.collection), e.collection.span)
        if e.var in self.env.consts:       # the checker's words (typecheck), for one report
            raise ConstError(e.span, already_defined(e.var, "const", self.env.consts[e.var].span,
                                                     e.span), SHADOW_HINT)
        if e.var in self.comprehension_vars:
            raise ConstError(e.span, already_defined(e.var, "comprehension",
                                                     self.comprehension_vars[e.var], e.span),
                             SHADOW_HINT)
        inner = _Evaluator(self.env, dict(self.bindings), self.depth)
        inner.comprehension_vars = {**self.comprehension_vars, e.var: e.span}
        out = []
        for item in items:
            self.env.steps += 1
            self.env.all_steps += 1
            if self.env.steps > MAX_COLLECTION or self.env.all_steps > MAX_CONST_WORK:
                raise _OverWork()
            inner.bindings[e.var] = item
            if e.cond is not None:
                keep = inner.eval(e.cond)
                if not isinstance(keep, bool):
                    raise ConstError(e.cond.span, f"{COMPREHENSION_CONDITION} must be bool, "
                                                  f"got {value_type(keep)}", CONDITION_HINT)
                if not keep:
                    continue
            out.append(inner.eval(e.element))
        return self._sized(e, tuple(out))

    # -- helpers --------------------------------------------------------------

    def _bool(self, v, node, where: str) -> bool:
        if not isinstance(v, bool):
            raise ConstError(node.span, f"{where} needs a bool, got {value_type(v)}")
        return v

    def _check(self, e, _type: str, problem: str | None) -> None:
        if problem:
            raise ConstError(e.span, problem)

    def _bounded(self, e, value):
        """An int result outside the signed 64-bit range is an error, as the same
        operation is a fault at run time (limits.MAX_INT_BITS)."""
        if value.__class__ is int and not INT_MIN <= value <= INT_MAX:
            raise ConstError(e.span, OVERFLOW)
        return value

    def _sized(self, e, value):
        if isinstance(value, (tuple, dict, frozenset, str)) and not isinstance(value, Vec):
            if len(value) > MAX_COLLECTION:
                raise ConstError(e.span, f"a constant collection may hold at most {MAX_COLLECTION} elements")
        return value

    def _py(self, e, fn, *args):
        try:
            return fn(*args)
        except _PY_ERRORS as exc:
            raise ConstError(e.span, _explain(exc)) from None


def iteration_items(value, span: Span) -> tuple:
    """The elements of a collection in iteration order (pcbl.lang.behaviors.iteration_order,
    pcbl.compile.afsm.iteration_items); a ConstError for anything else."""
    if isinstance(value, dict):
        return tuple(value)
    if isinstance(value, frozenset):      # sorted by type name, then value
        return tuple(sorted(value, key=lambda v: (
            type_name(v), v if isinstance(v, (int, float, str)) else repr(v))))
    if type(value) is tuple:
        return value
    raise ConstError(span, collection_error(COMPREHENSION_COLLECTION, value_type(value)),
                     COLLECTION_HINT)


def _int_pair(a, b) -> bool:
    return a.__class__ is int and b.__class__ is int


def _explain(exc: Exception) -> str:
    if isinstance(exc, ZeroDivisionError):
        return "division by zero" if "normalize" not in str(exc) else str(exc)
    text = str(exc)
    if "unsupported operand" in text or "not supported between" in text:
        return "these operand types do not go together: " + text.split(":", 1)[-1].strip()
    return text or type(exc).__name__
