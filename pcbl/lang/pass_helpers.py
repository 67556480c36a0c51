"""Small helpers shared by the checker's passes (:mod:`pcbl.lang.checker`,
:mod:`pcbl.lang.behaviors`, :mod:`pcbl.lang.wiring`, :mod:`pcbl.lang.learner_lowering`):
message text for places and collections, and the default and stored form of declared
values.  A module of its own, below every pass, so that no pass imports the driver.
"""
from __future__ import annotations

from pcbl.core.source import Span
from pcbl.core.values import Vec, format_value


def where(first: Span, here: Span) -> str:
    """'line 3' in the same file, else 'path:3:1'."""
    return f"line {first.line}" if first.path == here.path else str(first)


def describe(values) -> str:
    """Short text of a collection for messages: ``1..6`` or ``[1, 3, 5]``."""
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
