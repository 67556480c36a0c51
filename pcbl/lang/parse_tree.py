"""Parse-tree rules to AST nodes: one small method per grammar rule.

Used by :mod:`pcbl.lang.parser`, which walks lark's tree bottom-up without recursion and
calls :meth:`ToAst.build` with each rule's already built children.  This module does
not import lark: tokens are ``str`` values with ``type``, ``line`` and ``column``.
Problems that the grammar cannot express (a bad escape, an unknown ``combine`` mode,
``received(1)``) are collected in ``diagnostics``; the parser raises them together.
"""
from __future__ import annotations

import math
import sys

from pcbl.core.source import Span, error
from pcbl.core.values import INT_MAX
from pcbl.lang import ast

#: Rules whose nodes are expressions (their nesting is bounded, see pcbl/core/limits.py).
EXPRESSION_RULES = frozenset({
    "cond_expr", "or_op", "and_op", "not_op", "eq", "ne", "lt", "le", "gt", "ge",
    "in_op", "range_lit", "add", "sub", "mul", "div", "mod", "neg", "power_op",
    "index", "field", "call", "list_lit", "set_lit", "map_lit", "list_comp",
})

_BINARY = {"or_op": "or", "and_op": "and", "eq": "==", "ne": "!=", "lt": "<", "le": "<=",
           "gt": ">", "ge": ">=", "in_op": "in", "add": "+", "sub": "-", "mul": "*",
           "div": "/", "mod": "%", "power_op": "**"}

_ESCAPES = {'"': '"', "\\": "\\", "n": "\n", "t": "\t", "r": "\r", "0": "\0"}

_PREDICATE_TARGETS = {"received": "an input", "expired": "a timer", "running": "a timer",
                      "active": "a monostable"}


class ToAst:
    """Builds AST nodes with spans; ``build(rule, meta, children)`` is the entry point."""

    def __init__(self, path: str, text: str):
        self.path = path
        self.text = text
        self.diagnostics: list = []

    def build(self, rule: str, meta, children: list):
        if rule in _BINARY:
            left, right = children
            return ast.Binary(_BINARY[rule], left, right, span=self._span(meta))
        return getattr(self, rule)(self._span(meta), *children)

    # -- spans ---------------------------------------------------------------------

    def _span(self, meta) -> Span:
        if getattr(meta, "empty", True):
            return Span(self.path, 1, 1)
        return Span(self.path, meta.line, meta.column, meta.end_line, meta.end_column - 1)

    def _tok_span(self, tok) -> Span:
        return Span(self.path, tok.line, tok.column, tok.end_line, tok.end_column - 1)

    # -- program and declarations --------------------------------------------------

    def start(self, span, *decls):
        span = Span(self.path, 1, 1, span.end_line, span.end_column)
        return ast.Program(tuple(decls), path=self.path, span=span)

    def robot_decl(self, span, name):
        return ast.RobotDecl(str(name), span=span)

    def include_decl(self, span, path):
        return ast.Include(self._string(path), span=span)

    def const_decl(self, span, name, value):
        return ast.ConstDecl(str(name), value, span=span)

    def def_decl(self, span, name, params, body):
        return ast.DefDecl(str(name), params, body, span=span)

    def params(self, span, *names):
        return tuple(str(n) for n in names)

    def shared_decl(self, span, name, type_, init):
        return ast.SharedDecl(str(name), type_, init, span=span)

    def layer(self, span, name, *items):
        return ast.Layer(str(name), tuple(items), span=span)

    def behavior(self, span, name, replicate, *members):
        return ast.Behavior(str(name), replicate, tuple(members), span=span)

    def replicate(self, span, var, collection):
        return ast.ForClause(str(var), collection, span=span)

    def for_clause(self, span, var, collection):
        return ast.ForClause(str(var), collection, span=span)

    def connect(self, span, source, target, priority, suppress, *clauses):
        return ast.Connect(source, target, priority, suppress, tuple(clauses), span=span)

    def priority(self, span, value):
        return value

    def suppress(self, span, value):
        return value

    def inhibit(self, span, target, by, duration, *clauses):
        return ast.Inhibit(target, by, duration, tuple(clauses), span=span)

    def port_ref(self, span, behavior, index, port):
        return ast.PortRef(str(behavior), index, str(port), span=span)

    def motor_ref(self, span, name, index, field):
        return ast.MotorRef(str(name), index, None if field is None else str(field), span=span)

    def type(self, span, name):
        return ast.TypeRef(str(name), span=span)

    # -- learners ------------------------------------------------------------------

    def learner(self, span, name, *items):
        return ast.Learner(str(name), tuple(items), span=span)

    def feature(self, span, name, replicate, expr):
        return ast.Feature(str(name), replicate, expr, span=span)

    def learner_motor(self, span, name, replicate, *actions):
        return ast.LearnerMotor(str(name), replicate, tuple(actions), span=span)

    def action(self, span, name, *sends):
        return ast.Action(str(name), tuple(s for s in sends if s is not None), span=span)

    def action_send(self, span, target, value):
        return ast.ActionSend(target, value, span=span)

    def reward(self, span, expr):
        return ast.Reward(expr, span=span)

    def decide(self, span, cond):
        return ast.Decide(cond, span=span)

    def parameters(self, span, *items):
        return ast.Parameters(tuple(items), span=span)

    def parameter(self, span, name, value):
        return ast.Parameter(str(name), value, span=span)

    def partial_rule(self, span, view, *rest):
        *command, stats = rest
        return ast.PartialRuleDecl(view, tuple(command), stats, span=span)

    def command_item(self, span, motor, index, action):
        return ast.CommandItem(str(motor), index, str(action), span=span)

    def statistics(self, span, *parts):
        """``q Q e E i I``: the three names must be q, e, i in this order."""
        names = [str(parts[k]) for k in (0, 2, 4)]
        if names != ["q", "e", "i"]:
            self.diagnostics.append(error(span, "a rule's statistics are written `q Q e E i I`, "
                                                f"not `{' '.join(names)}`",
                                          "e.g. `rule when f do m = a q 1.5 e 0.25 i 3`"))
        return (parts[1], parts[3], parts[5])

    def frozen(self, span):
        return ast.Frozen(span=span)

    # -- behavior members ----------------------------------------------------------

    def input_decl(self, span, name, type_, default, combine):
        mode = None
        if combine is not None:
            mode = str(combine)
            if mode not in ast.COMBINE_MODES:
                self.diagnostics.append(error(
                    self._tok_span(combine), f"unknown combine mode `{mode}`",
                    "use one of " + ", ".join(f"`{m}`" for m in ast.COMBINE_MODES)))
        return ast.InputDecl(str(name), type_, default, mode, span=span)

    def output_decl(self, span, name, type_):
        return ast.OutputDecl(str(name), type_, span=span)

    def register_decl(self, span, name, type_, init):
        return ast.RegisterDecl(str(name), type_, init, span=span)

    def timer_decl(self, span, name):
        return ast.TimerDecl(str(name), span=span)

    def monostable_decl(self, span, name, duration):
        return ast.MonostableDecl(str(name), duration, span=span)

    def on_start(self, span, body):
        return ast.OnStart(body, span=span)

    def whenever(self, span, cond, body):
        return ast.Whenever(cond, body, span=span)

    def every(self, span, period, body):
        return ast.Every(period, body, span=span)

    # -- statements ----------------------------------------------------------------

    def block(self, span, *stmts):
        return tuple(stmts)

    def send(self, span, port, value):
        return ast.Send(str(port), value, span=span)

    def assign(self, span, name, *rest):
        *path, value = rest
        return ast.Assign(str(name), value, tuple(path) or None, span=span)

    def index_step(self, span, index):
        return index

    def field_step(self, span, name):
        return str(name)

    def let(self, span, name, value):
        return ast.Let(str(name), value, span=span)

    def if_stmt(self, span, cond, body, *rest):
        *elifs, otherwise = rest
        return ast.If(((cond, body), *elifs), otherwise, span=span)

    def elif_branch(self, span, cond, body):
        return (cond, body)

    def else_branch(self, span, body):
        return body

    def for_stmt(self, span, var, collection, body):
        return ast.For(str(var), collection, body, span=span)

    def wait(self, span, slices):
        return ast.Wait(slices, span=span)

    def wait_until(self, span, cond):
        return ast.WaitUntil(cond, span=span)

    def start_timer(self, span, timer, slices):
        return ast.StartTimer(str(timer), slices, span=span)

    def stop_timer(self, span, timer):
        return ast.StopTimer(str(timer), span=span)

    def trigger(self, span, monostable):
        return ast.Trigger(str(monostable), span=span)

    def log(self, span, *args):
        return ast.Log(tuple(args), span=span)

    # -- expressions ---------------------------------------------------------------

    def cond_expr(self, span, then, cond, otherwise):
        return ast.Conditional(cond, then, otherwise, span=span)

    def not_op(self, span, operand):
        return ast.Unary("not", operand, span=span)

    def neg(self, span, operand):
        return ast.Unary("-", operand, span=span)

    def range_lit(self, span, lo, hi):
        return ast.RangeLit(lo, hi, span=span)

    def index(self, span, obj, index):
        """``sensor.NAME[i]`` folds into the SensorRef; anything else is an Index."""
        if isinstance(obj, ast.SensorRef) and obj.index is None and obj.field is None:
            return ast.SensorRef(obj.name, index, None, span=span)
        return ast.Index(obj, index, span=span)

    def field(self, span, obj, name):
        """``sensor.NAME[i].FIELD`` folds into the SensorRef; else a Field."""
        if isinstance(obj, ast.SensorRef) and obj.field is None:
            return ast.SensorRef(obj.name, obj.index, str(name), span=span)
        return ast.Field(obj, str(name), span=span)

    def call(self, span, func, args):
        name = str(func)
        if name in _PREDICATE_TARGETS:
            return self._predicate(span, name, args)
        return ast.Call(name, args, span=span)

    def _predicate(self, span, kind, args):
        if len(args) == 1 and isinstance(args[0], ast.Name):
            return ast.Predicate(kind, args[0].id, span=span)
        what = _PREDICATE_TARGETS[kind]
        self.diagnostics.append(error(span, f"`{kind}` takes the name of {what}",
                                      f"write `{kind}(name)` with the name of {what} "
                                      "of this behavior"))
        return ast.Call(kind, args, span=span)

    def args(self, span, *items):
        return tuple(items)

    def sensor_ref(self, span, name):
        return ast.SensorRef(str(name), span=span)

    def name(self, span, tok):
        return ast.Name(str(tok), span=span)

    def slice_now(self, span):
        return ast.SliceNow(span=span)

    def int_lit(self, span, tok):
        # Counted before converting: Python refuses to convert more than 4300 digits.
        digits = str(tok).lstrip("0") or "0"
        if len(digits) > len(str(INT_MAX)) or int(digits) > INT_MAX:
            self.diagnostics.append(error(span, f"this integer is larger than {INT_MAX}, "
                                                "the largest int (signed 64 bits)"))
            return ast.Literal(0, span=span)
        return ast.Literal(int(digits), span=span)

    def float_lit(self, span, tok):
        value = float(tok)
        if math.isinf(value):
            self.diagnostics.append(error(span, "this float is too large (the largest is "
                                                f"about {sys.float_info.max:.6g})"))
            return ast.Literal(0.0, span=span)
        return ast.Literal(value, span=span)

    def string_lit(self, span, tok):
        return ast.Literal(self._string(tok), span=span)

    def true_lit(self, span):
        return ast.Literal(True, span=span)

    def false_lit(self, span):
        return ast.Literal(False, span=span)

    def list_lit(self, span, items):
        return ast.ListLit(items, span=span)

    def list_comp(self, span, element, var, collection, cond):
        return ast.Comprehension(element, str(var), collection, cond, span=span)

    def empty_map(self, span):
        return ast.MapLit((), span=span)

    def set_lit(self, span, *items):
        return ast.SetLit(tuple(items), span=span)

    def map_lit(self, span, *pairs):
        return ast.MapLit(tuple(pairs), span=span)

    def pair(self, span, key, value):
        return (key, value)

    # -- strings -------------------------------------------------------------------

    def _string(self, tok) -> str:
        """Decode a STRING token: ``\\" \\\\ \\n \\t \\r \\0``; other escapes are errors."""
        body = str(tok)[1:-1]
        out, i = [], 0
        while i < len(body):
            ch = body[i]
            if ch == "\\" and i + 1 < len(body):
                nxt = body[i + 1]
                if nxt in _ESCAPES:
                    out.append(_ESCAPES[nxt])
                else:
                    self._bad_escape(tok, i, nxt)
                i += 2
                continue
            out.append(ch)
            i += 1
        return "".join(out)

    def _bad_escape(self, tok, offset: int, char: str) -> None:
        column = tok.column + 1 + offset
        span = Span(self.path, tok.line, column, tok.line, column + 1)
        self.diagnostics.append(error(span, f"unknown escape `\\{char}` in a string",
                                      'write `\\\\` for a backslash; the escapes are '
                                      '\\" \\\\ \\n \\t \\r \\0'))
