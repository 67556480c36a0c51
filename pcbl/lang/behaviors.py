"""Checks inside one behavior: its members, its rules and their statements.

Everything that depends on the value of the replication variable (initial
values, durations, ``wait N``, ``for`` collections, sensor indices) is recorded
as a :class:`Site` and evaluated once per instance by :mod:`pcbl.lang.wiring`, so
``Step[7]`` gets its own message.  Where waits may stand: at the top level of a
``whenever`` body and inside its ``if`` branches, never in ``on start`` or
``every`` bodies (they run to completion in their slice) nor inside ``for`` loops
(a loop runs to completion within one slice): every slice does bounded work.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from pcbl.core.limits import MAX_FOR_NESTING
from pcbl.core.source import Span, nearest_name, warning
from pcbl.core.values import format_value, hashable
from pcbl.lang import ast
from pcbl.lang.consteval import ConstError, Poisoned
from pcbl.lang.pass_helpers import where
from pcbl.lang.typecheck import (COMPREHENSION_COLLECTION, NO_KEY, VECTORS, ExprTyper, Symbol,
                                 combine_error, compatible, element_type, member_kind, part_type)
from pcbl.lang.visitor import Visitor


@dataclass
class Site:
    """An expression to evaluate per instance.

    ``kind``: ``init`` (register init / input default of member ``name``),
    ``positive`` (must be a constant int >= 1: durations, periods, ``wait N``),
    ``optional`` (``start t N``: checked when constant), ``for`` (a constant
    collection; ``parent`` is the enclosing for site), ``sensor`` (an index
    checked against ``signal.indices`` when constant), ``element`` (an index of an
    element update, checked against the length of what it indexes when constant).
    """

    kind: str
    expr: Any
    what: str
    name: str | None = None
    parent: int | None = None
    signal: Any = None
    scope: Any = None
    """The names visible where the expression stands (for messages)."""
    work: int = 1
    """``for``: the work of one pass through the body (1 + the def calls it makes)."""
    calls: tuple = ()
    """``sensor`` inside a def: the chain of calls (:class:`ast.Call`) from the rule to
    the def that reads the sensor; ``expr`` is evaluated with that def's parameters."""
    length: int | None = None
    """``element`` (the index of an element update ``r[i] = v``, checked when
    constant): the length of the vector indexed, or None for a list (its length is
    that of register ``name``'s initial value when ``fixed``, else only i >= 0)."""
    fixed: bool = False


def replication_values(checker, info) -> None:
    """Evaluate ``[x in C]``; sets iterate sorted (:func:`set_order`), maps by key."""
    clause = info.decl.replicate
    if clause is None:
        return
    checker.reserved(clause.var, clause.span)
    values = collection_values(checker, clause.collection, "a replication collection")
    if values is None:
        info.broken = True
        return
    seen = set()
    for v in values:
        if not hashable(v):     # a value names its instance and keys the wires to it
            from pcbl.lang.typecheck import value_type
            checker.error(clause.collection.span, f"a {value_type(v)} cannot be a replication "
                                                  f"value of `{info.decl.name}`",
                          "replicate over ints, strings or other values that can be map keys")
            info.broken = True
            return
        key = (type(v).__name__, v)
        if key in seen:
            checker.error(clause.collection.span, f"value {v!r} appears twice in the replication "
                                                  f"of `{info.decl.name}`")
            info.broken = True
        seen.add(key)
    info.values = values


def collection_values(checker, expr, context: str, bindings=None) -> tuple | None:
    """The elements of a constant collection in iteration order, or None (reported)."""
    try:
        value = checker.env.eval(expr, bindings)
    except (ConstError, Poisoned, RecursionError) as exc:
        checker.const_problem(exc, context, bindings or ())
        return None
    return iteration_order(checker, value, expr.span, context)


def iteration_order(checker, value, span: Span, context: str) -> tuple | None:
    if isinstance(value, dict):
        return tuple(value)
    if isinstance(value, frozenset):
        return tuple(sorted(value, key=set_order))
    if isinstance(value, tuple) and type(value) is tuple:
        return value
    from pcbl.lang.typecheck import value_type
    checker.error(span, f"{context} must be a list, range, set or map, got {value_type(value)}")
    return None


def set_order(value) -> tuple:
    """Sets iterate sorted by type name, then value (the compiler uses the same key)."""
    from pcbl.core.values import type_name

    return (type_name(value), value if isinstance(value, (int, float, str)) else repr(value))


def check_behavior(checker, info) -> None:
    replication_values(checker, info)
    scope = checker.globals.child()
    clause = info.decl.replicate
    if clause is not None and not clause.var.startswith("__"):
        vtype = element_type(info.values) if info.values else "any"
        scope.names[clause.var] = Symbol(clause.var, "replica", vtype, clause.span)
    body = _Body(checker, info, scope)
    for member in info.decl.members:
        checker.where = member.span
        body.member(member)
    for member in info.decl.members:
        if isinstance(member, (ast.OnStart, ast.Whenever, ast.Every)):
            checker.where = member.span
            body.rule(member)


class _Body(Visitor):
    """Members and rules of one behavior, typed in the behavior's scope."""

    def __init__(self, checker, info, scope):
        self.c, self.info, self.scope = checker, info, scope
        self.for_stack: list[int] = []

    def typer(self, scope=None) -> ExprTyper:
        typer = ExprTyper(self.c, scope or self.scope, self.c.report, members=self.info.members)
        typer.on_sensor = lambda e, signal: self.site(
            "sensor", e.index, f"sensor.{e.name}", scope or self.scope, name=e.name, signal=signal)
        # A def that reads sensor.leg[i] with i a parameter: checked at each call.
        typer.on_def_sensor = lambda call, calls, e, signal: self.site(
            "sensor", e.index, f"sensor.{e.name}", scope or self.scope, name=e.name,
            signal=signal, calls=(call, *calls))
        # A comprehension over a constant collection: its work, per instance.
        typer.on_comprehension = lambda e: self.site(
            "comprehension", e.collection, COMPREHENSION_COLLECTION, scope or self.scope,
            parent=self.for_stack[-1] if self.for_stack else None,
            work=comprehension_work(e, self.c.def_costs))
        return typer

    def site(self, kind, expr, what, scope=None, **extra) -> int:
        self.info.sites.append(Site(kind, expr, what, scope=scope or self.scope, **extra))
        return len(self.info.sites) - 1

    # -- members --------------------------------------------------------------

    def member(self, m) -> None:
        if isinstance(m, (ast.OnStart, ast.Whenever, ast.Every)):
            return
        if self.c.reserved(m.name, m.span) or not self._unique(m):
            return
        kind = member_kind(m)
        self.info.members[m.name] = m
        t = "any"
        if isinstance(m, ast.InputDecl):
            t = self._valued(m, m.type, m.default, "default of input")
            problem = combine_error(m.combine or "last", t)
            if problem:
                self.c.error(m.span, problem)
        elif isinstance(m, ast.OutputDecl):
            t = self.c.type_ref(m.type) or "any"
        elif isinstance(m, ast.RegisterDecl):
            if m.type is None and m.init is None:
                self.c.error(m.span, f"register `{m.name}` needs a type or an initial value",
                             f"e.g. `register {m.name}: float = 0.0`")
            t = self._valued(m, m.type, m.init, "initial value of register")
        elif isinstance(m, ast.MonostableDecl):
            self.typer().expect(m.duration, "int", f"the duration of monostable `{m.name}`")
            self.site("positive", m.duration, f"the duration of monostable `{m.name}`")
        if kind in ("input", "output", "register"):
            self.info.types[m.name] = t
        self.scope.names[m.name] = Symbol(m.name, kind, t, m.span, m)

    def _errors(self) -> int:
        return sum(d.is_error for d in self.c.diagnostics)

    def _unique(self, m) -> bool:
        other = self.scope.lookup(m.name)
        if other is None:
            return True
        what = _KIND_WORDS.get(other.kind, other.kind)
        what = f"{what} `{m.name}`" if other.kind in _MEMBER_KINDS else what
        self.c.error(m.span, f"`{m.name}` is already defined as {what} "
                             f"(first defined here: {where(other.span, m.span)})")
        return False

    def _valued(self, m, ref, value, what) -> str:
        declared = self.c.type_ref(ref)
        before = self._errors()
        actual = self.typer().type_of(value) if value is not None else None
        if declared and actual and not compatible(declared, actual):
            self.c.error(value.span, f"the {what} `{m.name}` must be {declared}, got {actual}")
        if value is not None and self._errors() == before:  # else already explained
            self.site("init", value, f"the {what} `{m.name}`", name=m.name)
        return declared or actual or "any"

    # -- rules ----------------------------------------------------------------

    def rule(self, r) -> None:
        if isinstance(r, ast.OnStart):
            self.block(r.body, self.scope.child(), "on start")
        elif isinstance(r, ast.Every):
            self.typer().expect(r.period, "int", "the period of `every`")
            self.site("positive", r.period, "the period of `every`")
            self.block(r.body, self.scope.child(), "every")
        else:
            self.typer().expect(r.cond, "bool", "the condition of `whenever`")
            self._never_fires(r)
            self.block(r.body, self.scope.child(), "whenever")

    def _never_fires(self, r: ast.Whenever) -> None:
        ok, value = self.c.try_constant(r.cond)
        if ok and value is False:
            self.c.report(warning(r.cond.span, "this rule can never fire: its condition "
                                               "is always false"))
        for name in _required_receives(r.cond):
            self.info.received_rules.append((r.cond.span, name))

    def block(self, stmts, scope, rule: str) -> None:
        for s in stmts:
            self.c.where = s.span
            self.visit(s, scope, rule)

    def _Send(self, s: ast.Send, scope, rule):
        t = self.typer(scope).type_of(s.value)
        m = self.info.members.get(s.port)
        if m is None or not isinstance(m, ast.OutputDecl):
            outputs = [n for n, d in self.info.members.items() if isinstance(d, ast.OutputDecl)]
            near = nearest_name(s.port, outputs)
            what = f"`{s.port}` is {_a(member_kind(m))}" if m else f"there is no output `{s.port}`"
            self.c.error(s.span, f"`<-` sends on an output of this behavior; {what}",
                         f"did you mean `{near}`?" if near else None)
            return
        want = self.info.types.get(s.port, "any")
        if not compatible(want, t):
            self.c.error(s.value.span, f"cannot send {t} on output `{s.port}` of type {want}")

    def _Assign(self, s: ast.Assign, scope, rule):
        t = self.typer(scope).type_of(s.value)
        sym = scope.lookup(s.name)
        if sym is None:
            names = [n for n, x in self.info.members.items() if isinstance(x, ast.RegisterDecl)]
            near = nearest_name(s.name, names + list(self.c.shared_types))
            self.c.error(s.span, f"unknown register `{s.name}`",
                         f"did you mean `{near}`?" if near else
                         f"declare it: `register {s.name}: {t} = ...`" if s.path is None else
                         f"declare it with its initial value: `register {s.name} = ...`")
            return
        if sym.kind not in ("register", "shared"):
            verb = "assign to" if s.path is None else "update part of"
            hint = _ASSIGN_HINT.get(sym.kind, "").format(s.name) or None
            if s.path is not None and sym.kind == "const":
                hint = (f"a constant is fixed; keep a copy in a register "
                        f"(`register r: {self.c.const_type(s.name)} = {s.name}`) and update that")
            self.c.error(s.span, f"cannot {verb} {_ASSIGN_WHAT.get(sym.kind, sym.kind)} "
                                 f"`{s.name}`", hint)
            return
        if s.path is not None:
            self._update(s, sym, t, scope)
        elif not compatible(sym.type, t):
            self.c.error(s.value.span, f"cannot assign {t} to {sym.kind} `{s.name}` of type {sym.type}")

    def _update(self, s: ast.Assign, sym, value_type: str, scope) -> None:
        """``r[i] = v``, ``r.x = v``, ``r[i].x = v``: each step must fit the part it
        updates, and ``v`` the part's type (typecheck.part_type)."""
        typer = self.typer(scope)
        t, samples = sym.type, self._initial_values(sym)
        shown, from_values = s.name, False
        for depth, step in enumerate(s.path):
            if isinstance(step, str):
                part, parts, _key, problem = part_type(t, samples, step)
                if problem:
                    hint = "a vec2 has fields .x and .y" if t == "vec2" else \
                        "only the fields .x .y .z of vectors can be updated"
                    self.c.error(s.span, f"`{shown}.{step}`: {problem}", hint)
                    return
                shown += "." + step
            else:
                part, parts, key, problem = part_type(t, samples, None, self._key(step, scope))
                if problem:
                    problem = problem.replace(f"a {t}", _a(t))
                    self.c.error(s.span, f"`{shown}[...]`: {problem}",
                                 f"only lists, maps and vectors have parts to update; write "
                                 f"the whole {t}: `{shown} = ...`")
                    return
                kt = typer.type_of(step)
                if not compatible(key, kt):
                    what = "a key of" if t == "map" else "an index of"
                    self.c.error(step.span, f"{what} `{shown}` must be {key}, got {kt}",
                                 f"the keys of `{shown}` are {key}" if t == "map" else None)
                elif t in ("list",) + VECTORS:
                    self._element_site(s, sym, step, t, shown if depth else None, scope)
                shown += f"[{_index_text(step)}]"
            from_values = t in ("list", "map")
            t, samples = part, parts
        if not compatible(t, value_type):
            hint = (f"`{shown}` is {t} in the initial value of `{s.name}`, and an update "
                    "keeps that type" if from_values else None)
            self.c.error(s.value.span, f"cannot assign {value_type} to `{shown}`, which is {t}",
                         hint)

    def _key(self, index, scope):
        """The value of an index written as a literal or a constant's name (else
        NO_KEY): a map's entry at such a key has the type of its initial entry."""
        if isinstance(index, ast.Literal):
            return index.value
        sym = scope.lookup(index.id) if isinstance(index, ast.Name) else None
        ok, value = self.c.env.try_eval(index) if sym and sym.kind == "const" else (False, None)
        return value if ok else NO_KEY

    def _element_site(self, s, sym, index, t: str, inner: str | None, scope) -> None:
        """A constant index is checked per instance: against the vector's length, or
        the register's initial value when nothing writes the register as a whole
        (``inner`` is the text of a list inside the register's value, else None)."""
        if t in VECTORS:
            self.site("element", index, f"a {t}", scope, length=int(t[-1]))
            return
        fixed = inner is None and s.name not in whole_writes(
            self.c, self.info.decl.name if sym.kind == "register" else None)
        self.site("element", index, f"`{inner or s.name}`", scope, name=s.name, fixed=fixed)

    def _initial_values(self, sym) -> tuple:
        """The register's initial value (of the first instance), when known."""
        if sym.kind == "shared":
            return (self.c.shared[sym.name],) if sym.name in self.c.shared else ()
        init = sym.decl.init if isinstance(sym.decl, ast.RegisterDecl) else None
        if init is None:
            return ()
        clause, values = self.info.decl.replicate, self.info.values
        bindings = {clause.var: values[0]} if clause and values else {}
        ok, value = self.c.env.try_eval(init, bindings)
        return (value,) if ok else ()

    def _Let(self, s: ast.Let, scope, rule):
        t = self.typer(scope).type_of(s.value)
        if self._local_ok(s.name, s.span, scope):
            scope.names[s.name] = Symbol(s.name, "let", t, s.span)

    def _local_ok(self, name, span, scope) -> bool:
        if self.c.reserved(name, span):
            return False
        other = scope.lookup(name)
        if other is not None:
            self.c.error(span, f"`{name}` is already defined as {_KIND_WORDS.get(other.kind, other.kind)} "
                               f"(first defined here: {where(other.span, span)})")
            return False
        return True

    def _If(self, s: ast.If, scope, rule):
        for cond, body in s.branches:
            self.typer(scope).expect(cond, "bool", "the condition of `if`")
            self.block(body, scope.child(), rule)
        if s.otherwise is not None:
            self.block(s.otherwise, scope.child(), rule)

    def _For(self, s: ast.For, scope, rule):
        if len(self.for_stack) == MAX_FOR_NESTING:     # once, at the first loop too deep
            self.c.error(s.span, f"`for` loops nest more than {MAX_FOR_NESTING} deep",
                         "loop over a list of the combinations instead (a comprehension "
                         "can build it)")
        self.typer(scope).type_of(s.collection)
        calls = [c for stmt in s.body for c in calls_in(stmt)]
        work = 1 + sum(self.c.def_costs.get(c, 0) for c in calls)
        index = self.site("for", s.collection, "the collection of `for`", scope,
                          parent=self.for_stack[-1] if self.for_stack else None, work=work)
        inner = scope.child()
        if self._local_ok(s.var, s.span, scope):
            elem = self._first_elements(s.collection)
            inner.names[s.var] = Symbol(s.var, "loop", elem, s.span)
        self.for_stack.append(index)
        try:
            self.block(s.body, inner, rule)
        finally:
            self.for_stack.pop()

    def _first_elements(self, expr) -> str:
        """Element type, evaluating with the first replication value if needed."""
        if isinstance(expr, ast.RangeLit):     # ints, known without typing 100,000 of them
            return "int"
        clause, values = self.info.decl.replicate, self.info.values
        bindings = {clause.var: values[0]} if clause and values else {}
        ok, value = self.c.env.try_eval(expr, bindings)
        if ok and isinstance(value, (tuple, frozenset, dict)):
            return element_type(value)
        return "any"

    def _wait_allowed(self, s, rule) -> bool:
        if self.for_stack:
            self.c.error(s.span, "`wait` is not allowed inside a `for` loop",
                         "a loop runs to completion within one slice")
        elif rule == "on start":
            self.c.error(s.span, "`wait` is not allowed in `on start`",
                         "an `on start` body runs to completion in slice 0; use a whenever rule")
        elif rule == "every":
            self.c.error(s.span, "`wait` is not allowed in an `every` body",
                         "an `every` body runs to completion in its slice")
        else:
            return True
        return False

    def _Wait(self, s: ast.Wait, scope, rule):
        self.typer(scope).expect(s.slices, "int", "the number of slices of `wait`")
        if self._wait_allowed(s, rule):
            self.site("positive", s.slices, "the number of slices of `wait`", scope)

    def _WaitUntil(self, s: ast.WaitUntil, scope, rule):
        self.typer(scope).expect(s.cond, "bool", "the condition of `wait until`")
        self._wait_allowed(s, rule)

    def _StartTimer(self, s: ast.StartTimer, scope, rule):
        self._own(s.timer, ast.TimerDecl, "start", "timer", s.span)
        self.typer(scope).expect(s.slices, "int", "the duration of `start`")
        self.site("optional", s.slices, "the duration of `start`", scope)

    def _StopTimer(self, s: ast.StopTimer, scope, rule):
        self._own(s.timer, ast.TimerDecl, "stop", "timer", s.span)

    def _Trigger(self, s: ast.Trigger, scope, rule):
        self._own(s.monostable, ast.MonostableDecl, "trigger", "monostable", s.span)

    def _Log(self, s: ast.Log, scope, rule):
        for arg in s.args:
            self.typer(scope).type_of(arg)

    def _own(self, name, cls, verb, kind, span) -> None:
        m = self.info.members.get(name)
        if isinstance(m, cls):
            return
        same = [n for n, d in self.info.members.items() if isinstance(d, cls)]
        near = nearest_name(name, same)
        what = f"`{name}` is {_a(member_kind(m))}" if m else f"there is no {kind} `{name}`"
        self.c.error(span, f"`{verb}` needs a {kind} of this behavior; {what}",
                     f"did you mean `{verb} {near}`?" if near else None)


_MEMBER_KINDS = ("input", "output", "register", "timer", "monostable")
_KIND_WORDS = {"const": "a constant", "shared": "a shared register", "let": "a let-binding",
               "loop": "a loop variable", "replica": "the replication variable",
               "param": "a parameter", "input": "input", "output": "output",
               "register": "register", "timer": "timer", "monostable": "monostable"}
_ASSIGN_WHAT = {"const": "constant", "input": "input", "output": "output", "let": "let-binding",
                "loop": "loop variable", "replica": "replication variable", "timer": "timer",
                "monostable": "monostable", "param": "parameter"}
_ASSIGN_HINT = {"input": "inputs change only when a message is delivered",
                "output": "send on an output with `{0} <- value`",
                "let": "a let-binding is fixed; use a register to keep changing state",
                "timer": "use `start {0} N` or `stop {0}`",
                "monostable": "use `trigger {0}`"}


def _a(word: str) -> str:
    return ("an " if word[:1] in "aeiou" else "a ") + word


def _index_text(e) -> str:
    """An index as written, for messages: ``i``, ``2``, ``"k"``, else ``...``."""
    if isinstance(e, ast.Name):
        return e.id
    if isinstance(e, ast.Literal):
        return format_value(e.value) if not isinstance(e.value, str) else f'"{e.value}"'
    return "..."


def whole_writes(checker, behavior: str | None) -> set[str]:
    """The names that the rules of ``behavior`` write as a whole (``r = v``), or that
    any behavior does (None: for shared registers).  An update ``r[i] = v`` keeps a
    list's length, so without such writes a list register keeps its initial length."""
    if checker.plain_writes is None:
        checker.plain_writes = {
            name: {n.name for n in _all_nodes(info.decl.members)
                   if isinstance(n, ast.Assign) and n.path is None}
            for name, info in checker.behaviors.items()}
    if behavior is None:
        return set().union(*checker.plain_writes.values())
    return checker.plain_writes.get(behavior, set())


def expression_nodes(expr):
    """Every node of an expression (iterative), except inside a node that binds a name
    of its own (a ``var``): there a name may mean something else than outside."""
    stack = [expr]
    while stack:
        node = stack.pop()
        yield node
        if not hasattr(node, "var"):
            stack.extend(sub_nodes(node))


def _all_nodes(roots):
    """Every AST node under ``roots`` (iterative)."""
    stack = [n for r in roots for n in _nodes_in(r)]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(sub_nodes(node))


def _required_receives(cond) -> list[str]:
    """Inputs whose ``received`` must hold for ``cond`` to hold (through ``and``)."""
    if isinstance(cond, ast.Predicate) and cond.kind == "received":
        return [cond.target]
    if isinstance(cond, ast.Binary) and cond.op == "and":
        return _required_receives(cond.left) + _required_receives(cond.right)
    return []


def sub_nodes(node):
    """The AST nodes directly inside ``node`` (generic, via dataclass fields)."""
    for f in dataclasses.fields(node):
        if f.name == "span":
            continue
        yield from _nodes_in(getattr(node, f.name))


def _nodes_in(value):
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        yield value
    elif isinstance(value, tuple):
        for item in value:
            yield from _nodes_in(item)


def calls_in(expr) -> list[str]:
    """Names of all functions called inside an expression."""
    out, stack = [], [expr]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Call):
            out.append(node.func)
        stack.extend(sub_nodes(node))
    return out


def comprehension_work(e: ast.Comprehension, costs: dict[str, int]) -> int:
    """The work of one element of ``[element for x in C if cond]`` (limits.MAX_LOOP_WORK):
    1, plus the def calls its element and condition make (``costs``: def_call_costs).
    The checker and the generated code count the same way."""
    parts = (e.element,) if e.cond is None else (e.element, e.cond)
    return 1 + sum(costs.get(c, 0) for part in parts for c in calls_in(part))


def call_graph_cycles(defs: dict) -> list[list[str]]:
    """Each cycle of the def call graph once, as ``[f, g, f]`` starting at the
    def declared first."""
    graph = {n: [c for c in calls_in(d.body) if c in defs] for n, d in defs.items()}
    cycles, in_cycle = [], set()
    for start in defs:
        if start in in_cycle:
            continue
        path = _find_cycle(graph, start)
        if path:
            cycles.append(path)
            in_cycle.update(path)
    return cycles


def def_call_costs(defs: dict) -> dict[str, int]:
    """For each def of an acyclic call graph, how many def calls one call of it makes,
    itself included (an upper bound: both arms of a conditional count).  Iterative, in
    dependency order, so any length of chain is fine."""
    graph = {n: [c for c in calls_in(d.body) if c in defs] for n, d in defs.items()}
    costs: dict[str, int] = {}
    for start in defs:
        stack = [start]
        while stack:
            name = stack[-1]
            pending = [c for c in graph[name] if c not in costs and c not in stack]
            if pending:
                stack.extend(pending)
                continue
            stack.pop()
            costs[name] = 1 + sum(costs.get(c, 0) for c in graph[name])
    return costs


def _find_cycle(graph, start) -> list[str] | None:
    """A path start -> ... -> start, by depth-first search (iterative)."""
    stack, seen = [(start, [start])], set()
    while stack:
        node, path = stack.pop()
        for nxt in graph[node]:
            if nxt == start:
                return path + [start]
            if nxt not in seen:
                seen.add(nxt)
                stack.append((nxt, path + [nxt]))
    return None


def names_in(expr) -> set[str]:
    """Names and called functions inside an expression."""
    out, stack = set(), [expr]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Name):
            out.add(node.id)
        elif isinstance(node, ast.Call):
            out.add(node.func)
        stack.extend(sub_nodes(node))
    return out


def dependency_order(consts: dict, defs: dict) -> tuple[list[str], list[list[str]]]:
    """Constant names, each after the constants it uses (directly or in the body of
    a def it calls), and the cycles found, each as ``[A, B, A]`` starting at its
    first-declared constant.  Iterative, so any length of chain is fine."""
    def_names = {n: names_in(d.body) - set(d.params) for n, d in defs.items()}
    deps = {}
    for name, decl in consts.items():
        used = names_in(decl.value)
        for f in [u for u in used if u in def_names]:
            used |= def_names[f]
        deps[name] = sorted(u for u in used if u in consts)
    position = {n: i for i, n in enumerate(consts)}
    order, done, cycles, cyclic = [], set(), [], set()
    for root in consts:
        stack, path = [(root, iter(deps[root]))], [root]
        while stack:
            node, children = stack[-1]
            child = next(children, None)
            if child is None:
                stack.pop()
                path.pop()
                if node not in done:
                    done.add(node)
                    order.append(node)
            elif child in path:
                loop = path[path.index(child):]
                if not cyclic & set(loop):
                    start = min(range(len(loop)), key=lambda i: position[loop[i]])
                    loop = loop[start:] + loop[:start]
                    cycles.append(loop + [loop[0]])
                    cyclic |= set(loop)
            elif child not in done:
                path.append(child)
                stack.append((child, iter(deps[child])))
    return order, cycles
