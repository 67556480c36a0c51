"""Types of PCBL expressions: the type algebra and the expression typer.

Types are plain strings: ``bool int float vec2 vec3 str list map any`` (the names
a program may write, :data:`pcbl.lang.ast.TYPE_NAMES`) plus ``set`` and ``transform``
for values only the library makes.  ``any`` matches everything and ``int`` is
accepted where ``float`` is expected; every other mismatch is an error.  The same
operator rules serve the checker and the constant evaluator, so a constant and a
run-time expression are refused for the same reasons with the same words.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from pcbl.core.builtins import BUILTINS, ArgTypeError, Transform, arity_text
from pcbl.core.source import Diagnostic, Span, error, nearest_name
from pcbl.core.values import Vec, hashable, type_name
from pcbl.lang import ast
from pcbl.lang.learner_spec import ARBITER_CALL
from pcbl.lang.pass_helpers import where
from pcbl.lang.visitor import Visitor

NUMBERS = ("int", "float")
VECTORS = ("vec2", "vec3")


def value_type(value: Any) -> str:
    """The checker's type of a constant value (``transform`` and ``set`` included)."""
    return "transform" if isinstance(value, Transform) else type_name(value)


def compatible(expected: str, actual: str) -> bool:
    """May a value of type ``actual`` go where ``expected`` is wanted?"""
    return (expected == actual or "any" in (expected, actual)
            or (expected == "float" and actual == "int"))


def unify(a: str, b: str) -> str | None:
    """The common type of two branches, or None when they have none."""
    if a == b or b == "any":
        return a
    if a == "any":
        return b
    if {a, b} == {"int", "float"}:
        return "float"
    return None


def element_type(values) -> str:
    """The common type of a constant collection's elements (``any`` if mixed)."""
    result = None
    for v in values:
        t = value_type(v)
        result = t if result is None else unify(result, t)
        if result is None:
            return "any"
    return result or "any"


def unary_type(op: str, t: str) -> tuple[str, str | None]:
    """(result type, error message or None)."""
    if op == "not":
        return "bool", None if t in ("bool", "any") else f"`not` needs a bool, got {t}"
    if t == "bool":
        return "any", "arithmetic `-` on a bool"
    if t in NUMBERS + VECTORS + ("any",):
        return t, None
    return "any", f"`-` cannot negate a {t}"


def binary_type(op: str, l: str, r: str) -> tuple[str, str | None]:
    """(result type, error message or None) of ``l op r``."""
    if op in ("and", "or"):
        bad = [t for t in (l, r) if t not in ("bool", "any")]
        return "bool", f"`{op}` needs bool operands, got {bad[0]}" if bad else None
    if op in ("==", "!="):
        return "bool", None
    if op in ("<", "<=", ">", ">="):
        ok = (compatible("float", l) and compatible("float", r) and "bool" not in (l, r)) \
            or {l, r} <= {"str", "any"}
        return "bool", None if ok else f"cannot compare {l} and {r} with `{op}`"
    if op == "in":
        ok = r in ("list", "set", "map", "str", "any")
        return "bool", None if ok else f"`in` needs a list, set, map or str on the right, got {r}"
    if "bool" in (l, r):
        return "any", f"arithmetic `{op}` on a bool"
    result = _arith(op, l, r)
    if result is None:
        return "any", f"`{op}` cannot combine {l} and {r}"
    return result, None


def _arith(op: str, l: str, r: str) -> str | None:
    nums = l in NUMBERS and r in NUMBERS
    if "any" in (l, r):
        other = r if l == "any" else l
        return "any" if other in NUMBERS + VECTORS + ("any", "str", "list") else None
    if nums:
        if op == "/":
            return "float"
        return "int" if l == r == "int" else "float"
    if op in ("+", "-") and l == r and l in VECTORS:
        return l
    if op == "+" and l == r and l in ("str", "list"):
        return l
    if op == "*" and (l in VECTORS and r in NUMBERS):
        return l
    if op == "*" and (r in VECTORS and l in NUMBERS):
        return r
    if op == "/" and l in VECTORS and r in NUMBERS:
        return l
    return None


NO_KEY = object()
"""part_type's ``key`` when the index is not written as a literal or a constant."""


def part_type(t: str, samples: tuple, step: str | None,
              key: Any = NO_KEY) -> tuple[str, tuple, str, str | None]:
    """One step of an element or field update (``r[i] = v``, ``r.x = v``).

    ``t`` is the type of the whole and ``samples`` the values it is known to take (the
    register's initial value); ``step`` is a field name, or None for an index, whose
    value is ``key`` when it is written as a literal or a named constant.  Returns the
    part's type, its known values, the type an index must have and a problem (or
    None).  Lists and maps are typed flat (``list``, ``map``); the type of their
    elements is that of the known elements when they all have one (else ``any``), so
    ``register gains: list = [0.5, 1.0]`` has float elements; a map's entry at a key
    of its initial value has the type of that entry (``{"leg": 1, "load": 0.0}``).
    """
    if step is not None:
        if t in VECTORS and step in ("x", "y", "z")[: int(t[-1])]:
            return "float", (), "int", None
        if t == "any" and step in ("x", "y", "z"):
            return "any", (), "int", None
        return "any", (), "int", f"a {t} has no field `{step}`"
    if t in VECTORS:
        return "float", (), "int", None
    if t == "list":
        parts = tuple(v for s in samples if type(s) is tuple for v in s)
        return element_type(parts), parts, "int", None
    if t == "map":
        maps = [s for s in samples if isinstance(s, dict)]
        keys = tuple(k for s in maps for k in s)
        values = tuple(v for s in maps for v in s.values())
        if maps and key is not NO_KEY and hashable(key) and all(key in s for s in maps):
            values = tuple(s[key] for s in maps)
        return element_type(values), values, element_type(keys), None
    if t == "any":
        return "any", (), "any", None
    if t == "str":
        return "any", (), "int", "cannot update a character of a str"
    return "any", (), "any", f"cannot index a {t}"


def combine_error(mode: str, t: str) -> str | None:
    """Why ``combine mode`` cannot merge values of type ``t`` (None when it can)."""
    allowed = {"sum": NUMBERS + VECTORS, "min": NUMBERS, "max": NUMBERS,
               "any": ("bool",), "all": ("bool",)}.get(mode)
    if allowed is None or t == "any" or t in allowed:
        return None
    return f"combine `{mode}` needs {' or '.join(allowed)} values, but the input is {t}"


# ----------------------------------------------------------------------------
# Scopes
# ----------------------------------------------------------------------------

@dataclass
class Symbol:
    """A name in scope: ``kind`` is const, shared, input, output, register, timer,
    monostable, let, loop, replica or param."""

    name: str
    kind: str
    type: str
    span: Span
    decl: Any = None


class Scope:
    """Nested name tables: globals, then a behavior's members, then blocks."""

    def __init__(self, parent: "Scope | None" = None):
        self.parent = parent
        self.names: dict[str, Symbol] = {}

    def lookup(self, name: str) -> Symbol | None:
        scope = self
        while scope is not None:
            if name in scope.names:
                return scope.names[name]
            scope = scope.parent
        return None

    def all_names(self) -> set[str]:
        out, scope = set(), self
        while scope is not None:
            out |= set(scope.names)
            scope = scope.parent
        return out

    def child(self) -> "Scope":
        return Scope(self)


# ----------------------------------------------------------------------------
# The expression typer
# ----------------------------------------------------------------------------

KIND_HINTS = {
    "output": "outputs only send; keep the value in a register to read it",
    "timer": "use expired({0}) or running({0})",
    "monostable": "use active({0})",
}

PREDICATE_KINDS = {"received": "input", "expired": "timer", "running": "timer",
                   "active": "monostable"}

#: How messages name what a comprehension's parts are (the checker, the constant
#: evaluator and the per-instance checks say the same words, so one mistake is one
#: diagnostic).
COMPREHENSION_COLLECTION = "the collection of a comprehension"
COMPREHENSION_CONDITION = "the condition of a comprehension"
COLLECTION_HINT = "a comprehension iterates over a list, a range `a..b`, a set or a map's keys"
CONDITION_HINT = "the `if` of a comprehension keeps the elements for which it is true: " \
                 "write a comparison, e.g. `if x != 0`"
SHADOW_HINT = "give the comprehension's variable a name of its own (like a `for` variable, " \
              "it may not hide another name)"

#: What a name already in scope is, for "`x` is already defined as ..." (the words of
#: pcbl.lang.behaviors for `let` and `for`, plus comprehension variables).
KIND_WORDS = {"const": "a constant", "shared": "a shared register", "let": "a let-binding",
              "loop": "a loop variable", "replica": "the replication variable",
              "param": "a parameter", "comprehension": "a comprehension variable"}


def collection_error(context: str, t: str) -> str:
    """Why a value of type ``t`` cannot be iterated by ``for``, replication or a
    comprehension (the words of pcbl.lang.behaviors.iteration_order)."""
    return f"{context} must be a list, range, set or map, got {t}"


def already_defined(name: str, kind: str, first: Span, here: Span) -> str:
    """For example "`x` is already defined as a constant (first defined here: line 3)"."""
    return (f"`{name}` is already defined as {KIND_WORDS.get(kind, kind)} "
            f"(first defined here: {where(first, here)})")


class ExprTyper(Visitor):
    """Types expressions in a scope, reporting every problem through ``report``.

    ``pure`` is set for def bodies: no ``slice``, predicates or natives there (a def
    may read sensors: it is then not constant, see :class:`pcbl.lang.consteval.SensorInDef`).
    ``ctx`` is the checker (defs, natives, robot, constant values, def results).
    """

    def __init__(self, ctx, scope: Scope, report: Callable[[Diagnostic], None],
                 pure: bool = False, members: dict | None = None):
        self.ctx, self.scope, self.report, self.pure = ctx, scope, report, pure
        self.members = members or {}
        self.on_sensor: Callable | None = None
        """Called with (SensorRef, Signal) for each indexed sensor read (bounds checks)."""
        self.on_def_sensor: Callable | None = None
        """Called with (Call, calls, SensorRef, Signal) for each indexed sensor read
        inside a called def whose index depends on the def's parameters
        (``Checker.def_sensor_reads``): checked with the arguments of the call."""
        self.on_comprehension: Callable | None = None
        """Called with each Comprehension typed (per-instance bounds of its work)."""
        self._elements: dict[int, str] = {}
        """id of a Comprehension typed here -> the type of its elements."""

    def type_of(self, e: ast.Expr) -> str:
        return self.visit(e)

    def expect(self, e: ast.Expr, expected: str, what: str) -> str:
        """Type ``e`` and report when it is not ``expected``."""
        t = self.type_of(e)
        if not compatible(expected, t):
            self.report(error(e.span, f"{what} must be {expected}, got {t}"))
        return t

    def _err(self, span, message, hint=None) -> str:
        self.report(error(span, message, hint))
        return "any"

    def _Literal(self, e):
        return value_type(e.value)

    def _Name(self, e: ast.Name):
        if e.id.startswith("__"):
            return self._err(e.span, f"names starting with `__` are reserved (`{e.id}`)")
        sym = self.scope.lookup(e.id)
        if sym is None:
            near = nearest_name(e.id, self.scope.all_names())
            return self._err(e.span, f"unknown name `{e.id}`",
                             f"did you mean `{near}`?" if near else None)
        if sym.kind in KIND_HINTS:
            return self._err(e.span, f"{sym.kind} `{e.id}` cannot be read as a value",
                             KIND_HINTS[sym.kind].format(e.id))
        if sym.kind == "const":
            return self.ctx.const_type(e.id)
        return sym.type

    def _impure(self, e, what: str) -> str | None:
        if self.pure:
            return self._err(e.span, f"{what} cannot be used in a def (a def sees its "
                                     "parameters, constants, other defs and sensors)",
                             "pass it as an argument from the rule that calls the def")
        return None

    def _SliceNow(self, e):
        return self._impure(e, "`slice`") or "int"

    def _SensorRef(self, e: ast.SensorRef):
        if e.index is not None:
            self.expect(e.index, "any", "a sensor index")
        signal = self.ctx.signal("sensor", e.name, e.field, e.index, e.span)
        if signal is not None and signal.indices is not None and e.index is not None \
                and self.on_sensor is not None:
            self.on_sensor(e, signal)
        return signal.type if signal else "any"

    def _Unary(self, e: ast.Unary):
        t, problem = unary_type(e.op, self.type_of(e.operand))
        return self._err(e.span, problem) if problem else t

    def _Binary(self, e: ast.Binary):
        t, problem = binary_type(e.op, self.type_of(e.left), self.type_of(e.right))
        return self._err(e.span, problem) if problem else t

    def _Conditional(self, e: ast.Conditional):
        self.expect(e.cond, "bool", "the condition of `if ... else`")
        a, b = self.type_of(e.then), self.type_of(e.otherwise)
        both = unify(a, b)
        if both is None:
            return self._err(e.span, f"the two branches have different types ({a} and {b})")
        return both

    def _Call(self, e: ast.Call):
        args = [self.type_of(a) for a in e.args]
        if e.func == ARBITER_CALL:
            return self._arbiter(e, args)
        if e.func in self.ctx.defs:
            d = self.ctx.defs[e.func]
            if len(args) != len(d.params):
                return self._err(e.span, f"`{e.func}` takes {len(d.params)} arguments, got {len(args)}")
            if self.on_def_sensor is not None:
                for calls, ref, signal in self.ctx.def_sensor_reads(e.func):
                    self.on_def_sensor(e, calls, ref, signal)
            return self.ctx.def_result(e.func, args, e.span, self.report)
        builtin = BUILTINS.get(e.func)
        if builtin is not None:
            return self._builtin(e, builtin, args)
        if e.func in self.ctx.natives:
            return self._impure(e, f"native function `{e.func}`") or "any"
        if e.func in _STATEMENT_FORMS:     # `x = start(t)`: a statement, not a function
            return self._err(e.span, f"unknown function `{e.func}`",
                             f"`{e.func}` is a statement, not a function: write "
                             f"{_STATEMENT_FORMS[e.func]} on a line of its own")
        # Predicates are calls in the grammar's eyes too, so `recieved(x)` gets its hint.
        near = nearest_name(e.func, list(self.ctx.defs) + list(BUILTINS)
                            + list(self.ctx.natives) + list(ast.PREDICATES))
        return self._err(e.span, f"unknown function `{e.func}`",
                         f"did you mean `{near}`?" if near else None)

    def _arbiter(self, e: ast.Call, args: list[str]) -> str:
        """The generated call of a learner's arbiter (pcbl.lang.learner_lowering):
        ``__arbiter(decide, reward, feature, ...)``."""
        wants = [("bool", "the `decide when` condition")] + [("float", "the reward")] \
            + [("bool", "a feature")] * (len(args) - 2)
        for arg, t, (want, what) in zip(e.args, args, wants):
            if not compatible(want, t):
                self._err(arg.span, f"{what} must be {'a number' if want == 'float' else want}, "
                                    f"but this expression is {t}")
        return "list"

    def _builtin(self, e, builtin, args) -> str:
        n = len(args)
        if n < builtin.min_args or (builtin.max_args is not None and n > builtin.max_args):
            return self._err(e.span, f"`{e.func}` takes {arity_text(builtin)}, got {n}")
        try:
            result = builtin.result_type(args)
        except ArgTypeError as exc:
            return self._err(e.span, str(exc))
        if result == "any":
            ok, value = self.ctx.try_constant(e)
            if ok:
                return value_type(value)
        return result

    def _Predicate(self, e: ast.Predicate):
        if self._impure(e, f"`{e.kind}(...)`"):
            return "bool"
        want = PREDICATE_KINDS[e.kind]
        member = self.members.get(e.target)
        if member is None:
            names = [n for n, k in self.members.items() if _member_kind(k) == want]
            near = nearest_name(e.target, names)
            self._err(e.span, f"`{e.kind}` needs {_a(want)} of this behavior; "
                              f"there is no {want} `{e.target}`",
                             f"did you mean `{e.kind}({near})`?" if near else None)
            return "bool"
        kind = _member_kind(member)
        if kind != want:
            fix = {"input": "received(input)", "timer": "expired(timer) or running(timer)",
                   "monostable": "active(monostable)"}.get(kind)
            self._err(e.span, f"`{e.kind}` needs {_a(want)}, but `{e.target}` is {_a(kind)}",
                      f"for {_a(kind)} use {fix}" if fix else None)
        return "bool"

    def _Index(self, e: ast.Index):
        obj, key = self.type_of(e.obj), self.type_of(e.index)
        if obj in ("list", "str") + VECTORS and key not in ("int", "any"):
            return self._err(e.index.span, f"an index of a {obj} must be an int, got {key}")
        if obj in VECTORS:
            return "float"
        if obj == "str":
            return "str"
        if obj in ("list", "map"):
            if id(e.obj) in self._elements:
                return self._elements[id(e.obj)]
            return self.ctx.element_type_of(e.obj)
        if obj == "any":
            return "any"
        return self._err(e.span, f"cannot index a {obj}")

    def _Field(self, e: ast.Field):
        obj = self.type_of(e.obj)
        if obj == "any" or (obj in VECTORS and e.name in ("x", "y", "z")[: int(obj[-1])]):
            return "float" if obj != "any" else "any"
        return self._err(e.span, f"a {obj} has no field `{e.name}`",
                         "a vec2 has fields .x and .y" if obj == "vec2" else None)

    def _ListLit(self, e):
        for item in e.items:
            self.type_of(item)
        return "list"

    def _SetLit(self, e):
        for item in e.items:
            self.type_of(item)
        return "set"

    def _MapLit(self, e):
        for k, v in e.items:
            self.type_of(k)
            self.type_of(v)
        return "map"

    def _RangeLit(self, e):
        self.expect(e.lo, "int", "a range bound")
        self.expect(e.hi, "int", "a range bound")
        return "list"

    def _Comprehension(self, e: ast.Comprehension):
        """``[element for var in collection if cond]``: a list of element's type; ``var``
        is in scope in ``element`` and ``cond`` only and, like a `for` variable, may not
        hide another name."""
        t = self.type_of(e.collection)
        if t not in ("list", "set", "map", "any"):
            self._err(e.collection.span, collection_error(COMPREHENSION_COLLECTION, t),
                      COLLECTION_HINT)
        inner = self.scope.child()
        other = self.scope.lookup(e.var)
        if e.var.startswith("__"):
            self._err(e.span, f"names starting with `__` are reserved (`{e.var}`)")
        elif other is not None:
            self._err(e.span, already_defined(e.var, other.kind, other.span, e.span),
                      SHADOW_HINT)
        else:
            inner.names[e.var] = Symbol(e.var, "comprehension", self._elements_of(e.collection),
                                        e.span)
        outer, self.scope = self.scope, inner
        try:
            self._elements[id(e)] = self.type_of(e.element)
            if e.cond is not None:
                cond = self.type_of(e.cond)
                if not compatible("bool", cond):
                    self._err(e.cond.span, f"{COMPREHENSION_CONDITION} must be bool, got {cond}",
                              CONDITION_HINT)
        finally:
            self.scope = outer
        if self.on_comprehension is not None:
            self.on_comprehension(e)
        return "list"

    def _elements_of(self, collection) -> str:
        """The type of the values a comprehension variable takes (``any`` unless known:
        a comprehension's elements, or a constant collection's; a map's keys)."""
        if id(collection) in self._elements:
            return self._elements[id(collection)]
        ok, value = self.ctx.try_constant(collection)
        if ok and isinstance(value, dict):
            return element_type(value.keys())
        if ok and isinstance(value, (tuple, frozenset)) and not isinstance(value, Vec):
            return element_type(value)
        return "any"


#: The statements whose words are also names (a call of one of them is a mistake;
#: `log(x)` is the built-in logarithm).
_STATEMENT_FORMS = {"start": "`start TIMER N`", "stop": "`stop TIMER`",
                    "wait": "`wait N`", "trigger": "`trigger MONOSTABLE`"}


def _member_kind(decl) -> str:
    return {ast.InputDecl: "input", ast.OutputDecl: "output", ast.RegisterDecl: "register",
            ast.TimerDecl: "timer", ast.MonostableDecl: "monostable"}.get(type(decl), "member")


def member_kind(decl) -> str:
    """``input``, ``output``, ``register``, ``timer`` or ``monostable``."""
    return _member_kind(decl)


def _a(word: str) -> str:
    return ("an " if word[:1] in "aeiou" else "a ") + word
