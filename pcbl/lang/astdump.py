"""A stable, readable text form of an AST (``pcbl compile --emit ast``, golden tests).

One node per line, indented by two spaces per level: the node's class, then its
scalar fields inline, then each structured field on its own lines.  Leaves read like
the source (``Name leg``, ``Literal 2.5``, ``Literal "x"``, ``Predicate received(force)``).
Declarations and behavior members end with ``@line:col``; nothing else shows a span,
so a dump changes only when the tree (or a declaration's position) changes.  Fields
that are None are left out; an empty sequence prints as ``()``.
"""
from __future__ import annotations

import json
from dataclasses import fields, is_dataclass

from pcbl.lang import ast

__all__ = ["dump"]

_POSITIONED = (ast.RobotDecl, ast.Include, ast.ConstDecl, ast.DefDecl, ast.SharedDecl,
               ast.Layer, ast.Behavior, ast.Connect, ast.Inhibit, ast.InputDecl,
               ast.OutputDecl, ast.RegisterDecl, ast.TimerDecl, ast.MonostableDecl,
               ast.OnStart, ast.Whenever, ast.Every, ast.Learner, ast.Feature,
               ast.LearnerMotor, ast.Action, ast.Reward, ast.Decide, ast.Parameters,
               ast.PartialRuleDecl, ast.Frozen)

#: How the two halves of a pair are labelled (If branches, map items).
_PAIR_LABELS = {(ast.If, "branches"): ("cond", "body"), (ast.MapLit, "items"): ("key", "value")}


def dump(program) -> str:
    """The text form of ``program`` (any AST node works), ending with a newline."""
    lines: list[str] = []
    _node(program, 0, "", lines)
    return "\n".join(lines) + "\n"


def _node(node, depth: int, label: str, lines: list[str]) -> None:
    pad = "  " * depth
    leaf = _leaf(node)
    if leaf is not None:
        lines.append(f"{pad}{label}{leaf}")
        return
    scalars, nested = [], []
    for f in fields(node):
        value = getattr(node, f.name)
        if f.name == "span" or value is None or isinstance(node, ast.Program) and f.name == "path":
            continue
        if _is_scalar(value):
            scalars.append(f"{f.name}={_scalar(value)}")
        else:
            nested.append((f.name, value))
    head = " ".join([type(node).__name__, *scalars])
    if isinstance(node, _POSITIONED) and node.span.line:
        head += f"  @{node.span.line}:{node.span.column}"
    lines.append(f"{pad}{label}{head}")
    for name, value in nested:
        _field(node, name, value, depth + 1, lines)


def _field(owner, name: str, value, depth: int, lines: list[str]) -> None:
    pad = "  " * depth
    if not isinstance(value, tuple):
        _node(value, depth, f"{name}: ", lines)
        return
    if not value:
        lines.append(f"{pad}{name}: ()")
        return
    lines.append(f"{pad}{name}:")
    pair_labels = _PAIR_LABELS.get((type(owner), name))
    for item in value:
        if pair_labels and isinstance(item, tuple):
            first, second = pair_labels
            lines.append(f"{pad}  -")
            _field(owner, first, item[0], depth + 2, lines)
            _field(owner, second, item[1], depth + 2, lines)
        else:
            _node(item, depth + 1, "", lines)


def _leaf(node) -> str | None:
    """The one-line form of a leaf node, or None when the node has structure."""
    if isinstance(node, ast.Literal):
        return f"Literal {_scalar(node.value)}"
    if isinstance(node, ast.Name):
        return f"Name {node.id}"
    if isinstance(node, ast.SliceNow):
        return "SliceNow"
    if isinstance(node, ast.Predicate):
        return f"Predicate {node.kind}({node.target})"
    if isinstance(node, ast.TypeRef):
        return f"TypeRef {node.name}"
    if not is_dataclass(node):
        return _scalar(node)
    return None


def _is_scalar(value) -> bool:
    if isinstance(value, tuple):
        return bool(value) and all(isinstance(v, str) for v in value)
    return isinstance(value, (str, bool, int, float))


def _scalar(value) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    return repr(value)
