"""Simulators by name, for ``pcbl run --sim NAME`` and for ``robot NAME``.

Each entry names a module and a factory; modules are imported only when used, so
looking up a robot's spec for the checker stays cheap.
"""
from __future__ import annotations

import importlib
from typing import Any, Callable

from sim2d.robot import Robot, RobotSpec

#: name -> (module, factory function, spec constant) inside the sim2d package.
_SIMULATORS: dict[str, tuple[str, str, str]] = {
    "none": ("sim2d.none", "create", "SPEC"),
    "cart": ("sim2d.cart", "create", "SPEC"),
    "genghis": ("sim2d.genghis", "create", "SPEC"),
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
    entry = _SIMULATORS.get(name)
    if entry is None:
        return None
    return getattr(importlib.import_module(entry[0]), entry[2])


def create(name: str, **options: Any) -> Robot:
    """A new simulator ``name`` configured by its ``options`` (terrain, sizes, ...)."""
    if name in _REGISTERED and _REGISTERED[name][1] is not None:
        return _REGISTERED[name][1](**options)
    entry = _SIMULATORS.get(name)
    if entry is None:
        raise KeyError(name)
    return getattr(importlib.import_module(entry[0]), entry[1])(**options)
