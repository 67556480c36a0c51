"""Code generation: each AFSM state becomes Python code, generated from the AST.

PCBL.md section 4: "Code generation turns each state into a Python function (generated
from the AST, never from user text), so the scheduler loop only dispatches."

Every instance gets one generated function ``run(t, sensors)`` that runs all its rule
machines for slice ``t`` inline (one Python call per instance per slice).  Its state
lives in a per-instance list ``S`` (registers, input values and delivery stamps, timer
and monostable deadlines, machine states, locals kept across waits), read and written
with constant indices.  The layout makes the predicates of section 3 single compares:
``received(i)`` is ``S[r] == t``, ``expired(x)`` is ``S[e] == t``, ``running(x)`` is
``S[b] < t < S[e]``, ``active(m)`` is ``t < S[m]``.

User names never become Python names: registers and inputs are list slots, locals are
``l<n>_<name>``, defs ``_f_<name>``, built-ins ``_b_<name>`` and natives ``_n_<name>``
bound from tables, constants folded to ``repr`` literals or ``_k<n>`` table entries.
The module runs with an empty ``__builtins__`` plus the few helpers it needs.

Each generated line is one PCBL statement (or condition); :attr:`CompiledProgram.spans`
maps line numbers back to ``.pcbl`` spans, so the runtime locates a fault from the
traceback's line number at no cost while nothing fails.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from pcbl.compile import afsm
from pcbl.lang import ast
from pcbl.lang.visitor import Visitor
from pcbl.compile.afsm import AfsmInstance, AfsmProgram, Branch, Const, Goto, Local, Machine
from pcbl.lang.learner_spec import ARBITER_CALL
from pcbl.core.limits import MAX_INT_BITS, MAX_VALUE_LENGTH
from pcbl.lang.model import MotorEnd
from pcbl.core.source import PCBLError, Span, error
from pcbl.core.values import ValueTooLarge, Vec, is_finite, type_name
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
        return f"{self.g.function(e.func, e.span)}({', '.join(self.expr(a) for a in e.args)})"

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
            value = self.stored(s.value, self.port_types[s.name])
            self.em.line(ind, f"S[{self.lay.registers[s.name]}] = {value}", s.span)
        else:
            k = self.g.shared[s.name]
            value = self.stored(s.value, self.g.shared_types.get(s.name, "any"))
            self.em.line(ind, f"SHN[{k}] = {value}; shw({k})", s.span)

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
        self.em.line(ind, f"S[{b}] = t; S[{e}] = t + {self.expr(s.slices)}", s.span)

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

    def defs(self) -> None:
        for name, (params, body) in self.program.functions.items():
            gen = _InstanceGen(self, _EMPTY, Layout("<def>"))
            gen.locals = {p: f"p_{p}" for p in params}
            self.em.line(0, f"def _f_{name}({', '.join('p_' + p for p in params)}):")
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
    """A value sent on a channel to a motor must be finite (PCBL.md: a fault)."""
    if not is_finite(value):
        raise ValueError(f"non-finite value {value!r} sent to a motor")
    return value


# Types whose values cannot grow fast: ints grow only through `*` and `**`, which
# check their results; `+` adds at most one bit per operation.
_FIXED_SIZE_TYPES = frozenset({"bool", "int", "float", "vec2", "vec3", "transform"})
_INT_LIMIT = 1 << (MAX_INT_BITS - 1)


def _is_float_literal(e) -> bool:
    return isinstance(e, (Const, ast.Literal)) and isinstance(e.value, float)


def _overflow(value):
    if value.__class__ is int and not -_INT_LIMIT <= value < _INT_LIMIT:
        raise ValueTooLarge(f"integer overflow: the result has more than {MAX_INT_BITS} bits")
    return value


def _mul(a, b):
    return _overflow(a * b)


def _pow(a, b):
    # Refuse before computing: 2 ** 10**9 would take minutes to produce.
    if a.__class__ is int and b.__class__ is int and b > 0 and a.bit_length() * b > MAX_INT_BITS:
        raise ValueTooLarge(f"integer overflow: the result has more than {MAX_INT_BITS} bits")
    return a ** b


def _sized(value):
    """A value to keep (type ``any``, ``str``, ``list``, ``map``): ints within
    MAX_INT_BITS, collections and strings within MAX_VALUE_LENGTH; the runtime
    reports either as a fault of the instance."""
    cls = value.__class__
    if cls is int:
        return _overflow(value)
    if cls in (str, tuple, dict, frozenset) and len(value) > MAX_VALUE_LENGTH:
        raise ValueTooLarge(f"a {type_name(value)} of {len(value)} elements is longer "
                            f"than {MAX_VALUE_LENGTH}")
    return value


def _wait(n):
    if n < 1:
        raise ValueError(f"wait needs at least 1 slice, got {n!r}")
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
    "_fin": _fin, "_wait": _wait, "_mul": _mul, "_pow": _pow, "_sized": _sized, "_field": _field, "_items": _items, "_skey": signal_key,
    "tuple": tuple, "range": range, "frozenset": frozenset,
}


def generate(program: AfsmProgram) -> CompiledProgram:
    """Python code for every instance of ``program``, compiled once."""
    return _Generator(program).generate()
