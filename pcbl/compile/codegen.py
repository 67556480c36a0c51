"""Code generation: each AFSM state becomes Python code, generated from the AST.

Each state becomes Python code generated from the AST, never from user text, so the
scheduler loop only dispatches.

Every instance gets one generated function ``run(t, sensors)`` that runs all its rule
machines for slice ``t`` inline (one Python call per instance per slice).  Its state
lives in a per-instance list ``S`` (registers, input values and delivery stamps, timer
and monostable deadlines, machine states, locals kept across waits), read and written
with constant indices.  The layout makes the predicates of section 3 single compares:
``received(i)`` is ``S[r] == t``, ``expired(x)`` is ``S[e] == t``, ``running(x)`` is
``S[b] < t < S[e]``, ``active(m)`` is ``t < S[m]``.

User names never become Python names: registers and inputs are list slots, locals are
``l<n>_<name>``, comprehension variables ``c<n>_<name>``, defs ``_f_<name>``, built-ins
``_b_<name>`` and natives ``_n_<name>`` bound from tables, constants folded to ``repr``
literals or ``_k<n>`` table entries.  The module runs with an empty ``__builtins__``
plus the operations of :mod:`pcbl.compile.operations` it calls.

A list comprehension is a Python list comprehension made a tuple; its collection goes
through ``_each``, which charges its work to ``W``, the budget (limits.MAX_LOOP_WORK)
of the comprehensions an instance runs in one slice: a list made afresh by each ``run``
that has comprehensions, and passed on to the defs that have some.

Python's operators are PCBL's only for some operand types (``l[-1]``, ``3 and 4``,
``"%d" % x``, ``True + 1`` are not PCBL): where the static type of an operand
(:class:`_Types`) is known the checker has checked it and the plain operator is emitted;
where it is ``any`` an operation (``_add``, ``_truth``, ``_at``...) applies the checker's
rule at run time and faults otherwise.  Slots keep values of their types (``stored``), so
the typed paths (float arithmetic, bool conditions) need no check.

Each generated line is one PCBL statement (or condition); :attr:`CompiledProgram.spans`
maps line numbers back to ``.pcbl`` spans, so the runtime locates a fault from the
traceback's line number at no cost while nothing fails.
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Any, Callable

from pcbl.compile import afsm
from pcbl.compile.afsm import (AfsmInstance, AfsmProgram, Branch, Const, Goto, Local,
                               Machine)
from pcbl.compile.operations import FIELDS, FIXED_SIZE_TYPES, HELPERS, NUMERIC, VECTORS
from pcbl.core.builtins import BUILTINS, ArgTypeError, Transform
from pcbl.core.limits import MAX_LOOP_WORK, MAX_VALUE_LENGTH
from pcbl.core.source import PCBLError, Span, error
from pcbl.core.values import INT_MAX, INT_MIN, Vec
from pcbl.lang import ast
from pcbl.lang.behaviors import comprehension_work, def_call_costs, sub_nodes
from pcbl.lang.learner_spec import ARBITER_CALL
from pcbl.lang.model import MotorEnd
from pcbl.lang.typecheck import (NO_KEY, binary_type, element_type, part_type, unary_type,
                                 value_type)
from pcbl.lang.visitor import Visitor
from sim2d.robot import signal_key


def type_default(type_name: str):
    """The value of an input or register of this type that has no declared default."""
    return {"bool": False, "int": 0, "float": 0.0, "vec2": Vec(0.0, 0.0),
            "vec3": Vec(0.0, 0.0, 0.0), "str": "", "list": (), "map": {},
            "set": frozenset(), "transform": Transform.identity()}.get(type_name)


@dataclass
class Layout:
    """Where one instance keeps its state in its list ``S``."""

    name: str
    registers: dict[str, int] = field(default_factory=dict)
    inputs: dict[str, tuple[int, int]] = field(default_factory=dict)
    """input name -> (value slot, delivery-stamp slot)."""
    timers: dict[str, tuple[int, int]] = field(default_factory=dict)
    """timer name -> (start slot, expiry slot)."""
    monostables: dict[str, int] = field(default_factory=dict)
    outputs: dict[str, int] = field(default_factory=dict)
    """output name -> global output number (index into the send buffer)."""
    machines: list[tuple[int, int]] = field(default_factory=list)
    """per machine: (state slot, deadline slot), or (-1, -1) for one that never waits."""
    size: int = 0
    legend: list[str] = field(default_factory=list)
    """What each slot holds, for the comment heading the generated code."""

    def slot(self, what: str) -> int:
        self.legend.append(what)
        self.size += 1
        return self.size - 1


@dataclass
class CompiledProgram:
    """The generated module and what the runtime needs to drive it."""

    afsm: AfsmProgram
    python_source: str
    filename: str
    layouts: tuple[Layout, ...]
    outputs: tuple[tuple[str, str], ...]
    """Global output number -> (instance, output)."""
    shared: tuple[str, ...]
    """Shared register number -> name."""
    spans: dict[int, Span]
    """Generated line -> span of the PCBL statement it runs."""
    namespace: dict[str, Any]
    """The executed module: ``_init_<i>`` and ``_make_<i>`` per instance."""

    @property
    def instances(self) -> tuple[str, ...]:
        return tuple(lay.name for lay in self.layouts)


def safe(text: str) -> str:
    """Text for a comment of the generated module: no line breaks or odd characters
    (a path or a string index in an instance name must not end the comment)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class _Emitter:
    """Writes the module's lines, remembering the span of each."""

    def __init__(self):
        self.lines: list[str] = []
        self.spans: dict[int, Span] = {}
        self.globals: dict[str, Any] = {}
        self._values: dict[tuple, str] = {}

    def line(self, indent: int, code: str, span: Span | None = None, where: str = "") -> None:
        comment = ""
        if span is not None and span.line:
            comment = f"  # {safe(span.path)}:{span.line}" + (f" {where}" if where else "")
            self.spans[len(self.lines) + 1] = span
        self.lines.append("    " * indent + code + comment)

    def value(self, v) -> str:
        """Python text for a compile-time value: a literal, or a table entry."""
        if v is None or isinstance(v, (bool, int, str)) or \
                (isinstance(v, float) and math.isfinite(v)):
            return repr(v)
        return self.entry(v)

    def entry(self, v) -> str:
        """A table entry for ``v`` (a message naming a user's port is one, so that no
        user name appears in the code, even quoted)."""
        key = (type(v).__name__, repr(v))
        if key not in self._values:
            name = f"_k{len(self._values)}"
            self._values[key] = name
            self.globals[name] = v
        return self._values[key]


class _Types(Visitor):
    """The static type of an expression of one instance (or def), as far as the
    generated code can trust it: a type the value has at run time, or ``any``.  The
    checker's types, and those of the values slots hold: a register, a shared register
    or a send of a typed output gets a value of its type (``stored`` converts an int to
    a float and checks an ``any``), an input gets one from its sources (a float input
    fed by an int output may hold an int, so it is ``any`` here).  The generated code
    checks at run time only what is ``any`` here."""

    def __init__(self, gen: "_InstanceGen"):
        self.gen = gen
        self.bound: dict[str, str] = {}
        """Python name of a let, for or comprehension variable -> its type."""
        self.bound_elements: dict[str, str] = {}
        """Python name of a variable holding a list -> the type of all its elements."""
        self.bound_lengths: dict[str, int] = {}
        """Python name of a variable holding a list -> its length, where it is known."""
        self.bound_ranges: dict[str, tuple[int, int]] = {}
        """Python name of an int variable -> the least and greatest value it takes."""
        self.elements: dict[int, tuple[Any, str]] = {}
        """id of a comprehension -> (it, the type of all its elements), found when its
        code is generated (its variable bound)."""
        self.fault_free: set[str] = set()
        """Generated reads of a list's element at an index known in range (a variable
        at a variable or a variable plus a number), in the code these types are of:
        like _INLINE_ARGUMENT, they have no effect and cannot fault."""
        self._memo: dict[int, tuple[Any, str]] = {}

    def of(self, e) -> str:
        known = self._memo.get(id(e))
        if known is None:
            known = self._memo[id(e)] = (e, self.visit(e))    # e kept: its id stays unique
        return known[1]

    def bind(self, name: str, t: str, element: str = "any", length: int | None = None,
             values: tuple[int, int] | None = None) -> None:
        """``name`` holds values of type ``t``: a list of ``element`` s, of ``length``
        elements, an int from ``values[0]`` to ``values[1]``, where they are known."""
        self.bound[name] = t
        for table, fact, holds in ((self.bound_elements, element, element != "any"),
                                   (self.bound_lengths, length, length is not None),
                                   (self.bound_ranges, values, values is not None)):
            if holds and t == ("int" if table is self.bound_ranges else "list"):
                table[name] = fact
            else:
                table.pop(name, None)

    def bind_key(self, name: str, key: str) -> None:
        """Bind ``name`` as a parameter of a specialization key (:meth:`specialized_types`)."""
        t, _, rest = key.partition(":")
        element, _, length = rest.partition(":")
        self.bind(name, t, element or "any", int(length) if length else None)

    def length(self, e) -> int | None:
        """The number of elements of ``e``, a list or vector, whenever it is made, where
        it is known: a vector's, a literal's, a constant's, that of a comprehension
        without a condition over a constant, of a variable or def result holding one."""
        t = self.of(e)
        if t in VECTORS:
            return int(t[-1])
        if t != "list":
            return None
        if isinstance(e, ast.ListLit):
            return len(e.items)
        if isinstance(e, (Const, ast.Literal)):
            return len(e.value) if e.value.__class__ is tuple else None
        if isinstance(e, ast.Comprehension):
            items = afsm.const_collection(e.collection)
            return len(items) if e.cond is None and items is not None else None
        if isinstance(e, Local):
            return self.bound_lengths.get(self.gen.locals.get(e.id, ""))
        if isinstance(e, ast.Call) and e.func in self.gen.g.program.functions:
            return self.gen.g.def_result(e.func, self.specialized_types(e.args))[2]
        if isinstance(e, ast.Conditional):
            then = self.length(e.then)
            return then if then == self.length(e.otherwise) else None
        return None

    def values(self, e) -> tuple[int, int] | None:
        """The least and greatest value of ``e``, an int, where they are known: a
        constant's, a variable's over constant ints (:func:`_int_values`), a sum or
        difference of those."""
        if self.of(e) != "int":
            return None
        if isinstance(e, (Const, ast.Literal)):
            return (e.value, e.value) if e.value.__class__ is int else None
        if isinstance(e, Local):
            return self.bound_ranges.get(self.gen.locals.get(e.id, ""))
        if isinstance(e, ast.Binary) and e.op in ("+", "-"):
            a, b = self.values(e.left), self.values(e.right)
            if a is None or b is None:
                return None
            return (a[0] + b[0], a[1] + b[1]) if e.op == "+" else (a[0] - b[1], a[1] - b[0])
        return None

    def element(self, e) -> str:
        """The type every element of ``e``, a list, has at run time (one of
        :data:`SPECIALIZED`), or ``any``: a list made by a comprehension whose elements
        have one type, a list literal of items of one type (an int and a float have
        none), a range, a constant, a variable or def result holding such a list."""
        if self.of(e) != "list":
            return "any"
        if isinstance(e, ast.Comprehension):
            return self.elements.get(id(e), (None, "any"))[1]
        if isinstance(e, ast.ListLit):
            return _one_type([self.of(item) for item in e.items])
        if isinstance(e, ast.RangeLit):
            return "int"
        if isinstance(e, Local):
            return self.bound_elements.get(self.gen.locals.get(e.id, ""), "any")
        if isinstance(e, (Const, ast.Literal)):
            return self.gen.g.const_element(e.value)
        if isinstance(e, ast.Call) and e.func in self.gen.g.program.functions:
            return self.gen.g.def_result(e.func, self.specialized_types(e.args))[1]
        if isinstance(e, ast.Conditional):
            then = self.element(e.then)
            return then if then == self.element(e.otherwise) else "any"
        return "any"

    def _Const(self, e) -> str:
        return value_type(e.value)

    _Literal = _Const

    def _Local(self, e) -> str:
        return self.bound.get(self.gen.locals.get(e.id, ""), "any")

    def _Name(self, e) -> str:
        return self.gen.slot_types.get(e.id, "any")

    def _SliceNow(self, e) -> str:
        return "int"

    def _SensorRef(self, e) -> str:
        robot = self.gen.g.program.linked.robot
        signal = robot.find("sensor", e.name, e.field) if robot is not None else None
        return signal.type if signal is not None else "any"

    def _Unary(self, e) -> str:
        t, problem = unary_type(e.op, self.of(e.operand))
        return "any" if problem else t

    def _Binary(self, e) -> str:
        lt, rt = self.of(e.left), self.of(e.right)
        t, problem = binary_type(e.op, lt, rt)
        if problem:
            return "any"
        if t == "any":
            return _refined(e.op, lt, rt)
        return t

    def _Conditional(self, e) -> str:
        then, otherwise = self.of(e.then), self.of(e.otherwise)
        return then if then == otherwise else "any"      # int and float: either

    def _Call(self, e) -> str:
        g = self.gen.g
        if e.func in g.program.functions:
            return g.def_result(e.func, self.specialized_types(e.args))[0]
        builtin = BUILTINS.get(e.func)
        if builtin is None or e.func in g.natives:
            return "any"
        if e.func in ("min", "max") and len(e.args) == 1 and \
                self.element(e.args[0]) in ("int", "float"):
            return self.element(e.args[0])     # an element of the list (_minmax)
        if e.func == "sum" and len(e.args) == 1 and self.element(e.args[0]) in SUMMED \
                and self._not_empty(e.args[0]):
            return self.element(e.args[0])     # elements added up (not the 0 of [])
        try:
            return builtin.result_type([self.of(a) for a in e.args])
        except ArgTypeError:
            return "any"

    def _not_empty(self, e) -> bool:
        """Whether list ``e`` has an element whenever it is made: a literal with items,
        a constant that is not empty, a comprehension without a condition over one."""
        if isinstance(e, ast.ListLit):
            return bool(e.items)
        if isinstance(e, (Const, ast.Literal)):
            return e.value.__class__ is tuple and len(e.value) > 0
        if isinstance(e, ast.Comprehension) and e.cond is None:
            items = afsm.const_collection(e.collection)
            return items is not None and len(items) > 0
        return False

    def specialized_types(self, args) -> tuple[str, ...]:
        """The types a def's specialization for these arguments takes its parameters
        to have: one of :data:`SPECIALIZED`, ``list:T`` for a list whose elements all
        have type T (:meth:`element`), ``list:T:N`` for one of N elements
        (:meth:`length`; T may be ``any``), ``any`` for the others."""
        types = []
        for a in args:
            t = self.of(a)
            if t == "list":
                element, length = self.element(a), self.length(a)
                if length is not None:
                    t = f"list:{element}:{length}"
                elif element != "any":
                    t = f"list:{element}"
            types.append(t if t in SPECIALIZED or t.startswith("list:") else "any")
        return tuple(types)

    def _Predicate(self, e) -> str:
        return "bool"

    def _Index(self, e) -> str:
        obj = self.of(e.obj)
        if obj == "list":
            return self.element(e.obj)
        return "float" if obj in VECTORS else "str" if obj == "str" else "any"

    def _Field(self, e) -> str:
        return "float" if self.of(e.obj) in VECTORS and e.name in FIELDS else "any"

    def _ListLit(self, e) -> str:
        return "list"

    _RangeLit = _Comprehension = _ListLit

    def _SetLit(self, e) -> str:
        return "set"

    def _MapLit(self, e) -> str:
        return "map"


SUMMED = frozenset({"int", "float", "vec2", "vec3"})
"""Element types whose ``sum`` over a list that is not empty has that type (bools add
up to an int)."""


def _refined(op: str, lt: str, rt: str) -> str:
    """The type of ``lt op rt`` where one operand is ``any`` (binary_type: ``any``), as
    far as the operation's helper returns (it faults on the operands PCBL refuses,
    typecheck.binary_type): a vector plus or minus anything is a vector of that size,
    a vector times or over a number too; a float plus, minus or modulo anything, or
    divided by it, is a float (a vector is refused there)."""
    known = rt if lt == "any" else lt
    if known in VECTORS and (op in ("+", "-", "*") or op == "/" and lt == known):
        return known
    if known == "float" and (op in ("+", "-", "%") or op == "/" and lt == "float"):
        return "float"
    return "any"


def _int_values(items) -> tuple[int, int] | None:
    """The least and greatest element of a constant collection (a map's keys) when it
    has some and all are ints, else None: the values its `for` variable takes."""
    if items is None or not items or any(v.__class__ is not int for v in items):
        return None
    return min(items), max(items)


def _one_type(types: list[str]) -> str:
    """The type of values of these types when they all have one of :data:`SPECIALIZED`
    (an int and a float have none: each keeps its own), else ``any``."""
    return types[0] if types and types[0] in SPECIALIZED and \
        all(t == types[0] for t in types) else "any"


def _element_type(collection, items, known: dict) -> str:
    """The type of the elements a `for` or comprehension variable takes (``known``:
    the types found so far, by the id of the collection, which the caller keeps alive:
    two hundred loops over one 100,000-element constant look at it once)."""
    if isinstance(collection, ast.RangeLit):
        return "int"
    if items is None:
        return "any"
    if id(items) not in known:
        known[id(items)] = (items, element_type(afsm.iteration_items(items)))
    return known[id(items)][1]


class _InstanceGen(Visitor):
    """Generates ``_init_<i>`` and ``_make_<i>`` of one instance."""

    def __init__(self, gen: "_Generator", inst: AfsmInstance, layout: Layout):
        self.g, self.em, self.inst, self.lay = gen, gen.em, inst, layout
        self.port_types = {p.name: p.type for p in (*inst.outputs, *inst.registers)}
        self.slot_types = {**gen.shared_slot_types, **{p.name: p.type for p in inst.registers},
                           **{p.name: gen.input_type(inst.name, p) for p in inst.inputs}}
        """The type a register, input or shared register always holds (_Types)."""
        self.locals: dict[str, str] = {}
        self.local_slots: dict[int, dict[str, str]] = {}
        self.types = _Types(self)

    # -- expressions -------------------------------------------------------
    def expr(self, e) -> str:
        return self.visit(e)

    def _Const(self, e: Const) -> str:
        return self.em.value(e.value)

    def _Literal(self, e: ast.Literal) -> str:
        return self.em.value(e.value)

    def _Local(self, e: Local) -> str:
        return self.locals[e.id]

    def _Name(self, e: ast.Name) -> str:
        if e.id in self.lay.registers:
            return f"S[{self.lay.registers[e.id]}]"
        if e.id in self.lay.inputs:
            return f"S[{self.lay.inputs[e.id][0]}]"
        if e.id in self.g.shared:
            return f"SH[{self.g.shared[e.id]}]"
        raise PCBLError([error(e.span, f"internal: unresolved name `{e.id}`")])

    def _SliceNow(self, e) -> str:
        return "t"

    def _SensorRef(self, e: ast.SensorRef) -> str:
        if e.index is None or isinstance(e.index, (Const, ast.Literal)):
            key = signal_key(e.name, None if e.index is None else e.index.value, e.field)
            return f"sensors[{key!r}]"
        if self.types.of(e.index) == "int":      # the key from a table (an int: not a bool)
            return f"sensors[{self.g.key_table(e.name, e.field)}[{self.expr(e.index)}]]"
        return f"sensors[_skey({e.name!r}, {self.expr(e.index)}, {e.field!r})]"

    def truth(self, e, where: str) -> str:
        """Code for a condition: a value that is not a bool is a fault (Python would
        take ``3`` or ``[]`` as true or false), checked only where ``e`` is not a bool
        by its static type."""
        code = self.expr(e)
        if self.types.of(e) == "bool":
            return code
        if _SIMPLE.fullmatch(code):      # read twice: cheaper than a call where it is a bool
            return f"({code} is True or {code} is not False and _truth({code}, {where!r}))"
        return f"_truth({code}, {where!r})"

    def _Unary(self, e: ast.Unary) -> str:
        if e.op == "not":
            return f"(not {self.truth(e.operand, '`not`')})"
        if self.types.of(e.operand) in NUMERIC:
            return f"(-{self.expr(e.operand)})"
        return f"_neg({self.expr(e.operand)})"

    def _Binary(self, e: ast.Binary) -> str:
        op = e.op
        if op in ("and", "or"):
            return f"({self.truth(e.left, f'`{op}`')} {op} {self.truth(e.right, f'`{op}`')})"
        left, right = self.expr(e.left), self.expr(e.right)
        lt, rt = self.types.of(e.left), self.types.of(e.right)
        # Operands of known types were checked by the checker, and Python's operator is
        # PCBL's, but for the results that can grow (limits.MAX_INT_BITS,
        # MAX_VALUE_LENGTH) and `**` (a negative float to a fractional power); operands of
        # type `any` go through the helper that checks PCBL's rule (typecheck.binary_type).
        if op in ("==", "!="):
            return f"({left} {op} {right})"
        if op == "**":
            return f"_pow({left}, {right})"
        if binary_type(op, lt, rt)[1] is not None:
            # Typed operands PCBL refuses (the checker does in instance code; a def's
            # specialization may meet them): the helper faults as for `any` operands.
            return f"{_CHECKED[op]}({left}, {right})"
        if "any" in (lt, rt):
            helper = f"{_CHECKED[op]}({left}, {right})"
            if op != "in" and _SIMPLE.fullmatch(left) and _SIMPLE.fullmatch(right):
                # two floats, the common case in defs, without the call
                return (f"(({left} {op} {right}) if {left}.__class__ is float is "
                        f"{right}.__class__ else {helper})")
            return helper
        if op == "in" and rt == "str" and lt != "str":
            return f"_in({left}, {right})"
        if op == "*" and lt == rt == "int" or op == "+" and lt in ("str", "list"):
            return f"{_CHECKED[op]}({left}, {right})"
        return f"({left} {op} {right})"

    def _Conditional(self, e: ast.Conditional) -> str:
        return (f"({self.expr(e.then)} if {self.truth(e.cond, 'a conditional')} "
                f"else {self.expr(e.otherwise)})")

    def _Call(self, e: ast.Call) -> str:
        args = [self.expr(a) for a in e.args]
        if e.func in self.g.program.functions and all(
                _INLINE_ARGUMENT.fullmatch(a) or a in self.types.fault_free for a in args):
            inlined = self.g.inlined(e.func, self.types.specialized_types(e.args), args)
            if inlined is not None:
                return inlined
        if e.func in self.g.budgeted:       # a def with comprehensions: the slice's budget
            args.insert(0, "W")
        if e.func in self.g.sensing:        # a def that reads this slice's sensors
            args.insert(0, "sensors")
        if e.func in self.g.program.functions:       # specialized for its argument types
            name = self.g.specialized(e.func, self.types.specialized_types(e.args))
        else:
            name = self.g.function(e.func, e.span)
        if name == "_b_vec" and len(args) in (2, 3):
            if all(self.types.of(a) == "float" for a in e.args):    # floats: kept as they are
                return f"_tnew(_Vec, ({', '.join(args)}))"
            name = f"_vec{len(args)}"                 # floats kept without a check each
        return f"{name}({', '.join(args)})"

    def _Predicate(self, e: ast.Predicate) -> str:
        if e.kind == "received":
            return f"(S[{self.lay.inputs[e.target][1]}] == t)"
        if e.kind == "expired":
            return f"(S[{self.lay.timers[e.target][1]}] == t)"
        if e.kind == "running":
            b, x = self.lay.timers[e.target]
            return f"(S[{b}] < t < S[{x}])"
        return f"(t < S[{self.lay.monostables[e.target]}])"

    def _Index(self, e: ast.Index) -> str:
        """``obj[i]``: Python's own indexing only where it is PCBL's: a map's key, or a
        constant position from 0 (``l[-1]`` would count from the end, ``l[true]`` be
        ``l[1]``; Python faults what cannot be indexed)."""
        obj, key = self.expr(e.obj), self.expr(e.index)
        length, values = self.types.length(e.obj), self.types.values(e.index)
        if self.types.of(e.obj) in ("list", "vec2", "vec3") and length is not None \
                and values is not None and 0 <= values[0] and values[1] < length:
            code = f"{obj}[{key}]"      # a tuple, an int in range, whenever this runs
            if _INLINE_ARGUMENT.fullmatch(obj) and _CHEAP_INT.fullmatch(key):
                self.types.fault_free.add(code)
            return code
        if self.types.of(e.obj) == "map" or isinstance(e.index, (Const, ast.Literal)) \
                and e.index.value.__class__ is int and e.index.value >= 0:
            return f"{obj}[{key}]"
        if self.types.of(e.obj) in ("list", "vec2", "vec3") and self.types.of(e.index) == "int" \
                and _SIMPLE.fullmatch(obj) and _CHEAP_INT.fullmatch(key):
            # a tuple and an int read again (no effect, no fault): `_at` only out of range
            return f"({obj}[{key}] if 0 <= {key} < _len({obj}) else _at({obj}, {key}))"
        return f"_at({obj}, {key})"

    def _Field(self, e: ast.Field) -> str:
        t = self.types.of(e.obj)
        if e.name in FIELDS and t in VECTORS and FIELDS[e.name] < int(t[-1]):
            return f"{self.expr(e.obj)}[{FIELDS[e.name]}]"
        obj = self.expr(e.obj)
        if e.name in FIELDS and t == "any" and _SIMPLE.fullmatch(obj):   # read twice
            k = FIELDS[e.name]
            test = f"{obj}.__class__ is _Vec" + (f" and _len({obj}) == 3" if k == 2 else "")
            return f"({obj}[{k}] if {test} else _field({obj}, {e.name!r}))"
        return f"_field({obj}, {e.name!r})"

    def _ListLit(self, e: ast.ListLit) -> str:
        return "(" + "".join(self.expr(a) + ", " for a in e.items) + ")"

    def _SetLit(self, e: ast.SetLit) -> str:
        return "frozenset((" + "".join(self.expr(a) + ", " for a in e.items) + "))"

    def _MapLit(self, e: ast.MapLit) -> str:
        return "{" + ", ".join(f"{self.expr(k)}: {self.expr(v)}" for k, v in e.items) + "}"

    def _RangeLit(self, e: ast.RangeLit) -> str:
        return f"_range({self.expr(e.lo)}, {self.expr(e.hi)})"

    def _Comprehension(self, e: ast.Comprehension) -> str:
        """A Python list comprehension, made a tuple (lists are tuples).  Its variable is
        ``c<n>_<name>``.  ``_each`` hands it the collection's elements in the order of
        `for` once it has charged their work to ``W``, the budget of the comprehensions
        the instance runs in this slice (limits.MAX_LOOP_WORK), before any is computed."""
        work = comprehension_work(e, self.g.def_costs)
        items = afsm.const_collection(e.collection)
        if items is not None:
            source = f"_each(W, {self.em.value(items)}, {work})"
        elif isinstance(e.collection, ast.RangeLit):     # sized before it is built
            source = (f"_each_range(W, {self.expr(e.collection.lo)}, "
                      f"{self.expr(e.collection.hi)}, {work})")
        else:
            source = f"_each(W, {self.expr(e.collection)}, {work})"
        var = f"c{self.g.comprehensions}_{e.var.replace('#', '_')}"
        self.g.comprehensions += 1
        outer = self.locals.get(e.var)
        var_type = self._variable_type(e.collection, items)
        self.locals[e.var] = var
        self.types.bind(var, var_type, values=_int_values(items))
        try:
            element = self.expr(e.element)
            cond = "" if e.cond is None else \
                f" if {self.truth(e.cond, 'the condition of a comprehension')}"
            self.types.elements[id(e)] = (e, _one_type([self.types.of(e.element)]))
        finally:
            if outer is None:
                del self.locals[e.var]
            else:
                self.locals[e.var] = outer
        return f"tuple([{element} for {var} in {source}{cond}])"

    def _variable_type(self, collection, items) -> str:
        """The type of the variable of a `for` or comprehension over ``collection``
        (``items``: its value when it is constant): that of the elements of a constant
        or a range (_element_type), else of a list whose elements have one type
        (_Types.element; a map's keys, a set's elements: ``any``)."""
        if items is not None or isinstance(collection, ast.RangeLit):
            return _element_type(collection, items, self.g.element_types)
        return self.types.element(collection)

    # -- statements --------------------------------------------------------
    def code(self, stmts, ind: int, m: Machine) -> None:
        for s in stmts:
            self.stmt(s, ind, m)

    def target(self, name: str) -> str:
        """Python target for a let/for binding."""
        return self.locals[name]

    def stmt(self, s, ind: int, m: Machine) -> None:
        self.visit(s, ind, m)

    def _Send(self, s: ast.Send, ind: int, m: Machine) -> None:
        k = self.lay.outputs[s.port]
        t = self.port_types[s.port]
        value = self.stored(s.value, t, f"output `{s.port}`")
        targets = self.g.typed_targets.get(k, ())
        vt = self.types.of(s.value)
        if t == "any" and any(not (vt == tt or vt == "int" and tt == "float")
                              for tt, _ in targets):
            # An `any` output is not checked against its wires: a value that may not
            # fit a typed input is checked here, so the fault is the sender's.
            value = f"_sent({value}, {self.em.entry(targets)})"
        if k in self.g.motor_outputs:
            value = f"_fin({value}, {self.g.motor_outputs[k]!r})"
        self.em.line(ind, f"OV[{k}] = {value}; snd({k})", s.span)

    def _Assign(self, s: ast.Assign, ind: int, m: Machine) -> None:
        if s.name in self.lay.registers:
            slot, t = f"S[{self.lay.registers[s.name]}]", self.port_types[s.name]
            initial = self.g.initial[self.inst.name].get(s.name)
            value = self.update(slot, s, t, initial) if s.path else \
                self.stored(s.value, t, f"register `{s.name}`")
            self.em.line(ind, f"{slot} = {value}", s.span)
        else:
            k = self.g.shared[s.name]
            t = self.g.shared_types.get(s.name, "any")
            initial = self.g.program.linked.shared.get(s.name)
            value = self.update(f"SH[{k}]", s, t, initial) if s.path else \
                self.stored(s.value, t, f"shared register `{s.name}`")
            self.em.line(ind, f"SHN[{k}] = {value}; shw({k})", s.span)

    def update(self, whole: str, s: ast.Assign, t: str, initial) -> str:
        """``r[i].x = v``: the new value of ``r`` (``_upd``), with the part's type as
        the checker found it (typecheck.part_type): an int into a float part becomes
        a float (``stored``), as an int initial value of a float register does."""
        kinds, keys, samples = "", [], (initial,)
        for step in s.path:
            if isinstance(step, str):
                kinds, key = kinds + "f", str(FIELDS[step])
            else:
                kinds, key = kinds + "i", self.expr(step)
            keys.append(key)
            if isinstance(step, str):
                t, samples, _, _ = part_type(t, samples, step)
            else:     # the same key as the checker's: a literal or a named constant
                known = isinstance(step, ast.Literal) or isinstance(step, Const) and step.name
                t, samples, _, _ = part_type(t, samples, None, step.value if known else NO_KEY)
        value = self.stored(s.value, t, f"a part of `{s.name}`")
        return f"_upd({whole}, {kinds!r}, ({''.join(k + ', ' for k in keys)}), {value})"

    def _Let(self, s: ast.Let, ind: int, m: Machine) -> None:
        name = self.target(s.name)
        code = self.stored(s.value, 'any', '')        # its comprehensions' elements typed
        self.types.bind(name, self.types.of(s.value), self.types.element(s.value),
                        self.types.length(s.value), self.types.values(s.value))
        self.em.line(ind, f"{name} = {code}", s.span)

    def _If(self, s: ast.If | Branch, ind: int, m: Machine) -> None:
        arms = s.branches if isinstance(s, ast.If) else s.arms
        for i, (c, body) in enumerate(arms):
            self.em.line(ind, f"{'if' if i == 0 else 'elif'} "
                              f"{self.truth(c, 'the condition of `if`')}:", c.span)
            self.block(body, ind + 1, m)
        if s.otherwise:
            self.em.line(ind, "else:")
            self.block(s.otherwise, ind + 1, m)

    _Branch = _If

    def _For(self, s: ast.For, ind: int, m: Machine) -> None:
        """A `for` charges its work to the slice's budget ``W``, shared with the
        comprehensions (``_each``): the checker bounds each loop over a constant
        collection, this bounds them all together, and the loops over run-time values."""
        items = afsm.const_collection(s.collection)
        coll = self.em.value(items) if items is not None else self.expr(s.collection)
        work = _pass_work(s.body, self.g.def_costs)
        self.types.bind(self.target(s.var), self._variable_type(s.collection, items),
                        values=_int_values(items))
        self.em.line(ind, f"for {self.target(s.var)} in _each(W, {coll}, {work}, '`for`'):",
                     s.span)
        self.block(s.body, ind + 1, m)

    def _StartTimer(self, s: ast.StartTimer, ind: int, m: Machine) -> None:
        b, e = self.lay.timers[s.timer]
        duration = self.expr(s.slices)
        if not (isinstance(s.slices, (Const, ast.Literal)) and s.slices.value >= 1):
            duration = f"_duration({duration})"       # checked by the checker when constant
        self.em.line(ind, f"S[{b}] = t; S[{e}] = t + {duration}", s.span)

    def _StopTimer(self, s: ast.StopTimer, ind: int, m: Machine) -> None:
        self.em.line(ind, f"S[{self.lay.timers[s.timer][1]}] = -1", s.span)

    def _Trigger(self, s: ast.Trigger, ind: int, m: Machine) -> None:
        duration = dict(self.inst.monostables)[s.monostable]
        self.em.line(ind, f"S[{self.lay.monostables[s.monostable]}] = t + {self.expr(duration)}",
                     s.span)

    def _Log(self, s: ast.Log, ind: int, m: Machine) -> None:
        args = "".join(", " + self.expr(a) for a in s.args)
        self.em.line(ind, f"log(t, {self.inst.name!r}{args})", s.span)

    def _Goto(self, s: Goto, ind: int, m: Machine) -> None:
        self.goto(s, ind, m)

    def stored(self, value, type_: str, what: str) -> str:
        """Code for a value about to be kept (register, send, shared write, let) in a
        slot of type ``type_`` (``what`` names it): a value of type ``any`` in a typed
        slot is checked (and sized), an int in a float slot becomes a float, so a
        slot holds what its type says (_Types); an int is within limits.MAX_INT_BITS
        (``+`` and ``-`` do not check, the store does, inline), a string or collection
        within MAX_VALUE_LENGTH and the other value limits (``sized``)."""
        code, t = self.expr(value), self.types.of(value)
        if type_ != "any" and t != type_ and not (type_ == "float" and t == "int"):
            # an `any` value (or one the checker refused), checked at run time
            return f"_typed({code}, {type_!r}, {self.em.entry(what)})"
        if type_ == "float" and t == "int":
            if isinstance(value, (Const, ast.Literal)) and INT_MIN <= value.value <= INT_MAX:
                return self.em.value(float(value.value))
            return f"_flt({code})"
        if t == "int":
            if isinstance(value, (Const, ast.Literal)) and INT_MIN <= value.value <= INT_MAX \
                    or isinstance(value, (ast.Name, ast.SliceNow)):     # kept checked
                return code
            return f"(_v if {INT_MIN} <= (_v := {code}) <= {INT_MAX} else _overflow(_v))"
        if t in FIXED_SIZE_TYPES or isinstance(value, (ast.ListLit, ast.SetLit)) and all(
                self.types.of(item) in FIXED_SIZE_TYPES for item in value.items):
            return code           # a literal of numbers, bools, vectors: nothing to grow
        if isinstance(value, ast.Comprehension) and self.types.element(value) != "any":
            # no longer than its collection (``_each`` sized it), no nested collection
            return code
        if t == "list" and self.types.element(value) != "any" and \
                (self.types.length(value) or MAX_VALUE_LENGTH + 1) <= MAX_VALUE_LENGTH:
            return code           # a short list without a nested collection
        return f"_sized({code})"

    def block(self, stmts, ind: int, m: Machine) -> None:
        # A body may generate nothing (empty, or only a transition of a machine that
        # never waits); Python still needs a statement under the `if`.
        before = len(self.em.lines)
        self.code(stmts, ind, m)
        if len(self.em.lines) == before:
            self.em.line(ind, "pass")

    def goto(self, g: Goto, ind: int, m: Machine) -> None:
        pc, deadline = self.lay.machines[m.index]
        if pc < 0:
            return
        if g.target and m.states[g.target].kind == "delay":
            n = g.delay
            fixed = isinstance(n, (Const, ast.Literal)) and isinstance(n.value, int) and n.value >= 1
            delay = self.expr(n) if fixed else f"_wait({self.expr(n)})"
            self.em.line(ind, f"S[{pc}] = {g.target}; S[{deadline}] = t + {delay}", g.span)
        else:
            self.em.line(ind, f"S[{pc}] = {g.target}", g.span if g.target else None)

    # -- machines ----------------------------------------------------------
    def guard(self, m: Machine) -> str:
        head = m.states[0]
        if head.kind == "test":
            return self.truth(head.guard, "the condition of `whenever`")
        if head.kind == "start":
            return "t == 0"
        return f"t % {self.expr(head.guard)} == 0"

    def machine(self, m: Machine) -> None:
        em = self.em
        self.locals = dict(self.local_slots.get(m.index, {}))
        self.types = _Types(self)          # the locals of this machine
        pc, deadline = self.lay.machines[m.index]
        for name in m.locals:
            if name not in self.locals:
                self.locals[name] = f"l{len(self.locals)}_{name.replace('#', '_')}"
        head = m.states[0]
        kind = "on start" if m.kind == "start" else f"{m.kind} {afsm.text(head.guard)}"
        em.line(2, f"# machine {m.index}: {safe(kind)}")
        ind = 2
        if m.waits:
            em.line(2, f"pc = S[{pc}]")
            em.line(2, "if pc == 0:")
            ind = 3
        em.line(ind, f"if {self.guard(m)}:", head.span if head.kind == "test" else m.span,
                "(test)" if head.kind == "test" else "")
        self.block(m.states[1].code, ind + 1, m)
        for st in m.states[2:]:
            em.line(2, f"elif pc == {st.number}:  # state {st.number}: resume after "
                       f"{'wait' if st.kind == 'delay' else 'wait until'}, line {st.span.line}")
            if st.kind == "delay":
                em.line(3, f"if t >= S[{deadline}]:")
            else:
                em.line(3, f"if {self.truth(st.guard, 'the condition of `wait until`')}:",
                        st.guard.span, "(wait until)")
            self.block(st.code, 4, m)

    def allocate(self) -> None:
        lay, inst = self.lay, self.inst
        for p in inst.registers:
            lay.registers[p.name] = lay.slot(p.name)
        for p in inst.inputs:
            lay.inputs[p.name] = (lay.slot(p.name), lay.slot(f"received({p.name})"))
        for name in inst.timers:
            lay.timers[name] = (lay.slot(f"{name} started"), lay.slot(f"{name} expires"))
        for name, _ in inst.monostables:
            lay.monostables[name] = lay.slot(f"{name} active until")
        for m in inst.machines:
            if not m.waits:
                lay.machines.append((-1, -1))
                continue
            lay.machines.append((lay.slot(f"machine {m.index} state"),
                                 lay.slot(f"machine {m.index} resume slice")))
            # Locals of a machine that suspends must outlive the call.
            self.local_slots[m.index] = {n: f"S[{lay.slot(n)}]" for n in m.locals}

    def init(self, i: int) -> None:
        """``_init_<i>()``: the instance's initial state list."""
        em, lay = self.em, self.lay
        legend = ", ".join(f"{k} {what}" for k, what in enumerate(lay.legend))
        em.line(0, f"# S: {safe(legend)}")
        em.line(0, f"def _init_{i}():")
        em.line(1, f"S = [-1] * {lay.size}")
        if self.g.needs_budget(p.init for p in (*self.inst.registers, *self.inst.inputs)):
            em.line(1, f"W = [{MAX_LOOP_WORK}]  # work left to the comprehensions")
        for p in self.inst.registers:
            em.line(1, f"S[{lay.registers[p.name]}] = {self.initial(p)}", p.span)
        for p in self.inst.inputs:
            em.line(1, f"S[{lay.inputs[p.name][0]}] = {self.initial(p)}", p.span)
        for pc, _ in lay.machines:
            if pc >= 0:
                em.line(1, f"S[{pc}] = 0")
        em.line(1, "return S")
        em.line(0, "")

    def initial(self, p) -> str:
        """The initial value of a register or input: a float slot starts with a float
        (``= 1`` is ``1.0``), as it keeps one (``stored``)."""
        if p.init is None:
            return self.em.value(type_default(p.type))
        if p.type == "float" and self.types.of(p.init) == "int":
            return self.stored(p.init, "float", "")
        return self.expr(p.init)

    def make(self, i: int) -> None:
        """``_make_<i>(...)``: binds the buffers and returns ``run(t, sensors)``."""
        em = self.em
        arbiter = ", arb" if self.inst.name in self.g.learners else ""   # pcbl.runtime.arbiter
        em.line(0, f"def _make_{i}(S, OV, snd, SH, SHN, shw, log{arbiter}):")
        em.line(1, f"def run(t, sensors):  # {safe(self.inst.name)}")
        if self.g.needs_budget((*self.inst.machines, *self.inst.monostables)):
            em.line(2, f"W = [{MAX_LOOP_WORK}]  # work left to this slice's comprehensions")
        for m in self.inst.machines:
            self.machine(m)
        em.line(2, "return")
        em.line(1, "return run")
        em.line(0, "")


class _Generator:
    def __init__(self, program: AfsmProgram):
        self.program = program
        self.em = _Emitter()
        linked = program.linked
        self.shared = {name: i for i, name in enumerate(linked.shared)}
        self.shared_types = linked.shared_types
        self.shared_slot_types = {n: "any" if t == "float" and linked.shared.get(n).__class__
                                  is not float else t for n, t in linked.shared_types.items()}
        """The type a shared register always holds (_Types): a float one that starts
        with an int may hold one."""
        self.natives = linked.natives
        self.learners = {spec.name for spec in linked.learners}
        self.motor_outputs: dict[int, tuple[str, ...]] = {}
        """Output number -> the types of the motors it drives (checked at the send)."""
        self.typed_targets: dict[int, tuple[tuple[str, str], ...]] = {}
        """Output number -> (type, name) of the typed inputs it feeds (an `any` output
        is checked against them at the send)."""
        self.input_sources: dict[tuple[str, str], set[str]] = {}
        """(instance, input) -> the types of the outputs that feed it."""
        self.outputs: list[tuple[str, str]] = []
        self.sensing = sensing_defs(program.functions)
        """Defs that read sensors (directly or through other defs): they take the
        slice's ``sensors`` as their first argument."""
        self.def_costs = def_call_costs(linked.functions)
        self.budgeted = comprehension_defs(program.functions)
        """Defs with comprehensions (directly or in the defs they call): they take the
        caller's budget ``W`` (``_each``) as their first argument after ``sensors``."""
        self.comprehensions = 0
        """Comprehensions generated so far (their variables are numbered)."""
        self.initial = {inst.name: inst.initial for inst in linked.instances}
        self.element_types: dict[int, tuple[Any, str]] = {}
        """id of a constant collection -> (it, the type of its elements) (_element_type)."""
        self.specializations: dict[tuple[str, tuple[str, ...]], str] = {}
        """(def, the types of its parameters) -> the Python name of its specialization."""
        self.specialized_count: dict[str, int] = {}
        """def -> how many specializations it has (at most MAX_SPECIALIZATIONS)."""
        self.def_types: dict[tuple[str, tuple[str, ...]], tuple[str, str, int | None]] = {}
        """(def, the types of its parameters) -> the type of its result and of its
        elements (def_result)."""
        self.typed_keys: dict[str, int] = {}
        """def -> how many parameter types def_result has typed its body for (at most
        MAX_SPECIALIZATIONS, then once for ``any``: defs calling defs with permuted
        arguments would otherwise type bodies exponentially many times)."""
        self.const_elements: dict[int, tuple[Any, str]] = {}
        """id of a constant list -> (it, the type of all its elements) (const_element)."""
        self.pending: list[tuple[str, str, str, Span]] = []
        """Specializations to emit after the instances: (header, name, code, span)."""
        self.inlinable: dict[str, tuple[bool, bool]] = {}
        """def -> whether its calls may be written inline (no comprehension, no def
        call), with
        numbers as arguments (no index or field) (inlined)."""
        self.key_tables: dict[tuple[str, str | None], str] = {}
        """(sensor, field) -> the name of its table of keys by int index."""

    def motor_type(self, key: str) -> str:
        """The type of the motor with :func:`sim2d.robot.signal_key` ``key``."""
        robot = self.program.linked.robot
        name, fld = re.fullmatch(r"([^\[.]+)(?:\[.*\])?(?:\.([^.\]]+))?", key).groups()
        signal = robot.find("motor", name, fld) if robot is not None else None
        return signal.type if signal is not None else "any"

    def input_type(self, instance: str, port) -> str:
        """The type an input always holds (_Types): its own, but ``any`` for a float
        input that an output of another type feeds (it may hold an int)."""
        sources = self.input_sources.get((instance, port.name), set())
        return "any" if port.type == "float" and sources - {"float"} else port.type

    def function(self, name: str, span: Span) -> str:
        if name in self.program.functions:
            return f"_f_{name}"
        if name == ARBITER_CALL:
            return "arb"
        if name in self.natives:
            self.em.globals[f"_n_{name}"] = self.natives[name]
            return f"_n_{name}"
        if name in BUILTINS:
            self.em.globals[f"_b_{name}"] = BUILTINS[name].impl
            return f"_b_{name}"
        raise PCBLError([error(span, f"internal: unknown function `{name}`")])

    def needs_budget(self, nodes) -> bool:
        """Whether some statement or expression inside ``nodes`` runs a `for` or a
        comprehension."""
        return any(isinstance(node, (ast.Comprehension, ast.For))
                   or isinstance(node, ast.Call) and node.func in self.budgeted
                   for root in nodes for node in _expression_nodes(root))

    def _def_gen(self, name: str, types: tuple[str, ...]) -> _InstanceGen:
        """A generator of the body of def ``name`` whose parameters have these types."""
        params, _body = self.program.functions[name]
        gen = _InstanceGen(self, _EMPTY, Layout("<def>"))
        gen.locals = {p: f"p_{p}" for p in params}
        for p, t in zip(params, types):
            if t != "any":
                gen.types.bind_key(f"p_{p}", t)
        return gen

    def _def_header(self, name: str, python_name: str) -> str:
        params, _body = self.program.functions[name]
        names = ["sensors"] * (name in self.sensing) + ["W"] * (name in self.budgeted) \
            + ["p_" + p for p in params]
        return f"def {python_name}({', '.join(names)}):"

    def def_result(self, name: str, types: tuple[str, ...]) -> tuple[str, str, int | None]:
        """The type of what def ``name`` returns for parameters of these types, and
        where it is a list the type of its elements and its length: its body's
        (_Types), where it is one of :data:`SPECIALIZED` or a list, else ``any``.  Defs
        are not recursive (the checker), so this ends."""
        key = (name, types)
        if key not in self.def_types and self.typed_keys.get(name, 0) >= MAX_SPECIALIZATIONS:
            key = (name, ("any",) * len(types))   # what holds for any arguments (bounds the work)
        if key not in self.def_types:
            self.typed_keys[name] = self.typed_keys.get(name, 0) + 1
            body = self.program.functions[name][1]
            gen = self._def_gen(name, types)
            t = gen.types.of(body)
            if t == "list":
                gen.expr(body)            # the code, for the types of its comprehensions
                self.def_types[key] = (t, gen.types.element(body), gen.types.length(body))
            else:
                self.def_types[key] = (t if t in SPECIALIZED else "any", "any", None)
        return self.def_types[key]

    def const_element(self, value) -> str:
        """The type all elements of a constant list have (one of :data:`SPECIALIZED`),
        else ``any``."""
        if value.__class__ is not tuple:
            return "any"
        if id(value) not in self.const_elements:
            self.const_elements[id(value)] = (value, _one_type([value_type(v) for v in value]))
        return self.const_elements[id(value)][1]

    def specialized(self, name: str, types: tuple[str, ...]) -> str:
        """The Python name of def ``name`` for arguments of these types: a version of
        it generated with its parameters of those types (the typed code that instance
        code gets: plain operators, fields by position, sensor keys from tables), or
        the generic ``_f_<name>`` where no argument has a type of :data:`SPECIALIZED`
        (or the def has :data:`MAX_SPECIALIZATIONS` already).  Its name is
        ``_f_<n>_<name>``, which no def's ``_f_<name>`` is (a name does not begin with a
        digit), and it begins with ``_f_``, so a fault in it is located at the call."""
        key = (name, types)
        if all(t == "any" for t in types):
            return f"_f_{name}"
        if key not in self.specializations:
            if self.specialized_count.get(name, 0) >= MAX_SPECIALIZATIONS:
                return f"_f_{name}"
            self.specialized_count[name] = self.specialized_count.get(name, 0) + 1
            python_name = self.specializations[key] = f"_f_{len(self.specializations)}_{name}"
            body = self.program.functions[name][1]
            code = self._def_gen(name, types).expr(body)
            self.pending.append((self._def_header(name, python_name), code, body.span))
        return self.specializations[key]

    def inlined(self, name: str, types: tuple[str, ...], args: list[str]) -> str | None:
        """The body of def ``name`` written in place of its call, with arguments
        ``args`` of these types (:meth:`specialized`'s typed code), for a short def
        without comprehensions or def calls, called with variables, slots or literals
        (_INLINE_ARGUMENT), or elements read in range (_Types.fault_free): reading one
        again, or not at all, has no effect and cannot fault, so the call's value and
        faults are the same, located at the call's statement as a def's are.  None for
        other defs."""
        params, body = self.program.functions[name]
        if name not in self.inlinable:
            nodes = list(_expression_nodes(body))
            self.inlinable[name] = (
                # no comprehension, and no call of a def: the inlined code is made from
                # this body alone, so its size and the work are the body's
                not any(isinstance(node, ast.Comprehension) or isinstance(node, ast.Call)
                        and node.func in self.program.functions for node in nodes),
                not any(isinstance(node, (ast.Index, ast.Field)) for node in nodes))
        plain, unindexed = self.inlinable[name]
        if not plain or not unindexed and any(a[0] in "(0123456789" or a in _CONSTANT_NAMES
                                              for a in args):
            return None       # (a number indexed would be Python's SyntaxWarning)
        gen = _InstanceGen(self, _EMPTY, Layout("<def>"))
        gen.locals = dict(zip(params, args))
        for code, t in zip(args, types):
            if t != "any":
                gen.types.bind_key(code, t)
        code = gen.expr(body)
        return f"({code})" if len(code) <= MAX_INLINED else None

    def key_table(self, name: str, fld: str | None) -> str:
        """The name of a table of the keys of sensor ``name.fld`` by int index (an int
        index: ``True`` would find 1's key); an index not in it gets its key made
        (:class:`_KeyTable`)."""
        if (name, fld) not in self.key_tables:
            robot = self.program.linked.robot
            signal = robot.find("sensor", name, fld) if robot is not None else None
            indices = [i for i in (signal.indices or ()) if i.__class__ is int] \
                if signal is not None else []
            table = _KeyTable(name, fld, indices)
            self.key_tables[(name, fld)] = self.em.entry(table)
        return self.key_tables[(name, fld)]

    def defs(self) -> None:
        for name, (params, body) in self.program.functions.items():
            gen = self._def_gen(name, ("any",) * len(params))
            self.em.line(0, self._def_header(name, f"_f_{name}"))
            self.em.line(1, f"return {gen.expr(body)}", body.span)
            self.em.line(0, "")

    def specializations_code(self) -> None:
        """The specialized defs (:meth:`specialized`), made while generating the code
        that calls them (a specialization's own calls may add more)."""
        if self.pending:
            self.em.line(0, "# ---- defs specialized for the types of their arguments ----")
        while self.pending:
            header, code, span = self.pending.pop(0)
            self.em.line(0, header)
            self.em.line(1, f"return {code}", span)
            self.em.line(0, "")

    def generate(self) -> CompiledProgram:
        program, em = self.program, self.em
        em.line(0, f"# Generated by pcbl.compile.codegen from {safe(program.path)}; do not edit.")
        em.line(0, "")
        layouts = []
        for inst in program.instances:
            lay = Layout(inst.name)
            for p in inst.outputs:
                lay.outputs[p.name] = len(self.outputs)
                self.outputs.append((inst.name, p.name))
            layouts.append(lay)
        index = {o: k for k, o in enumerate(self.outputs)}
        ports = {(inst.name, p.name): p.type for inst in program.instances
                 for p in (*inst.inputs, *inst.outputs)}
        for ch in program.linked.channels:
            k = index[(ch.source, ch.output)]
            if isinstance(ch.target, MotorEnd):
                t = self.motor_type(ch.target.key)
                if t not in self.motor_outputs.get(k, ()):
                    self.motor_outputs[k] = (*self.motor_outputs.get(k, ()), t)
                continue
            end = (ch.target.instance, ch.target.port)
            self.input_sources.setdefault(end, set()).add(ports[(ch.source, ch.output)])
            if ports[end] != "any":
                target = (ports[end], f"{end[0]}.{end[1]}")
                if target not in self.typed_targets.get(k, ()):
                    self.typed_targets[k] = (*self.typed_targets.get(k, ()), target)
        self.defs()
        for i, (inst, lay) in enumerate(zip(program.instances, layouts)):
            gen = _InstanceGen(self, inst, lay)
            gen.allocate()
            em.line(0, f"# ---- {safe(inst.name)} ----", inst.span)
            gen.init(i)
            gen.make(i)
        self.specializations_code()
        source = "\n".join(em.lines) + "\n"
        filename = f"<pcbl {safe(program.path)}>"
        namespace = dict(em.globals)
        namespace.update(HELPERS)
        namespace["__builtins__"] = {}
        exec(compile(source, filename, "exec"), namespace)
        return CompiledProgram(program, source, filename, tuple(layouts), tuple(self.outputs),
                               tuple(self.shared), dict(em.spans), namespace)


_EMPTY = AfsmInstance("<def>", "<def>", None, (), (), (), (), (), (), ())

SPECIALIZED = frozenset({"bool", "int", "float", "vec2", "vec3"})
"""The argument types a def is specialized for, and the result types a call of a def
is known to have (_Types): the value types whose typed code is the operations'
fast path, bit for bit, or the same helper where PCBL refuses the operation."""
_CONSTANT_NAMES = ("True", "False", "None")
MAX_INLINED = 240
"""Characters of a def's code at most, for its calls to be written inline."""
_INLINE_ARGUMENT = re.compile(r"[A-Za-z_]\w*|S[H]?\[\d+\]|\(-\d+(\.\d+)?(e-?\d+)?\)"
                              r"|\d+(\.\d+)?(e-?\d+)?|'[^'\\]*'")
"""Arguments a def written inline may read any number of times: a variable, an
instance's slot or shared register, a number (``(-1.0)``) or a string."""
MAX_SPECIALIZATIONS = 16
"""Specializations of one def at most (the code stays within a few times the program's)."""


class _KeyTable(dict):
    """``sensor.NAME[i].FIELD``'s keys by int index: the :func:`sim2d.robot.signal_key`
    of each index, made once; an index not in the table gets its key made."""

    def __init__(self, name: str, fld: str | None, indices) -> None:
        super().__init__((i, signal_key(name, i, fld)) for i in indices)
        self.name, self.field = name, fld

    def __missing__(self, index) -> str:
        return signal_key(self.name, index, self.field)

    def __repr__(self) -> str:
        return f"_KeyTable({self.name!r}, {self.field!r})"


_SIMPLE = re.compile(r"[A-Za-z_]\w*(\[(\d+|'[^'\\]*')\])*")
"""Generated code that reads a name or a slot (``p_x``, ``S[3]``, ``sensors['leg[1].x']``):
no effect and cheap, so it may be read twice."""


_CHEAP_INT = re.compile(r"\d+|[A-Za-z_]\w*|\((\d+|[A-Za-z_]\w*) [-+] \d+\)")
"""Generated code of an int that may be read three times: a literal, a variable, a
variable plus or minus a literal (``(c3_i - 1)``: ints do not fault on ``+``)."""


_CHECKED = {"+": "_add", "-": "_sub", "*": "_mul", "/": "_div", "%": "_mod", "**": "_pow",
            "<": "_lt", "<=": "_le", ">": "_gt", ">=": "_ge", "in": "_in"}
"""The helper of each binary operator for operands of type ``any``."""


def sensing_defs(functions: dict) -> set[str]:
    """The defs (name -> (params, body)) that read a sensor, in their body or through
    the defs they call."""
    return _defs_reaching(functions, lambda node: isinstance(node, ast.SensorRef))


def comprehension_defs(functions: dict) -> set[str]:
    """The defs (name -> (params, body)) that run a comprehension, in their body or
    through the defs they call."""
    return _defs_reaching(functions, lambda node: isinstance(node, ast.Comprehension))


def _defs_reaching(functions: dict, wanted: Callable[[Any], bool]) -> set[str]:
    """The defs whose body has a node that is ``wanted``, or that call such a def
    (directly or through others): the closure over the call graph."""
    calls: dict[str, set[str]] = {}
    found: set[str] = set()
    for name, (_params, body) in functions.items():
        calls[name] = set()
        for node in _expression_nodes(body):
            if wanted(node):
                found.add(name)
            elif isinstance(node, ast.Call) and node.func in functions:
                calls[name].add(node.func)
    grown = True
    while grown:
        more = {n for n, called in calls.items() if n not in found and called & found}
        found |= more
        grown = bool(more)
    return found


def _pass_work(body, costs: dict[str, int]) -> int:
    """The work of one pass through a `for` body (limits.MAX_LOOP_WORK): 1, plus the
    def calls it makes (``costs``: def_call_costs), but for those in nested loops and
    comprehensions, which charge their own work when they run."""
    work, stack = 1, list(body)
    while stack:
        node = stack.pop()
        if isinstance(node, tuple):
            stack.extend(node)
        elif isinstance(node, (ast.For, ast.Comprehension)):
            stack.append(node.collection)
        elif dataclasses.is_dataclass(node) and not isinstance(node, Const):
            if isinstance(node, ast.Call):
                work += costs.get(node.func, 0)
            stack.extend(sub_nodes(node))
    return work


def _expression_nodes(root):
    """Every AST/IR node inside ``root`` (any tree of dataclasses and tuples), but not
    inside folded constants."""
    stack = [root]
    while stack:
        node = stack.pop()
        if isinstance(node, tuple):
            stack.extend(node)
            continue
        if isinstance(node, Const) or not dataclasses.is_dataclass(node):
            continue
        yield node
        stack.extend(sub_nodes(node))


def generate(program: AfsmProgram) -> CompiledProgram:
    """Python code for every instance of ``program``, compiled once."""
    return _Generator(program).generate()
