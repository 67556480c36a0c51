"""The PCBL abstract syntax tree: frozen, value-equal dataclasses.

Every node carries a ``span`` that is excluded from equality, so tests can
compare whole trees (``parse(src) == Program(...)``).  Sequences are tuples.
The parser (``pcbl.lang.parser``) is the only producer of these nodes from text.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

from pcbl.core.source import NO_SPAN, Span


def _span() -> Span:
    return field(default=NO_SPAN, compare=False, repr=False)


# ----------------------------------------------------------------------------
# Types
# ----------------------------------------------------------------------------

#: The names a type annotation may use (docs/language.md section 1).
TYPE_NAMES = ("bool", "int", "float", "vec2", "vec3", "str", "list", "map", "any")


@dataclass(frozen=True)
class TypeRef:
    """A type annotation, e.g. ``float`` or ``list``; ``name`` is one of TYPE_NAMES
    when the program is valid (the checker reports unknown names)."""

    name: str
    span: Span = _span()


# ----------------------------------------------------------------------------
# Expressions
# ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Literal:
    """``1``, ``2.5``, ``true``, ``"text"``; ``value`` is the Python value."""

    value: Union[bool, int, float, str]
    span: Span = _span()


@dataclass(frozen=True)
class Name:
    """A reference to a constant, register, input, let-binding, loop or replication
    variable, shared register or def parameter."""

    id: str
    span: Span = _span()


@dataclass(frozen=True)
class SliceNow:
    """The keyword ``slice``: the current slice number (an int)."""

    span: Span = _span()


@dataclass(frozen=True)
class SensorRef:
    """``sensor.NAME``, ``sensor.NAME[index]``, ``sensor.NAME.FIELD``,
    ``sensor.NAME[index].FIELD``: a reading of the bound robot."""

    name: str
    index: "Expr | None" = None
    field: str | None = None
    span: Span = _span()


@dataclass(frozen=True)
class Unary:
    """``op`` is ``"-"`` or ``"not"``."""

    op: str
    operand: "Expr"
    span: Span = _span()


@dataclass(frozen=True)
class Binary:
    """``op`` is one of ``or and == != < <= > >= in + - * / % **``."""

    op: str
    left: "Expr"
    right: "Expr"
    span: Span = _span()


@dataclass(frozen=True)
class Conditional:
    """``then if cond else otherwise``."""

    cond: "Expr"
    then: "Expr"
    otherwise: "Expr"
    span: Span = _span()


@dataclass(frozen=True)
class Call:
    """A call of a built-in, a ``def`` or a host-registered native function."""

    func: str
    args: tuple["Expr", ...]
    span: Span = _span()


#: Predicates on a behavior's own declarations (docs/language.md section 3).
PREDICATES = ("received", "expired", "running", "active")


@dataclass(frozen=True)
class Predicate:
    """``received(input)``, ``expired(timer)``, ``running(timer)``,
    ``active(monostable)``; ``kind`` is one of PREDICATES."""

    kind: str
    target: str
    span: Span = _span()


@dataclass(frozen=True)
class Index:
    """``obj[index]`` (lists are 0-based; maps by key)."""

    obj: "Expr"
    index: "Expr"
    span: Span = _span()


@dataclass(frozen=True)
class Field:
    """``obj.x``, ``obj.y``, ``obj.z`` on vectors (and fields of records)."""

    obj: "Expr"
    name: str
    span: Span = _span()


@dataclass(frozen=True)
class ListLit:
    items: tuple["Expr", ...]
    span: Span = _span()


@dataclass(frozen=True)
class SetLit:
    items: tuple["Expr", ...]
    span: Span = _span()


@dataclass(frozen=True)
class MapLit:
    """``{key: value, ...}``; ``{}`` is an empty map."""

    items: tuple[tuple["Expr", "Expr"], ...]
    span: Span = _span()


@dataclass(frozen=True)
class RangeLit:
    """``lo..hi``, inclusive at both ends (``1..6`` is 1,2,3,4,5,6)."""

    lo: "Expr"
    hi: "Expr"
    span: Span = _span()


@dataclass(frozen=True)
class Comprehension:
    """``[element for var in collection if cond]``: a list; ``cond`` is None when there
    is no ``if``.  ``var`` is visible in ``element`` and ``cond`` only; the collection
    (a list, range, set or map: its keys) is iterated in the order of ``for``."""

    element: "Expr"
    var: str
    collection: "Expr"
    cond: "Expr | None" = None
    span: Span = _span()


Expr = Union[Literal, Name, SliceNow, SensorRef, Unary, Binary, Conditional, Call,
             Predicate, Index, Field, ListLit, SetLit, MapLit, RangeLit, Comprehension]


# ----------------------------------------------------------------------------
# Statements
# ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Send:
    """``port <- value``: send on an output of this behavior."""

    port: str
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class Assign:
    """``name = value``: write a register (immediate) or a shared register
    (seen by everyone next slice).

    With a ``path``, an element or field update: ``r[i] = v``, ``r.x = v``,
    ``r[i].x = v`` (``path`` is ``(Name i,)``, ``("x",)``, ``(Name i, "x")``: an
    expression is an index, a string a vector field).  It writes ``r`` a new value
    equal to ``r`` but for that part (values are immutable); None for a plain write."""

    name: str
    value: Expr
    path: "tuple[Expr | str, ...] | None" = None
    span: Span = _span()


@dataclass(frozen=True)
class Let:
    """``let name = value``: a local binding, visible to the end of its block."""

    name: str
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class If:
    """``if c1 {..} elif c2 {..} else {..}``; ``branches`` pairs conditions and bodies."""

    branches: tuple[tuple[Expr, "Block"], ...]
    otherwise: "Block | None" = None
    span: Span = _span()


@dataclass(frozen=True)
class For:
    """``for var in COLLECTION {..}``; the collection must be a compile-time constant."""

    var: str
    collection: Expr
    body: "Block"
    span: Span = _span()


@dataclass(frozen=True)
class Wait:
    """``wait N``: resume N slices later (N >= 1)."""

    slices: Expr
    span: Span = _span()


@dataclass(frozen=True)
class WaitUntil:
    """``wait until c``: give up this slice, resume in the first later slice where c holds."""

    cond: Expr
    span: Span = _span()


@dataclass(frozen=True)
class StartTimer:
    """``start timer N``."""

    timer: str
    slices: Expr
    span: Span = _span()


@dataclass(frozen=True)
class StopTimer:
    """``stop timer``."""

    timer: str
    span: Span = _span()


@dataclass(frozen=True)
class Trigger:
    """``trigger monostable``."""

    monostable: str
    span: Span = _span()


@dataclass(frozen=True)
class Log:
    """``log expr, ...``: prints ``t=<slice> <Behavior[index]>: <values>``."""

    args: tuple[Expr, ...]
    span: Span = _span()


Stmt = Union[Send, Assign, Let, If, For, Wait, WaitUntil, StartTimer, StopTimer, Trigger, Log]
Block = tuple[Stmt, ...]


# ----------------------------------------------------------------------------
# Behavior members
# ----------------------------------------------------------------------------

#: How an input merges several surviving messages of one slice (docs/language.md section 7).
COMBINE_MODES = ("last", "sum", "min", "max", "any", "all")


@dataclass(frozen=True)
class InputDecl:
    """``input name: type = default combine mode``; type, default and combine optional
    (combine defaults to ``last``)."""

    name: str
    type: TypeRef | None = None
    default: Expr | None = None
    combine: str | None = None
    span: Span = _span()


@dataclass(frozen=True)
class OutputDecl:
    name: str
    type: TypeRef | None = None
    span: Span = _span()


@dataclass(frozen=True)
class RegisterDecl:
    name: str
    type: TypeRef | None = None
    init: Expr | None = None
    span: Span = _span()


@dataclass(frozen=True)
class TimerDecl:
    name: str
    span: Span = _span()


@dataclass(frozen=True)
class MonostableDecl:
    """``monostable name for N``: active N slices after each trigger."""

    name: str
    duration: Expr
    span: Span = _span()


@dataclass(frozen=True)
class OnStart:
    body: Block
    span: Span = _span()


@dataclass(frozen=True)
class Whenever:
    cond: Expr
    body: Block
    span: Span = _span()


@dataclass(frozen=True)
class Every:
    """``every N {..}``: runs in slices 0, N, 2N, ..."""

    period: Expr
    body: Block
    span: Span = _span()


Member = Union[InputDecl, OutputDecl, RegisterDecl, TimerDecl, MonostableDecl,
               OnStart, Whenever, Every]
Rule = Union[OnStart, Whenever, Every]


# ----------------------------------------------------------------------------
# Declarations
# ----------------------------------------------------------------------------

@dataclass(frozen=True)
class ForClause:
    """``var in COLLECTION``: replication of a behavior, or of a connect/inhibit."""

    var: str
    collection: Expr
    span: Span = _span()


@dataclass(frozen=True)
class Behavior:
    """``behavior Name[var in C] { members }``; ``replicate`` is None when not replicated."""

    name: str
    replicate: ForClause | None
    members: tuple[Member, ...]
    span: Span = _span()


@dataclass(frozen=True)
class PortRef:
    """``Behavior.port`` or ``Behavior[index].port``: one end of a wire."""

    behavior: str
    index: Expr | None
    port: str
    span: Span = _span()


@dataclass(frozen=True)
class MotorRef:
    """``motor.NAME``, ``motor.NAME[index]``, ``motor.NAME.FIELD`` or
    ``motor.NAME[index].FIELD``: a command input of the bound robot."""

    name: str
    index: Expr | None = None
    field: str | None = None
    span: Span = _span()


@dataclass(frozen=True)
class Connect:
    """``connect S.out -> T.in priority P suppress for N for x in C``.

    ``priority`` defaults to 0; ``suppress`` is None unless ``suppress for N``.
    ``clauses`` replicate the wire, one per ``for`` (nested, first outermost).
    """

    source: PortRef
    target: PortRef | MotorRef
    priority: Expr | None = None
    suppress: Expr | None = None
    clauses: tuple[ForClause, ...] = ()
    span: Span = _span()


@dataclass(frozen=True)
class Inhibit:
    """``inhibit X.out by Y.out for N for x in C``: while Y sends, X's sends are dropped
    for N slices."""

    target: PortRef
    by: PortRef
    duration: Expr
    clauses: tuple[ForClause, ...] = ()
    span: Span = _span()


@dataclass(frozen=True)
class RobotDecl:
    name: str
    span: Span = _span()


@dataclass(frozen=True)
class Include:
    """``include "path"``: relative to the including file; each file once."""

    path: str
    span: Span = _span()


@dataclass(frozen=True)
class ConstDecl:
    name: str
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class DefDecl:
    """``def name(params) = body``: a pure function with an expression body."""

    name: str
    params: tuple[str, ...]
    body: Expr
    span: Span = _span()


@dataclass(frozen=True)
class SharedDecl:
    """``shared name: type = init``: a program-wide register."""

    name: str
    type: TypeRef | None
    init: Expr
    span: Span = _span()


@dataclass(frozen=True)
class Layer:
    """``layer name { behaviors and wires }``: a named group (for ``--upto``)."""

    name: str
    items: tuple["Decl", ...]
    span: Span = _span()


# ----------------------------------------------------------------------------
# Learners (docs/language.md section 11)
# ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Feature:
    """``feature name[var in C] = expr``: a binary feature detector (section 5.1.1),
    one per replication value (``in_air[3]``); the expression must be bool."""

    name: str
    replicate: ForClause | None
    expr: Expr
    span: Span = _span()


@dataclass(frozen=True)
class ActionSend:
    """``Step[leg].trigger <- true`` inside an action: a send on a wire to an input or
    a motor of the robot."""

    target: "PortRef | MotorRef"
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class Action:
    """``action name: send, send``: an elementary action (``m <- v``); no sends = idle."""

    name: str
    sends: tuple[ActionSend, ...]
    span: Span = _span()


@dataclass(frozen=True)
class LearnerMotor:
    """``motor name[var in C] { action ... }``: a virtual motor; its actions are
    mutually incompatible (section 6.5.1)."""

    name: str
    replicate: ForClause | None
    actions: tuple[Action, ...]
    span: Span = _span()


@dataclass(frozen=True)
class Reward:
    """``reward = expr``: the reward of each slice (summed between decisions)."""

    expr: Expr
    span: Span = _span()


@dataclass(frozen=True)
class Decide:
    """``decide when expr``: the slices in which the learner chooses actions."""

    cond: Expr
    span: Span = _span()


@dataclass(frozen=True)
class Parameter:
    """``gamma = 0.2`` in ``parameters { .. }``."""

    name: str
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class Parameters:
    items: tuple[Parameter, ...]
    span: Span = _span()


@dataclass(frozen=True)
class CommandItem:
    """``step[1] = go``: motor (with its index) and action."""

    motor: str
    index: Expr | None
    action: str
    span: Span = _span()


@dataclass(frozen=True)
class PartialRuleDecl:
    """``rule when <view> do <command> q Q e E i I``: a partial rule w = (v, c) with its
    statistics (section 6.2); ``command`` empty is TRUE_c (``do true``); ``stats`` is
    None when not written (q = e = i = 0)."""

    view: Expr
    command: tuple[CommandItem, ...]
    stats: "tuple[Expr, Expr, Expr] | None" = None
    span: Span = _span()


@dataclass(frozen=True)
class Frozen:
    """``frozen``: no learning; the rules are the whole controller (chosen among as the
    learner did, or by q alone with ``greedy = true``: :mod:`pcbl.runtime.arbiter`)."""

    span: Span = _span()


LearnerItem = Union[Member, Feature, LearnerMotor, Reward, Decide, Parameters,
                    PartialRuleDecl, Frozen]


@dataclass(frozen=True)
class Learner:
    """``learner Name { items }``: a behavior whose actions the partial rule algorithm
    chooses (docs/language.md section 11); ``items`` in source order."""

    name: str
    items: tuple[LearnerItem, ...]
    span: Span = _span()


Decl = Union[RobotDecl, Include, ConstDecl, DefDecl, SharedDecl, Layer, Behavior,
             Connect, Inhibit, Learner]


@dataclass(frozen=True)
class Program:
    """One parsed file: its declarations in source order.  ``path`` is the file's
    path as given (for resolving includes and for diagnostics)."""

    decls: tuple[Decl, ...]
    path: str = field(default="<string>", compare=False)
    span: Span = _span()
