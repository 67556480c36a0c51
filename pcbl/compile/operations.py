"""The operations generated code calls: PCBL's semantics where Python's differ, and
the run-time limits (docs/language.md sections 5, 8 and 9).

:mod:`pcbl.compile.codegen` emits a plain Python operator where the operands' static
types make it PCBL's, and a call of one of these where an operand has type ``any``
(``_add``, ``_truth``, ``_at``...), where a result can grow (``_mul``, ``_pow``,
``sized``), or where a value crosses into a slot, a motor or a loop (``_typed``,
``_fin``, ``_each``).  Each raises a plain Python exception with the user's message
(TypeError, ValueError, ValueTooLarge, BadIndex), which the runtime reports as a fault
of the instance.  :data:`HELPERS` is what the generated module sees of them, by the
names it calls them.
"""
from __future__ import annotations

import math
import operator
from itertools import chain
from typing import Callable

from pcbl.compile import afsm
from pcbl.core.builtins import BUILTINS, Transform
from pcbl.core.limits import (MAX_LOOP_WORK, MAX_VALUE_DEPTH, MAX_VALUE_ELEMENTS,
                              MAX_VALUE_LENGTH)
from pcbl.core.values import (INT_MAX, INT_MIN, OVERFLOW, BadIndex, ValueTooLarge, Vec,
                              bounded_int, format_value, is_finite, power, type_name)
from pcbl.lang.typecheck import binary_type, unary_type
from sim2d.robot import signal_key

FIELDS = {"x": 0, "y": 1, "z": 2}
"""The vector fields, by their position."""

def _fin(value, types: tuple[str, ...]):
    """A value sent on a channel to motors of these types (docs/language.md section 8:
    else a fault of the sender): a finite number for a float motor (not a bool, a str,
    a list or nothing, which the simulator would read as 0), a bool for a bool motor.
    An int is within limits.MAX_INT_BITS (``stored``), so a float can hold it."""
    cls = value.__class__
    if cls is float and -math.inf < value < math.inf and types == ("float",):
        return value                                            # the common case
    if cls is Vec and types and "float" not in types and "bool" not in types:
        for c in value:                                         # a vector motor's
            if not -math.inf < c < math.inf:
                break
        else:
            return value
    for t in types:
        if t == "float" and cls is not float and cls is not int \
                or t == "bool" and cls is not bool:
            raise TypeError(f"a {t} motor cannot take {_a_value(value)}")
        if not is_finite(value):
            raise ValueError(f"non-finite value {format_value(value)} sent to a motor")
    return value


def _a_value(value) -> str:
    """``a str``, ``an int``, ``nothing (no value yet)``: a value's type in a message."""
    if value is None:
        return "nothing (no value yet)"
    kind = "transform" if value.__class__ is Transform else type_name(value)
    return ("an " if kind[0] in "aeiou" else "a ") + kind


# Types whose values cannot grow fast: ints are checked where they are kept (stored),
# and `*` and `**` check their results, since they grow exponentially within an
# expression.
FIXED_SIZE_TYPES = frozenset({"bool", "float", "vec2", "vec3", "transform"})
NUMERIC = frozenset({"int", "float", "vec2", "vec3"})
VECTORS = frozenset({"vec2", "vec3"})


def _overflow(value):
    """The fault of an int result out of range (``stored`` tests the range inline)."""
    raise ValueTooLarge(OVERFLOW)


def kind_of(value) -> str:
    """The PCBL type of a run-time value (``transform`` too), as the checker names it."""
    return "transform" if value.__class__ is Transform else type_name(value)


def _pcbl_rule(op: str, a, b) -> None:
    """PCBL's rule for ``a op b`` (typecheck.binary_type, the checker's words): a
    fault where Python would give ``True + 1``, ``"%d" % 5``, ``"ab" * 3``, ``{1} < {2}``."""
    _, problem = binary_type(op, kind_of(a), kind_of(b))
    if problem:
        raise TypeError(problem)


def _room(n: int, kind: str) -> None:
    """A string or list about to be built of ``n`` elements (limits.MAX_VALUE_LENGTH)."""
    if n > MAX_VALUE_LENGTH:
        raise ValueTooLarge(f"a {kind} of {n} elements would be longer than {MAX_VALUE_LENGTH}")


def _add(a, b):
    ca, cb = a.__class__, b.__class__
    if (ca is float or ca is int) and (cb is float or cb is int) or ca is cb is Vec:
        return a + b
    _pcbl_rule("+", a, b)
    if ca is str or ca is tuple:       # joined: sized before it is built
        _room(len(a) + len(b), type_name(a))
    return a + b


def _sub(a, b):
    ca, cb = a.__class__, b.__class__
    if not ((ca is float or ca is int) and (cb is float or cb is int) or ca is cb is Vec):
        _pcbl_rule("-", a, b)
    return a - b


def _mul(a, b):
    ca, cb = a.__class__, b.__class__
    if ca is float and (cb is float or cb is int) or cb is float and ca is int:
        return a * b
    if ca is int and cb is int:
        value = a * b
        if not INT_MIN <= value <= INT_MAX:
            raise ValueTooLarge(OVERFLOW)
        return value
    if not ((ca is float or ca is int) and (cb is float or cb is int)):
        _pcbl_rule("*", a, b)
    return a * b


def _div(a, b):
    ca, cb = a.__class__, b.__class__
    if not ((ca is float or ca is int) and (cb is float or cb is int)):
        _pcbl_rule("/", a, b)
    return a / b


def _mod(a, b):
    ca, cb = a.__class__, b.__class__
    if not ((ca is float or ca is int) and (cb is float or cb is int)):
        _pcbl_rule("%", a, b)       # `%` on a str would format it
    return a % b


def _pow(a, b):
    ca, cb = a.__class__, b.__class__
    if ca is float and cb is int:          # power(a, b), inline for the common case
        try:
            return a ** b
        except OverflowError:
            pass                           # power says so
    elif not ((ca is float or ca is int) and (cb is float or cb is int)):
        _pcbl_rule("**", a, b)
    return power(a, b)


def _order(op: str):
    compare = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge}[op]

    def checked(a, b):
        ca, cb = a.__class__, b.__class__
        if not ((ca is float or ca is int) and (cb is float or cb is int)):
            _pcbl_rule(op, a, b)     # not lists (Python orders them), sets (subsets), bools
        return compare(a, b)
    return checked


def _in(a, b):
    _pcbl_rule("in", a, b)
    cls = b.__class__
    if cls is str and a.__class__ is not str:
        raise TypeError(f"`in` a str needs a str on the left, got {type_name(a)}")
    if cls is not str and cls is not tuple:
        _map_key(a)                    # a set's element, a map's key: hashable
    return a in b


def _neg(a):
    _, problem = unary_type("-", kind_of(a))
    if problem:
        raise TypeError(problem)
    return -a


def _truth(value, where: str):
    """A condition, an operand of `not`, `and`, `or`: a bool (consteval says the same)."""
    if value.__class__ is bool:
        return value
    raise TypeError(f"{where} needs a bool, got {_a_value(value)}")


def _at(obj, key):
    """``obj[key]``, PCBL's indexing (consteval's): a list, str or vector from 0 to its
    length - 1 (Python would count ``-1`` from the end), a map by key."""
    cls = obj.__class__
    if cls is dict:
        return obj[_map_key(key)]
    if cls is not tuple and cls is not str and cls is not Vec:
        raise TypeError(f"cannot index {_a_value(obj)}")
    if key.__class__ is not int:
        raise TypeError(f"an index must be an int, got {type_name(key)}")
    if not 0 <= key < len(obj):
        size = f"0..{len(obj) - 1}" if obj else f"the {type_name(obj)} is empty"
        raise BadIndex(f"index {key} is out of range ({size}; indices are 0-based)")
    return obj[key]


_tuple_new = tuple.__new__
_vec_builtin = BUILTINS["vec"].impl


def _vec3(a, b, c):
    """``vec(a, b, c)``: three floats make the vector as they are (``Vec.__new__``
    would keep them too); anything else goes through the built-in, which checks and
    converts each component."""
    if a.__class__ is float and b.__class__ is float and c.__class__ is float:
        return _tuple_new(Vec, (a, b, c))
    return _vec_builtin(a, b, c)


def _vec2(a, b):
    """``vec(a, b)``, as :func:`_vec3`."""
    if a.__class__ is float and b.__class__ is float:
        return _tuple_new(Vec, (a, b))
    return _vec_builtin(a, b)


def _range(lo, hi) -> tuple:
    """``lo..hi`` at run time: ints, and sized (limits.MAX_VALUE_LENGTH) before it is built."""
    if lo.__class__ is not int or hi.__class__ is not int:
        raise TypeError(f"range bounds must be ints, got {type_name(lo)} and {type_name(hi)}")
    if hi - lo + 1 > MAX_VALUE_LENGTH:
        raise ValueTooLarge(f"the range {lo}..{hi} has {hi - lo + 1} elements: more than "
                            f"{MAX_VALUE_LENGTH}")
    return tuple(range(lo, hi + 1))


def fits(value, t: str) -> bool:
    """Whether ``value`` may be kept in a slot of PCBL type ``t`` (an int in a float one)."""
    cls = value.__class__
    if t == "float":
        return cls is float or cls is int
    if t in VECTORS:
        return cls is Vec and len(value) == int(t[-1])
    return kind_of(value) == t or t == "any"


def _typed(value, t: str, what: str):
    """A value of type ``any`` kept in a slot of type ``t`` (``what``): of that type
    (a fault otherwise: the checker's words), an int made a float for a float slot,
    and sized as any kept value."""
    if not fits(value, t):
        raise TypeError(f"cannot assign {type_name(value) if value is not None else 'nothing'}"
                        f" to {what} of type {t}")
    if t == "float":
        return float(value)
    return value if t in FIXED_SIZE_TYPES else sized(value)


def _sent(value, targets: tuple[tuple[str, str], ...]):
    """A value of type ``any`` sent to typed inputs ((type, name) each): of their types
    (a fault of the sender otherwise, not a surprise in the receiver)."""
    for t, name in targets:
        if not fits(value, t):
            raise TypeError(f"cannot send {_a_value(value)} to input `{name}` of type {t}")
    return value


_NESTING = (tuple, dict, frozenset)      # the classes of lists, maps and sets (not Vec)


def sized(value):
    """A value to keep (type ``any``, ``str``, ``list``, ``map``): ints within
    MAX_INT_BITS, collections and strings within MAX_VALUE_LENGTH, collections within
    MAX_VALUE_DEPTH and MAX_VALUE_ELEMENTS; the runtime reports each as a fault of the
    instance."""
    cls = value.__class__
    if cls is float or cls is bool or cls is Vec:
        return value
    if cls is int:
        return bounded_int(value)
    if cls in (str, tuple, dict, frozenset) and len(value) > MAX_VALUE_LENGTH:
        raise ValueTooLarge(f"a {type_name(value)} of {len(value)} elements is longer "
                            f"than {MAX_VALUE_LENGTH}")
    if cls in _NESTING and any(item.__class__ in _NESTING for item in _items_of(value)):
        _check_nesting(value)
    return value


def _items_of(value):
    """The parts of a list or set, the keys and values of a map (without copying)."""
    return chain(value, value.values()) if value.__class__ is dict else value


def _check_nesting(value) -> None:
    """Fault a collection deeper than MAX_VALUE_DEPTH or with more than
    MAX_VALUE_ELEMENTS elements in all.  Each part is measured once (by identity), so
    a value that shares its parts (``[r, r]``) costs its memory, not its printed size."""
    measured: dict[int, tuple[int, int]] = {}      # id -> (depth, elements in all)
    stack = [(value, 1, False)]                    # (part, its level, children measured)
    while stack:
        node, level, children_done = stack.pop()
        if id(node) in measured:
            continue
        items = _items_of(node)
        if not children_done:
            if level > MAX_VALUE_DEPTH:
                raise ValueTooLarge(f"a {type_name(value)} nested more than "
                                    f"{MAX_VALUE_DEPTH} deep")
            stack.append((node, level, True))
            for item in items:
                if item.__class__ in _NESTING and id(item) not in measured:
                    stack.append((item, level + 1, False))
            continue
        depth, elements = 1, len(node)
        for item in items:
            if item.__class__ in _NESTING:
                d, n = measured[id(item)]
                depth, elements = max(depth, d + 1), elements + n
        if depth > MAX_VALUE_DEPTH:
            raise ValueTooLarge(f"a {type_name(value)} nested more than {MAX_VALUE_DEPTH} deep")
        if elements > MAX_VALUE_ELEMENTS:
            raise ValueTooLarge(f"a {type_name(value)} of more than {MAX_VALUE_ELEMENTS} "
                                f"elements in all its levels")
        measured[id(node)] = (depth, elements)



def _each(W, value, work: int, what: str = "comprehension") -> tuple:
    """The elements of the collection of a comprehension or a `for` (``what``), in the
    order of `for` (a list's, a map's keys, a set sorted), once ``len * work`` is
    charged to the budget ``W``: a fault, before anything is computed, over
    limits.MAX_VALUE_LENGTH elements or when the loops and comprehensions of the
    instance would do more than limits.MAX_LOOP_WORK work in the slice."""
    cls = value.__class__
    if cls is tuple:                       # _charge, inline for the common case
        n = len(value)
        if n <= MAX_VALUE_LENGTH:
            W[0] -= n * work
            if W[0] >= 0:
                return value
            W[0] += n * work               # _charge takes it again and says why not
    elif cls is not dict and cls is not frozenset:
        raise TypeError(f"a {what} iterates over a list, a set or a map, not {_a_value(value)}")
    _charge(W, len(value), work, what)
    return value if cls is tuple else afsm.iteration_items(value)


def _each_range(W, lo, hi, work: int) -> tuple:
    """``lo..hi`` for a comprehension, charged (as ``_each``) before it is built."""
    if lo.__class__ is not int or hi.__class__ is not int:
        raise TypeError(f"range bounds must be ints, got {type_name(lo)} and {type_name(hi)}")
    _charge(W, max(0, hi - lo + 1), work, "comprehension")
    return tuple(range(lo, hi + 1))


def _charge(W, n: int, work: int, what: str) -> None:
    if n > MAX_VALUE_LENGTH:
        raise ValueTooLarge(f"a {what} over {n} elements: more than {MAX_VALUE_LENGTH}")
    W[0] -= n * work
    if W[0] < 0:
        raise ValueTooLarge(f"the comprehensions and `for` loops of this slice would make "
                            f"more than {MAX_LOOP_WORK} steps of work (this one: {n} elements"
                            + (f", each calling defs {work - 1} times)" if work > 1 else ")"))


def _flt(value):
    """An int kept in a float slot or part of a value (``gains[i] = 1``) becomes a float."""
    return float(value) if value.__class__ is int else value


def _upd(whole, kinds: str, keys: tuple, value):
    """``whole`` with the part at ``keys`` replaced by ``value`` (``r[i].x = v``): a new
    list, map or vector at each level, as values are never changed in place.  ``kinds``
    has one letter per key: ``i`` an index (or map key), ``f`` a field (0, 1, 2 for
    .x .y .z).  A list index must be in range, a map key on the way must exist, and a
    map that gains a key stays within limits.MAX_VALUE_LENGTH."""
    parts = [whole]
    for kind, key in zip(kinds[:-1], keys):
        parts.append(_part(parts[-1], kind, key))
    for part, kind, key in zip(reversed(parts), reversed(kinds), reversed(keys)):
        value = _with(part, kind, key, value)
    return value


def _part(whole, kind: str, key):
    if whole.__class__ is dict and kind == "i":
        return whole[_map_key(key)]
    return whole[_position(whole, kind, key)]


def _with(whole, kind: str, key, value):
    cls = whole.__class__
    if cls is dict and kind == "i":
        new = dict(whole)
        new[_map_key(key)] = value
        if len(new) > MAX_VALUE_LENGTH:
            raise ValueTooLarge(f"a map of {len(new)} elements is longer than {MAX_VALUE_LENGTH}")
        return new
    k = _position(whole, kind, key)
    if cls is Vec:
        if value.__class__ not in (int, float):
            raise TypeError(f"a vector component must be a number, got {type_name(value)}")
        return Vec(*whole[:k], value, *whole[k + 1:])
    return whole[:k] + (value,) + whole[k + 1:]


def _position(whole, kind: str, key) -> int:
    """The checked position of a list index or vector field in ``whole``."""
    cls = whole.__class__
    if kind == "f":
        if cls is Vec and key < len(whole):
            return key
        raise TypeError(f"a {type_name(whole)} has no field `{'xyz'[key]}`")
    if cls is not tuple and cls is not Vec:
        kind = type_name(whole)
        what = "a character of a str" if cls is str else \
            "part of an unset value" if whole is None else \
            ("part of an " if kind[0] in "aeiou" else "part of a ") + kind
        raise TypeError(f"cannot update {what}")
    if key.__class__ is not int:
        raise TypeError(f"an index must be an int, got {type_name(key)}")
    if not 0 <= key < len(whole):
        size = f"0..{len(whole) - 1}" if whole else "the list is empty"
        raise BadIndex(f"index {key} is out of range ({size}; lists are 0-based)"
                       if cls is tuple else f"index {key} is out of range for a "
                       f"vec{len(whole)} ({size})")
    return key


def _map_key(key):
    try:
        hash(key)
    except TypeError:
        raise TypeError(f"a {type_name(key)} cannot be a map key") from None
    return key


def _wait(n):
    return _slices(n, "wait needs")


def _duration(n):
    """A run-time timer duration: at least 1 slice, as the checker asks of a constant
    one (0, a negative number or NaN would make a timer that never runs)."""
    return _slices(n, "the duration of `start` must be")


def _slices(n, what: str):
    """A number of slices given at run time: a number (not a bool, which Python would
    take for 0 or 1) of at least 1 (`not >=`: NaN fails it too)."""
    if n.__class__ is not int and n.__class__ is not float:
        raise TypeError(f"{what} a number of slices, got {_a_value(n)}")
    if not n >= 1:
        raise ValueError(f"{what} at least 1 slice, got {format_value(n)}")
    return n


def _field(value, name: str):
    """``value.name`` for a field other than x, y, z (only on an ``any`` value): an
    entry of a map, never a Python attribute."""
    if value.__class__ is Vec and name in FIELDS and FIELDS[name] < len(value):
        return value[FIELDS[name]]
    if value.__class__ is dict and name in value:
        return value[name]
    raise TypeError(f"{_a_value(value)} has no field `{name}`")


HELPERS: dict[str, Callable] = {
    "_fin": _fin, "_wait": _wait, "_duration": _duration, "_sized": sized, "_field": _field,
    "_skey": signal_key, "_upd": _upd, "_flt": _flt, "_each": _each,
    "_each_range": _each_range, "_overflow": _overflow, "_truth": _truth, "_neg": _neg,
    "_at": _at, "_range": _range, "_typed": _typed, "_sent": _sent,
    "_add": _add, "_sub": _sub, "_mul": _mul, "_div": _div, "_mod": _mod, "_pow": _pow,
    "_lt": _order("<"), "_le": _order("<="), "_gt": _order(">"), "_ge": _order(">="), "_in": _in,
    "_vec2": _vec2, "_vec3": _vec3, "_tnew": _tuple_new, "_Vec": Vec, "_len": len,
    "tuple": tuple, "frozenset": frozenset, "float": float,
}
