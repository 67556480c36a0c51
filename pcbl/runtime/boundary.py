"""Values crossing from Python into a running program.

Inside a program every value is a PCBL value (:mod:`pcbl.core.values`: ``bool``, ``int``,
``float``, ``str``, vectors, lists as tuples, maps as dicts, sets as frozensets,
transforms, and None for an ``any`` input not yet delivered) within the run-time
limits of docs/language.md section 9.  What a native function returns, and what a
host injects or writes into a register, is converted once, here: numpy scalars and
subclasses of the base types become the base type, Python lists and sets become PCBL
lists and sets; anything else (an object, a numpy array, a complex number) is
refused with a message naming its type, so no foreign object -- whose ``__float__``,
``__eq__`` or ``__hash__`` would run the host's code anywhere -- reaches the router,
a motor or the trace.  A native function's exception or refused result is a fault of
the calling instance (:func:`native`); a host's refused value is an error at its call.
"""
from __future__ import annotations

import sys
from typing import Any, Callable

from pcbl.core.builtins import Transform
from pcbl.core.limits import MAX_VALUE_DEPTH, MAX_VALUE_ELEMENTS, MAX_VALUE_LENGTH
from pcbl.core.values import ValueTooLarge, Vec, bounded_int, printable

_SCALARS = (bool, int, float, str)
_MESSAGE_CHARS = 300
"""The longest native exception message kept in a fault (the rest is cut)."""


class NativeError(Exception):
    """A native function raised, or returned what is not a PCBL value: a fault of the
    instance that called it (its message names the function)."""


def to_value(value: Any) -> Any:
    """``value`` as a PCBL value.  TypeError when it is not one (the message names the
    Python type), ValueTooLarge when it is over the run-time limits (an int outside the
    signed 64-bit range; a string or collection longer than MAX_VALUE_LENGTH; nested
    deeper than MAX_VALUE_DEPTH; more than MAX_VALUE_ELEMENTS elements in all, each
    shared part counted where it appears)."""
    return _Converter().convert(value, 1)


class _Converter:
    def __init__(self):
        self.elements = 0

    def convert(self, value, level: int):
        cls = value.__class__
        if cls is float or cls is bool or value is None:
            return value
        if cls is int:
            return bounded_int(value)
        if cls is str:
            return _text(value)
        if cls is Vec or cls is Transform:
            return value
        if isinstance(value, (tuple, list, dict, set, frozenset)) and cls is not Vec:
            return self.collection(value, level)
        if isinstance(value, _SCALARS):  # a subclass: its own methods are not PCBL's
            base = next(b for b in _SCALARS if isinstance(value, b))
            return self.convert(base(value) if base is not str else str.__str__(value), level)
        numpy = sys.modules.get("numpy")
        if numpy is not None and isinstance(value, numpy.generic):
            return self.convert(value.item(), level)
        raise TypeError(f"a {_python_type(value)} is not a PCBL value")

    def collection(self, value, level: int):
        if level > MAX_VALUE_DEPTH:
            raise ValueTooLarge(f"a value nested more than {MAX_VALUE_DEPTH} deep")
        if len(value) > MAX_VALUE_LENGTH:
            raise ValueTooLarge(f"a {_kind(value)} of {len(value)} elements is longer than "
                                f"{MAX_VALUE_LENGTH}")
        self.elements += len(value)
        if self.elements > MAX_VALUE_ELEMENTS:
            raise ValueTooLarge(f"a value with more than {MAX_VALUE_ELEMENTS} elements")
        level += 1
        if isinstance(value, dict):
            out = {}
            for k, v in list(value.items()):
                key = self.convert(k, level)
                if isinstance(key, dict):
                    raise TypeError("a map cannot be a map key")
                out[key] = self.convert(v, level)
            return out
        items = tuple(self.convert(v, level) for v in tuple(value))
        if isinstance(value, (set, frozenset)):
            if any(isinstance(v, dict) for v in items):
                raise TypeError("a map cannot be an element of a set")
            return frozenset(items)
        return items


def _text(value: str) -> str:
    if len(value) > MAX_VALUE_LENGTH:
        raise ValueTooLarge(f"a str of {len(value)} characters is longer than "
                            f"{MAX_VALUE_LENGTH}")
    return value


def _kind(value) -> str:
    return "map" if isinstance(value, dict) else "set" if isinstance(value, (set, frozenset)) \
        else "list"


def _python_type(value) -> str:
    cls = type(value)
    module = getattr(cls, "__module__", "")
    name = getattr(cls, "__qualname__", "object")
    return printable(name if module in ("builtins", "") else f"{module}.{name}")[:100]


def native(name: str, function: Callable) -> Callable:
    """``function`` as a program calls it: its result converted by :func:`to_value`,
    its exceptions (of any kind but the host's own control flow: KeyboardInterrupt,
    SystemExit, GeneratorExit and other BaseExceptions go through) and a result that is
    no PCBL value raised as a :class:`NativeError`, a fault of the calling instance."""
    def call(*args):
        try:
            result = function(*args)
        except Exception as exc:
            raise NativeError(_failure(name, exc)) from exc
        try:
            return to_value(result)
        except (TypeError, ValueError, ArithmeticError, RecursionError) as exc:
            raise NativeError(f"native function {name} returned a value PCBL cannot use: "
                              f"{exc}") from None
        except Exception as exc:     # a foreign object's own method raised
            raise NativeError(f"native function {name} returned a {_python_type(result)} "
                              f"that cannot be read ({type(exc).__name__})") from exc

    call.__name__ = call.__qualname__ = f"native_{name}"
    call.__wrapped__ = function
    return call


def _failure(name: str, exc: Exception) -> str:
    try:
        text = str(exc)
    except Exception:  # an exception whose __str__ raises
        text = ""
    text = printable(text or type(exc).__name__)
    if len(text) > _MESSAGE_CHARS:
        text = text[:_MESSAGE_CHARS] + "..."
    return f"native function {name} failed: {text}"
