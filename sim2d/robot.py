"""The robot interface every simulator (and a user's own robot) implements.

A robot declares its sensors and motors as :class:`Signal` s with names and PCBL
types; the checker uses them to type ``sensor.*`` reads and ``motor.*`` wires.
Values travel as flat dicts keyed by :func:`signal_key` (``"leg[3].x"``,
``"pitch"``), so generated code can precompute its keys.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable


def signal_key(name: str, index: Any = None, field: str | None = None) -> str:
    """``leg``, 3, ``x`` -> ``"leg[3].x"``; ``pitch`` -> ``"pitch"``."""
    key = name if index is None else f"{name}[{index}]"
    return key if field is None else f"{key}.{field}"


_BOOL_WORDS = {"true": True, "yes": True, "on": True, "1": True,
               "false": False, "no": False, "off": False, "0": False}


def bool_option(value: Any) -> bool:
    """A yes/no option of a robot or an experiment, as a bool or as a word: true/false,
    yes/no, on/off, 1/0 in any case (``bool("false")`` would be True).  Anything else
    raises ValueError."""
    if isinstance(value, bool):
        return value
    word = str(value).strip().lower()
    if word in _BOOL_WORDS:
        return _BOOL_WORDS[word]
    raise ValueError(f"not true or false: {value!r}")


@dataclass(frozen=True)
class Signal:
    """One sensor or motor (or a family of them, one per index)."""

    name: str
    """Group name, as in ``sensor.NAME`` / ``motor.NAME``."""
    type: str
    """PCBL type of the value: bool, int, float, vec2, vec3, list, ..."""
    field: str | None = None
    """Field under the group (``sensor.leg[i].x``), or None."""
    indices: tuple[Any, ...] | None = None
    """The valid index values (e.g. legs 1..6), or None for an unindexed signal."""
    doc: str = ""

    def keys(self) -> list[str]:
        if self.indices is None:
            return [signal_key(self.name, None, self.field)]
        return [signal_key(self.name, i, self.field) for i in self.indices]


@dataclass(frozen=True)
class RobotSpec:
    """What a robot offers to a PCBL program: its name, sensors and motors."""

    name: str
    sensors: tuple[Signal, ...] = ()
    motors: tuple[Signal, ...] = ()
    slice_seconds: float = 0.1
    """Simulated time of one slice."""
    doc: str = ""
    _by_key: dict = field(default=None, init=False, repr=False, compare=False)

    def find(self, kind: str, name: str, field: str | None) -> Signal | None:
        """The sensor (``kind="sensor"``) or motor (``"motor"``) called ``name.field``."""
        for signal in self.sensors if kind == "sensor" else self.motors:
            if signal.name == name and signal.field == field:
                return signal
        return None

    def names(self, kind: str) -> list[str]:
        """Readable names for hints: ``leg[].x``, ``pitch``."""
        out = []
        for s in self.sensors if kind == "sensor" else self.motors:
            base = s.name + ("[]" if s.indices is not None else "")
            out.append(base if s.field is None else f"{base}.{s.field}")
        return out


@runtime_checkable
class Robot(Protocol):
    """A robot a program can be bound to: a simulator or the user's own object.

    ``reset(seed)`` returns the sensor values of slice 0; ``step(commands)``
    applies the motor commands of the current slice (a dict keyed by motor key;
    motors with no command are absent), advances one slice, and returns the next
    sensor values.  ``summary()`` gives figures for ``pcbl run --json``
    (``distance``, ``falls`` and anything else the robot measures).
    """

    spec: RobotSpec

    def reset(self, seed: int) -> dict[str, Any]: ...

    def step(self, commands: dict[str, Any]) -> dict[str, Any]: ...

    def summary(self) -> dict[str, Any]: ...
