"""The AFSM intermediate representation: each rule of each instance as a machine.

Each rule becomes one machine: a test state for its condition and one state per body
segment between waits; a behavior is the product of its rule machines plus its
registers, timers and monostables; the wiring becomes channel tables with priorities,
suppression and inhibition timers.

:func:`lower` turns a checked :class:`pcbl.lang.model.LinkedProgram` into an
:class:`AfsmProgram`:

- names are resolved once here: constants and replication variables become
  :class:`Const` nodes (folded values), ``let`` and ``for`` bindings become
  :class:`Local` nodes with a name unique in their rule (so code moved across a wait
  still means the same thing);
- a rule body is cut at each ``wait`` by a CPS-like transform: the statements up to a
  wait form a segment ending in a :class:`Goto` to the state of the rest; a wait inside
  an ``if`` makes the ``if`` a :class:`Branch` whose arms each end in a transition, with
  the code after the ``if`` copied into each arm (a ``for`` cannot hold a wait: the
  checker rejects it, a loop runs within one slice).

:func:`dump` prints the result as stable text (``pcbl compile --emit afsm``).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from pcbl.core.source import NO_SPAN, PCBLError, Span, error
from pcbl.core.values import format_value, string_literal, type_name
from pcbl.lang import ast
from pcbl.lang.compiled_size import waits
from pcbl.lang.model import Channel, Inhibition, InputEnd, LinkedProgram, MotorEnd
from pcbl.lang.visitor import Visitor


def _span() -> Span:
    return field(default=NO_SPAN, compare=False, repr=False)


# ----------------------------------------------------------------------------
# IR nodes added to the AST's expressions and statements
# ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Const:
    """A value known at compile time: a folded constant or replication variable."""

    value: Any
    name: str | None = None
    """The name it was written as (for dumps), or None for a computed value."""
    span: Span = _span()


@dataclass(frozen=True)
class Local:
    """A ``let`` or ``for`` binding; ``id`` is unique within its rule (``x``, ``x#2``)."""

    id: str
    span: Span = _span()


@dataclass(frozen=True)
class Goto:
    """End of a segment: go to state ``target`` of the same machine.

    ``target`` 0 means the body completed (back to the test state, condition tested
    again from the next slice on).  ``delay`` is the ``wait N`` expression when the
    target state resumes N slices later; a target of kind ``until`` resumes in the
    first later slice where its guard holds."""

    target: int
    delay: Any = None
    span: Span = _span()


@dataclass(frozen=True)
class Branch:
    """An ``if`` holding a wait: every arm ends in a transition."""

    arms: tuple[tuple[Any, tuple], ...]
    otherwise: tuple
    span: Span = _span()


#: A segment's code: wait-free AST statements, then a final Goto or Branch.
Code = tuple


@dataclass(frozen=True)
class State:
    """One state of a rule machine.

    ``kind``: ``test`` (state 0 of a whenever rule: ``guard`` is its condition),
    ``start`` / ``every`` (state 0 of an ``on start`` / ``every N`` rule, no test),
    ``body`` (state 1: the first segment, entered from state 0 in the same slice),
    ``delay`` (entered after ``wait N``), ``until`` (``guard`` is the wait condition).
    """

    number: int
    kind: str
    guard: Any = None
    code: Code = ()
    span: Span = _span()


@dataclass(frozen=True)
class Machine:
    """The machine of one rule; ``states[0]`` is its test (or idle) state."""

    index: int
    """Position of the rule in its behavior (declaration order, from 0)."""
    kind: str
    """``start``, ``every`` or ``whenever``."""
    states: tuple[State, ...]
    locals: tuple[str, ...] = ()
    """Unique names of the rule's let/for bindings."""
    span: Span = _span()

    @property
    def waits(self) -> bool:
        """True when the machine has states beyond test and body (it can suspend)."""
        return len(self.states) > 2


@dataclass(frozen=True)
class Port:
    """An input, output or register of an instance, with its resolved type."""

    name: str
    type: str
    init: Any = None
    """Default (input) or initial value (register) expression, folded; None if absent."""
    combine: str = "last"
    span: Span = _span()


@dataclass(frozen=True)
class AfsmInstance:
    name: str
    behavior: str
    layer: str | None
    bindings: tuple[tuple[str, Any], ...]
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]
    registers: tuple[Port, ...]
    timers: tuple[str, ...]
    monostables: tuple[tuple[str, Any], ...]
    """(name, duration expression) pairs."""
    machines: tuple[Machine, ...]
    span: Span = _span()


@dataclass(frozen=True)
class InputTable:
    """The channel table of one input or motor: who may deliver there, strongest first."""

    target: str
    """``Inst.port`` or ``motor.KEY``."""
    end: InputEnd | MotorEnd
    combine: str
    channels: tuple[Channel, ...]
    """Sorted by priority (highest first), then declaration number."""


@dataclass(frozen=True)
class AfsmProgram:
    path: str
    linked: LinkedProgram
    instances: tuple[AfsmInstance, ...]
    functions: dict[str, tuple[tuple[str, ...], Any]]
    """User defs: name -> (parameter names, folded body)."""
    tables: tuple[InputTable, ...]
    """Channel tables of inputs (instance order) then of motors (key order)."""
    inhibitions: tuple[Inhibition, ...]


# ----------------------------------------------------------------------------
# Lowering
# ----------------------------------------------------------------------------

class _Resolver:
    """Resolves names of one instance: locals, then replication variables, then the
    instance's inputs and registers, then shared registers, then constants."""

    def __init__(self, linked: LinkedProgram, bindings: dict[str, Any], members: set[str]):
        self.linked, self.bindings, self.members = linked, bindings, members
        self.scopes: list[dict[str, str]] = []
        self.counts: dict[str, int] = {}
        self.locals: list[str] = []

    def bind(self, name: str) -> str:
        n = self.counts.get(name, 0) + 1
        self.counts[name] = n
        unique = name if n == 1 else f"{name}#{n}"
        self.scopes[-1][name] = unique
        self.locals.append(unique)
        return unique

    def name(self, e: ast.Name):
        for scope in reversed(self.scopes):
            if e.id in scope:
                return Local(scope[e.id], e.span)
        if e.id in self.bindings:
            return Const(self.bindings[e.id], None, e.span)
        if e.id in self.members or e.id in self.linked.shared:
            return e
        if e.id in self.linked.constants:
            return Const(self.linked.constants[e.id], e.id, e.span)
        return e

    def expr(self, e):
        """``e`` with names resolved (a new tree; spans kept)."""
        if isinstance(e, ast.Name):
            return self.name(e)
        if isinstance(e, (ast.Literal, ast.SliceNow, ast.Predicate, Const, Local)) or e is None:
            return e
        if isinstance(e, ast.Comprehension):
            return self.comprehension(e)
        changes = {}
        for f in e.__dataclass_fields__:
            if f == "span":
                continue
            v = getattr(e, f)
            if isinstance(v, tuple):
                changes[f] = tuple(tuple(self.expr(x) for x in item) if isinstance(item, tuple)
                                   else self.expr(item) for item in v)
            elif not isinstance(v, (str, int, float, bool)) and v is not None:
                changes[f] = self.expr(v)
        return replace(e, **changes)

    def comprehension(self, e: ast.Comprehension) -> ast.Comprehension:
        """``var`` is bound in the element and the condition only, with a name unique in
        the rule like a local's; it is not one of the rule's locals (nothing keeps it
        across a wait: the generated comprehension binds it)."""
        collection = self.expr(e.collection)
        n = self.counts.get(e.var, 0) + 1
        self.counts[e.var] = n
        var = e.var if n == 1 else f"{e.var}#{n}"
        self.scopes.append({e.var: var})
        try:
            return replace(e, var=var, collection=collection, element=self.expr(e.element),
                           cond=self.expr(e.cond))
        finally:
            self.scopes.pop()

    def block(self, stmts) -> tuple:
        self.scopes.append({})
        try:
            return tuple(self.stmt(s) for s in stmts)
        finally:
            self.scopes.pop()

    def stmt(self, s):
        x = self.expr
        if isinstance(s, ast.Let):
            value = x(s.value)
            return replace(s, name=self.bind(s.name), value=value)
        if isinstance(s, ast.If):
            return replace(s, branches=tuple((x(c), self.block(b)) for c, b in s.branches),
                           otherwise=None if s.otherwise is None else self.block(s.otherwise))
        if isinstance(s, ast.For):
            coll = x(s.collection)
            self.scopes.append({})
            try:
                var = self.bind(s.var)
                body = self.block(s.body)
            finally:
                self.scopes.pop()
            return replace(s, var=var, collection=coll, body=body)
        if isinstance(s, (ast.Send, ast.Assign, ast.Log, ast.Wait, ast.WaitUntil,
                          ast.StartTimer)):
            changes = {f: x(getattr(s, f)) for f in ("value", "slices", "cond")
                       if hasattr(s, f)}
            if isinstance(s, ast.Assign) and s.path is not None:
                changes["path"] = tuple(p if isinstance(p, str) else x(p) for p in s.path)
            if isinstance(s, ast.Log):
                changes["args"] = tuple(x(a) for a in s.args)
            return replace(s, **changes)
        return s


def const_collection(e) -> tuple | None:
    """The items of a compile-time collection expression in iteration order (sets
    sorted, maps by key order), or None when it is not known at compile time."""
    if isinstance(e, Const):
        return iteration_items(e.value)
    if isinstance(e, ast.RangeLit) and all(isinstance(v, (Const, ast.Literal)) for v in (e.lo, e.hi)):
        return tuple(range(e.lo.value, e.hi.value + 1))
    if isinstance(e, ast.ListLit) and all(isinstance(v, (Const, ast.Literal)) for v in e.items):
        return tuple(v.value for v in e.items)
    return None


def iteration_items(value) -> tuple:
    """Deterministic iteration order of a collection value (docs/language.md section 7: no
    dependence on hash order): lists and ranges in order, map keys in insertion order,
    sets sorted by type then value."""
    if isinstance(value, frozenset | set):
        return tuple(sorted(value, key=lambda v: (type_name(v), v if isinstance(v, (int, float, str)) else repr(v))))
    if isinstance(value, dict):
        return tuple(value)
    return tuple(value)


class _MachineBuilder:
    """The CPS-like transform of one rule body into states (module docstring)."""

    def __init__(self):
        self.states: list[State | None] = [None, None]

    def new_state(self, kind: str, guard, span: Span) -> int:
        self.states.append(State(len(self.states), kind, guard, (), span))
        return len(self.states) - 1

    def fill(self, number: int, code: Code) -> None:
        self.states[number] = replace(self.states[number], code=code)

    def block(self, stmts: tuple, k: Code) -> Code:
        """Code that runs ``stmts`` and then continues with code ``k``.  A wait ends
        the segment under way and starts the next one in a loop, not a recursion: a
        rule may hold a thousand waits (an ``if`` that waits recurses, for the code
        after it; the checker bounds how many: limits.MAX_RULE_DEPTH)."""
        code: Code | None = None          # the first segment, returned
        state = None                      # the state whose segment is under way
        out: list = []

        def end(segment: Code) -> None:
            nonlocal code
            if state is None:
                code = segment
            else:
                self.fill(state, segment)

        for i, s in enumerate(stmts):
            if not waits(s):
                out.append(s)
            elif isinstance(s, (ast.Wait, ast.WaitUntil)):
                wait = isinstance(s, ast.Wait)
                target = self.new_state("delay" if wait else "until",
                                        None if wait else s.cond, s.span)
                end(tuple(out) + (Goto(target, s.slices if wait else None, s.span),))
                state, out = target, []
            elif isinstance(s, ast.If):
                after = self.block(stmts[i + 1:], k)
                arms = tuple((c, self.block(b, after)) for c, b in s.branches)
                end(tuple(out) + (Branch(arms, self.block(s.otherwise or (), after), s.span),))
                return code
            else:  # the checker rejects a wait inside a `for` (a loop runs within one slice)
                raise PCBLError([error(s.span, "`wait` is not allowed inside a `for` loop")])
        end(tuple(out) + k)
        return code


def _lower_rule(index: int, rule, res: _Resolver) -> Machine:
    res.locals = []
    res.counts = {}
    body = res.block(rule.body)
    mb = _MachineBuilder()
    if isinstance(rule, ast.Whenever):
        kind, head = "whenever", State(0, "test", res.expr(rule.cond), (), rule.cond.span)
    elif isinstance(rule, ast.Every):
        kind, head = "every", State(0, "every", res.expr(rule.period), (), rule.span)
    else:
        kind, head = "start", State(0, "start", None, (), rule.span)
    code = mb.block(body, (Goto(0, None, rule.span),))
    mb.states[0] = head
    mb.states[1] = State(1, "body", None, code, rule.span)
    return Machine(index, kind, tuple(mb.states), tuple(res.locals), rule.span)


def _type_of(inst, decl) -> str:
    t = inst.types.get(decl.name)
    if t is None and getattr(decl, "type", None) is not None:
        t = decl.type.name
    return t or "any"


def _lower_instance(linked: LinkedProgram, inst) -> AfsmInstance:
    members = inst.behavior.members
    names = {m.name for m in members if hasattr(m, "name")}
    res = _Resolver(linked, dict(inst.bindings), names)
    res.scopes.append({})
    inputs, outputs, registers, timers, monos, rules = [], [], [], [], [], []
    for m in members:
        if isinstance(m, ast.InputDecl):
            inputs.append(Port(m.name, _type_of(inst, m), res.expr(m.default),
                               m.combine or "last", m.span))
        elif isinstance(m, ast.OutputDecl):
            outputs.append(Port(m.name, _type_of(inst, m), None, "last", m.span))
        elif isinstance(m, ast.RegisterDecl):
            registers.append(Port(m.name, _type_of(inst, m), res.expr(m.init), "last", m.span))
        elif isinstance(m, ast.TimerDecl):
            timers.append(m.name)
        elif isinstance(m, ast.MonostableDecl):
            monos.append((m.name, res.expr(m.duration)))
        else:
            rules.append(m)
    # docs/language.md section 7: `on start` bodies in slice 0 first, then the rules in order.
    rules.sort(key=lambda r: not isinstance(r, ast.OnStart))
    machines = tuple(_lower_rule(i, r, res) for i, r in enumerate(rules))
    return AfsmInstance(inst.name, inst.behavior.name, inst.layer, inst.bindings,
                        tuple(inputs), tuple(outputs), tuple(registers), tuple(timers),
                        tuple(monos), machines, inst.behavior.span)


def _lower_function(linked: LinkedProgram, d: ast.DefDecl):
    res = _Resolver(linked, {}, set())
    res.scopes.append({p: p for p in d.params})
    return d.params, res.expr(d.body)


def _tables(linked: LinkedProgram, instances: tuple[AfsmInstance, ...]) -> tuple[InputTable, ...]:
    by_target: dict[Any, list[Channel]] = {}
    for ch in linked.channels:
        by_target.setdefault(ch.target, []).append(ch)
    tables = []
    for inst in instances:
        for port in inst.inputs:
            end = InputEnd(inst.name, port.name)
            chans = sorted(by_target.get(end, ()), key=lambda c: (-c.priority, c.number))
            tables.append(InputTable(f"{inst.name}.{port.name}", end, port.combine, tuple(chans)))
    motors = sorted((t for t in by_target if isinstance(t, MotorEnd)), key=lambda t: t.key)
    for end in motors:
        chans = sorted(by_target[end], key=lambda c: (-c.priority, c.number))
        tables.append(InputTable(f"motor.{end.key}", end, "last", tuple(chans)))
    return tuple(tables)


def lower(linked: LinkedProgram) -> AfsmProgram:
    """The AFSM form of a checked program (docs/architecture.md)."""
    instances = tuple(_lower_instance(linked, inst) for inst in linked.instances)
    functions = {name: _lower_function(linked, d) for name, d in linked.functions.items()}
    return AfsmProgram(linked.path, linked, instances, functions,
                       _tables(linked, instances), tuple(linked.inhibitions))


# ----------------------------------------------------------------------------
# Text form
# ----------------------------------------------------------------------------

_PREC = {"or": 1, "and": 2, "==": 4, "!=": 4, "<": 4, "<=": 4, ">": 4, ">=": 4, "in": 4,
         "+": 5, "-": 5, "*": 6, "/": 6, "%": 6, "**": 8}


def text(e, prec: int = 0) -> str:
    """PCBL-like source text of an (IR) expression."""
    s, p = _EXPR_TEXT.visit(e)
    return f"({s})" if p < prec else s


class _ExprText(Visitor):
    """An expression as (PCBL text, precedence of its outermost operator)."""

    def _Const(self, e: Const):
        return (e.name if e.name else _value_text(e.value)), 9

    def _Literal(self, e: ast.Literal):
        return _value_text(e.value), 9

    def _Name(self, e: ast.Name | Local):
        return e.id, 9

    _Local = _Name

    def _SliceNow(self, e: ast.SliceNow):
        return "slice", 9

    def _SensorRef(self, e: ast.SensorRef):
        s = "sensor." + e.name + (f"[{text(e.index)}]" if e.index is not None else "")
        return s + (f".{e.field}" if e.field else ""), 9

    def _Unary(self, e: ast.Unary):
        if e.op == "not":
            return "not " + text(e.operand, 3), 3
        return "-" + text(e.operand, 7), 7

    def _Binary(self, e: ast.Binary):
        p = _PREC[e.op]
        right = p + 1 if e.op != "**" else p
        left = p if e.op != "**" else p + 1
        return f"{text(e.left, left)} {e.op} {text(e.right, right)}", p

    def _Conditional(self, e: ast.Conditional):
        return f"{text(e.then, 1)} if {text(e.cond, 1)} else {text(e.otherwise)}", 0

    def _Call(self, e: ast.Call):
        return f"{e.func}(" + ", ".join(text(a) for a in e.args) + ")", 9

    def _Predicate(self, e: ast.Predicate):
        return f"{e.kind}({e.target})", 9

    def _Index(self, e: ast.Index):
        return f"{text(e.obj, 9)}[{text(e.index)}]", 9

    def _Field(self, e: ast.Field):
        return f"{text(e.obj, 9)}.{e.name}", 9

    def _ListLit(self, e: ast.ListLit):
        return "[" + ", ".join(text(a) for a in e.items) + "]", 9

    def _SetLit(self, e: ast.SetLit):
        return "{" + ", ".join(text(a) for a in e.items) + "}", 9

    def _MapLit(self, e: ast.MapLit):
        return "{" + ", ".join(f"{text(k)}: {text(v)}" for k, v in e.items) + "}", 9

    def _RangeLit(self, e: ast.RangeLit):
        return f"{text(e.lo, 6)}..{text(e.hi, 6)}", 5

    def _Comprehension(self, e: ast.Comprehension):
        cond = "" if e.cond is None else f" if {text(e.cond, 1)}"
        return f"[{text(e.element)} for {e.var} in {text(e.collection, 1)}{cond}]", 9


_EXPR_TEXT = _ExprText()


def _value_text(v) -> str:
    if isinstance(v, str):
        return string_literal(v)
    return format_value(v)


def _line(span: Span) -> str:
    return f"  # line {span.line}" if span is not None and span.line else ""


def _stmt_lines(s, indent: str, m: Machine) -> list[str]:
    if isinstance(s, Goto):
        return [indent + _goto_text(s, m)]
    if isinstance(s, Branch):
        out = []
        for i, (c, code) in enumerate(s.arms):
            out.append(f"{indent}{'if' if i == 0 else '} elif'} {text(c)} {{{_line(c.span)}")
            out += _code_lines(code, indent + "  ", m)
        out.append(f"{indent}}} else {{")
        out += _code_lines(s.otherwise, indent + "  ", m)
        return out + [indent + "}"]
    if isinstance(s, ast.If):
        out = []
        for i, (c, body) in enumerate(s.branches):
            out.append(f"{indent}{'if' if i == 0 else '} elif'} {text(c)} {{{_line(c.span)}")
            out += _code_lines(body, indent + "  ", m)
        if s.otherwise is not None:
            out.append(indent + "} else {")
            out += _code_lines(s.otherwise, indent + "  ", m)
        return out + [indent + "}"]
    if isinstance(s, ast.For):
        out = [f"{indent}for {s.var} in {text(s.collection)} {{{_line(s.span)}"]
        return out + _code_lines(s.body, indent + "  ", m) + [indent + "}"]
    return [indent + stmt_text(s) + _line(s.span)]


class _StmtText(Visitor):
    """A wait-free simple statement as PCBL text."""

    def _Send(self, s: ast.Send):
        return f"{s.port} <- {text(s.value)}"

    def _Assign(self, s: ast.Assign):
        path = "".join(f".{p}" if isinstance(p, str) else f"[{text(p)}]" for p in s.path or ())
        return f"{s.name}{path} = {text(s.value)}"

    def _Let(self, s: ast.Let):
        return f"let {s.name} = {text(s.value)}"

    def _StartTimer(self, s: ast.StartTimer):
        return f"start {s.timer} {text(s.slices)}"

    def _StopTimer(self, s: ast.StopTimer):
        return f"stop {s.timer}"

    def _Trigger(self, s: ast.Trigger):
        return f"trigger {s.monostable}"

    def _Log(self, s: ast.Log):
        return "log " + ", ".join(text(a) for a in s.args)


_STMT_TEXT = _StmtText()


def stmt_text(s) -> str:
    """One wait-free simple statement as PCBL text."""
    return _STMT_TEXT.visit(s)


def _goto_text(g: Goto, m: Machine) -> str:
    if g.target == 0:
        return "-> done (test again next slice)" if m.kind == "whenever" else "-> done"
    target = m.states[g.target]
    if target.kind == "delay":
        return f"-> state {g.target} after wait {text(g.delay)}{_line(g.span)}"
    return f"-> state {g.target} when {text(target.guard)} (from next slice){_line(g.span)}"


def _code_lines(code, indent: str, m: Machine) -> list[str]:
    out = []
    for s in code:
        out += _stmt_lines(s, indent, m)
    return out


def _machine_lines(inst: AfsmInstance, m: Machine) -> list[str]:
    head = {"whenever": "whenever", "every": "every", "start": "on start"}[m.kind]
    out = [f"  machine {m.index} ({head}){_line(m.span)}"]
    for st in m.states:
        if st.kind == "test":
            out.append(f"    state 0 test: when {text(st.guard)} -> state 1")
        elif st.kind == "every":
            out.append(f"    state 0 idle: in slices 0, {text(st.guard)}, ... -> state 1")
        elif st.kind == "start":
            out.append("    state 0 idle: in slice 0 -> state 1")
        else:
            what = (f"resume when {text(st.guard)}" if st.kind == "until"
                    else {"body": "body", "delay": "resume after delay"}[st.kind])
            out.append(f"    state {st.number} {what}:{_line(st.span) if st.kind != 'body' else ''}")
            out += _code_lines(st.code, "      ", m)
    return out


def _instance_lines(inst: AfsmInstance, path: str) -> list[str]:
    """The instance's declarations and machines; line numbers are in ``path`` unless
    the header names the included file the behavior comes from."""
    where = f" layer {inst.layer}" if inst.layer else ""
    if inst.span.line and inst.span.path != path:
        where += f" from {inst.span.path}"
    binds = "".join(f" {k}={format_value(v)}" for k, v in inst.bindings)
    out = [f"instance {inst.name} (behavior {inst.behavior}{where}{binds})"]
    for p in inst.inputs:
        init = f" = {text(p.init)}" if p.init is not None else ""
        out.append(f"  input {p.name}: {p.type}{init} combine {p.combine}")
    out += [f"  output {p.name}: {p.type}" for p in inst.outputs]
    for p in inst.registers:
        init = f" = {text(p.init)}" if p.init is not None else ""
        out.append(f"  register {p.name}: {p.type}{init}")
    out += [f"  timer {t}" for t in inst.timers]
    out += [f"  monostable {n} for {text(d)}" for n, d in inst.monostables]
    for m in inst.machines:
        out += _machine_lines(inst, m)
    return out


def _table_lines(t: InputTable) -> list[str]:
    """Each wire with its number: the ``wire`` of the trace's records (docs/trace.md)."""
    out = [f"channels to {t.target} (combine {t.combine}):"]
    for c in t.channels:
        supp = f" suppress for {c.suppress}" if c.suppress else ""
        out.append(f"  #{c.number} {c.source}.{c.output} priority {c.priority}{supp}"
                   f"{_where(c.span)}")
    return out


def _where(span: Span | None) -> str:
    """`  # path:line` of a connection declared in any file of the program."""
    return f"  # {span.path}:{span.line}" if span is not None and span.line else ""


def dump(program: AfsmProgram) -> str:
    """Stable, readable text of the machines and channel tables (``--emit afsm``)."""
    out = [f"program {program.path}"]
    for name, (params, body) in program.functions.items():
        out.append(f"def {name}({', '.join(params)}) = {text(body)}")
    for name, value in program.linked.shared.items():
        out.append(f"shared {name}: {program.linked.shared_types.get(name, 'any')} = "
                   f"{_value_text(value)}")
    for inst in program.instances:
        out.append("")
        out += _instance_lines(inst, program.path)
    out.append("")
    for t in program.tables:
        if t.channels:
            out += _table_lines(t)
    for inh in program.inhibitions:
        out.append(f"inhibit {inh.instance}.{inh.output} by {inh.by_instance}.{inh.by_output} "
                   f"for {inh.duration}{_where(inh.span)}")
    for spec in program.linked.learners:
        out.append("")
        out += _learner_lines(spec)
    return "\n".join(out) + "\n"


def _learner_lines(spec) -> list[str]:
    """A learner's arbiter: features, motors, parameters, and each hand-written partial
    rule as the whenever rule it stands for (pcbl.lang.learner_lowering)."""
    from pcbl.lang.learner_spec import PARAMETER_FIELDS
    from pcbl.learning.blocks import command_text, config, partial_rule, view_text

    mode = ("frozen, greedy" if spec.greedy() else "frozen: no learning") if spec.frozen else "learning"
    out = [f"learner {spec.name} ({mode}; arbiter of instance {spec.name})"]
    out += [f"  feature {k}: {name}" for k, name in enumerate(spec.features)]
    out += [f"  motor {k}: {name} actions {' '.join(acts)}"
            for k, (name, acts) in enumerate(spec.motors)]
    parameters = config(spec)
    out.append("  parameters " + " ".join(f"{name}={_value_text(getattr(parameters, f))}"
                                          for name, f in PARAMETER_FIELDS.items()))
    for r in spec.rules:
        rule = partial_rule(r)
        out.append(f"  whenever {view_text(spec.features, rule)} propose "
                   f"{command_text(spec.motors, rule)} q {rule.q!r} e {rule.e!r} i {rule.i}"
                   f"{_line(r.span)}")
    return out
