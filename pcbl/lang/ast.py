"""The PCBL abstract syntax tree: frozen, value-equal dataclasses (:mod:`pcbl.core.frozen`).

Every node carries a ``span`` that is excluded from equality, so tests can
compare whole trees (``parse(src) == Program(...)``).  Sequences are tuples.
The parser (``pcbl.lang.parser``) is the only producer of these nodes from text.
"""
from __future__ import annotations

from dataclasses import field
from typing import Union

from pcbl.core.frozen import FrozenBase, frozen
from pcbl.core.source import NO_SPAN, Span


def _span() -> Span:
    return field(default=NO_SPAN, compare=False, repr=False)


# ----------------------------------------------------------------------------
# Types
# ----------------------------------------------------------------------------

#: The names a type annotation may use (docs/language.md section 1).
TYPE_NAMES = ("bool", "int", "float", "vec2", "vec3", "str", "list", "map", "any")


@frozen
class TypeRef(FrozenBase):
    """A type annotation, e.g. ``float`` or ``list``; ``name`` is one of TYPE_NAMES
    when the program is valid (the checker reports unknown names)."""

    name: str
    span: Span = _span()


# ----------------------------------------------------------------------------
# Expressions
# ----------------------------------------------------------------------------

@frozen
class Literal(FrozenBase):
    """``1``, ``2.5``, ``true``, ``"text"``; ``value`` is the Python value."""

    value: Union[bool, int, float, str]
    span: Span = _span()


@frozen
class Name(FrozenBase):
    """A reference to a constant, register, input, let-binding, loop or replication
    variable, shared register or def parameter."""

    id: str
    span: Span = _span()


@frozen
class SliceNow(FrozenBase):
    """The keyword ``slice``: the current slice number (an int)."""

    span: Span = _span()


@frozen
class SensorRef(FrozenBase):
    """``sensor.NAME``, ``sensor.NAME[index]``, ``sensor.NAME.FIELD``,
    ``sensor.NAME[index].FIELD``: a reading of the bound robot."""

    name: str
    index: "Expr | None" = None
    field: str | None = None
    span: Span = _span()


@frozen
class Unary(FrozenBase):
    """``op`` is ``"-"`` or ``"not"``."""

    op: str
    operand: "Expr"
    span: Span = _span()


@frozen
class Binary(FrozenBase):
    """``op`` is one of ``or and == != < <= > >= in + - * / % **``."""

    op: str
    left: "Expr"
    right: "Expr"
    span: Span = _span()


@frozen
class Conditional(FrozenBase):
    """``then if cond else otherwise``."""

    cond: "Expr"
    then: "Expr"
    otherwise: "Expr"
    span: Span = _span()


@frozen
class Call(FrozenBase):
    """A call of a built-in, a ``def`` or a host-registered native function."""

    func: str
    args: tuple["Expr", ...]
    span: Span = _span()


#: Predicates on a behavior's own declarations (docs/language.md section 3).
PREDICATES = ("received", "expired", "running", "active")


@frozen
class Predicate(FrozenBase):
    """``received(input)``, ``expired(timer)``, ``running(timer)``,
    ``active(monostable)``; ``kind`` is one of PREDICATES."""

    kind: str
    target: str
    span: Span = _span()


@frozen
class Index(FrozenBase):
    """``obj[index]`` (lists are 0-based; maps by key)."""

    obj: "Expr"
    index: "Expr"
    span: Span = _span()


@frozen
class Field(FrozenBase):
    """``obj.x``, ``obj.y``, ``obj.z`` on vectors (and fields of records)."""

    obj: "Expr"
    name: str
    span: Span = _span()


@frozen
class ListLit(FrozenBase):
    items: tuple["Expr", ...]
    span: Span = _span()


@frozen
class SetLit(FrozenBase):
    items: tuple["Expr", ...]
    span: Span = _span()


@frozen
class MapLit(FrozenBase):
    """``{key: value, ...}``; ``{}`` is an empty map."""

    items: tuple[tuple["Expr", "Expr"], ...]
    span: Span = _span()


@frozen
class RangeLit(FrozenBase):
    """``lo..hi``, inclusive at both ends (``1..6`` is 1,2,3,4,5,6)."""

    lo: "Expr"
    hi: "Expr"
    span: Span = _span()


@frozen
class Comprehension(FrozenBase):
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

@frozen
class Send(FrozenBase):
    """``port <- value``: send on an output of this behavior."""

    port: str
    value: Expr
    span: Span = _span()


@frozen
class Assign(FrozenBase):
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


@frozen
class Let(FrozenBase):
    """``let name = value``: a local binding, visible to the end of its block."""

    name: str
    value: Expr
    span: Span = _span()


@frozen
class If(FrozenBase):
    """``if c1 {..} elif c2 {..} else {..}``; ``branches`` pairs conditions and bodies."""

    branches: tuple[tuple[Expr, "Block"], ...]
    otherwise: "Block | None" = None
    span: Span = _span()


@frozen
class For(FrozenBase):
    """``for var in COLLECTION {..}``; the collection must be a compile-time constant."""

    var: str
    collection: Expr
    body: "Block"
    span: Span = _span()


@frozen
class Wait(FrozenBase):
    """``wait N``: resume N slices later (N >= 1)."""

    slices: Expr
    span: Span = _span()


@frozen
class WaitUntil(FrozenBase):
    """``wait until c``: give up this slice, resume in the first later slice where c holds."""

    cond: Expr
    span: Span = _span()


@frozen
class StartTimer(FrozenBase):
    """``start timer N``."""

    timer: str
    slices: Expr
    span: Span = _span()


@frozen
class StopTimer(FrozenBase):
    """``stop timer``."""

    timer: str
    span: Span = _span()


@frozen
class Trigger(FrozenBase):
    """``trigger monostable``."""

    monostable: str
    span: Span = _span()


@frozen
class Log(FrozenBase):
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


@frozen
class InputDecl(FrozenBase):
    """``input name: type = default combine mode``; type, default and combine optional
    (combine defaults to ``last``)."""

    name: str
    type: TypeRef | None = None
    default: Expr | None = None
    combine: str | None = None
    span: Span = _span()


@frozen
class OutputDecl(FrozenBase):
    name: str
    type: TypeRef | None = None
    span: Span = _span()


@frozen
class RegisterDecl(FrozenBase):
    name: str
    type: TypeRef | None = None
    init: Expr | None = None
    span: Span = _span()


@frozen
class TimerDecl(FrozenBase):
    name: str
    span: Span = _span()


@frozen
class MonostableDecl(FrozenBase):
    """``monostable name for N``: active N slices after each trigger."""

    name: str
    duration: Expr
    span: Span = _span()


@frozen
class OnStart(FrozenBase):
    body: Block
    span: Span = _span()


@frozen
class Whenever(FrozenBase):
    cond: Expr
    body: Block
    span: Span = _span()


@frozen
class Every(FrozenBase):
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

@frozen
class ForClause(FrozenBase):
    """``var in COLLECTION``: replication of a behavior, or of a connect/inhibit."""

    var: str
    collection: Expr
    span: Span = _span()


@frozen
class Behavior(FrozenBase):
    """``behavior Name[var in C] { members }``; ``replicate`` is None when not replicated."""

    name: str
    replicate: ForClause | None
    members: tuple[Member, ...]
    span: Span = _span()


@frozen
class PortRef(FrozenBase):
    """``Behavior.port`` or ``Behavior[index].port``: one end of a wire."""

    behavior: str
    index: Expr | None
    port: str
    span: Span = _span()


@frozen
class MotorRef(FrozenBase):
    """``motor.NAME``, ``motor.NAME[index]``, ``motor.NAME.FIELD`` or
    ``motor.NAME[index].FIELD``: a command input of the bound robot."""

    name: str
    index: Expr | None = None
    field: str | None = None
    span: Span = _span()


@frozen
class Connect(FrozenBase):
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


@frozen
class Inhibit(FrozenBase):
    """``inhibit X.out by Y.out for N for x in C``: while Y sends, X's sends are dropped
    for N slices."""

    target: PortRef
    by: PortRef
    duration: Expr
    clauses: tuple[ForClause, ...] = ()
    span: Span = _span()


@frozen
class RobotDecl(FrozenBase):
    name: str
    span: Span = _span()


@frozen
class Include(FrozenBase):
    """``include "path"``: relative to the including file; each file once."""

    path: str
    span: Span = _span()


@frozen
class ConstDecl(FrozenBase):
    name: str
    value: Expr
    span: Span = _span()


@frozen
class DefDecl(FrozenBase):
    """``def name(params) = body``: a pure function with an expression body."""

    name: str
    params: tuple[str, ...]
    body: Expr
    span: Span = _span()


@frozen
class SharedDecl(FrozenBase):
    """``shared name: type = init``: a program-wide register."""

    name: str
    type: TypeRef | None
    init: Expr
    span: Span = _span()


@frozen
class Layer(FrozenBase):
    """``layer name { behaviors and wires }``: a named group (for ``--upto``)."""

    name: str
    items: tuple["Decl", ...]
    span: Span = _span()


# ----------------------------------------------------------------------------
# Learners (docs/language.md section 11)
# ----------------------------------------------------------------------------

@frozen
class Feature(FrozenBase):
    """``feature name[var in C] = expr``: a binary feature detector (section 5.1.1),
    one per replication value (``in_air[3]``); the expression must be bool."""

    name: str
    replicate: ForClause | None
    expr: Expr
    span: Span = _span()


@frozen
class ActionSend(FrozenBase):
    """``Step[leg].trigger <- true`` inside an action: a send on a wire to an input or
    a motor of the robot."""

    target: "PortRef | MotorRef"
    value: Expr
    span: Span = _span()


@frozen
class Action(FrozenBase):
    """``action name: send, send``: an elementary action (``m <- v``); no sends = idle."""

    name: str
    sends: tuple[ActionSend, ...]
    span: Span = _span()


@frozen
class LearnerMotor(FrozenBase):
    """``motor name[var in C] { action ... }``: a virtual motor; its actions are
    mutually incompatible (section 6.5.1)."""

    name: str
    replicate: ForClause | None
    actions: tuple[Action, ...]
    span: Span = _span()


@frozen
class Reward(FrozenBase):
    """``reward = expr``: the reward of each slice (summed between decisions)."""

    expr: Expr
    span: Span = _span()


@frozen
class Decide(FrozenBase):
    """``decide when expr``: the slices in which the learner chooses actions."""

    cond: Expr
    span: Span = _span()


@frozen
class Parameter(FrozenBase):
    """``gamma = 0.2`` in ``parameters { .. }``."""

    name: str
    value: Expr
    span: Span = _span()


@frozen
class Parameters(FrozenBase):
    items: tuple[Parameter, ...]
    span: Span = _span()


@frozen
class CommandItem(FrozenBase):
    """``step[1] = go``: motor (with its index) and action."""

    motor: str
    index: Expr | None
    action: str
    span: Span = _span()


@frozen
class PartialRuleDecl(FrozenBase):
    """``rule when <view> do <command> q Q e E i I``: a partial rule w = (v, c) with its
    statistics (section 6.2); ``command`` empty is TRUE_c (``do true``); ``stats`` is
    None when not written (q = e = i = 0)."""

    view: Expr
    command: tuple[CommandItem, ...]
    stats: "tuple[Expr, Expr, Expr] | None" = None
    span: Span = _span()


@frozen
class Frozen(FrozenBase):
    """``frozen``: no learning; the rules are the whole controller (chosen among as the
    learner did, or by q alone with ``greedy = true``: :mod:`pcbl.runtime.arbiter`)."""

    span: Span = _span()


LearnerItem = Union[Member, Feature, LearnerMotor, Reward, Decide, Parameters,
                    PartialRuleDecl, Frozen]


@frozen
class Learner(FrozenBase):
    """``learner Name { items }``: a behavior whose actions the partial rule algorithm
    chooses (docs/language.md section 11); ``items`` in source order."""

    name: str
    items: tuple[LearnerItem, ...]
    span: Span = _span()


Decl = Union[RobotDecl, Include, ConstDecl, DefDecl, SharedDecl, Layer, Behavior,
             Connect, Inhibit, Learner]


@frozen
class Program(FrozenBase):
    """One parsed file: its declarations in source order.  ``path`` is the file's
    path as given (for resolving includes and for diagnostics)."""

    decls: tuple[Decl, ...]
    path: str = field(default="<string>", compare=False)
    span: Span = _span()
