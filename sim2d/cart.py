"""A toy robot for tests and examples: a cart, a point of mass on a line.

The cart sits at ``position`` on a line with a wall at ``length``.  It is driven two
ways at once: a ``force`` that accelerates its body (damped by ``friction``), and two
wheels whose speeds follow their ``wheel[i].target`` under a rate limit; the mean of
the wheel speeds adds to the body's velocity.  The wall stops it: at the wall the
``bumper`` reads true and no motion carries it further.  Everything is deterministic
for a given seed; sensor noise (option ``noise``, off by default) is drawn from a
``numpy.random.Generator`` seeded by :meth:`Cart.reset`.

Sensors: ``position``, ``velocity`` (floats), ``bumper`` (bool),
``wheel[i].speed`` (float, i in 1..2).  Motors: ``force`` (float),
``wheel[i].target`` (float, i in 1..2), ``led`` (bool).  One slice is 0.1 s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from sim2d.options import SEED, OptionError, Range, parse
from sim2d.robot import signal_key
from sim2d.specs import CART as SPEC
from sim2d.specs import CART_WHEELS as WHEELS
from sim2d.specs import SLICE_SECONDS

_FORCE = signal_key("force")
_LED = signal_key("led")
_TARGETS = {i: signal_key("wheel", i, "target") for i in WHEELS}
_SPEEDS = {i: signal_key("wheel", i, "speed") for i in WHEELS}


@dataclass
class CartOptions:
    """The cart's parameters (``pcbl run --sim cart --option key=value``)."""

    length: float = 10.0
    """Position of the wall (m)."""
    friction: float = 0.5
    """Viscous damping of the body's own velocity (1/s)."""
    mass: float = 1.0
    """Mass of the body (kg)."""
    wheel_rate: float = 0.2
    """Largest change of a wheel's speed in one slice (m/s)."""
    start: float = 0.0
    """Initial position (m)."""
    noise: float = 0.0
    """Standard deviation of Gaussian noise on position, velocity and wheel speeds."""
    seed: int | None = None
    """Seed used when :meth:`Cart.reset` gets none."""

    RANGES: ClassVar[dict[str, Range]] = {
        "length": Range(float, -1e6, 1e6), "start": Range(float, -1e6, 1e6),
        # damping of more than 1 / SLICE_SECONDS would reverse the velocity each slice
        "friction": Range(float, 0.0, 1 / SLICE_SECONDS),
        "mass": Range(float, above=0.0, hi=1e6), "wheel_rate": Range(float, 0.0, 1e6),
        "noise": Range(float, 0.0, 1e6), "seed": SEED}
    """The valid values of each option (:mod:`sim2d.options`)."""


def _number(value: Any) -> float:
    """A motor command as a finite float (anything else counts as 0)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return 0.0
    return number if math.isfinite(number) else 0.0


class Cart:
    """The cart simulator; see the module docstring."""

    spec = SPEC

    def __init__(self, options: CartOptions) -> None:
        if options.length <= options.start:
            raise OptionError("cart option 'length' must be greater than 'start'")
        self.options = options
        self.reset(options.seed or 0)

    def reset(self, seed: int = 0) -> dict[str, Any]:
        self.rng = np.random.default_rng(seed)
        self.position = float(self.options.start)
        self.body_velocity = 0.0
        self.wheels = {i: 0.0 for i in WHEELS}
        self.slices = 0
        self.bumps = 0
        self.led_slices = 0
        self.travelled = 0.0
        return self._sensors()

    @property
    def velocity(self) -> float:
        return self.body_velocity + sum(self.wheels.values()) / len(self.wheels)

    @property
    def bumper(self) -> bool:
        return self.position >= self.options.length

    def step(self, commands: dict[str, Any]) -> dict[str, Any]:
        o, dt = self.options, SLICE_SECONDS
        force = _number(commands.get(_FORCE, 0.0))
        self.body_velocity += (force / o.mass - o.friction * self.body_velocity) * dt
        for i in WHEELS:
            target = _number(commands.get(_TARGETS[i], self.wheels[i]))
            change = max(-o.wheel_rate, min(o.wheel_rate, target - self.wheels[i]))
            self.wheels[i] += change
        before = self.position
        self.position += self.velocity * dt
        if self.position >= o.length:          # the wall stops the body, not the wheels
            self.position = o.length
            self.body_velocity = min(self.body_velocity, 0.0)
        self.travelled += abs(self.position - before)
        self.slices += 1
        self.bumps += self.bumper
        self.led_slices += bool(commands.get(_LED, False))
        return self._sensors()

    def _sensors(self) -> dict[str, Any]:
        velocity = 0.0 if self.bumper and self.velocity > 0 else self.velocity
        values = {"position": self.position, "velocity": velocity}
        values.update({_SPEEDS[i]: self.wheels[i] for i in WHEELS})
        if self.options.noise > 0:
            noise = self.rng.normal(0.0, self.options.noise, size=len(values))
            values = {k: v + float(n) for (k, v), n in zip(values.items(), noise)}
        values["bumper"] = self.bumper
        return values

    def summary(self) -> dict[str, Any]:
        return {
            "distance": self.position - self.options.start,
            "falls": 0,
            "position": self.position,
            "travelled": self.travelled,
            "bumps": self.bumps,
            "led_slices": self.led_slices,
        }


def create(**options: Any) -> Cart:
    """A new cart; ``options`` are the fields of :class:`CartOptions` (text from the
    command line is converted to the field's kind); OptionError for an unknown option
    or a value out of its range."""
    return Cart(parse(CartOptions, options, "cart option"))
