"""The checker: from parsed files to a :class:`~pcbl.lang.model.LinkedProgram`.

It parses, merges includes (:mod:`pcbl.lang.loader`), collects the program's global
names, evaluates constants (:mod:`pcbl.lang.consteval`), types every expression
(:mod:`pcbl.lang.typecheck`), checks each behavior's members and rules (:mod:`pcbl.lang.behaviors`),
then expands replication into instances and wires into channels
(:mod:`pcbl.lang.wiring`).  All diagnostics of all files are collected; any error
raises one :class:`PCBLError`.  No input, however wrong, makes it raise anything
else: any other exception is a bug of PCBL, and it propagates as it is (the CLI
reports it as an internal error, exit 3), never dressed as a diagnostic of the program.
A diagnostic in an included file carries ``note: included from ...`` lines
(:meth:`pcbl.lang.loader.Loaded.annotate`).  :func:`check_files` checks several files
as ``pcbl check`` does (included files through their includers, each diagnostic once).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Any, Callable

from pcbl.core.builtins import BUILTINS
from pcbl.core.limits import MAX_DEF_CALLS, MAX_DEF_DEPTH
from pcbl.core.source import (NO_SPAN, Diagnostic, PCBLError, Source, Span, error, nearest_name,
                              warning)
from pcbl.lang import ast
from pcbl.lang.consteval import ConstEnv, ConstError, NotConstant, Poisoned, SensorInDef
from pcbl.lang.loader import file_identity, load
from pcbl.lang.model import LinkedProgram
from pcbl.lang.pass_helpers import coerce, describe, where
from pcbl.lang.typecheck import ExprTyper, Scope, Symbol, compatible, element_type, value_type
from sim2d.robot import RobotSpec, Signal


def check_text(text: str, path: str = "<string>", natives: dict[str, Callable] | None = None,
               *, robots: dict[str, RobotSpec] | None = None) -> LinkedProgram:
    """Parse and check ``text``; ``robots`` adds robot specs by name (tests, hosts)."""
    from pcbl.lang.parser import parse

    source = Source(path, text)
    program = parse(text, path)
    return check_program(program, source, natives, robots=robots, parse=parse)


def check_file(path: str, natives: dict[str, Callable] | None = None,
               *, robots: dict[str, RobotSpec] | None = None, parse=None) -> LinkedProgram:
    """Read, parse and check the file at ``path`` (and what it includes)."""
    try:
        text = Source.from_path(path).text
    except (OSError, UnicodeDecodeError) as exc:
        reason = "not UTF-8 text" if isinstance(exc, UnicodeDecodeError) else (exc.strerror or str(exc))
        raise PCBLError([error(Span(str(path), 1, 1), f"cannot read {path}: {reason}")]) from None
    if parse is None:
        return check_text(text, str(path), natives, robots=robots)
    source = Source(str(path), text)
    return check_program(parse(text, str(path)), source, natives, robots=robots, parse=parse)


@dataclass
class FileCheck:
    """The outcome of one file of :func:`check_files`."""

    path: str
    diagnostics: list[Diagnostic] = field(default_factory=list)
    """All diagnostics of the program, sorted (none when ``part_of`` is set)."""
    sources: dict[str, Source] = field(default_factory=dict)
    fresh: list[Diagnostic] = field(default_factory=list)
    """The diagnostics that no earlier file of the list reported (a file included by
    several programs has its warnings shown once)."""
    part_of: str | None = None
    """Another file of the list that includes this one: it was checked as part of
    that program, not as a program of its own."""

    @property
    def errors(self) -> int:
        return sum(d.is_error for d in self.diagnostics)


def check_files(paths, natives: dict[str, Callable] | None = None, *,
                robots: dict[str, RobotSpec] | None = None) -> list[FileCheck]:
    """Check several files as ``pcbl check A B ...`` does, one :class:`FileCheck` each,
    in order.

    A file that another file of the list includes (directly or through others) is
    not a program of its own (it may be a library of constants, or a lower layer
    whose inputs the upper layers feed): it is checked as part of the first such
    file that no other file of the list includes (mutual includes: the first named).
    A diagnostic that an earlier program already reported (a file included by both)
    is not in ``fresh``.  Each file is parsed once.
    """
    from pcbl.lang.parser import memoized

    parse = memoized()
    paths = [str(p) for p in paths]
    ids = [file_identity(p) for p in paths]
    closures = [_include_closure(p, parse) for p in paths]

    def included_by(i: int, j: int) -> bool:
        return ids[j] != ids[i] and ids[i] in closures[j]

    def is_root(i: int) -> bool:
        return not any(included_by(i, j) and (ids[j] not in closures[i] or j < i)
                       for j in range(len(paths)))

    roots = [i for i in range(len(paths)) if is_root(i)]
    results: list[FileCheck] = []
    seen: set[tuple] = set()
    for i, path in enumerate(paths):
        owner = next((j for j in roots if included_by(i, j)), None) if i not in roots else None
        if owner is not None:
            results.append(FileCheck(path, part_of=paths[owner]))
            continue
        try:
            linked = check_file(path, natives, robots=robots, parse=parse)
            found, sources = sorted(linked.diagnostics), linked.sources
        except PCBLError as exc:
            found, sources = list(exc.diagnostics), exc.sources
        keys = [(file_identity(d.span.path), d.span.line, d.span.column, d.severity, d.message)
                for d in found]
        fresh = [d for d, key in zip(found, keys) if key not in seen]
        seen.update(keys)
        results.append(FileCheck(path, found, sources, fresh))
    return results


def _include_closure(path: str, parse) -> set[str]:
    """The identities of ``path`` and of every file it includes (as far as they parse)."""
    try:
        source = Source.from_path(path)
        program = parse(source.text, path)
        loaded = load(program, source, parse)
    except Exception:              # unreadable or unparsable: checking it will say why
        return {file_identity(path)}
    return {file_identity(p) for p in loaded.sources} | {file_identity(path)}


def check_program(program: ast.Program, source: Source | None = None,
                  natives: dict[str, Callable] | None = None, *,
                  robots: dict[str, RobotSpec] | None = None, parse=None,
                  read=Source.from_path) -> LinkedProgram:
    """Check an already parsed program (hand-built ASTs in tests use this); ``read``
    reads included files (pcbl.lang.loader.Read)."""
    if parse is None:
        from pcbl.lang.parser import parse
    checker = Checker(natives, robots)
    checker.where = program.span
    loaded = load(program, source, parse, read)
    checker.diagnostics.extend(loaded.diagnostics)
    if loaded.parse_failed:
        raise PCBLError([loaded.annotate(d) for d in checker.diagnostics], loaded.sources)
    linked = checker.run(program.path, loaded.decls, loaded.sources)
    errors = [d for d in checker.diagnostics if d.is_error]
    if errors:
        raise PCBLError([loaded.annotate(d) for d in checker.diagnostics], loaded.sources)
    # Where each included file was included from, as `note:` lines (gcc's "In file
    # included from").
    return replace(linked, diagnostics=tuple(loaded.annotate(d) for d in linked.diagnostics))


@dataclass
class BehaviorInfo:
    """What the checker learns about one behavior declaration."""

    decl: ast.Behavior
    layer: str | None
    members: dict[str, Any] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)
    values: tuple | None = None
    """Replication values in iteration order, or None when not replicated."""
    broken: bool = False
    """Replication failed: no instances, and wires to it are not checked."""
    sites: list = field(default_factory=list)
    """Expressions evaluated per instance (see :mod:`pcbl.lang.behaviors`)."""
    received_rules: list = field(default_factory=list)
    """(whenever span, input) for rules that can fire only when the input receives."""
    instances: dict = field(default_factory=dict)
    """(type, value) of the replication value (None unreplicated) -> instance name."""
    nodes: int = 0
    """The size of one instance's compiled code (pcbl.lang.compiled_size)."""


class Checker:
    """Global names, constants, defs, shared registers and the robot."""

    def __init__(self, natives=None, robots=None):
        self.diagnostics: list[Diagnostic] = []
        self._reported: set = set()
        self.natives: dict[str, Callable] = dict(natives or {})
        self.robots = dict(robots or {})
        self.consts: dict[str, ast.ConstDecl] = {}
        self.defs: dict[str, ast.DefDecl] = {}
        self.shared_decls: dict[str, ast.SharedDecl] = {}
        self.shared: dict[str, Any] = {}
        self.shared_types: dict[str, str] = {}
        self.behaviors: dict[str, BehaviorInfo] = {}
        self.layers: list[str] = []
        self.wires: list[tuple[Any, str | None]] = []
        self.learner_decls: list = []
        """(ast.Learner, layer, BehaviorInfo) of each learner block (pcbl.lang.learner_lowering)."""
        self.learners: list = []
        """The LearnerSpec of each learner block (LinkedProgram.learners)."""
        self.robot: RobotSpec | None = None
        self.robot_decl: ast.RobotDecl | None = None
        self.env = ConstEnv(self.consts, self.defs)
        self.const_scope = Scope()
        self.globals = self.const_scope.child()
        self._global_names: dict[str, tuple[str, Span]] = {}
        self._layer_spans: dict[str, dict[str, Span]] = {}
        """Layer name -> file -> the span of its `layer` block in that file."""
        self._def_results: dict = {}
        self._broken_defs: set[str] = set()
        self.def_costs: dict[str, int] = {}
        """Def calls one call of each def makes (see check_def_costs)."""
        self._def_depth = 0
        self._sensor_reads: dict[str, list] = {}
        """Memo of def_sensor_reads."""
        self.plain_writes: dict[str, set[str]] | None = None
        """Behavior -> the names its rules write as a whole (pcbl.lang.behaviors.whole_writes)."""
        self.where: Span = NO_SPAN

    # -- reporting ------------------------------------------------------------

    def report(self, diagnostic: Diagnostic) -> None:
        key = (diagnostic.span, diagnostic.severity, diagnostic.message)
        if key not in self._reported:
            self._reported.add(key)
            self.diagnostics.append(diagnostic)

    def error(self, span: Span, message: str, hint: str | None = None) -> None:
        self.report(error(span, message, hint))

    # -- the phases -------------------------------------------------------------

    def run(self, path: str, decls: list, sources: dict[str, Source]) -> LinkedProgram:
        from pcbl.lang import behaviors as rules
        from pcbl.lang import compiled_size, learner_lowering, wiring

        for decl in decls:
            self.declare(decl, None)
        self.check_constants()
        self.check_defs()
        self.check_shared()
        learner_lowering.expand(self)
        for info in self.behaviors.values():
            self.where = info.decl.span
            rules.check_behavior(self, info)
            compiled_size.check_behavior(self, info)
        instances = wiring.expand_instances(self)
        channels, inhibitions = wiring.expand_wires(self)
        if not any(d.is_error for d in self.diagnostics):  # else mostly noise from broken wires
            if self.behaviors:
                wiring.warn_unused(self, instances, channels, inhibitions)
                self.warn_unused_constants()
            else:                          # every constant is unused: one warning says it
                self.warn_no_behaviors(path, decls)
        return LinkedProgram(
            path=path, robot=self.robot,
            constants=self.env.good_values(),
            functions=dict(self.defs), natives=dict(self.natives),
            shared=dict(self.shared), shared_types=dict(self.shared_types),
            instances=tuple(instances), channels=tuple(channels),
            inhibitions=tuple(inhibitions), layers=tuple(self.layers), sources=dict(sources),
            learners=tuple(self.learners),
            diagnostics=tuple(sorted(d for d in self.diagnostics if not d.is_error)))

    # -- declarations -----------------------------------------------------------

    def declare(self, decl, layer: str | None) -> None:
        self.where = decl.span
        if isinstance(decl, ast.RobotDecl):
            self._robot(decl, layer)
        elif isinstance(decl, ast.Include):
            self.error(decl.span, "`include` must be at the top level of a file, not in a layer")
        elif isinstance(decl, ast.ConstDecl):
            if self.global_name(decl.name, "constant", decl.span):
                self.consts[decl.name] = decl
                self.const_scope.names[decl.name] = Symbol(decl.name, "const", "any", decl.span, decl)
        elif isinstance(decl, ast.DefDecl):
            if self.global_name(decl.name, "def", decl.span):
                self.defs[decl.name] = decl
        elif isinstance(decl, ast.SharedDecl):
            if self.global_name(decl.name, "shared register", decl.span):
                self.shared_decls[decl.name] = decl
        elif isinstance(decl, ast.Layer):
            self._layer(decl, layer)
        elif isinstance(decl, ast.Behavior):
            self._behavior_decl(decl, layer)
        elif isinstance(decl, (ast.Connect, ast.Inhibit)):
            self.wires.append((decl, layer))
        elif isinstance(decl, ast.Learner):
            from pcbl.lang.learner_lowering import declare

            declare(self, decl, layer)

    def reserved(self, name: str, span: Span) -> bool:
        if name.startswith("__"):
            self.error(span, f"names starting with `__` are reserved (`{name}`)")
            return True
        return False

    def global_name(self, name: str, kind: str, span: Span) -> bool:
        """Enter a const/def/shared name; False (and an error) when taken or reserved."""
        if self.reserved(name, span):
            return False
        if name in self._global_names:
            other_kind, other = self._global_names[name]
            self.error(span, f"{kind} `{name}` is already defined as a {other_kind} "
                             f"(first defined here: {where(other, span)})")
            return False
        self._global_names[name] = (kind, span)
        return True

    def _robot(self, decl: ast.RobotDecl, layer) -> None:
        if layer is not None:
            self.error(decl.span, "`robot` must be at the top level, not in a layer")
            return
        if self.robot_decl is not None:
            if decl.name != self.robot_decl.name:
                self.error(decl.span, f"the program is already bound to robot "
                                      f"`{self.robot_decl.name}` (first defined here: "
                                      f"{where(self.robot_decl.span, decl.span)})")
            return
        self.robot_decl = decl
        spec = self.robots.get(decl.name)
        if spec is None:
            from sim2d import registry
            try:
                spec = registry.robot_spec(decl.name)
            except Exception as exc:  # a broken simulator module is a user-visible problem
                self.error(decl.span, f"robot `{decl.name}` cannot be loaded: {exc}")
                return
            if spec is None:
                names = sorted(set(registry.names()) | set(self.robots))
                near = nearest_name(decl.name, names)
                self.error(decl.span, f"unknown robot `{decl.name}`",
                           f"did you mean `{near}`?" if near else "known robots: " + ", ".join(names))
                return
        self.robot = spec

    def _layer(self, decl: ast.Layer, layer) -> None:
        if layer is not None:
            self.error(decl.span, f"layers cannot be nested (`{decl.name}` is inside `{layer}`)")
            return
        if not self.reserved(decl.name, decl.span):
            # A layer may span files: a `layer NAME { }` of another file adds to it, and
            # the layer stays where it first appeared.  Within one file it is one block.
            opened = self._layer_spans.setdefault(decl.name, {})
            if decl.span.path in opened:
                first = opened[decl.span.path]
                self.error(decl.span, f"layer `{decl.name}` is already defined (first defined "
                                      f"here: {where(first, decl.span)})",
                           f"put these declarations in that block: a layer is one block "
                           f"per file (another file may add to `{decl.name}` with its own "
                           f"`layer {decl.name} {{ ... }}`)")
            else:
                if not opened:
                    self.layers.append(decl.name)
                opened[decl.span.path] = decl.span
        for item in decl.items:
            self.declare(item, decl.name)

    def _behavior_decl(self, decl: ast.Behavior, layer) -> None:
        if self.reserved(decl.name, decl.span):
            return
        if decl.name in self.behaviors:
            first = self.behaviors[decl.name].decl.span
            self.error(decl.span, f"behavior `{decl.name}` is already defined "
                                  f"(first defined here: {where(first, decl.span)})")
            return
        self.behaviors[decl.name] = BehaviorInfo(decl, layer)

    # -- constants ----------------------------------------------------------------

    def check_constants(self) -> None:
        """Evaluate every constant, dependencies first, so that a long chain of
        constants never nests deeply in Python."""
        from pcbl.lang.behaviors import dependency_order

        order, cycles = dependency_order(self.consts, self.defs)
        for cycle in cycles:
            first = self.consts[cycle[0]]
            self.error(first.span, f"constant `{cycle[0]}` is defined in terms of itself "
                                   f"({' -> '.join(cycle)})")
            for name in cycle[:-1]:
                self.env.mark_failed(name)
        for name in order:
            decl = self.consts[name]
            self.where = decl.span
            try:
                self.env.const(name, decl.span)
            except RecursionError:
                self.error(decl.span, f"constant `{name}` is defined through too long a "
                                      "chain of other constants")
            except (ConstError, Poisoned):
                pass
        done = set()
        for exc in self.env.failures.values():
            if id(exc) not in done:
                done.add(id(exc))
                self.const_problem(exc, "a constant")

    def const_problem(self, exc: Exception, context: str, bindings=(), scope=None) -> None:
        """Report why a constant evaluation failed, in words fit for ``context``.
        ``scope`` is given inside behaviors, where the typer already reported
        unknown names."""
        if isinstance(exc, Poisoned):
            return
        if isinstance(exc, RecursionError):
            self.error(self.where, f"{context} is nested too deeply")
            return
        if isinstance(exc, SensorInDef):
            self._sensor_in_def(exc, context)
        elif isinstance(exc, NotConstant) and exc.name is not None:
            self._not_constant(exc, context, bindings, scope)
        elif isinstance(exc, NotConstant) and context != "a constant":
            self.error(exc.span, f"{context} must be a compile-time constant, but {exc.what} is not")
        else:
            self.error(exc.span, exc.message, exc.hint)

    def _sensor_in_def(self, exc: SensorInDef, context: str) -> None:
        """``const X = foot_x(1)`` with ``def foot_x(i) = sensor.leg[i].x``: reported
        at the call, with a note at the sensor read."""
        through = f" (through `{exc.reader}`)" if exc.reader != exc.func else ""
        sensor = f"sensor.{exc.ref.name}"
        self.report(error(exc.span, f"a def that reads a sensor is not constant: {context} "
                                    f"cannot call `{exc.func}`, which reads `{sensor}`{through}",
                          "call it from a rule, where sensors have values (constants are "
                          "computed before the robot runs)")
                    .with_notes((f"`{sensor}` is read here: {exc.ref.span}",)))

    def _not_constant(self, exc: NotConstant, context: str, bindings, scope) -> None:
        name = exc.name
        if exc.what.startswith("function"):
            if name in self.natives:
                self.error(exc.span, f"native function `{name}` cannot be used in {context} "
                                     "(natives run only at run time)")
            elif scope is None:
                near = nearest_name(name, list(self.defs) + list(BUILTINS))
                self.error(exc.span, f"unknown function `{name}`",
                           f"did you mean `{near}`?" if near else None)
            return
        if name.startswith("__"):
            if scope is None:
                self.error(exc.span, f"names starting with `__` are reserved (`{name}`)")
            return
        known = scope.lookup(name) is not None if scope is not None else (
            name in self._global_names or self.globals.lookup(name) is not None)
        if known:
            what = "a constant" if context == "a constant" else context
            self.error(exc.span, f"{what} must be a compile-time constant, but `{name}` is not")
        elif scope is None:
            near = nearest_name(name, itertools.chain(self.consts, bindings) if bindings
                                else self.consts)
            self.error(exc.span, f"unknown name `{name}`", f"did you mean `{near}`?" if near else None)

    def warn_no_behaviors(self, path: str, decls: list) -> None:
        """A program that does nothing: at its `robot` line, else at the file's start."""
        robot = self.robot_decl
        span = robot.span if robot is not None and robot.span.path == path else Span(path, 1, 1)
        if not decls:
            self.report(warning(span, "the program is empty: it has no behaviors and does "
                                      "nothing when run",
                                "add a behavior, e.g. `behavior Hello { every 10 "
                                "{ log \"hello\" } }`"))
            return
        self.report(warning(span, "the program has no behaviors: it does nothing when run",
                            "add a `behavior`, or check this file through one that "
                            "includes it (a file meant only for `include`)"))

    def warn_unused_constants(self) -> None:
        for name, decl in self.consts.items():
            if name not in self.env.used:
                self.report(warning(decl.span, f"constant `{name}` is never used"))

    def const_type(self, name: str) -> str:
        self.env.used.add(name)
        try:
            return value_type(self.env.const(name, NO_SPAN))
        except (ConstError, Poisoned, RecursionError):
            return "any"

    def try_constant(self, expr) -> tuple[bool, Any]:
        return self.env.try_eval(expr)

    def element_type_of(self, expr) -> str:
        ok, value = self.try_constant(expr)
        if ok and isinstance(value, dict):
            return element_type(value.values())
        if ok and isinstance(value, tuple):
            return element_type(value)
        return "any"

    # -- defs ---------------------------------------------------------------------

    def check_defs(self) -> None:
        from pcbl.lang.behaviors import call_graph_cycles

        for cycle in call_graph_cycles(self.defs):
            first = self.defs[cycle[0]]
            self.error(first.span, f"def `{cycle[0]}` is recursive ({' -> '.join(cycle)}); "
                                   "defs may not call themselves, directly or through others")
            self._broken_defs.update(cycle)
        self.check_def_costs()
        for name, decl in self.defs.items():
            self.where = decl.span
            scope = self.const_scope.child()
            for p in decl.params:
                if self.reserved(p, decl.span):
                    continue
                if p in scope.names:
                    self.error(decl.span, f"parameter `{p}` of `{name}` appears twice")
                scope.names[p] = Symbol(p, "param", "any", decl.span)
            before = sum(d.is_error for d in self.diagnostics)
            typer = ExprTyper(self, scope, self.report, pure=True)
            typer.on_sensor = self._def_sensor_index
            typer.type_of(decl.body)
            if sum(d.is_error for d in self.diagnostics) > before:
                self._broken_defs.add(name)

    def _def_sensor_index(self, ref: ast.SensorRef, signal: Signal) -> None:
        """A sensor index in a def body that is constant by itself is checked there
        (one that depends on the parameters, at each call: def_sensor_reads)."""
        from pcbl.lang.wiring import sensor_index_problem

        ok, value = self.env.try_eval(ref.index)
        problem = sensor_index_problem(f"sensor.{ref.name}", value, signal) if ok else None
        if problem:
            self.error(ref.index.span, problem)

    def def_sensor_reads(self, name: str, depth: int = 0) -> list:
        """The indexed sensor reads in def ``name`` whose index depends on parameters,
        in its body or in the defs it calls: ``(calls, SensorRef, Signal)``, ``calls``
        the chain of calls from its body down to the def that reads.  A rule's call of
        ``name`` checks them with its arguments when they are constant
        (pcbl.lang.behaviors, ``sensor`` sites); other indices are checked at run time."""
        from pcbl.lang.behaviors import expression_nodes

        if name in self._sensor_reads:
            return self._sensor_reads[name]
        self._sensor_reads[name] = []          # guards against re-entry
        out: list = []
        if name in self._broken_defs or self.robot is None or depth >= MAX_DEF_DEPTH:
            return out
        for node in expression_nodes(self.defs[name].body):
            if isinstance(node, ast.SensorRef) and node.index is not None:
                signal = self.robot.find("sensor", node.name, node.field)
                if signal is not None and signal.indices is not None \
                        and not self.env.try_eval(node.index)[0]:
                    out.append(((), node, signal))
            elif isinstance(node, ast.Call) and node.func in self.defs \
                    and len(node.args) == len(self.defs[node.func].params):
                out += [((node, *calls), ref, signal)
                        for calls, ref, signal in self.def_sensor_reads(node.func, depth + 1)]
        self._sensor_reads[name] = out
        return out

    def check_def_costs(self) -> None:
        """Bounded work per slice also holds through defs (limits.MAX_DEF_CALLS)."""
        from pcbl.lang.behaviors import calls_in, def_call_costs

        acyclic = {n: d for n, d in self.defs.items() if n not in self._broken_defs}
        costs = def_call_costs(acyclic)
        self.def_costs = costs
        for name, cost in costs.items():
            # Report the first def over the limit, not every def that calls it.
            if cost > MAX_DEF_CALLS and all(costs[c] <= MAX_DEF_CALLS
                                            for c in calls_in(self.defs[name].body)
                                            if c in costs):
                self.error(self.defs[name].span,
                           f"one call of `{name}` makes {cost} calls of defs "
                           f"(the limit is {MAX_DEF_CALLS})",
                           "call it once (e.g. `let v = ...` in the rule) and pass the value on")
                self._broken_defs.add(name)

    def def_result(self, name: str, args: list[str], span: Span, report) -> str:
        """Result type of calling def ``name`` with ``args``; a body that cannot take
        those types is reported at the call."""
        if name in self._broken_defs:
            return "any"
        if self._def_depth >= MAX_DEF_DEPTH:
            report(error(span, f"calls of defs nest deeper than {MAX_DEF_DEPTH}"))
            return "any"
        self._def_depth += 1
        try:
            return self._def_result(name, args, span, report)
        finally:
            self._def_depth -= 1

    def _def_result(self, name: str, args: list[str], span: Span, report) -> str:
        key = (name, tuple(args))
        if key not in self._def_results:
            self._def_results[key] = ("any", None)  # guards against re-entry
            decl = self.defs[name]
            scope = self.const_scope.child()
            for p, t in zip(decl.params, args):
                scope.names[p] = Symbol(p, "param", t, decl.span)
            found: list[Diagnostic] = []
            result = ExprTyper(self, scope, found.append, pure=True).type_of(decl.body)
            problem = next((d.message for d in found if d.is_error), None)
            if problem and " cannot be called with (" in problem:
                problem = problem.rsplit("): ", 1)[-1]  # name the root cause once
            self._def_results[key] = (result, problem)
        result, problem = self._def_results[key]
        if problem:
            report(error(span, f"`{name}` cannot be called with ({', '.join(args)}): {problem}"))
        return result

    # -- shared registers and types -------------------------------------------------

    def check_shared(self) -> None:
        for name, decl in self.shared_decls.items():
            self.where = decl.span
            declared = self.type_ref(decl.type)
            value, ok = None, True
            try:
                value = self.env.eval(decl.init)
            except (ConstError, Poisoned, RecursionError) as exc:
                self.const_problem(exc, f"the initial value of shared `{name}`")
                ok = False
            t = declared or (value_type(value) if ok else "any")
            if ok and declared and not compatible(declared, value_type(value)):
                self.error(decl.init.span, f"shared `{name}` is {declared} but its initial "
                                           f"value is {value_type(value)}")
            self.shared[name] = coerce(value, t)
            self.shared_types[name] = t
            self.globals.names[name] = Symbol(name, "shared", t, decl.span, decl)

    def type_ref(self, ref: ast.TypeRef | None) -> str | None:
        """The type named by an annotation (None when absent; ``any`` when unknown)."""
        if ref is None:
            return None
        if ref.name not in ast.TYPE_NAMES:
            near = nearest_name(ref.name, ast.TYPE_NAMES)
            self.error(ref.span, f"unknown type `{ref.name}`",
                       f"did you mean `{near}`?" if near else "types: " + ", ".join(ast.TYPE_NAMES))
            return "any"
        return ref.name

    # -- the robot ------------------------------------------------------------------

    def signal(self, kind: str, name: str, fld: str | None, index, span: Span) -> Signal | None:
        """The robot's sensor or motor ``name[.field]``, or None (and an error)."""
        shown = f"{kind}.{name}" + ("[...]" if index is not None else "") + (f".{fld}" if fld else "")
        if self.robot is None:
            if self.robot_decl is None:
                self.error(span, f"`{shown}` needs a robot, but the program has no `robot` "
                                 "declaration", "add `robot NAME` at the top, e.g. `robot cart`")
            return None
        signal = self.robot.find(kind, name, fld)
        if signal is None:
            wanted = name + ("[]" if index is not None else "") + (f".{fld}" if fld else "")
            near = nearest_name(wanted, self.robot.names(kind))
            self.error(span, f"robot `{self.robot.name}` has no {kind} `{wanted}`",
                       f"did you mean `{kind}.{near}`?" if near else
                       f"its {kind}s: " + ", ".join(self.robot.names(kind)))
            return None
        if signal.indices is None and index is not None:
            self.error(span, f"{kind} `{name}` takes no index")
        elif signal.indices is not None and index is None:
            self.error(span, f"{kind} `{name}` needs an index, one of {describe(signal.indices)}",
                       f"write `{kind}.{name}[i]" + (f".{fld}`" if fld else "`"))
        return signal
