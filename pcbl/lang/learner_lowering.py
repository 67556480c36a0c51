"""Learner blocks become an ordinary behavior, its wires and a LearnerSpec (docs/language.md
section 5).

``learner Gait { feature ..; motor ..; reward = ..; decide when ..; parameters {..};
rule when .. do ..; frozen; other behavior members }`` lowers to ``behavior Gait`` with
the block's own members (inputs, registers, rules), one output per place an action
sends to (wired there at priority 0) and, first of its rules, the arbiter rule::

    whenever true {
      let choice = __arbiter(<decide>, <reward>, <feature 1>, ..., <feature n>)
      if choice[0] == 0 { <sends of action 0 of motor 0> } elif choice[0] == 1 { .. }
      ...
    }

so features, reward and sends are typed, checked, lowered to machines and generated
like any other PCBL code.  ``__arbiter`` (:mod:`pcbl.runtime.arbiter`, bound by the runtime)
sums the reward of the slices since the last decision and, in slices where
``decide`` holds, runs one slice of the partial rule algorithm (Algorithm 6.1 or 6.5)
and returns the chosen action of every motor (-1 elsewhere).  Each partial rule
w = (v, c) of the controller means ``whenever v { propose c with q, e, relevance }``;
the arbiter holds them as the rows of one rule table, since learning adds and removes
rules while the program runs (``pcbl compile --emit afsm`` lists them that way).
"""
from __future__ import annotations

import math
import re
from dataclasses import fields, is_dataclass, replace

from pcbl.core.source import Span, nearest_name
from pcbl.core.values import format_value, printable
from pcbl.lang import ast
from pcbl.lang.behaviors import collection_values
from pcbl.lang.learner_spec import (ARBITER_CALL, ARBITER_PARAMETERS, PARAMETER_FIELDS, LearnerSpec,
                                    RuleSpec)
from pcbl.lang.pass_helpers import where

#: At most this many action combinations (the arbiter evaluates all of them).
MAX_COMBINATIONS = 4096

_RULES = (ast.OnStart, ast.Whenever, ast.Every)
_SINGLE = {ast.Reward: "reward", ast.Decide: "decide when", ast.Parameters: "parameters",
           ast.Frozen: "frozen"}
_LEARNER_ITEMS = (ast.Feature, ast.LearnerMotor, ast.PartialRuleDecl, *_SINGLE)

#: parameter -> (check, what the value must be)
_RANGES = {
    "gamma": (lambda v: _number(v) and 0 <= v <= 1, "a number in [0, 1]"),
    "beta": (lambda v: _number(v) and 0 < v <= 1, "a number in (0, 1]"),
    "eta": (lambda v: _integer(v) and v >= 1, "an integer >= 1"),
    "alpha": (lambda v: _number(v) and 0 < v <= 1, "a number in (0, 1]"),
    "tau": (lambda v: _integer(v) and v >= 1, "an integer >= 1"),
    "mu": (lambda v: _integer(v) and v >= 2, "an integer >= 2"),
    "lambda": (lambda v: _number(v) and 0 <= v <= 1, "a number in [0, 1]"),
    "initial": (lambda v: v in ("order2", "order1", "empty"), '"order2", "order1" or "empty"'),
    "evaluation": (lambda v: v in ("tree", "brute"), '"tree" or "brute"'),
    "restructured": (lambda v: isinstance(v, bool), "true or false"),
    "e_bar": (lambda v: _number(v) and v >= 0, "a number >= 0"),
    "greedy": (lambda v: isinstance(v, bool), "true or false"),
}


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _integer(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


#: a rule's statistics -> (name, check, what the value must be)
_STATISTICS = (("q", _number, "a number"),
               ("e", lambda v: _number(v) and v >= 0, "a number >= 0"),
               ("i", lambda v: _integer(v) and v >= 0, "an integer >= 0"))


def declare(checker, decl: ast.Learner, layer) -> None:
    """Reserve the behavior name now (duplicates are found in declaration order); the
    behavior itself is built by :func:`expand` once constants are known."""
    stub = ast.Behavior(decl.name, None, _members(decl), span=decl.span)
    checker._behavior_decl(stub, layer)
    info = checker.behaviors.get(decl.name)
    if info is not None and info.decl is stub:
        checker.learner_decls.append((decl, layer, info))


def expand(checker) -> None:
    """Build every declared learner's behavior, wires and spec."""
    for decl, layer, info in checker.learner_decls:
        checker.where = decl.span
        lowering = _Lowering(checker, decl)
        behavior, wires, spec = lowering.run()
        info.decl = behavior
        checker.wires.extend((w, layer) for w in wires)
        checker.learners.append(spec)


def _members(decl: ast.Learner) -> tuple:
    return tuple(item for item in decl.items if not isinstance(item, _LEARNER_ITEMS))


def substitute(node, var: str, value):
    """``node`` with the name ``var`` replaced by the literal ``value`` (a replication
    value of a feature or motor; expressions have no binders, so this is exact)."""
    if isinstance(node, ast.Name):
        return ast.Literal(value, span=node.span) if node.id == var else node
    if isinstance(node, tuple):
        return tuple(substitute(x, var, value) for x in node)
    if not is_dataclass(node) or isinstance(node, (ast.Literal, ast.SliceNow, ast.Predicate)):
        return node
    changes = {f.name: substitute(getattr(node, f.name), var, value)
               for f in fields(node) if f.name != "span"}
    return replace(node, **changes)


class _Lowering:
    def __init__(self, checker, decl: ast.Learner):
        self.c, self.decl = checker, decl
        self.members = _members(decl)
        self.taken = {m.name for m in self.members if hasattr(m, "name")}
        self.features: list[tuple[str, ast.Expr]] = []     # (display name, expression)
        self.feature_bases: dict[str, tuple] = {}           # base -> replication values or None
        self.motors: list[tuple[str, list[str], list[list]]] = []   # name, actions, sends
        self.motor_bases: dict[str, tuple] = {}
        self.outputs: dict[tuple, str] = {}                 # target key -> output name
        self.output_types: dict[str, ast.TypeRef | None] = {}
        self.wires: list[ast.Connect] = []

    # -- the whole block ------------------------------------------------------------

    def run(self):
        single = self._singles()
        for item in self.decl.items:
            if isinstance(item, ast.Feature):
                self._feature(item)
            elif isinstance(item, ast.LearnerMotor):
                self._motor(item)
        frozen = single.get(ast.Frozen)
        reward = single.get(ast.Reward)
        if reward is None and frozen is None:
            self.c.error(self.decl.span, f"learner `{self.decl.name}` has no `reward = ...`",
                         "add e.g. `reward = sensor.odometry - last` (or `frozen` to only "
                         "use its rules)")
        if not self.motors:
            self.c.error(self.decl.span, f"learner `{self.decl.name}` has no `motor`",
                         "add e.g. `motor m { action a: Out.port <- 1.0; action idle }`")
        self._combinations()
        params = self._parameters(single.get(ast.Parameters))
        arbiter = {k: params.pop(k) for k in ARBITER_PARAMETERS if k in params}
        if arbiter.get("greedy") and frozen is None:
            self.c.error(single[ast.Parameters].span, "`greedy = true` is for a frozen learner",
                         "a learning learner explores through its guesses (section 6.2.1); "
                         "add `frozen` or remove `greedy`")
        rules = self._rules()
        spec = LearnerSpec(self.decl.name, tuple(n for n, _ in self.features),
                           tuple((n, tuple(a)) for n, a, _ in self.motors), params,
                           tuple(rules), frozen is not None, self.decl.span, arbiter)
        return self._behavior(single), self.wires, spec

    def _singles(self) -> dict:
        found: dict = {}
        for item in self.decl.items:
            kind = type(item)
            if kind not in _SINGLE:
                continue
            if kind in found:
                self.c.error(item.span, f"a learner has one `{_SINGLE[kind]}` (first "
                                        f"written here: {where(found[kind].span, item.span)})")
            else:
                found[kind] = item
        return found

    # -- features and motors ------------------------------------------------------

    def _replication(self, clause: ast.ForClause | None, what: str):
        """The replication values of a feature or motor ((None,) when not replicated)."""
        if clause is None:
            return (None,)
        self.c.reserved(clause.var, clause.span)
        values = collection_values(self.c, clause.collection, "a replication collection")
        if values is None:
            return None
        for v in values:
            if not isinstance(v, (bool, int, float, str)):
                self.c.error(clause.collection.span, f"{what} are replicated over numbers, "
                                                     f"bools or strings, not {format_value(v)}")
                return None
        return values

    def _unique(self, table: dict, name: str, span: Span, what: str) -> bool:
        if name in table:
            self.c.error(span, f"{what} `{name}` is already defined in learner `{self.decl.name}`")
            return False
        return not self.c.reserved(name, span)

    def _feature(self, f: ast.Feature) -> None:
        if not self._unique(self.feature_bases, f.name, f.span, "feature"):
            return
        values = self._replication(f.replicate, "features")
        self.feature_bases[f.name] = values if f.replicate else None
        for v in values or ():
            expr = f.expr if v is None else substitute(f.expr, f.replicate.var, v)
            self.features.append((_display(f.name, v), expr))

    def _motor(self, m: ast.LearnerMotor) -> None:
        if not self._unique(self.motor_bases, m.name, m.span, "motor"):
            return
        values = self._replication(m.replicate, "motors")
        self.motor_bases[m.name] = values if m.replicate else None
        if not m.actions:
            self.c.error(m.span, f"motor `{m.name}` has no actions",
                         "add at least two, e.g. `action go: Step.trigger <- true; action stay`")
            return
        names: list[str] = []
        for a in m.actions:
            if a.name in names:
                self.c.error(a.span, f"motor `{m.name}` already has an action `{a.name}`")
            elif not self.c.reserved(a.name, a.span):
                names.append(a.name)
        kept = [next(a for a in m.actions if a.name == n) for n in names]   # first of each name
        var = None if m.replicate is None else m.replicate.var
        for v in values or ():
            sends = []
            for a in kept:
                out = [self._send(s, var, v) for s in a.sends]
                sends.append([s for s in out if s is not None])
            self.motors.append((_display(m.name, v), list(names), sends))

    def _send(self, s: ast.ActionSend, var, value):
        """An action's send: the generated output it goes through (wired once)."""
        target = s.target if var is None else substitute(s.target, var, value)
        val = s.value if var is None else substitute(s.value, var, value)
        index = None
        if target.index is not None:
            ok, index = self.c.try_constant(target.index)
            if not ok:
                self.c.error(target.index.span, "the index of an action's target must be a "
                                                "compile-time constant")
                return None
        if isinstance(target, ast.PortRef):
            key = ("port", target.behavior, _key(index), target.port)
            name = "_".join(str(p) for p in (target.behavior, _show(index), target.port) if p != "")
        else:
            key = ("motor", target.name, _key(index), target.field)
            name = "_".join(str(p) for p in ("motor", target.name, _show(index), target.field or "")
                            if p != "")
        if key not in self.outputs:
            self.outputs[key] = out = self._fresh(re.sub(r"\W", "_", name))
            self.output_types[out] = self._target_type(target)
            source = ast.PortRef(self.decl.name, None, out, span=s.span)
            self.wires.append(ast.Connect(source, target, span=s.span))
        return ast.Send(self.outputs[key], val, span=s.span)

    def _target_type(self, target) -> ast.TypeRef | None:
        """The type of the input or motor an output is wired to, when declared, so that
        the sends of actions are type-checked against it."""
        if isinstance(target, ast.MotorRef):
            signal = self.c.robot.find("motor", target.name, target.field) if self.c.robot else None
            return ast.TypeRef(signal.type, span=target.span) if signal is not None else None
        info = self.c.behaviors.get(target.behavior)
        decl = info.decl if info is not None else None
        for m in decl.members if decl is not None else ():
            if isinstance(m, ast.InputDecl) and m.name == target.port:
                return m.type
        return None

    def _fresh(self, name: str) -> str:
        base, n = name, 1
        while name in self.taken:
            n += 1
            name = f"{base}_{n}"
        self.taken.add(name)
        return name

    def _combinations(self) -> None:
        count = math.prod(len(a) for _, a, _ in self.motors)
        if count > MAX_COMBINATIONS:
            self.c.error(self.decl.span, f"learner `{self.decl.name}` has {count} action "
                                         f"combinations (the limit is {MAX_COMBINATIONS})",
                         "use fewer motors or fewer actions per motor")

    # -- parameters ---------------------------------------------------------------------

    def _parameters(self, block: ast.Parameters | None) -> dict:
        out: dict = {}
        seen: set[str] = set()
        names = [*PARAMETER_FIELDS, *ARBITER_PARAMETERS]
        for p in block.items if block else ():
            if p.name not in names:
                near = nearest_name(p.name, names)
                self.c.error(p.span, f"unknown learner parameter `{p.name}`",
                             f"did you mean `{near}`?" if near else
                             "parameters: " + ", ".join(names))
                continue
            if p.name in seen:
                self.c.error(p.span, f"parameter `{p.name}` is given twice")
                continue
            seen.add(p.name)
            ok, value = self.c.try_constant(p.value)
            check, what = _RANGES[p.name]
            if not ok:
                self.c.error(p.value.span, f"parameter `{p.name}` must be a compile-time constant")
            elif not check(value):
                self.c.error(p.value.span, f"parameter `{p.name}` must be {what}, "
                                           f"got {format_value(value)}")
            else:
                out[PARAMETER_FIELDS.get(p.name, p.name)] = \
                    float(value) if what.startswith("a number") else value
        if "tau" in out and "mu" in out and out["tau"] >= out["mu"]:
            self.c.error(block.span, f"`tau` ({out['tau']}) must be smaller than `mu` ({out['mu']})",
                         "tau is the room kept free among the mu rules (Algorithm 6.4)")
        return out

    # -- hand-written rules ----------------------------------------------------------

    def _rules(self) -> list[RuleSpec]:
        feature_index = {n: k for k, (n, _) in enumerate(self.features)}
        motor_index = {n: k for k, (n, _, _) in enumerate(self.motors)}
        out: list[RuleSpec] = []
        seen: dict = {}
        for r in self.decl.items:
            if not isinstance(r, ast.PartialRuleDecl):
                continue
            self.c.where = r.span
            lits = self._view(r.view, feature_index)
            acts = self._command(r.command, motor_index)
            stats = self._stats(r)
            if lits is None or acts is None or stats is None:
                continue
            key = (frozenset(lits), frozenset(acts))
            if key in seen:
                self.c.error(r.span, f"this rule repeats the rule at {where(seen[key], r.span)}")
                continue
            seen[key] = r.span
            out.append(RuleSpec(tuple(sorted(lits)), tuple(sorted(acts)), *stats, span=r.span))
        return out

    def _view(self, e, index: dict) -> list | None:
        """A conjunction of features and negated features, or ``true`` (TRUE_v)."""
        if isinstance(e, ast.Literal) and e.value is True:
            return []
        lits: list = []
        stack = [e]
        while stack:
            x = stack.pop()
            if isinstance(x, ast.Binary) and x.op == "and":
                stack += [x.right, x.left]
                continue
            positive = not (isinstance(x, ast.Unary) and x.op == "not")
            name = self._ref(x if positive else x.operand, index, self.feature_bases, "feature")
            if name is None:
                return None
            lit = (index[name], positive)
            if (lit[0], not positive) in lits:
                self.c.error(x.span, f"the view asks for `{name}` and `not {name}`: it can never hold")
                return None
            if lit not in lits:
                lits.append(lit)
        return lits

    def _command(self, items, index: dict) -> list | None:
        acts: list = []
        for item in items:
            ref = ast.Name(item.motor, span=item.span) if item.index is None else \
                ast.Index(ast.Name(item.motor, span=item.span), item.index, span=item.span)
            name = self._ref(ref, index, self.motor_bases, "motor")
            if name is None:
                return None
            m = index[name]
            actions = self.motors[m][1]
            if item.action not in actions:
                near = nearest_name(item.action, actions)
                self.c.error(item.span, f"motor `{name}` has no action `{item.action}`",
                             f"did you mean `{near}`?" if near else "its actions: " + ", ".join(actions))
                return None
            if any(a[0] == m for a in acts):
                self.c.error(item.span, f"motor `{name}` is given two actions; the actions of one "
                                        "motor are incompatible")
                return None
            acts.append((m, actions.index(item.action)))
        return acts

    def _ref(self, e, index: dict, bases: dict, what: str) -> str | None:
        """``f`` or ``f[i]`` naming one feature (or motor) of this learner."""
        if isinstance(e, ast.Name):
            base, value, span = e.id, None, e.span
        elif isinstance(e, ast.Index) and isinstance(e.obj, ast.Name):
            base, span = e.obj.id, e.span
            ok, value = self.c.try_constant(e.index)
            if not ok:
                self.c.error(e.index.span, f"the index of a {what} must be a compile-time constant")
                return None
        else:
            self.c.error(e.span, f"a rule's {'view' if what == 'feature' else 'command'} names "
                                 f"{what}s of learner `{self.decl.name}`",
                         "write e.g. `rule when f[1] and not g do m[2] = a`" if what == "feature"
                         else "write e.g. `do m[1] = a, n = b`")
            return None
        if base not in bases:
            near = nearest_name(base, list(bases))
            shown = ", ".join(f"`{n}`" for n in index) or "none"
            self.c.error(span, f"learner `{self.decl.name}` has no {what} `{base}`",
                         f"did you mean `{near}`?" if near else f"its {what}s: {shown}")
            return None
        name = _display(base, value)
        if name not in index:
            if bases[base] is None:
                self.c.error(span, f"{what} `{base}` is not replicated; write `{base}` without an index")
            elif value is None:
                self.c.error(span, f"{what} `{base}` is replicated; write `{base}[i]`",
                             f"i in {', '.join(_show(v) for v in bases[base])}")
            else:
                self.c.error(span, f"{what} `{base}` has no index {_show(value)}",
                             f"indices: {', '.join(_show(v) for v in bases[base])}")
            return None
        return name

    def _stats(self, r: ast.PartialRuleDecl):
        if r.stats is None:
            return (0.0, 0.0, 0)
        values = []
        for e, (what, check, need) in zip(r.stats, _STATISTICS):
            ok, v = self.c.try_constant(e)
            if not ok or not check(v):
                self.c.error(e.span, f"`{what}` of a rule must be {need}"
                                     + ("" if ok else ", known at compile time"))
                return None
            values.append(v)
        return (float(values[0]), float(values[1]), int(values[2]))

    # -- the generated behavior -------------------------------------------------------

    def _behavior(self, single: dict) -> ast.Behavior:
        span = self.decl.span
        decide = single[ast.Decide].cond if ast.Decide in single else ast.Literal(True, span=span)
        reward = single[ast.Reward].expr if ast.Reward in single else ast.Literal(0.0, span=span)
        call = ast.Call(ARBITER_CALL, (decide, reward, *(e for _, e in self.features)), span=span)
        choice = self._fresh("choice")
        body: list = [ast.Let(choice, call, span=span)]
        for m, (_, _, sends) in enumerate(self.motors):
            pick = ast.Index(ast.Name(choice, span=span), ast.Literal(m, span=span), span=span)
            branches = tuple((ast.Binary("==", pick, ast.Literal(k, span=span), span=span), tuple(s))
                             for k, s in enumerate(sends) if s)
            if branches:
                body.append(ast.If(branches, span=span))
        outputs = tuple(ast.OutputDecl(name, self.output_types[name], span=span)
                        for name in self.outputs.values())
        arbiter = ast.Whenever(ast.Literal(True, span=span), tuple(body), span=span)
        decls = tuple(m for m in self.members if not isinstance(m, _RULES))
        rules = tuple(m for m in self.members if isinstance(m, _RULES))
        return ast.Behavior(self.decl.name, None, decls + outputs + (arbiter,) + rules, span=span)


def _key(value) -> tuple:
    return (type(value).__name__, value)


def _show(value) -> str:
    return "" if value is None else printable(value) if isinstance(value, str) else format_value(value)


def _display(base: str, value) -> str:
    """``in_air[3]`` (a string index bare, as instance names show it), or ``near``."""
    return base if value is None else f"{base}[{_show(value)}]"
