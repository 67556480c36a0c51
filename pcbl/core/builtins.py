"""The built-in function library of PCBL.

One table, :data:`BUILTINS`, maps each name to a :class:`Builtin`: its arity, a
pure Python implementation and a rule giving its result type from its argument
types.  The checker uses the arity and the type rule, the constant evaluator and
the generated code call ``impl`` directly, so compile-time and run-time results
agree by construction.  Implementations are deterministic and raise plain Python
exceptions (ZeroDivisionError, ValueError, IndexError, TypeError) on bad values;
the runtime turns those into a RuntimeFault with a span.

Rigid transforms (the dissertation's kinematic chains) are 4x4 homogeneous
matrices in the immutable :class:`Transform`.  ``compose(A, B)`` is the matrix
product ``A @ B``: applying it to a point applies ``B`` first, then ``A``, so a
chain ``compose(T1, T2, ..., Tn)`` maps points of the last frame into the first,
the way a chain of link transforms is written in robotics texts.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import reduce
from operator import add
from typing import Callable

from pcbl.core.values import (OVERFLOW, ValueTooLarge, Vec, bounded_int, format_value,
                              printable)

_tuple_new = tuple.__new__

NUMBERS = ("int", "float")


class ArgTypeError(Exception):
    """An argument type a built-in cannot take; the message is for the user."""


# ----------------------------------------------------------------------------
# Transforms
# ----------------------------------------------------------------------------

class Transform:
    """An immutable 4x4 homogeneous transform, stored row-major as 16 floats."""

    __slots__ = ("m",)

    def __init__(self, m) -> None:
        values = tuple(float(v) for v in m)
        if len(values) != 16:
            raise ValueError("a transform has 16 entries")
        object.__setattr__(self, "m", values)

    def __setattr__(self, name, value):
        raise AttributeError("Transform is immutable")

    @classmethod
    def identity(cls) -> "Transform":
        return cls._of((1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
                        0.0, 0.0, 0.0, 1.0))

    def row(self, i: int) -> tuple[float, ...]:
        return self.m[4 * i: 4 * i + 4]

    @classmethod
    def _of(cls, m: tuple) -> "Transform":
        """A transform of 16 floats known to be floats (a product of two transforms)."""
        t = object.__new__(cls)
        object.__setattr__(t, "m", m)
        return t

    # The sums are written out (the gait's gestures compose transforms every slice),
    # each starting from 0.0 as ``sum`` does, so every result is the same to the bit.
    def __matmul__(self, other: "Transform") -> "Transform":
        if not isinstance(other, Transform):
            return NotImplemented
        (a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14, a15) = self.m
        (b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11, b12, b13, b14, b15) = other.m
        return Transform._of((
            0.0 + a0 * b0 + a1 * b4 + a2 * b8 + a3 * b12,
            0.0 + a0 * b1 + a1 * b5 + a2 * b9 + a3 * b13,
            0.0 + a0 * b2 + a1 * b6 + a2 * b10 + a3 * b14,
            0.0 + a0 * b3 + a1 * b7 + a2 * b11 + a3 * b15,
            0.0 + a4 * b0 + a5 * b4 + a6 * b8 + a7 * b12,
            0.0 + a4 * b1 + a5 * b5 + a6 * b9 + a7 * b13,
            0.0 + a4 * b2 + a5 * b6 + a6 * b10 + a7 * b14,
            0.0 + a4 * b3 + a5 * b7 + a6 * b11 + a7 * b15,
            0.0 + a8 * b0 + a9 * b4 + a10 * b8 + a11 * b12,
            0.0 + a8 * b1 + a9 * b5 + a10 * b9 + a11 * b13,
            0.0 + a8 * b2 + a9 * b6 + a10 * b10 + a11 * b14,
            0.0 + a8 * b3 + a9 * b7 + a10 * b11 + a11 * b15,
            0.0 + a12 * b0 + a13 * b4 + a14 * b8 + a15 * b12,
            0.0 + a12 * b1 + a13 * b5 + a14 * b9 + a15 * b13,
            0.0 + a12 * b2 + a13 * b6 + a14 * b10 + a15 * b14,
            0.0 + a12 * b3 + a13 * b7 + a14 * b11 + a15 * b15))

    def apply(self, point) -> Vec:
        """The image of a point (a vec3, or a vec2 taken with z = 0) as a vec3."""
        if not isinstance(point, Vec):
            raise TypeError(f"apply needs a vector point, got {_tname(point)}")
        m, x, y = self.m, point[0], point[1]
        z = point[2] if len(point) == 3 else 0.0
        # floats (a Vec's components and a transform's entries): kept as they are
        return _tuple_new(Vec, (0.0 + m[0] * x + m[1] * y + m[2] * z + m[3] * 1.0,
                                0.0 + m[4] * x + m[5] * y + m[6] * z + m[7] * 1.0,
                                0.0 + m[8] * x + m[9] * y + m[10] * z + m[11] * 1.0))

    def inverse(self) -> "Transform":
        """Inverse of a rigid transform: rotation transposed, translation rotated back."""
        r = [[self.m[4 * i + j] for j in range(3)] for i in range(3)]
        t = [self.m[4 * i + 3] for i in range(3)]
        rows = []
        for i in range(3):
            rt = [r[j][i] for j in range(3)]
            rows += rt + [-sum(rt[j] * t[j] for j in range(3))]
        return Transform(rows + [0, 0, 0, 1])

    def __eq__(self, other) -> bool:
        return isinstance(other, Transform) and self.m == other.m

    def __hash__(self) -> int:
        return hash(self.m)

    def __repr__(self) -> str:
        rows = ("[" + ", ".join(format_value(v) for v in self.row(i)) + "]" for i in range(4))
        return "transform(" + ", ".join(rows) + ")"


# The entries are written as the floats ``Transform`` would make of them (``float(1)``
# is ``1.0``; a cosine is a float), so the transforms are built without a pass each.
def _translation(dx: float, dy: float, dz: float) -> Transform:
    return Transform._of((1.0, 0.0, 0.0, float(dx), 0.0, 1.0, 0.0, float(dy),
                          0.0, 0.0, 1.0, float(dz), 0.0, 0.0, 0.0, 1.0))


def _translation_along(axis: str, d: float) -> Transform:
    """The translation by ``d`` along a coordinate axis."""
    return _translation(d if axis == "x" else 0.0, d if axis == "y" else 0.0,
                        d if axis == "z" else 0.0)


def _abs(x):
    return abs(x) if x.__class__ is float else abs(_number(x))


def _rotation(axis: str, angle: float) -> Transform:
    """Right-handed rotation by ``angle`` radians about a coordinate axis."""
    c, s = math.cos(angle), math.sin(angle)
    if axis == "x":
        return Transform._of((1.0, 0.0, 0.0, 0.0, 0.0, c, -s, 0.0, 0.0, s, c, 0.0,
                              0.0, 0.0, 0.0, 1.0))
    if axis == "y":
        return Transform._of((c, 0.0, s, 0.0, 0.0, 1.0, 0.0, 0.0, -s, 0.0, c, 0.0,
                              0.0, 0.0, 0.0, 1.0))
    return Transform._of((c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
                          0.0, 0.0, 0.0, 1.0))


# ----------------------------------------------------------------------------
# Implementations (plain Python, raising plain exceptions)
# ----------------------------------------------------------------------------

def _tname(value) -> str:
    from pcbl.core.values import type_name
    return "transform" if isinstance(value, Transform) else type_name(value)


def _number(value, what: str = "argument") -> float:
    if value.__class__ is float or value.__class__ is int:       # the common case
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{what} must be a number, got {_tname(value)}")
    return value


def _vector(value, what: str = "argument") -> Vec:
    if not isinstance(value, Vec):
        raise TypeError(f"{what} must be a vector, got {_tname(value)}")
    return value


def _sign(x):
    x = _number(x)
    s = (x > 0) - (x < 0)
    return float(s) if isinstance(x, float) else s


def _clamp(x, lo, hi):
    if x.__class__ is float and lo.__class__ is float and hi.__class__ is float:
        if lo > hi:
            raise ValueError(f"clamp: lower bound {lo} is above upper bound {hi}")
        return min(max(x, lo), hi)            # a float: nothing to widen
    _number(x), _number(lo), _number(hi)
    if lo > hi:
        raise ValueError(f"clamp: lower bound {lo} is above upper bound {hi}")
    return _widened(min(max(x, lo), hi), (x, lo, hi))


def _widened(result, args):
    """A float when some argument is (the type rule's result, _numeric): ``min(1, 2.5)``
    is ``1.0``, as the checker types it, not Python's int ``1``."""
    if result.__class__ is int and any(a.__class__ is float for a in args):
        return float(result)
    return result


def _minmax(pick):
    def impl(*args):
        items = tuple(args[0]) if len(args) == 1 and isinstance(args[0], (tuple, frozenset)) else args
        if not items:
            raise ValueError(f"{pick.__name__} of an empty list")
        for item in items:
            _number(item, "element")
        return _widened(pick(items), items)
    return impl


def _sum(items):
    if items.__class__ is not tuple:
        items = _collection(items)
    if not items:
        return 0
    return reduce(add, items)       # items[0] + items[1] + ..., from the left


def _mean(items):
    if items.__class__ is not tuple:
        items = _collection(items)
    if not items:
        raise ValueError("mean of an empty list")
    for item in items:          # a float, as its type rule says (not a mean vector)
        if item.__class__ is not float and item.__class__ is not int:
            _number(item, "element")
    return reduce(add, items) / len(items)


def _collection(items) -> tuple:
    if isinstance(items, frozenset):
        return tuple(sorted(items, key=repr))
    if not isinstance(items, tuple) or isinstance(items, Vec):
        raise TypeError(f"expected a list, got {_tname(items)}")
    return items


def _truth_all(items, pick):
    items = _collection(items)
    for item in items:
        if not isinstance(item, bool):
            raise TypeError(f"expected a list of bool, got an element of type {_tname(item)}")
    return pick(items)


def _log(x, base=None):
    x = _number(x)
    if x <= 0:
        raise ValueError(f"log of a non-positive number ({format_value(x)})")
    return math.log(x) if base is None else math.log(x, _number(base))


def _sqrt(x):
    if x.__class__ is not float:
        x = _number(x)
    if x < 0:
        raise ValueError(f"sqrt of a negative number ({format_value(x)})")
    return math.sqrt(x)


# The int results of conversions (int, floor, ceil, round) are within
# limits.MAX_INT_BITS like those of arithmetic: int(1e300) would have 997 bits.
def _round(x, digits=None):
    x = _number(x)
    return bounded_int(round(x)) if digits is None else float(round(x, int(_number(digits))))


# What int() and float() read from a str: ASCII digits, an optional sign, for a float
# a point and an exponent; no spaces, no `_`, no other script's digits, no "nan" or
# "inf" (Python's int() and float() accept all of these).
_INT_TEXT = re.compile(r"[+-]?[0-9]+", re.ASCII)
_FLOAT_TEXT = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?", re.ASCII)
_LONGEST_INT_TEXT = 40
"""More characters than any int within limits.MAX_INT_BITS is written with (a sign,
leading zeros aside); longer text is not converted (Python refuses 4,300 digits)."""


def _int(x):
    if isinstance(x, str):
        if not _INT_TEXT.fullmatch(x):
            raise ValueError(f"int: \"{_shown(x)}\" is not a whole number (ASCII digits "
                             "with an optional sign)")
        if len(x.lstrip("+-").lstrip("0")) > _LONGEST_INT_TEXT:
            raise ValueTooLarge(OVERFLOW)
        return bounded_int(int(x))
    return bounded_int(int(_number(x) if not isinstance(x, bool) else x))


def _float(x):
    if isinstance(x, str):
        if not _FLOAT_TEXT.fullmatch(x):
            raise ValueError(f"float: \"{_shown(x)}\" is not a number (ASCII digits with an "
                             "optional sign, point and exponent)")
        value = float(x)
        if not math.isfinite(value):
            raise ValueError(f"float: \"{_shown(x)}\" is too large for a float")
        return value
    return float(_number(x) if not isinstance(x, bool) else x)


def _shown(text: str) -> str:
    """A str argument in a message: escaped, and at most 40 characters of it."""
    return printable(text[:40]) + ("..." if len(text) > 40 else "")


def _str(x):
    return x if isinstance(x, str) else format_value(x)


def _dot(a, b):
    if a.__class__ is Vec and b.__class__ is Vec and len(a) == len(b):   # the products, summed
        if len(a) == 3:                                                 # as below
            return sum((a[0] * b[0], a[1] * b[1], a[2] * b[2]))
        return sum((a[0] * b[0], a[1] * b[1]))
    a, b = _vector(a), _vector(b)
    a._same(b)
    return sum(x * y for x, y in zip(a, b))


def _cross(a, b):
    """vec3 x vec3 -> vec3; vec2 x vec2 -> the z component (a float)."""
    a, b = _vector(a), _vector(b)
    a._same(b)
    if len(a) == 2:
        return a[0] * b[1] - a[1] * b[0]
    return Vec(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _norm(v):
    if v.__class__ is Vec:
        return math.sqrt(sum((v[0] * v[0], v[1] * v[1]) if len(v) == 2 else
                             (v[0] * v[0], v[1] * v[1], v[2] * v[2])))
    return math.sqrt(sum(c * c for c in _vector(v)))


def _normalize(v):
    n = _norm(v)
    if n == 0:
        raise ZeroDivisionError("cannot normalize a zero vector")
    return v / n


def _dist(a, b):
    return _norm(_vector(a) - _vector(b))


def _compose(*ts):
    result = Transform.identity()
    for t in ts:
        if t.__class__ is not Transform and not isinstance(t, Transform):
            raise TypeError(f"compose takes transforms, got {_tname(t)}")
        result = result @ t
    return result


def _apply(t, p):
    if t.__class__ is Transform:
        return t.apply(p)
    if not isinstance(t, Transform):
        raise TypeError(f"apply needs a transform first, got {_tname(t)}")
    return t.apply(p)


def _inverse(t):
    if not isinstance(t, Transform):
        raise TypeError(f"inverse takes a transform, got {_tname(t)}")
    return t.inverse()


def _len(c):
    if isinstance(c, (tuple, dict, frozenset, str)):
        return len(c)
    raise TypeError(f"len of {_tname(c)}")


def _math1(fn):
    def impl(x):
        return fn(x) if x.__class__ is float else fn(_number(x))
    return impl


# ----------------------------------------------------------------------------
# Result-type rules
# ----------------------------------------------------------------------------

def _require(arg_types, allowed, fname) -> None:
    for i, t in enumerate(arg_types, 1):
        if t != "any" and t not in allowed:
            raise ArgTypeError(f"`{fname}` argument {i} must be {' or '.join(allowed)}, got {t}")


def _numeric(fname, result=None):
    """All arguments numbers; result ``result`` or int when all are int, else float."""
    def rule(ts):
        _require(ts, NUMBERS, fname)
        if result:
            return result
        if "any" in ts:
            return "any"
        return "int" if all(t == "int" for t in ts) else "float"
    return rule


def _minmax_rule(fname):
    def rule(ts):
        if len(ts) == 1:
            _require(ts, ("list", "set"), fname)
            return "any"
        return _numeric(fname)(ts)
    return rule


def _same_vectors(fname, result):
    def rule(ts):
        _require(ts, ("vec2", "vec3"), fname)
        known = {t for t in ts if t != "any"}
        if len(known) > 1:
            raise ArgTypeError(f"`{fname}` needs two vectors of the same size, got {' and '.join(ts)}")
        return result(known.pop() if known else "any")
    return rule


def _vec_rule(ts):
    _require(ts, NUMBERS, "vec")
    return f"vec{len(ts)}"


def _fixed(result, *arg_allowed, fname=""):
    def rule(ts):
        for i, t in enumerate(ts):
            allowed = arg_allowed[min(i, len(arg_allowed) - 1)] if arg_allowed else None
            if allowed and t != "any" and t not in allowed:
                raise ArgTypeError(f"`{fname}` argument {i + 1} must be {' or '.join(allowed)}, got {t}")
        return result
    return rule


@dataclass(frozen=True)
class Builtin:
    """One built-in function: arity bounds (``max_args`` None = no limit), the pure
    implementation, the type rule (raises ArgTypeError) and a one-line doc."""

    name: str
    min_args: int
    max_args: int | None
    impl: Callable
    result_type: Callable[[list[str]], str]
    doc: str


def _b(name, lo, hi, impl, rule, doc) -> tuple[str, Builtin]:
    return name, Builtin(name, lo, hi, impl, rule, doc)


_VEC = ("vec2", "vec3")
_COLL = ("list", "set")
_TRANSFORMS = [
    _b(n, 1, 1, (lambda a, ax=n[1].lower(): _rotation(ax, _number(a))) if n[0] == "R" else
       (lambda d, ax=n[1].lower(): _translation_along(ax, _number(d))),
       _fixed("transform", NUMBERS, fname=n),
       f"{'rotation by an angle in radians about' if n[0] == 'R' else 'translation along'} the {n[1].lower()} axis")
    for n in ("Tx", "Ty", "Tz", "Rx", "Ry", "Rz")
]

BUILTINS: dict[str, Builtin] = dict([
    _b("abs", 1, 1, _abs, _numeric("abs"), "absolute value"),
    _b("min", 1, None, _minmax(min), _minmax_rule("min"), "smallest of numbers or of a list"),
    _b("max", 1, None, _minmax(max), _minmax_rule("max"), "largest of numbers or of a list"),
    _b("sqrt", 1, 1, _sqrt, _numeric("sqrt", "float"), "square root"),
    _b("sin", 1, 1, _math1(math.sin), _numeric("sin", "float"), "sine (radians)"),
    _b("cos", 1, 1, _math1(math.cos), _numeric("cos", "float"), "cosine (radians)"),
    _b("tan", 1, 1, _math1(math.tan), _numeric("tan", "float"), "tangent (radians)"),
    _b("atan2", 2, 2, lambda y, x: math.atan2(_number(y), _number(x)), _numeric("atan2", "float"),
       "angle of (x, y) in radians"),
    _b("exp", 1, 1, _math1(math.exp), _numeric("exp", "float"), "e to the power x"),
    _b("log", 1, 2, _log, _numeric("log", "float"), "natural logarithm, or log(x, base)"),
    _b("floor", 1, 1, lambda x: bounded_int(math.floor(_number(x))), _numeric("floor", "int"),
       "largest int <= x"),
    _b("ceil", 1, 1, lambda x: bounded_int(math.ceil(_number(x))), _numeric("ceil", "int"),
       "smallest int >= x"),
    _b("round", 1, 2, _round, lambda ts: _numeric("round", "int" if len(ts) == 1 else "float")(ts),
       "nearest int (halves to even), or round(x, digits) as a float"),
    _b("sign", 1, 1, _sign, _numeric("sign"), "-1, 0 or 1 (same type as x)"),
    _b("clamp", 3, 3, _clamp, _numeric("clamp"), "clamp(x, lo, hi)"),
    _b("pow", 2, 2, lambda a, b: math.pow(_number(a), _number(b)), _numeric("pow", "float"),
       "a to the power b, as a float"),
    _b("len", 1, 1, _len, _fixed("int", ("list", "map", "set", "str"), fname="len"),
       "number of elements"),
    _b("int", 1, 1, _int, _fixed("int", ("int", "float", "bool", "str"), fname="int"),
       "conversion to int (truncates)"),
    _b("float", 1, 1, _float, _fixed("float", ("int", "float", "bool", "str"), fname="float"),
       "conversion to float"),
    _b("str", 1, 1, _str, _fixed("str"), "the value as text (as log prints it)"),
    _b("vec", 2, 3, lambda *c: Vec(*(_number(x) for x in c)), _vec_rule, "vec(x, y) or vec(x, y, z)"),
    _b("dot", 2, 2, _dot, _same_vectors("dot", lambda t: "float"), "dot product"),
    _b("cross", 2, 2, _cross,
       _same_vectors("cross", lambda t: {"vec3": "vec3", "vec2": "float"}.get(t, "any")),
       "cross product (of two vec2: the z component)"),
    _b("norm", 1, 1, _norm, _fixed("float", _VEC, fname="norm"), "Euclidean length"),
    _b("normalize", 1, 1, _normalize, _same_vectors("normalize", lambda t: t), "unit vector"),
    _b("dist", 2, 2, _dist, _same_vectors("dist", lambda t: "float"), "distance of two points"),
    *_TRANSFORMS,
    _b("compose", 1, None, _compose, _fixed("transform", ("transform",), fname="compose"),
       "compose(A, B, ...) = A @ B @ ...: B is applied first"),
    _b("apply", 2, 2, _apply, _fixed("vec3", ("transform",), _VEC, fname="apply"),
       "apply(T, point): the transformed point as a vec3"),
    _b("inverse", 1, 1, _inverse, _fixed("transform", ("transform",), fname="inverse"),
       "inverse of a rigid transform"),
    _b("sum", 1, 1, _sum, _fixed("any", _COLL, fname="sum"), "sum of a list (0 when empty)"),
    _b("mean", 1, 1, _mean, _fixed("float", _COLL, fname="mean"), "average of a list"),
    _b("any", 1, 1, lambda c: _truth_all(c, any), _fixed("bool", _COLL, fname="any"),
       "true when some element is true"),
    _b("all", 1, 1, lambda c: _truth_all(c, all), _fixed("bool", _COLL, fname="all"),
       "true when every element is true"),
])


def builtin_names() -> list[str]:
    """All built-in function names, sorted (for 'did you mean' hints)."""
    return sorted(BUILTINS)


def arity_text(b: Builtin) -> str:
    """'1 argument', '2 or 3 arguments', 'at least 1 argument' for messages."""
    if b.max_args is None:
        return f"at least {b.min_args} argument{'s' if b.min_args != 1 else ''}"
    if b.min_args == b.max_args:
        return f"{b.min_args} argument{'s' if b.min_args != 1 else ''}"
    return f"{b.min_args} to {b.max_args} arguments"
