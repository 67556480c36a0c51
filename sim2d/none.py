"""The empty robot: no sensors, no motors (``pcbl run --sim none``).

A program bound to it can only compute, talk between behaviors and ``log``.
"""
from __future__ import annotations

from typing import Any

from sim2d.options import OptionError
from sim2d.specs import NONE as SPEC


class NoRobot:
    """A robot with nothing to read or drive; it only counts slices."""

    spec = SPEC

    def __init__(self) -> None:
        self.slices = 0

    def reset(self, seed: int = 0) -> dict[str, Any]:
        self.slices = 0
        return {}

    def step(self, commands: dict[str, Any]) -> dict[str, Any]:
        self.slices += 1
        return {}

    def summary(self) -> dict[str, Any]:
        return {"distance": 0.0, "falls": 0, "slices": self.slices}


def create(**options: Any) -> NoRobot:
    """A new empty robot; it takes no options."""
    if options:
        raise OptionError(f"robot 'none' takes no options, got: {', '.join(sorted(options))}")
    return NoRobot()
