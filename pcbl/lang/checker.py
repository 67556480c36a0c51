"""The checker: from parsed files to a :class:`~pcbl.lang.model.LinkedProgram`.

It parses, merges includes (:mod:`pcbl.lang.loader`), collects the program's global
names, evaluates constants (:mod:`pcbl.lang.consteval`), types every expression
(:mod:`pcbl.lang.typecheck`), checks each behavior's members and rules (:mod:`pcbl.lang.behaviors`),
then expands replication into instances and wires into channels
(:mod:`pcbl.lang.wiring`).  All diagnostics of all files are collected; any error
raises one :class:`PCBLError`.  No input, however wrong, makes it raise anything
else: an unexpected exception becomes an "internal error" diagnostic (a bug to fix).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from pcbl.lang import ast
from pcbl.core.builtins import BUILTINS
from pcbl.lang.consteval import ConstEnv, ConstError, NotConstant, Poisoned
from pcbl.core.limits import MAX_DEF_CALLS, MAX_DEF_DEPTH
from pcbl.lang.loader import load
from pcbl.lang.model import LinkedProgram
from pcbl.core.source import NO_SPAN, Diagnostic, PCBLError, Source, Span, error, nearest_name, warning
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
               *, robots: dict[str, RobotSpec] | None = None) -> LinkedProgram:
    """Read, parse and check the file at ``path`` (and what it includes)."""
    try:
        text = Source.from_path(path).text
    except (OSError, UnicodeDecodeError) as exc:
        reason = "not UTF-8 text" if isinstance(exc, UnicodeDecodeError) else (exc.strerror or str(exc))
        raise PCBLError([error(Span(str(path), 1, 1), f"cannot read {path}: {reason}")]) from None
    return check_text(text, str(path), natives, robots=robots)


def check_program(program: ast.Program, source: Source | None = None,
                  natives: dict[str, Callable] | None = None, *,
                  robots: dict[str, RobotSpec] | None = None, parse=None) -> LinkedProgram:
    """Check an already parsed program (hand-built ASTs in tests use this)."""
    if parse is None:
        from pcbl.lang.parser import parse
    checker = Checker(natives, robots)
    checker.where = program.span
    loaded = checker.guarded(lambda: load(program, source, parse))
    if loaded is None:
        raise PCBLError(checker.diagnostics, {source.path: source} if source else {})
    checker.diagnostics.extend(loaded.diagnostics)
    if loaded.parse_failed:
        raise PCBLError(checker.diagnostics, loaded.sources)
    linked = checker.guarded(lambda: checker.run(program.path, loaded.decls, loaded.sources))
    errors = [d for d in checker.diagnostics if d.is_error]
    if errors or linked is None:
        raise PCBLError(checker.diagnostics, loaded.sources)
    return linked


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
        self._layer_spans: dict[str, Span] = {}
        self._def_results: dict = {}
        self._broken_defs: set[str] = set()
        self.def_costs: dict[str, int] = {}
        """Def calls one call of each def makes (see check_def_costs)."""
        self._def_depth = 0
        self.where: Span = NO_SPAN

    # -- reporting ------------------------------------------------------------

    def report(self, diagnostic: Diagnostic) -> None:
        key = (diagnostic.span, diagnostic.severity, diagnostic.message)
        if key not in self._reported:
            self._reported.add(key)
            self.diagnostics.append(diagnostic)

    def error(self, span: Span, message: str, hint: str | None = None) -> None:
        self.report(error(span, message, hint))

    def guarded(self, work: Callable):
        """Run ``work``; an unexpected exception becomes an internal-error diagnostic."""
        try:
            return work()
        except Exception as exc:  # last resort: a checker bug must not reach the user raw
            self.error(self.where, f"internal error in the checker: {type(exc).__name__}: {exc}",
                       "this is a bug in PCBL, not in your program; please report it")
            return None

    # -- the phases -------------------------------------------------------------

    def run(self, path: str, decls: list, sources: dict[str, Source]) -> LinkedProgram:
        from pcbl.lang import learner_lowering
        from pcbl.lang import behaviors as rules
        from pcbl.lang import wiring

        for decl in decls:
            self.declare(decl, None)
        self.check_constants()
        self.check_defs()
        self.check_shared()
        learner_lowering.expand(self)
        for info in self.behaviors.values():
            self.where = info.decl.span
            rules.check_behavior(self, info)
        instances = wiring.expand_instances(self)
        channels, inhibitions = wiring.expand_wires(self)
        if not any(d.is_error for d in self.diagnostics):  # else mostly noise from broken wires
            wiring.warn_unused(self, instances, channels, inhibitions)
            self.warn_unused_constants()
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
            if decl.name in self._layer_spans:
                self.error(decl.span, f"layer `{decl.name}` is already defined (first defined "
                                      f"here: {where(self._layer_spans[decl.name], decl.span)})")
            else:
                self._layer_spans[decl.name] = decl.span
                self.layers.append(decl.name)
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
        if isinstance(exc, NotConstant) and exc.name is not None:
            self._not_constant(exc, context, bindings, scope)
        elif isinstance(exc, NotConstant) and context != "a constant":
            self.error(exc.span, f"{context} must be a compile-time constant, but {exc.what} is not")
        else:
            self.error(exc.span, exc.message, exc.hint)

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
            near = nearest_name(name, list(self.consts) + list(bindings))
            self.error(exc.span, f"unknown name `{name}`", f"did you mean `{near}`?" if near else None)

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
            ExprTyper(self, scope, self.report, pure=True).type_of(decl.body)
            if sum(d.is_error for d in self.diagnostics) > before:
                self._broken_defs.add(name)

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


def where(first: Span, here: Span) -> str:
    """'line 3' in the same file, else 'path:3:1'."""
    return f"line {first.line}" if first.path == here.path else str(first)


def describe(values) -> str:
    """Short text of a collection for messages: ``1..6`` or ``[1, 3, 5]``."""
    from pcbl.core.values import format_value

    values = tuple(values)
    ints = [v for v in values if isinstance(v, int) and not isinstance(v, bool)]
    if values and len(ints) == len(values) and len(values) > 2 \
            and list(values) == list(range(values[0], values[0] + len(values))):
        return f"{values[0]}..{values[-1]}"
    shown = ", ".join(format_value(v) for v in values[:8])
    return "[" + shown + (", ..." if len(values) > 8 else "") + "]"


_ZERO = {"bool": False, "int": 0, "float": 0.0, "str": "", "list": (), "map": {}}


def zero_value(t: str):
    """The default of an input or register declared with a type but no value."""
    from pcbl.core.values import Vec

    if t == "vec2":
        return Vec(0, 0)
    if t == "vec3":
        return Vec(0, 0, 0)
    return _ZERO.get(t)


def coerce(value, t: str):
    """An int stored where a float is declared becomes a float (prints as 1.0)."""
    if t == "float" and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value
