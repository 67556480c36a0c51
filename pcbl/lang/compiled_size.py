"""How large and how deep a rule's compiled code is, known before it is compiled.

The compiler (:mod:`pcbl.compile.afsm`, then :mod:`pcbl.compile.codegen`) makes
Python code of each rule of each instance, and Python refuses code nested too
deeply, or takes seconds for a program of a million statements.  The checker asks
these limits of the program (limits.MAX_FOR_NESTING, MAX_RULE_DEPTH, MAX_NESTING,
MAX_PROGRAM_NODES), so that what checks also compiles, in seconds.

:func:`rule_shape` follows the lowering of :mod:`pcbl.compile.afsm`: the code after
a ``wait`` becomes a state of its own, and the code after an ``if`` that waits is
copied into each of its branches (once per branch, and each copy holds the copies of
the ``if`` s after it).  It walks the body from its end, so a rule of thousands of
statements takes no recursion (only the nesting of blocks, bounded by the parser).
"""
from __future__ import annotations

from dataclasses import dataclass

from pcbl.core.frozen import FrozenBase
from pcbl.core.limits import MAX_NESTING, MAX_RULE_DEPTH
from pcbl.core.source import Span
from pcbl.lang import ast


@dataclass(frozen=True)
class Shape:
    """Code as the compiler emits it."""

    nodes: int = 0
    """Its size: the statements and expression nodes it holds."""
    depth: int = 0
    """Deepest nesting in Python's syntax tree: a block one level, an ``elif`` one
    level deeper than the branch before it (Python nests it in that branch's
    ``else``)."""
    blocks: int = 0
    """Deepest nesting of indented blocks."""

    def then(self, other: "Shape") -> "Shape":
        """This code, then ``other``."""
        return Shape(self.nodes + other.nodes, max(self.depth, other.depth),
                     max(self.blocks, other.blocks))


_ONE = Shape(1, 1, 1)
"""The transition that ends a segment (and the ``pass`` of an empty block)."""


def rule_shape(body) -> Shape:
    """The shape of the compiled code of a rule with statements ``body``: the code of
    all its states, ``depth`` counting the states before the deepest (the compiled
    rule dispatches on its state with one ``elif`` per state)."""
    states: list[Shape] = []
    first = _code(tuple(body), _ONE, states)
    every = [first, *states]
    return Shape(sum(s.nodes + 2 for s in every),         # + a state's dispatch and test
                 len(every) + max(s.depth for s in every), max(s.blocks for s in every))


def _code(stmts: tuple, k: Shape, states: list[Shape]) -> Shape:
    """The code that runs ``stmts``, then code ``k`` (pcbl.compile.afsm,
    ``_MachineBuilder.block``); the states it makes are appended to ``states``."""
    cont = k
    for s in reversed(stmts):
        if isinstance(s, (ast.Wait, ast.WaitUntil)):
            states.append(cont)                 # the rest runs in a state of its own,
            cont = _ONE                         # entered by a transition
        elif isinstance(s, ast.If) and waits(s):  # `cont` is copied into each branch
            arms = [_code(tuple(b), cont, states) for _, b in s.branches]
            cont = _if(arms + [_code(tuple(s.otherwise or ()), cont, states)],
                       [c for c, _ in s.branches])
        else:
            cont = _statement(s).then(cont)
    return cont


def _statement(s) -> Shape:
    if isinstance(s, ast.If):
        arms = [_block(b) for _, b in s.branches]
        return _if(arms + ([_block(s.otherwise)] if s.otherwise is not None else []),
                   [c for c, _ in s.branches])
    if isinstance(s, ast.For):
        body = _block(s.body)
        return Shape(_nodes(s.collection) + 1 + body.nodes, 1 + body.depth, 1 + body.blocks)
    return Shape(_nodes(s), 1, 1)


def _block(stmts) -> Shape:
    out = _ONE if not stmts else Shape()
    for s in stmts:
        out = _statement(s).then(out)
    return out


def _if(arms: list[Shape], conds) -> Shape:
    """``if``/``elif``/``else`` with these branch bodies: branch ``i`` nests ``i``
    levels deeper than the first."""
    return Shape(sum(_nodes(c) + 1 for c in conds) + sum(a.nodes for a in arms),
                 max(i + 1 + a.depth for i, a in enumerate(arms)),
                 1 + max(a.blocks for a in arms))


def _nodes(value) -> int:
    """The AST nodes in ``value`` (iterative)."""
    count, stack = 0, [value]
    while stack:
        v = stack.pop()
        if v.__class__ is tuple:
            stack.extend(v)
        elif isinstance(v, FrozenBase) and not isinstance(v, Span):
            count += 1
            stack.extend(v.__dict__.values())
    return count


def waits(s) -> bool:
    """Whether statement ``s`` holds a ``wait`` (so lowering splits its rule into states;
    pcbl.compile.afsm uses this too)."""
    if isinstance(s, (ast.Wait, ast.WaitUntil)):
        return True
    if isinstance(s, ast.If):
        return any(waits(x) for _, b in s.branches for x in b) or \
            any(waits(x) for x in (s.otherwise or ()))
    if isinstance(s, ast.For):
        return any(waits(x) for x in s.body)
    return False


def check_behavior(checker, info) -> None:
    """Report each rule of behavior ``info`` (a :class:`pcbl.lang.checker.BehaviorInfo`)
    whose compiled code would nest too deeply, and set ``info.nodes``, the size of the
    compiled code of one instance (pcbl.lang.wiring sums it over the instances)."""
    rules = (ast.OnStart, ast.Whenever, ast.Every)
    total = 0
    for m in info.decl.members:
        if not isinstance(m, rules):
            total += _nodes(m)
            continue
        shape = rule_shape(m.body)
        total += shape.nodes + _nodes(getattr(m, "cond", getattr(m, "period", None)))
        if shape.depth > MAX_RULE_DEPTH:
            checker.error(m.span, f"this rule's compiled code would nest {shape.depth} levels "
                                  f"deep (the limit is {MAX_RULE_DEPTH})",
                          "each `elif` nests one level deeper than the branch before it, "
                          "each `wait` one state deeper: split the rule, or look the value "
                          "up in a constant map instead of a long `elif` chain")
        elif shape.blocks > MAX_NESTING:
            checker.error(m.span, f"this rule's compiled code would nest {shape.blocks} blocks "
                                  f"deep (the limit is {MAX_NESTING}): the code after an `if` "
                                  "that waits is copied into each of its branches",
                          "end every branch of such an `if` with a `wait`, or split the rule")
    info.nodes = total
