"""Run-time values of PCBL and how they print.

PCBL values are Python values: ``bool``, ``int``, ``float``, ``str``, :class:`Vec`
(``vec2``/``vec3``), tuples (``list``, immutable), dicts (``map``, never mutated
after construction) and frozensets (sets).  Operators follow Python semantics
(``/`` is true division, ``%`` floors) on the operand types PCBL allows
(pcbl.lang.typecheck.binary_type), with :class:`Vec` adding element-wise arithmetic,
so generated code uses Python operators directly where the types are known; where
Python would do something PCBL does not (a complex power, an int past
limits.MAX_INT_BITS), :func:`power` and :func:`bounded_int` say so.
"""
from __future__ import annotations

import math

from pcbl.core.limits import MAX_INT_BITS, MAX_VALUE_DEPTH


class ValueTooLarge(OverflowError):
    """A run-time value over limits.MAX_INT_BITS or limits.MAX_VALUE_LENGTH, or the
    comprehensions of a slice over limits.MAX_LOOP_WORK (pcbl.compile.codegen)."""


INT_MIN, INT_MAX = -(1 << (MAX_INT_BITS - 1)), (1 << (MAX_INT_BITS - 1)) - 1
"""The range of a run-time int (limits.MAX_INT_BITS, signed)."""
OVERFLOW = (f"integer overflow: the result is outside the {MAX_INT_BITS}-bit range "
            f"(-2**{MAX_INT_BITS - 1} .. 2**{MAX_INT_BITS - 1} - 1)")


def bounded_int(value: int) -> int:
    """``value``, or :class:`ValueTooLarge` (integer overflow) outside INT_MIN..INT_MAX."""
    if not INT_MIN <= value <= INT_MAX:
        raise ValueTooLarge(OVERFLOW)
    return value


def power(a, b):
    """``a ** b`` for two numbers, real or a fault: a negative number to a fractional
    power (a complex number in Python), a float result too large, an int result past
    limits.MAX_INT_BITS (refused before it is computed: ``2 ** 10**9`` takes minutes)."""
    if a.__class__ is int and b.__class__ is int and b > 0:
        # |a| >= 2 ** (bits - 1), so a ** b has at least (bits - 1) * b + 1 bits;
        # anything below is at most twice MAX_INT_BITS wide, cheap to compute.
        if (a.bit_length() - 1) * b >= MAX_INT_BITS:
            raise ValueTooLarge(OVERFLOW)
        return bounded_int(a ** b)
    if a < 0 and b.__class__ is float and math.isfinite(b) and not b.is_integer():
        raise ValueError(f"a negative number ({format_value(a)}) to a fractional power "
                         f"({format_value(b)}) has no real value")
    try:
        return a ** b
    except OverflowError:
        raise ValueTooLarge("the result of `**` is too large for a float") from None


class BadIndex(IndexError):
    """An element update's index outside its list or vector; the message says which
    index and the range (a fault, like other index errors)."""


_tuple_new = tuple.__new__


class Vec(tuple):
    """An immutable 2- or 3-vector with element-wise ``+ -``, scalar ``* /`` and
    fields ``.x .y .z``."""

    __slots__ = ()

    def __new__(cls, *components: float) -> "Vec":
        n = len(components)
        if n == 3:
            a, b, c = components
            if a.__class__ is float and b.__class__ is float and c.__class__ is float:
                return _tuple_new(cls, components)        # already floats: kept as they are
        elif n == 2:
            a, b = components
            if a.__class__ is float and b.__class__ is float:
                return _tuple_new(cls, components)
        else:
            raise ValueError(f"vec takes 2 or 3 components, got {len(components)}")
        return _tuple_new(cls, (float(c) for c in components))

    x = property(lambda self: self[0])
    y = property(lambda self: self[1])

    @property
    def z(self) -> float:
        if len(self) < 3:
            raise AttributeError("a vec2 has no field z")
        return self[2]

    def _same(self, other: "Vec") -> None:
        if not isinstance(other, Vec) or len(other) != len(self):
            raise TypeError(f"cannot combine vec{len(self)} with {type_name(other)}")

    # The components are floats (``__new__``), so a sum, difference, product or
    # quotient of two of them is the float ``float()`` would give: the written-out
    # forms below make the same vectors, bit for bit, without a generator and a
    # second pass through ``__new__``.
    def __add__(self, other):
        if other.__class__ is Vec and len(other) == len(self):
            if len(self) == 3:
                return _tuple_new(Vec, (self[0] + other[0], self[1] + other[1],
                                        self[2] + other[2]))
            return _tuple_new(Vec, (self[0] + other[0], self[1] + other[1]))
        self._same(other)
        return Vec(*(a + b for a, b in zip(self, other)))

    def __sub__(self, other):
        if other.__class__ is Vec and len(other) == len(self):
            if len(self) == 3:
                return _tuple_new(Vec, (self[0] - other[0], self[1] - other[1],
                                        self[2] - other[2]))
            return _tuple_new(Vec, (self[0] - other[0], self[1] - other[1]))
        self._same(other)
        return Vec(*(a - b for a, b in zip(self, other)))

    def __mul__(self, k):
        if k.__class__ is float or k.__class__ is int:
            if len(self) == 3:
                return _tuple_new(Vec, (self[0] * k, self[1] * k, self[2] * k))
            return _tuple_new(Vec, (self[0] * k, self[1] * k))
        if isinstance(k, Vec) or not isinstance(k, (int, float)):
            raise TypeError(f"cannot multiply vec{len(self)} by {type_name(k)}")
        return Vec(*(a * k for a in self))

    __rmul__ = __mul__

    def __truediv__(self, k):
        if k.__class__ is float or k.__class__ is int:
            if len(self) == 3:
                return _tuple_new(Vec, (self[0] / k, self[1] / k, self[2] / k))
            return _tuple_new(Vec, (self[0] / k, self[1] / k))
        if isinstance(k, Vec) or not isinstance(k, (int, float)):
            raise TypeError(f"cannot divide vec{len(self)} by {type_name(k)}")
        return Vec(*(a / k for a in self))

    def __neg__(self):
        if len(self) == 3:
            return _tuple_new(Vec, (-self[0], -self[1], -self[2]))
        return Vec(*(-a for a in self))

    def __repr__(self) -> str:
        return "vec(" + ", ".join(format_value(c) for c in self) + ")"


def hashable(value) -> bool:
    """Whether ``value`` can be a map key or a set element (a map inside cannot)."""
    try:
        hash(value)
    except TypeError:
        return False
    return True


def type_name(value) -> str:
    """The PCBL type name of a run-time value."""
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, Vec):
        return f"vec{len(value)}"
    if isinstance(value, tuple):
        return "list"
    if isinstance(value, dict):
        return "map"
    if isinstance(value, frozenset):
        return "set"
    return "any"


def is_finite(value) -> bool:
    """False when a number (or any component of a vector or list) is NaN or infinite."""
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, tuple):
        return all(is_finite(v) for v in value)
    return True


def format_value(value) -> str:
    """Deterministic, readable text for ``log`` output and dumps."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = f"{value:.6g}"
        # Keep floats recognisable as floats: 0.9999999999999999 prints as 1.0, not 1.
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, Vec):
        return repr(value)
    if isinstance(value, tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, frozenset):
        return "{" + ", ".join(sorted(format_value(v) for v in value)) + "}"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{format_value(k)}: {format_value(v)}"
                               for k, v in value.items()) + "}"
    if isinstance(value, str):
        return printable(value)
    if isinstance(value, int) and value.bit_length() > TEXT_INT_BITS:
        return f"<a {value.bit_length()}-bit integer>"
    return str(value)


TEXT_INT_BITS = 14_000
"""Ints wider than this (about 4,200 digits) print as ``<a N-bit integer>``: Python
refuses to write an int of more than 4,300 digits as text, and such a number is
unreadable anyway (an ``int`` register doubled by ``+`` for thousands of slices)."""

_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
_LITERAL_ESCAPES = {"\\": "\\\\", '"': '\\"', "\n": "\\n", "\t": "\\t", "\r": "\\r", "\0": "\\0"}


def string_literal(text: str) -> str:
    """``text`` as a PCBL string literal that reads back as ``text`` (the escapes of
    docs/language.md section 1: ``\\" \\\\ \\n \\t \\r \\0``): what writes PCBL source
    (``pcbl learn``'s include paths, ``--emit afsm``) uses it, so no text becomes code."""
    return '"' + "".join(_LITERAL_ESCAPES.get(c, c) for c in text) + '"'


def printable(text: str) -> str:
    """``text`` with every character that a terminal would not show as itself written
    as an escape (``\\n``, ``\\x1b``, ``\\u202e``): a newline, a terminal control sequence
    or a bidi override in a string must not forge or hide a line of ``log`` output."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else _ESCAPES.get(c) or _code(ord(c)) for c in text)


def _code(n: int) -> str:
    return f"\\x{n:02x}" if n < 0x100 else f"\\u{n:04x}" if n < 0x10000 else f"\\U{n:08x}"


def to_json(value, depth: int = 0):
    """A JSON-ready form of a value (traces, ``--json``), always writable as strict
    JSON: NaN and infinities as the strings ``"nan"``, ``"inf"``, ``"-inf"``; an int too
    wide to write as digits (TEXT_INT_BITS) and values JSON does not know, such as
    transforms, as their printed text; sets sorted; lists, maps and sets nested deeper
    than limits.MAX_VALUE_DEPTH cut there with the string ``"<deeper than 100>"``.  The
    run-time limits and the host boundary (pcbl.runtime.boundary) keep every value a
    program keeps within both; this keeps a trace writable whatever it is given."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, int):
        return value if value.bit_length() <= TEXT_INT_BITS else format_value(value)
    if isinstance(value, (tuple, dict, frozenset)):
        if depth >= MAX_VALUE_DEPTH:
            return _TOO_DEEP
        if isinstance(value, dict):
            return {format_value(k): to_json(v, depth + 1) for k, v in value.items()}
        items = [to_json(v, depth + 1) for v in value]
        return sorted(items, key=repr) if isinstance(value, frozenset) else items
    return format_value(value)


_TOO_DEEP = f"<deeper than {MAX_VALUE_DEPTH}>"
