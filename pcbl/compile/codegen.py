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
plus the few helpers it needs.

A list comprehension is a Python list comprehension made a tuple; its collection goes
through ``_each``, which charges its work to ``W``, the budget (limits.MAX_LOOP_WORK)
of the comprehensions an instance runs in one slice: a list made afresh by each ``run``
that has comprehensions, and passed on to the defs that have some.

Each generated line is one PCBL statement (or condition); :attr:`CompiledProgram.spans`
maps line numbers back to ``.pcbl`` spans, so the runtime locates a fault from the
traceback's line number at no cost while nothing fails.
"""
from __future__ import annotations

import dataclasses
import math
from itertools import chain
from dataclasses import dataclass, field
from typing import Any, Callable

from pcbl.compile import afsm
from pcbl.compile.afsm import AfsmInstance, AfsmProgram, Branch, Const, Goto, Local, Machine
from pcbl.core.limits import (MAX_INT_BITS, MAX_LOOP_WORK, MAX_VALUE_DEPTH, MAX_VALUE_ELEMENTS,
                              MAX_VALUE_LENGTH)
from pcbl.core.source import PCBLError, Span, error
from pcbl.core.values import BadIndex, ValueTooLarge, Vec, is_finite, type_name
from pcbl.lang import ast
from pcbl.lang.behaviors import comprehension_work, def_call_costs, sub_nodes
from pcbl.lang.learner_spec import ARBITER_CALL
from pcbl.lang.model import MotorEnd
from pcbl.lang.typecheck import NO_KEY, part_type
from pcbl.lang.visitor import Visitor
from sim2d.robot import signal_key

_FIELDS = {"x": 0, "y": 1, "z": 2}


def type_default(type_name: str):
    """The value of an input or register of this type that has no declared default."""
    from pcbl.core.builtins import Transform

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
        key = (type(v).__name__, repr(v))
        if key not in self._values:
            name = f"_k{len(self._values)}"
            self._values[key] = name
            self.globals[name] = v
        return self._values[key]


class _InstanceGen(Visitor):
    """Generates ``_init_<i>`` and ``_make_<i>`` of one instance."""

    def __init__(self, gen: "_Generator", inst: AfsmInstance, layout: Layout):
        self.g, self.em, self.inst, self.lay = gen, gen.em, inst, layout
        self.port_types = {p.name: p.type for p in (*inst.outputs, *inst.registers)}
        self.locals: dict[str, str] = {}
        self.local_slots: dict[int, dict[str, str]] = {}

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
        return f"sensors[_skey({e.name!r}, {self.expr(e.index)}, {e.field!r})]"

    def _Unary(self, e: ast.Unary) -> str:
        return f"(not {self.expr(e.operand)})" if e.op == "not" else f"(-{self.expr(e.operand)})"

    def _Binary(self, e: ast.Binary) -> str:
        left, right = self.expr(e.left), self.expr(e.right)
        # Integer `*` and `**` can grow without bound (limits.MAX_INT_BITS); a float
        # literal on either side (gains, the common case) cannot make an int.
        if e.op == "**":
            return f"_pow({left}, {right})"
        if e.op == "*" and not (_is_float_literal(e.left) or _is_float_literal(e.right)):
            return f"_mul({left}, {right})"
        return f"({left} {e.op} {right})"

    def _Conditional(self, e: ast.Conditional) -> str:
        return f"({self.expr(e.then)} if {self.expr(e.cond)} else {self.expr(e.otherwise)})"

    def _Call(self, e: ast.Call) -> str:
        args = [self.expr(a) for a in e.args]
        if e.func in self.g.budgeted:       # a def with comprehensions: the slice's budget
            args.insert(0, "W")
        if e.func in self.g.sensing:        # a def that reads this slice's sensors
            args.insert(0, "sensors")
        return f"{self.g.function(e.func, e.span)}({', '.join(args)})"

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
        return f"{self.expr(e.obj)}[{self.expr(e.index)}]"

    def _Field(self, e: ast.Field) -> str:
        if e.name in _FIELDS:
            return f"{self.expr(e.obj)}[{_FIELDS[e.name]}]"
        return f"_field({self.expr(e.obj)}, {e.name!r})"

    def _ListLit(self, e: ast.ListLit) -> str:
        return "(" + "".join(self.expr(a) + ", " for a in e.items) + ")"

    def _SetLit(self, e: ast.SetLit) -> str:
        return "frozenset((" + "".join(self.expr(a) + ", " for a in e.items) + "))"

    def _MapLit(self, e: ast.MapLit) -> str:
        return "{" + ", ".join(f"{self.expr(k)}: {self.expr(v)}" for k, v in e.items) + "}"

    def _RangeLit(self, e: ast.RangeLit) -> str:
        return f"tuple(range({self.expr(e.lo)}, {self.expr(e.hi)} + 1))"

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
        self.locals[e.var] = var
        try:
            element = self.expr(e.element)
            cond = "" if e.cond is None else f" if {self.expr(e.cond)}"
        finally:
            if outer is None:
                del self.locals[e.var]
            else:
                self.locals[e.var] = outer
        return f"tuple([{element} for {var} in {source}{cond}])"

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
        value = self.stored(s.value, self.port_types[s.port])
        if k in self.g.motor_outputs:
            value = f"_fin({value})"
        self.em.line(ind, f"OV[{k}] = {value}; snd({k})", s.span)

    def _Assign(self, s: ast.Assign, ind: int, m: Machine) -> None:
        if s.name in self.lay.registers:
            slot, t = f"S[{self.lay.registers[s.name]}]", self.port_types[s.name]
            initial = self.g.initial[self.inst.name].get(s.name)
            value = self.update(slot, s, t, initial) if s.path else self.stored(s.value, t)
            self.em.line(ind, f"{slot} = {value}", s.span)
        else:
            k = self.g.shared[s.name]
            t = self.g.shared_types.get(s.name, "any")
            initial = self.g.program.linked.shared.get(s.name)
            value = self.update(f"SH[{k}]", s, t, initial) if s.path else self.stored(s.value, t)
            self.em.line(ind, f"SHN[{k}] = {value}; shw({k})", s.span)

    def update(self, whole: str, s: ast.Assign, t: str, initial) -> str:
        """``r[i].x = v``: the new value of ``r`` (``_upd``), with the part's type as
        the checker found it (typecheck.part_type): an int into a float part becomes
        a float, as an int initial value of a float register does."""
        kinds, keys, samples = "", [], (initial,)
        whole_type = t
        for step in s.path:
            whole_type = t
            if isinstance(step, str):
                kinds, key = kinds + "f", str(_FIELDS[step])
            else:
                kinds, key = kinds + "i", self.expr(step)
            keys.append(key)
            if isinstance(step, str):
                t, samples, _, _ = part_type(t, samples, step)
            else:     # the same key as the checker's: a literal or a named constant
                known = isinstance(step, ast.Literal) or isinstance(step, Const) and step.name
                t, samples, _, _ = part_type(t, samples, None, step.value if known else NO_KEY)
        value = self.stored(s.value, t)
        if t == "float" and whole_type not in ("vec2", "vec3") and not _is_float_literal(s.value):
            number = s.value.value if isinstance(s.value, (Const, ast.Literal)) else None
            value = (self.em.value(float(number)) if number.__class__ is int
                     else f"_flt({value})")
        return f"_upd({whole}, {kinds!r}, ({''.join(k + ', ' for k in keys)}), {value})"

    def _Let(self, s: ast.Let, ind: int, m: Machine) -> None:
        self.em.line(ind, f"{self.target(s.name)} = {self.stored(s.value, 'any')}", s.span)

    def _If(self, s: ast.If | Branch, ind: int, m: Machine) -> None:
        arms = s.branches if isinstance(s, ast.If) else s.arms
        for i, (c, body) in enumerate(arms):
            self.em.line(ind, f"{'if' if i == 0 else 'elif'} {self.expr(c)}:", c.span)
            self.block(body, ind + 1, m)
        if s.otherwise:
            self.em.line(ind, "else:")
            self.block(s.otherwise, ind + 1, m)

    _Branch = _If

    def _For(self, s: ast.For, ind: int, m: Machine) -> None:
        items = afsm.const_collection(s.collection)
        coll = self.em.value(items) if items is not None else f"_items({self.expr(s.collection)})"
        self.em.line(ind, f"for {self.target(s.var)} in {coll}:", s.span)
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

    def stored(self, value, type_: str) -> str:
        """Code for a value about to be kept (register, send, shared write, let): sized
        by limits.MAX_INT_BITS / MAX_VALUE_LENGTH unless its type cannot grow."""
        code = self.expr(value)
        return code if type_ in _FIXED_SIZE_TYPES else f"_sized({code})"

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
            return self.expr(head.guard)
        if head.kind == "start":
            return "t == 0"
        return f"t % {self.expr(head.guard)} == 0"

    def machine(self, m: Machine) -> None:
        em = self.em
        self.locals = dict(self.local_slots.get(m.index, {}))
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
                em.line(3, f"if {self.expr(st.guard)}:", st.guard.span, "(wait until)")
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
            value = self.expr(p.init) if p.init is not None else em.value(type_default(p.type))
            em.line(1, f"S[{lay.registers[p.name]}] = {value}", p.span)
        for p in self.inst.inputs:
            value = self.expr(p.init) if p.init is not None else em.value(type_default(p.type))
            em.line(1, f"S[{lay.inputs[p.name][0]}] = {value}", p.span)
        for pc, _ in lay.machines:
            if pc >= 0:
                em.line(1, f"S[{pc}] = 0")
        em.line(1, "return S")
        em.line(0, "")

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
        self.natives = linked.natives
        self.learners = {spec.name for spec in linked.learners}
        self.motor_outputs: set[int] = set()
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

    def function(self, name: str, span: Span) -> str:
        from pcbl.core.builtins import BUILTINS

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
        """Whether some expression inside ``nodes`` runs a comprehension."""
        return any(isinstance(node, ast.Comprehension)
                   or isinstance(node, ast.Call) and node.func in self.budgeted
                   for root in nodes for node in _expression_nodes(root))

    def defs(self) -> None:
        for name, (params, body) in self.program.functions.items():
            gen = _InstanceGen(self, _EMPTY, Layout("<def>"))
            gen.locals = {p: f"p_{p}" for p in params}
            names = ["sensors"] * (name in self.sensing) + ["W"] * (name in self.budgeted) \
                + ["p_" + p for p in params]
            self.em.line(0, f"def _f_{name}({', '.join(names)}):")
            self.em.line(1, f"return {gen.expr(body)}", body.span)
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
        for ch in program.linked.channels:
            if isinstance(ch.target, MotorEnd):
                self.motor_outputs.add(index[(ch.source, ch.output)])
        self.defs()
        for i, (inst, lay) in enumerate(zip(program.instances, layouts)):
            gen = _InstanceGen(self, inst, lay)
            gen.allocate()
            em.line(0, f"# ---- {safe(inst.name)} ----", inst.span)
            gen.init(i)
            gen.make(i)
        source = "\n".join(em.lines) + "\n"
        filename = f"<pcbl {safe(program.path)}>"
        namespace = dict(em.globals)
        namespace.update(_HELPERS)
        namespace["__builtins__"] = {}
        exec(compile(source, filename, "exec"), namespace)
        return CompiledProgram(program, source, filename, tuple(layouts), tuple(self.outputs),
                               tuple(self.shared), dict(em.spans), namespace)


_EMPTY = AfsmInstance("<def>", "<def>", None, (), (), (), (), (), (), ())


def _fin(value):
    """A value sent on a channel to a motor must be finite (docs/language.md section 8: a fault)."""
    if not is_finite(value):
        raise ValueError(f"non-finite value {value!r} sent to a motor")
    return value


# Types whose values cannot grow fast: ints grow only through `*` and `**`, which
# check their results; `+` adds at most one bit per operation.
_FIXED_SIZE_TYPES = frozenset({"bool", "int", "float", "vec2", "vec3", "transform"})
_INT_LIMIT = 1 << (MAX_INT_BITS - 1)
_OVERFLOW = (f"integer overflow: the result is outside the {MAX_INT_BITS}-bit range "
             f"(-2**{MAX_INT_BITS - 1} .. 2**{MAX_INT_BITS - 1} - 1)")


def _is_float_literal(e) -> bool:
    return isinstance(e, (Const, ast.Literal)) and isinstance(e.value, float)


def _overflow(value):
    if value.__class__ is int and not -_INT_LIMIT <= value < _INT_LIMIT:
        raise ValueTooLarge(_OVERFLOW)
    return value


def _mul(a, b):
    return _overflow(a * b)


def _pow(a, b):
    if a.__class__ is int and b.__class__ is int and b > 0:
        # |a| >= 2 ** (bits - 1), so a ** b has at least (bits - 1) * b + 1 bits: refuse
        # that before computing (2 ** 10**9 would take minutes); anything below is at most
        # twice MAX_INT_BITS wide, cheap to compute and check exactly.
        if (a.bit_length() - 1) * b >= MAX_INT_BITS:
            raise ValueTooLarge(_OVERFLOW)
        return _overflow(a ** b)
    return a ** b


_NESTING = (tuple, dict, frozenset)      # the classes of lists, maps and sets (not Vec)


def _sized(value):
    """A value to keep (type ``any``, ``str``, ``list``, ``map``): ints within
    MAX_INT_BITS, collections and strings within MAX_VALUE_LENGTH, collections within
    MAX_VALUE_DEPTH and MAX_VALUE_ELEMENTS; the runtime reports each as a fault of the
    instance."""
    cls = value.__class__
    if cls is int:
        return _overflow(value)
    if cls in (str, tuple, dict, frozenset) and len(value) > MAX_VALUE_LENGTH:
        raise ValueTooLarge(f"a {type_name(value)} of {len(value)} elements is longer "
                            f"than {MAX_VALUE_LENGTH}")
    if cls in _NESTING and any(item.__class__ in _NESTING for item in _items_of(value)):
        _check_nesting(value)
    return value


def _items_of(value):
    """The parts of a list or set, the keys and values of a map (without copying)."""
    return chain(value, value.values()) if value.__class__ is dict else value


def _check_nesting(value) -> None:
    """Fault a collection deeper than MAX_VALUE_DEPTH or with more than
    MAX_VALUE_ELEMENTS elements in all.  Each part is measured once (by identity), so
    a value that shares its parts (``[r, r]``) costs its memory, not its printed size."""
    measured: dict[int, tuple[int, int]] = {}      # id -> (depth, elements in all)
    stack = [(value, 1, False)]                    # (part, its level, children measured)
    while stack:
        node, level, children_done = stack.pop()
        if id(node) in measured:
            continue
        items = _items_of(node)
        if not children_done:
            if level > MAX_VALUE_DEPTH:
                raise ValueTooLarge(f"a {type_name(value)} nested more than "
                                    f"{MAX_VALUE_DEPTH} deep")
            stack.append((node, level, True))
            for item in items:
                if item.__class__ in _NESTING and id(item) not in measured:
                    stack.append((item, level + 1, False))
            continue
        depth, elements = 1, len(node)
        for item in items:
            if item.__class__ in _NESTING:
                d, n = measured[id(item)]
                depth, elements = max(depth, d + 1), elements + n
        if depth > MAX_VALUE_DEPTH:
            raise ValueTooLarge(f"a {type_name(value)} nested more than {MAX_VALUE_DEPTH} deep")
        if elements > MAX_VALUE_ELEMENTS:
            raise ValueTooLarge(f"a {type_name(value)} of more than {MAX_VALUE_ELEMENTS} "
                                f"elements in all its levels")
        measured[id(node)] = (depth, elements)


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


def _each(W, value, work: int) -> tuple:
    """The elements of a comprehension's collection, in the order of `for` (a list's,
    a map's keys, a set sorted), once ``len * work`` is charged to the budget ``W``: a
    fault, before anything is computed, over limits.MAX_VALUE_LENGTH elements or when
    the comprehensions of the instance would do more than limits.MAX_LOOP_WORK work in
    the slice."""
    cls = value.__class__
    if cls is not tuple and cls is not dict and cls is not frozenset:
        what = "nothing (no value yet)" if value is None else f"a {type_name(value)}"
        raise TypeError(f"a comprehension iterates over a list, a set or a map, not {what}")
    _charge(W, len(value), work)
    return value if cls is tuple else afsm.iteration_items(value)


def _each_range(W, lo, hi, work: int) -> tuple:
    """``lo..hi`` for a comprehension, charged (as ``_each``) before it is built."""
    if lo.__class__ is not int or hi.__class__ is not int:
        raise TypeError(f"range bounds must be ints, got {type_name(lo)} and {type_name(hi)}")
    _charge(W, max(0, hi - lo + 1), work)
    return tuple(range(lo, hi + 1))


def _charge(W, n: int, work: int) -> None:
    if n > MAX_VALUE_LENGTH:
        raise ValueTooLarge(f"a comprehension over {n} elements: more than "
                            f"{MAX_VALUE_LENGTH}")
    W[0] -= n * work
    if W[0] < 0:
        raise ValueTooLarge(f"the comprehensions of this slice would make more than "
                            f"{MAX_LOOP_WORK} steps of work (this one: {n} elements"
                            + (f", each calling defs {work - 1} times)" if work > 1 else ")"))


def _flt(value):
    """An int kept in a float part of a value (``gains[i] = 1``) becomes a float."""
    return float(value) if value.__class__ is int else value


def _upd(whole, kinds: str, keys: tuple, value):
    """``whole`` with the part at ``keys`` replaced by ``value`` (``r[i].x = v``): a new
    list, map or vector at each level, as values are never changed in place.  ``kinds``
    has one letter per key: ``i`` an index (or map key), ``f`` a field (0, 1, 2 for
    .x .y .z).  A list index must be in range, a map key on the way must exist, and a
    map that gains a key stays within limits.MAX_VALUE_LENGTH."""
    parts = [whole]
    for kind, key in zip(kinds[:-1], keys):
        parts.append(_part(parts[-1], kind, key))
    for part, kind, key in zip(reversed(parts), reversed(kinds), reversed(keys)):
        value = _with(part, kind, key, value)
    return value


def _part(whole, kind: str, key):
    if whole.__class__ is dict and kind == "i":
        return whole[_map_key(key)]
    return whole[_position(whole, kind, key)]


def _with(whole, kind: str, key, value):
    cls = whole.__class__
    if cls is dict and kind == "i":
        new = dict(whole)
        new[_map_key(key)] = value
        if len(new) > MAX_VALUE_LENGTH:
            raise ValueTooLarge(f"a map of {len(new)} elements is longer than {MAX_VALUE_LENGTH}")
        return new
    k = _position(whole, kind, key)
    if cls is Vec:
        if value.__class__ not in (int, float):
            raise TypeError(f"a vector component must be a number, got {type_name(value)}")
        return Vec(*whole[:k], value, *whole[k + 1:])
    return whole[:k] + (value,) + whole[k + 1:]


def _position(whole, kind: str, key) -> int:
    """The checked position of a list index or vector field in ``whole``."""
    cls = whole.__class__
    if kind == "f":
        if cls is Vec and key < len(whole):
            return key
        raise TypeError(f"a {type_name(whole)} has no field `{'xyz'[key]}`")
    if cls is not tuple and cls is not Vec:
        kind = type_name(whole)
        what = "a character of a str" if cls is str else \
            "part of an unset value" if whole is None else \
            ("part of an " if kind[0] in "aeiou" else "part of a ") + kind
        raise TypeError(f"cannot update {what}")
    if key.__class__ is not int:
        raise TypeError(f"an index must be an int, got {type_name(key)}")
    if not 0 <= key < len(whole):
        size = f"0..{len(whole) - 1}" if whole else "the list is empty"
        raise BadIndex(f"index {key} is out of range ({size}; lists are 0-based)"
                       if cls is tuple else f"index {key} is out of range for a "
                       f"vec{len(whole)} ({size})")
    return key


def _map_key(key):
    try:
        hash(key)
    except TypeError:
        raise TypeError(f"a {type_name(key)} cannot be a map key") from None
    return key


def _wait(n):
    if not n >= 1:            # `not >=`: NaN fails it too
        raise ValueError(f"wait needs at least 1 slice, got {n!r}")
    return n


def _duration(n):
    """A run-time timer duration: at least 1 slice, as the checker asks of a constant
    one (0, a negative number or NaN would make a timer that never runs)."""
    if not n >= 1:
        raise ValueError(f"the duration of `start` must be at least 1 slice, got {n!r}")
    return n


def _field(value, name: str):
    """``value.name`` for a field other than x, y, z (only on an ``any`` value): an
    entry of a map, never a Python attribute."""
    if isinstance(value, dict) and name in value:
        return value[name]
    raise TypeError(f"a {type_name(value)} has no field `{name}`")


def _items(value) -> tuple:
    return afsm.iteration_items(value)


_HELPERS: dict[str, Callable] = {
    "_fin": _fin, "_wait": _wait, "_duration": _duration, "_mul": _mul, "_pow": _pow, "_sized": _sized, "_field": _field, "_items": _items, "_skey": signal_key,
    "_upd": _upd, "_flt": _flt, "_each": _each, "_each_range": _each_range,
    "tuple": tuple, "range": range, "frozenset": frozenset,
}


def generate(program: AfsmProgram) -> CompiledProgram:
    """Python code for every instance of ``program``, compiled once."""
    return _Generator(program).generate()
