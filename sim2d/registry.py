"""Simulators by name, for ``pcbl run --sim NAME`` and for ``robot NAME``.

Each entry names a module and a factory; modules are imported only when used.  The
built-in robots' specs are in :mod:`sim2d.specs`, so the checker's look-up of a
robot's sensors and motors imports no simulator.
"""
from __future__ import annotations

import importlib
from typing import Any, Callable

from sim2d.robot import Robot, RobotSpec
from sim2d.specs import BUILT_IN

#: name -> (module, factory function) inside the sim2d package.
_SIMULATORS: dict[str, tuple[str, str]] = {
    "none": ("sim2d.none", "create"),
    "cart": ("sim2d.cart", "create"),
    "genghis": ("sim2d.genghis", "create"),
    "argos": ("sim2d.argos", "create"),
}


#: Robots registered at run time by a host program (:func:`register`):
#: name -> (spec, factory or None).
_REGISTERED: dict[str, tuple[RobotSpec, Callable[..., Robot] | None]] = {}


def names() -> list[str]:
    return sorted(set(_SIMULATORS) | set(_REGISTERED))


def register(spec: RobotSpec, factory: Callable[..., Robot] | None = None) -> None:
    """Make a host's own robot known by ``spec.name``, so that a program can say
    ``robot NAME`` (the checker then types its ``sensor.*`` and ``motor.*``) and, when
    ``factory`` is given, ``create(NAME, **options)`` builds one.  Registering the
    same name again replaces the entry; the built-in simulators cannot be replaced."""
    if spec.name in _SIMULATORS:
        raise ValueError(f"robot {spec.name!r} is a built-in simulator")
    _REGISTERED[spec.name] = (spec, factory)


def robot_spec(name: str) -> RobotSpec | None:
    """The sensors and motors of robot ``name``, or None if there is no such robot."""
    if name in _REGISTERED:
        return _REGISTERED[name][0]
    return BUILT_IN.get(name)


def create(name: str, **options: Any) -> Robot:
    """A new simulator ``name`` configured by its ``options`` (terrain, sizes, ...)."""
    if name in _REGISTERED and _REGISTERED[name][1] is not None:
        return _REGISTERED[name][1](**options)
    entry = _SIMULATORS.get(name)
    if entry is None:
        raise KeyError(name)
    return getattr(importlib.import_module(entry[0]), entry[1])(**options)
