"""The linked program: what the checker hands to the compiler.

The checker (``pcbl.lang.checker``) resolves includes, evaluates constants, expands
replicated behaviors and wires into concrete instances and channels, and checks
names, types and wiring.  A :class:`LinkedProgram` exists only for a program with
no errors (warnings are kept in ``diagnostics``); the compiler (``pcbl.compile.afsm``,
``pcbl.compile.codegen``) trusts it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from pcbl.core.source import Diagnostic, Source, Span
from pcbl.lang import ast
from sim2d.robot import RobotSpec


@dataclass(frozen=True)
class Instance:
    """One behavior instance: ``Step[3]`` for ``behavior Step[leg in LEGS]`` with
    leg = 3, or ``Heading`` for an unreplicated behavior."""

    name: str
    """Display name used in logs, traces and the API: ``Step[3]``, ``Heading``."""
    behavior: ast.Behavior
    layer: str | None
    """Name of the enclosing ``layer``, or None at top level."""
    bindings: tuple[tuple[str, Any], ...] = ()
    """The replication variable and its value, e.g. (("leg", 3),)."""
    types: dict[str, str] = field(default_factory=dict, compare=False)
    """Resolved PCBL type of each input, output and register of this instance."""
    initial: dict[str, Any] = field(default_factory=dict, compare=False)
    """Constant-evaluated initial value of each register and default of each input
    (with this instance's bindings; the zero of its type when none is written,
    None for an untyped input without a default)."""


@dataclass(frozen=True)
class InputEnd:
    """A wire's target: input ``port`` of instance ``instance``."""

    instance: str
    port: str


@dataclass(frozen=True)
class MotorEnd:
    """A wire's target: the robot motor with :func:`sim2d.robot.signal_key` ``key``."""

    key: str


@dataclass(frozen=True)
class Channel:
    """One concrete wire from an output to an input or a motor."""

    number: int
    """Declaration order over the whole program (combine ``last``: highest wins)."""
    source: str
    """Sending instance name."""
    output: str
    target: InputEnd | MotorEnd
    priority: int = 0
    suppress: int = 0
    """``suppress for N``: N > 0 silences lower priorities for N slices."""
    span: Span | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Inhibition:
    """``inhibit X.out by Y.out for N``, made concrete: while ``by`` sends, sends of
    ``instance.output`` are dropped for ``duration`` slices."""

    instance: str
    output: str
    by_instance: str
    by_output: str
    duration: int
    span: Span | None = field(default=None, compare=False)


@dataclass(frozen=True)
class LinkedProgram:
    """A whole checked program, includes merged, replication expanded."""

    path: str
    robot: RobotSpec | None
    constants: dict[str, Any]
    functions: dict[str, ast.DefDecl]
    """User ``def`` s by name."""
    natives: dict[str, Callable]
    """Host-registered native functions by name."""
    shared: dict[str, Any]
    """Shared registers and their initial values."""
    shared_types: dict[str, str]
    instances: tuple[Instance, ...]
    channels: tuple[Channel, ...]
    inhibitions: tuple[Inhibition, ...]
    layers: tuple[str, ...]
    """Layer names, bottom first, in include/declaration order (for ``--upto``): each
    name once, where its first ``layer`` block appears (a layer may span files)."""
    sources: dict[str, Source]
    diagnostics: tuple[Diagnostic, ...] = ()
    """Warnings of a program without errors."""
    learners: tuple = ()
    """:class:`pcbl.lang.learner_spec.LearnerSpec` of each learner block (docs/language.md section 11)."""

    def instance(self, name: str) -> Instance:
        for inst in self.instances:
            if inst.name == name:
                return inst
        raise KeyError(name)
