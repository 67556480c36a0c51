"""Elaboration: replicated behaviors become instances, wires become channels.

An instance of ``behavior Step[leg in LEGS]`` is named ``Step[3]`` (a string
value is shown bare: ``Balance[x]``, with a newline, a control or a bidi character
escaped, as ``log`` shows strings, so that no name forges or hides a line of output;
two values whose names would be the same, as ``1`` and ``"1"``, are an error).  Each ``connect``/``inhibit`` is expanded
over its ``for`` clauses (first outermost); index expressions are evaluated per
combination and checked against the replication values of the behavior they
name, motor ends against the robot's signals.  Channels are numbered in
declaration order after expansion.  Warnings about unconnected ports and rules
that can never fire come last, when all wires are known.
"""
from __future__ import annotations

from typing import Any

from pcbl.core.limits import (MAX_CHANNELS, MAX_COLLECTION, MAX_INSTANCES, MAX_LOOP_WORK,
                              MAX_PROGRAM_NODES)
from pcbl.core.source import error, warning
from pcbl.core.values import format_value, printable, string_literal
from pcbl.lang import ast
from pcbl.lang.behaviors import collection_values, iteration_order, names_in
from pcbl.lang.consteval import ConstError, NotConstant, Poisoned
from pcbl.lang.model import Channel, Inhibition, InputEnd, Instance, MotorEnd
from pcbl.lang.pass_helpers import coerce, describe, zero_value
from pcbl.lang.typecheck import compatible, value_type
from sim2d.robot import signal_key


class _Stop(Exception):
    """A resource limit was reached: stop expanding (already reported)."""


def value_key(value) -> tuple:
    """Replication values are told apart by type too (1, 1.0 and true differ)."""
    return (type(value).__name__, value)


def show(value) -> str:
    return printable(value) if isinstance(value, str) else format_value(value)


def instance_name(behavior: str, value) -> str:
    return behavior if value is None else f"{behavior}[{show(value)}]"


# ----------------------------------------------------------------------------
# Instances
# ----------------------------------------------------------------------------

def expand_instances(checker) -> list[Instance]:
    out: list[Instance] = []
    nodes = 0
    for info in checker.behaviors.values():
        if info.broken:
            continue
        checker.where = info.decl.span
        values = info.values if info.values is not None else (None,)
        if len(out) + len(values) > MAX_INSTANCES:
            checker.error(info.decl.span, f"the program has more than {MAX_INSTANCES} "
                                          "behavior instances")
            info.broken = True
            break
        nodes += info.nodes * len(values)
        if nodes > MAX_PROGRAM_NODES:
            many = f" times {len(values)} instances" if info.values is not None else ""
            checker.error(info.decl.span, f"the program would compile to more than "
                                          f"{MAX_PROGRAM_NODES} nodes of code (`{info.decl.name}` "
                                          f"has {info.nodes}{many}, {nodes} so far)",
                          "replicate fewer instances or make the behavior smaller (a def "
                          "or a `for` loop keeps one copy of its code)")
            info.broken = True
            break
        var = info.decl.replicate.var if info.decl.replicate else None
        names: dict[str, Any] = {}
        for value in values:
            bindings = {} if value is None else {var: value}
            name = instance_name(info.decl.name, value)
            if name in names:
                checker.error(info.decl.replicate.collection.span,
                              f"the replication values {_literal(names[name])} and "
                              f"{_literal(value)} would both name the instance `{name}`",
                              "replicate over values of one type")
                continue
            names[name] = value
            initial = _instance_sites(checker, info, bindings, name if value is not None else "")
            info.instances[None if value is None else value_key(value)] = name
            out.append(Instance(name, info.decl, info.layer, tuple(bindings.items()),
                                types=dict(info.types), initial=initial))
    return out


def _literal(value) -> str:
    return string_literal(value) if isinstance(value, str) else format_value(value)


def _instance_sites(checker, info, bindings, name: str) -> dict[str, Any]:
    """Evaluate the behavior's per-instance expressions; return the initial values."""

    initial = {m: zero_value(t) for m, t in info.types.items()
               if not isinstance(info.members[m], ast.OutputDecl)}
    sizes: dict[int, int] = {}
    suffix = f" in {name}" if name else ""
    for i, site in enumerate(info.sites):
        if site.calls:
            _def_sensor_site(checker, site, bindings,
                             _depends(bindings, site.calls[0].args, suffix))
            continue
        try:
            value = checker.env.eval(site.expr, bindings)
        except NotConstant as exc:
            if site.kind not in ("optional", "sensor", "element", "comprehension"):
                checker.const_problem(exc, site.what, bindings, site.scope)
            continue
        except ConstError as exc:
            checker.const_problem(exc, site.what, bindings, site.scope)
            continue
        except (Poisoned, RecursionError):
            continue
        if site.kind == "init":
            initial[site.name] = coerce(value, info.types.get(site.name, "any"))
        elif site.kind in ("positive", "optional"):
            _positive(checker, site, value, suffix)
        elif site.kind == "for":
            _for_size(checker, site, value, sizes, i)
        elif site.kind == "comprehension":
            _comprehension_size(checker, site, value, sizes,
                                _depends(bindings, [site.expr], suffix))
        elif site.kind == "sensor":
            problem = sensor_index_problem(site.what, value, site.signal)
            if problem:
                checker.error(site.expr.span, problem + _depends(bindings, [site.expr], suffix))
        elif site.kind == "element":
            init = getattr(info.members.get(site.name), "init", None) if site.fixed else None
            _element_index(checker, site, value, initial,
                           _depends(bindings, [site.expr, init], suffix))
    return initial


def _depends(bindings, exprs, suffix: str) -> str:
    """``suffix`` (`` in Step[3]``) when one of ``exprs`` uses the replication variable;
    else '' (the same message for every instance is then reported once)."""
    used = set().union(*(names_in(e) for e in exprs if e is not None))
    return suffix if used & set(bindings) else ""


def sensor_index_problem(what: str, value, signal) -> str | None:
    """Why ``value`` cannot index sensor ``what`` (None when it can)."""
    if value_key(value) in {value_key(v) for v in signal.indices}:
        return None
    return f"{what}[{show(value)}]: index {show(value)} is not in {describe(signal.indices)}"


def _def_sensor_site(checker, site, bindings, suffix: str) -> None:
    """``sensor.leg[i]`` in a def with ``i`` a parameter, at one call from a rule: the
    index is checked when the call's arguments are constant (else at run time)."""
    values = dict(bindings)
    try:
        for call in site.calls:
            params = checker.defs[call.func].params
            values = {p: checker.env.eval(a, values) for p, a in zip(params, call.args)}
        value = checker.env.eval(site.expr, values)
    except (ConstError, Poisoned, RecursionError):
        return
    problem = sensor_index_problem(site.what, value, site.signal)
    if problem:
        call, reader = site.calls[0], site.calls[-1].func
        checker.report(error(call.span, f"{problem} in this call of `{call.func}`{suffix}",
                             f"`{reader}` reads {site.what}[...] with an index made from "
                             "the arguments of this call")
                       .with_notes((f"`{site.what}` is read here: {site.expr.span} "
                                    f"(in `{reader}`)",)))


def _element_index(checker, site, value, initial: dict, suffix: str) -> None:
    """A constant index of an element update ``r[i] = v``: within the vector, and
    within the list when its length is fixed (its initial value's: nothing in the
    program writes it as a whole); never negative (lists are 0-based)."""
    if isinstance(value, bool) or not isinstance(value, int):
        return                              # the typer has reported the type
    n = site.length
    if n is None and site.fixed:
        whole = initial[site.name] if site.name in initial else checker.shared.get(site.name)
        n = len(whole) if type(whole) is tuple else None
    if site.length is not None and not 0 <= value < n:
        checker.error(site.expr.span, f"index {value} is out of range for {site.what} "
                                      f"(0..{n - 1}){suffix}",
                      "a vector's components are 0..1 (.x .y), or 0..2 (.x .y .z) for a vec3")
    elif value < 0:
        checker.error(site.expr.span, f"index {value} is out of range for {site.what}: "
                                      f"lists are 0-based, indices are 0, 1, ...{suffix}")
    elif n is not None and value >= n:
        size = f"0..{n - 1}" if n else "it is empty"
        checker.error(site.expr.span, f"index {value} is out of range for {site.what} "
                                      f"({size}; lists are 0-based){suffix}",
                      f"{site.what} keeps the length of its initial value ({n}): nothing "
                      "assigns it as a whole, and an update never adds an element")


def _positive(checker, site, value, suffix: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        return  # the typer has reported the type
    if value < 1:
        checker.error(site.expr.span, f"{site.what} must be at least 1, got {value}{suffix}")


def _for_size(checker, site, value, sizes, i) -> None:
    order = iteration_order(checker, value, site.expr.span, site.what)
    if order is None:
        return
    total = len(order) * (sizes.get(site.parent, 1) if site.parent is not None else 1)
    sizes[i] = total
    if total > MAX_COLLECTION:
        checker.error(site.expr.span, f"this `for` would run {total} iterations, counting "
                                      f"enclosing loops (the limit is {MAX_COLLECTION})")
    elif total * site.work > MAX_LOOP_WORK:
        checker.error(site.expr.span, f"this `for` would make {total * site.work} steps of "
                                      f"work per slice: {total} iterations, each calling defs "
                                      f"{site.work - 1} times (the limit is {MAX_LOOP_WORK})")


def _comprehension_size(checker, site, value, sizes, suffix: str) -> None:
    """A comprehension over a constant collection: its work, counting enclosing `for`
    loops, within limits.MAX_LOOP_WORK (one over a run-time list is bounded when it
    runs: pcbl.compile.codegen)."""
    order = iteration_order(checker, value, site.expr.span, site.what)
    if order is None:
        return
    loops = sizes.get(site.parent, 1) if site.parent is not None else 1
    work = len(order) * loops * site.work
    if work > MAX_LOOP_WORK:
        each = f", each calling defs {site.work - 1} times" if site.work > 1 else ""
        times = f", {loops} times (enclosing loops)" if loops > 1 else ""
        checker.error(site.expr.span, f"this comprehension would make {work} steps of work "
                                      f"per slice: {len(order)} elements{each}{times} "
                                      f"(the limit is {MAX_LOOP_WORK}){suffix}",
                      "iterate over fewer elements, or compute the list once, as a `const`")


# ----------------------------------------------------------------------------
# Wires
# ----------------------------------------------------------------------------

def expand_wires(checker) -> tuple[list[Channel], list[Inhibition]]:
    channels: list[Channel] = []
    inhibitions: list[Inhibition] = []
    budget = [MAX_CHANNELS]
    try:
        for decl, _layer in checker.wires:
            checker.where = decl.span
            for bindings in _combinations(checker, decl, decl.clauses, {}, budget):
                if isinstance(decl, ast.Connect):
                    _connect(checker, decl, bindings, channels)
                else:
                    _inhibit(checker, decl, bindings, inhibitions)
    except _Stop:
        pass
    return channels, inhibitions


def _combinations(checker, decl, clauses, bindings, budget):
    """Every binding of the for clauses, first clause outermost."""
    if not clauses:
        budget[0] -= 1
        if budget[0] < 0:
            checker.error(decl.span, f"the wiring expands to more than {MAX_CHANNELS} channels")
            raise _Stop
        yield dict(bindings)
        return
    clause = clauses[0]
    if checker.reserved(clause.var, clause.span):
        return
    values = collection_values(checker, clause.collection, "the collection of a `for` clause",
                               bindings)
    for value in values or ():
        yield from _combinations(checker, decl, clauses[1:], {**bindings, clause.var: value}, budget)


def _connect(checker, decl: ast.Connect, bindings, channels) -> None:
    source = _port(checker, decl.source, bindings, "output", "a wire starts at an output")
    if isinstance(decl.target, ast.MotorRef):
        target = _motor(checker, decl.target, bindings)
    else:
        target = _port(checker, decl.target, bindings, "input", "a wire ends at an input or a motor")
        if target is not None:
            target = (InputEnd(target[0], target[1]), target[2], f"`{target[0]}.{target[1]}`")
    priority = _constant_int(checker, decl.priority, bindings, "the priority", 0, None)
    suppress = _constant_int(checker, decl.suppress, bindings, "the suppress duration", 0, 1)
    if source is None or target is None or priority is None or suppress is None:
        return
    (src, out, out_t), (end, in_t, shown) = source, target
    if not compatible(in_t, out_t):
        checker.error(decl.span, f"type mismatch: `{src}.{out}` sends {out_t} but {shown} "
                                 f"takes {in_t}")
        return
    if len(channels) >= MAX_CHANNELS:
        checker.error(decl.span, f"the wiring expands to more than {MAX_CHANNELS} channels")
        raise _Stop
    channels.append(Channel(len(channels), src, out, end, priority, suppress, decl.span))


def _inhibit(checker, decl: ast.Inhibit, bindings, inhibitions) -> None:
    target = _port(checker, decl.target, bindings, "output", "`inhibit` names an output")
    by = _port(checker, decl.by, bindings, "output", "`inhibit ... by` names an output")
    duration = _constant_int(checker, decl.duration, bindings, "the inhibit duration", None, 1)
    if target and by and duration is not None:
        inhibitions.append(Inhibition(target[0], target[1], by[0], by[1], duration, decl.span))


def _constant_int(checker, expr, bindings, what, default, minimum):
    if expr is None:
        return default
    try:
        value = checker.env.eval(expr, bindings)
    except (ConstError, Poisoned, RecursionError) as exc:
        checker.const_problem(exc, what, bindings)
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        checker.error(expr.span, f"{what} must be a constant int, got {value_type(value)}")
        return None
    if minimum is not None and value < minimum:
        checker.error(expr.span, f"{what} must be at least {minimum}, got {value}")
        return None
    return value


def _port(checker, ref: ast.PortRef, bindings, want: str, rule: str):
    """(instance, port, type) of one wire end, or None (reported)."""
    from pcbl.core.source import nearest_name
    from pcbl.lang.typecheck import member_kind

    info = checker.behaviors.get(ref.behavior)
    if info is None:
        near = nearest_name(ref.behavior, checker.behaviors)
        checker.error(ref.span, f"unknown behavior `{ref.behavior}`",
                      f"did you mean `{near}`?" if near else None)
        return None
    if info.broken:
        return None
    member = info.members.get(ref.port)
    if member is None or member_kind(member) != want:
        same = [n for n, m in info.members.items() if member_kind(m) == want]
        near = nearest_name(ref.port, same)
        if member is None:
            checker.error(ref.span, f"behavior `{ref.behavior}` has no {want} `{ref.port}`",
                          f"did you mean `{ref.behavior}.{near}`?" if near else None)
        else:
            checker.error(ref.span, f"`{ref.port}` is an {member_kind(member)} of "
                                    f"`{ref.behavior}`; {rule}")
        return None
    name = _instance(checker, info, ref, bindings)
    return None if name is None else (name, ref.port, info.types.get(ref.port, "any"))


def _instance(checker, info, ref: ast.PortRef, bindings) -> str | None:
    decl = info.decl
    if info.values is None:
        if ref.index is not None:
            checker.error(ref.index.span, f"`{decl.name}` is not replicated; write "
                                          f"`{decl.name}.{ref.port}`")
            return None
        return info.instances.get(None)
    clause = decl.replicate
    if ref.index is None:
        checker.error(ref.span, f"`{decl.name}` is replicated over {_collection_text(info)}; "
                                "name one instance",
                      f"e.g. `{decl.name}[{clause.var}].{ref.port}` with "
                      f"`for {clause.var} in {_source_text(info)}` at the end of the wire")
        return None
    try:
        value = checker.env.eval(ref.index, bindings)
    except (ConstError, Poisoned, RecursionError) as exc:
        checker.const_problem(exc, f"the index of `{decl.name}[...]`", bindings)
        return None
    name = info.instances.get(value_key(value))
    if name is None:
        checker.error(ref.index.span, f"{decl.name}[{show(value)}]: index {show(value)} is not "
                                      f"in {_collection_text(info)}")
    return name


def _motor(checker, ref: ast.MotorRef, bindings):
    """(MotorEnd, type, shown name) of a motor end, or None (reported)."""

    signal = checker.signal("motor", ref.name, ref.field, ref.index, ref.span)
    if signal is None:
        return None
    index = None
    if ref.index is not None and signal.indices is not None:
        try:
            index = checker.env.eval(ref.index, bindings)
        except (ConstError, Poisoned, RecursionError) as exc:
            checker.const_problem(exc, f"the index of `motor.{ref.name}[...]`", bindings)
            return None
        if value_key(index) not in {value_key(v) for v in signal.indices}:
            checker.error(ref.index.span, f"motor.{ref.name}[{show(index)}]: index {show(index)} "
                                          f"is not in {describe(signal.indices)}")
            return None
    elif ref.index is not None or signal.indices is not None:
        return None
    key = signal_key(ref.name, index, ref.field)
    return MotorEnd(key), signal.type, f"`motor.{key}`"


def _collection_text(info) -> str:
    """``LEGS (1..6)`` for a named collection, ``1..6`` for a literal one."""

    clause = info.decl.replicate
    if isinstance(clause.collection, ast.Name):
        return f"{clause.collection.id} ({describe(info.values)})"
    return describe(info.values)


def _source_text(info) -> str:

    clause = info.decl.replicate
    return clause.collection.id if isinstance(clause.collection, ast.Name) else describe(info.values)


# ----------------------------------------------------------------------------
# Warnings that need the whole wiring
# ----------------------------------------------------------------------------

def warn_unused(checker, instances, channels, inhibitions) -> None:
    fed = {(c.target.instance, c.target.port) for c in channels if isinstance(c.target, InputEnd)}
    used = {(c.source, c.output) for c in channels} | \
           {(i.by_instance, i.by_output) for i in inhibitions}
    for info in checker.behaviors.values():
        if info.broken or not info.instances:
            continue
        names = list(info.instances.values())
        for port, member in info.members.items():
            if isinstance(member, ast.InputDecl):
                _warn_port(checker, info, member, names, fed, "input", "is never connected")
            elif isinstance(member, ast.OutputDecl):
                _warn_port(checker, info, member, names, used, "output", "is connected to nothing")
        for span, port in info.received_rules:
            if isinstance(info.members.get(port), ast.InputDecl) and not any((n, port) in fed for n in names):
                checker.report(warning(span, f"this rule can never fire: input `{port}` has "
                                             "no incoming wire",
                                       "connect an output to it (or inject messages from the host)"))


def _warn_port(checker, info, member, names, linked, kind, verb) -> None:
    missing = [n for n in names if (n, member.name) not in linked]
    if not missing:
        return
    if len(missing) == len(names):
        checker.report(warning(member.span, f"{kind} `{member.name}` of `{info.decl.name}` {verb}"))
        return
    shown = ", ".join(missing[:3]) + (f" and {len(missing) - 3} more" if len(missing) > 3 else "")
    checker.report(warning(member.span, f"{kind} `{member.name}` {verb} for {shown}"))
