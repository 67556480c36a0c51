"""Options as a user gives them: each declared with its kind and valid range
(:class:`Range`), converted from command-line text and checked before any work
starts.  A bad one is an :class:`OptionError` that names the option, the value and
the valid range.

A dataclass of options declares the ranges of its fields in a class attribute
``RANGES`` (a dict; a subclass's ``RANGES`` adds to its bases'), as the
simulators' :class:`~sim2d.cart.CartOptions` and :class:`~sim2d.genghis.GenghisOptions`
do, and the parameters of the experiments and the command line's own options
(``pcbl.cli``) use the same ranges and messages: one mechanism for every option.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from sim2d.robot import bool_option


class OptionError(ValueError):
    """A bad option or parameter from the user (an unknown name, a value of the wrong
    kind or out of its range): raised by validation before any work starts, and bad
    usage (exit code 2) on the command line.  Any other exception from a run is a bug."""


_SHOWN = 40
"""Longest value text quoted in a message (a 4,000-digit number is cut)."""


@dataclass(frozen=True)
class Range:
    """The valid values of one option: ``kind`` (int, float, str or bool) and, for
    numbers, the bounds ``lo`` and ``hi`` (inclusive; ``above`` is an exclusive lower
    bound instead of ``lo``), for text the ``choices`` (any text when empty).  NaN and
    infinities are never valid."""

    kind: type
    lo: float | None = None
    hi: float | None = None
    above: float | None = None
    choices: tuple[str, ...] = ()

    def describe(self) -> str:
        """``a whole number in 0..100``, ``a number > 0 and <= 1000``, ``one of a, b``."""
        if self.kind is bool:
            return "true or false"
        if self.kind is str:
            return "one of " + ", ".join(self.choices) if self.choices else "a text"
        noun = "a whole number" if self.kind is int else "a number"
        if self.above is None and self.lo is not None and self.hi is not None:
            return f"{noun} in {_bound(self.lo)}..{_bound(self.hi)}"
        bounds = [f"> {_bound(self.above)}" if self.above is not None else
                  f">= {_bound(self.lo)}" if self.lo is not None else "",
                  f"<= {_bound(self.hi)}" if self.hi is not None else ""]
        return " ".join([noun, " and ".join(b for b in bounds if b)]).strip()

    def convert(self, value: Any) -> Any:
        """``value`` (command-line text or a Python value) as this kind, checked;
        ValueError saying what it must be otherwise."""
        converted = self._converted(value)
        if converted is None or not self._within(converted):
            raise ValueError(f"must be {self.describe()}, got {shown(value)}")
        return float(converted) if self.kind is float else converted

    def _converted(self, value: Any) -> Any:
        if self.kind is bool:
            try:
                return bool_option(value)
            except ValueError:
                return None
        if self.kind is str:
            return value if isinstance(value, str) else None
        if isinstance(value, bool):
            return None
        if isinstance(value, str):
            text = value.strip()
            if self.kind is int:   # not int(): it refuses 4,300 digits with a ValueError of its own
                digits = text[1:] if text[:1] in "+-" else text
                return int(text) if digits.isascii() and digits.isdigit() and len(digits) <= _SHOWN else None
            try:
                return float(text)
            except ValueError:
                return None
        if self.kind is int:
            return value if isinstance(value, int) else None
        return value if isinstance(value, (int, float)) else None

    def _within(self, value: Any) -> bool:
        if self.kind is str:
            return not self.choices or value in self.choices
        if self.kind is bool:
            return True
        if isinstance(value, float) and not math.isfinite(value):
            return False
        return ((self.lo is None or value >= self.lo) and (self.hi is None or value <= self.hi)
                and (self.above is None or value > self.above))


def shown(value: Any) -> str:
    """``value`` quoted for a message, cut to a readable length."""
    text = value if isinstance(value, str) else str(value)
    if len(text) > _SHOWN:
        return f"{text[:_SHOWN]!r}... ({len(text)} characters)"
    return repr(text) if isinstance(value, str) else text


def _bound(number: float) -> str:
    """A range's bound as written: 10000, not 1e+04; 0.05."""
    return str(int(number)) if float(number).is_integer() else repr(float(number))


SEED = Range(int, 0, 2 ** 63 - 1)
"""Every seed: numpy's generators take any non-negative integer; 63 bits keep a seed
a signed 64-bit integer wherever it is written down (JSON readers included)."""


def ranges(cls: type) -> dict[str, Range]:
    """The declared range of each field of dataclass ``cls`` (its ``RANGES`` and its
    bases'); a bool field needs none, a text field without one takes any text.
    TypeError for a number field without a range (a declaration's bug)."""
    declared: dict[str, Range] = {}
    for base in reversed(cls.__mro__):
        declared.update(vars(base).get("RANGES", {}))
    out = {}
    for f in dataclasses.fields(cls):
        if f.name in declared:
            out[f.name] = declared[f.name]
        elif isinstance(f.default, (bool, str)):
            out[f.name] = Range(type(f.default))
        else:
            raise TypeError(f"{cls.__name__}.{f.name} has no declared range in RANGES")
    return out


def parse(cls: type, values: dict[str, Any], what: str) -> Any:
    """An instance of options dataclass ``cls`` from ``values`` (text or Python
    values), each converted and checked by its range; ``what`` names the options in
    messages (``genghis option``).  OptionError for an unknown name or a bad value."""
    known = ranges(cls)
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise OptionError(f"unknown {what} {unknown[0]!r}; options are: " + ", ".join(known))
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    converted = {}
    for name, value in values.items():
        if value is None and defaults[name] is None:     # an optional option left out
            converted[name] = None
            continue
        try:
            converted[name] = known[name].convert(value)
        except ValueError as exc:
            raise OptionError(f"{what} {name!r} {exc}") from None
    return cls(**converted)


def check(options: Any, what: str) -> None:
    """OptionError unless every field of dataclass instance ``options`` (made in
    Python, not by :func:`parse`) is within its range."""
    defaults = {f.name: f.default for f in dataclasses.fields(options)}
    for name, limits in ranges(type(options)).items():
        value = getattr(options, name)
        if value is None and defaults[name] is None:
            continue
        try:
            if limits.convert(value) != value:          # "yes" for a bool, say
                raise ValueError(f"must be {limits.describe()}, got {shown(value)}")
        except ValueError as exc:
            raise OptionError(f"{what} {name!r} {exc}") from None


__all__ = ["SEED", "OptionError", "Range", "check", "parse", "ranges", "shown"]
