"""The embedding API: load a PCBL program, bind it to a robot, run it.

No command line involved::

    import pcbl
    program = pcbl.loads(text, natives={"gain": lambda x: 2 * x})
    session = program.bind("cart", length=5.0)      # or your own Robot, or None
    session.run(100)
    print(session.register("Cruise", "ticks"), session.faults)

:func:`load` / :func:`loads` parse, check and compile (raising
:class:`~pcbl.core.source.PCBLError` with all diagnostics of a program that has errors);
:meth:`Program.bind` makes a :class:`Session` around :class:`pcbl.runtime.scheduler.Runtime`.
See ``docs/embedding.md``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from pcbl.core.source import Diagnostic, PCBLError, RuntimeFault, Source, render_diagnostics
from pcbl.lang.model import LinkedProgram
from pcbl.runtime.trace import JsonlTracer
from sim2d import registry
from sim2d.robot import Robot, RobotSpec

#: ``Program.bind(robot=DECLARED)``: the program's own ``robot`` line, else no robot.
DECLARED = "<declared>"


Robots = Iterable[RobotSpec] | Mapping[str, RobotSpec] | None


def load(path: str | Path, natives: dict[str, Callable] | None = None,
         robots: Robots = None) -> "Program":
    """Parse, check and compile the program in file ``path`` (includes resolved
    relative to it).  ``natives`` maps names to Python callables the program may call;
    ``robots`` adds robot specs (your own robots) that ``robot NAME`` may name, besides
    the simulators of :mod:`sim2d.registry`."""
    from pcbl.lang import checker

    return _compile(checker.check_file(str(path), natives=_natives(natives),
                                       robots=_robot_specs(robots)))


def loads(text: str, path: str = "<string>", natives: dict[str, Callable] | None = None,
          robots: Robots = None) -> "Program":
    """Like :func:`load` for program text; ``path`` names it in diagnostics."""
    from pcbl.lang import checker

    return _compile(checker.check_text(text, path=path, natives=_natives(natives),
                                       robots=_robot_specs(robots)))


def _natives(natives: dict[str, Callable] | None) -> dict[str, Callable]:
    """The natives as programs call them (:func:`pcbl.runtime.boundary.native`): their
    exceptions, and results that are no PCBL value, are faults of the calling instance."""
    from pcbl.runtime.boundary import native

    for name, function in (natives or {}).items():
        if not callable(function):
            raise TypeError(f"native {name!r} is a {type(function).__name__}, not callable")
    return {name: native(name, function) for name, function in (natives or {}).items()}


def _robot_specs(robots: Robots) -> dict[str, RobotSpec]:
    if robots is None:
        return {}
    if isinstance(robots, Mapping):
        return dict(robots)
    return {spec.name: spec for spec in robots}


def register_robot(spec: RobotSpec, factory: Callable[..., Robot] | None = None) -> None:
    """Make your own robot known by name (for ``robot NAME`` in a program); see
    :func:`sim2d.registry.register`.  Call it before loading the program."""
    registry.register(spec, factory)


def _compile(linked: LinkedProgram) -> "Program":
    from pcbl.compile import afsm, codegen

    machines = afsm.lower(linked)
    return Program(linked, machines, codegen.generate(machines))


@dataclass
class Program:
    """A checked and compiled program, ready to bind to robots (any number of times)."""

    linked: LinkedProgram
    """What the checker produced: instances, channels, sources."""
    afsm: Any
    """The :class:`pcbl.compile.afsm.AfsmProgram` (``pcbl compile --emit afsm``)."""
    compiled: Any
    """The :class:`pcbl.compile.codegen.CompiledProgram` (``.python_source``)."""

    @property
    def path(self) -> str:
        return self.linked.path

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.linked.diagnostics if not d.is_error]

    @property
    def robot_name(self) -> str | None:
        """The robot named by the program's ``robot`` line, or None."""
        return self.linked.robot.name if self.linked.robot is not None else None

    @property
    def instances(self) -> list[str]:
        """Behavior instance names, in declaration order (``Step[3]``, ``Heading``)."""
        return [inst.name for inst in self.linked.instances]

    @property
    def layers(self) -> list[str]:
        """Layer names, bottom first, in include/declaration order (a layer that spans
        files once, where it first appears)."""
        return list(self.linked.layers)

    def upto(self, layer: str) -> "Program":
        """This program with only the layers up to ``layer`` (in declaration order) and
        the behaviors outside any layer, as :func:`pcbl.lang.layers.upto` cuts it: a
        subsumption controller runs with its lower competences alone.  ValueError
        for an unknown layer."""
        from pcbl.lang import layers

        try:
            return _compile(layers.upto(self.linked, layer))
        except PCBLError as exc:
            problem = exc.diagnostics[0]
            hint = f" ({problem.hint})" if problem.hint else ""
            raise ValueError(f"{problem.message}{hint}") from None

    def render_warnings(self) -> str:
        return render_diagnostics(self.warnings, self.linked.sources)

    def bind(self, robot: str | Robot | None = DECLARED, *, seed: int = 0,
             strict: bool = False, tracer: Any = None,
             log: Callable[[str], None] | None = print,
             on_fault: Callable[[RuntimeFault, int], None] | None = None,
             sim_options: Mapping[str, Any] | None = None, **options: Any) -> "Session":
        """A running session of this program on ``robot``: a simulator name (with
        ``options`` for its factory), your own object implementing
        :class:`sim2d.robot.Robot`, None for no robot at all, or (the default) the
        simulator named by the program's ``robot`` line, if any.  ``log`` receives
        each ``log`` line (None: keep them in :attr:`Session.logs` only), and the
        line of each fault unless ``on_fault`` receives (fault, slice) instead.
        ``sim_options`` gives the factory's options as a mapping, for an option whose
        name is one of ``bind``'s own (argos's ``robot``)."""
        options = {**(sim_options or {}), **options}
        return Session(self, make_robot(self, robot, options), seed=seed, strict=strict,
                       tracer=tracer, log=log, on_fault=on_fault)


def make_robot(program: Program, robot: str | Robot | None, options: dict) -> Robot | None:
    """The robot object for :meth:`Program.bind`; ValueError for unknown names or options."""
    if isinstance(robot, str) and robot == DECLARED:
        robot = program.robot_name
        if robot is None and options:
            raise ValueError("robot options given but the program names no robot")
    if robot is None:
        if options:
            raise ValueError("robot options given but no robot to pass them to")
        return None
    if isinstance(robot, str):
        if robot not in registry.names():
            if robot == program.robot_name:
                raise ValueError(f"robot {robot!r} has no simulator; bind an object of "
                                 "your own robot class instead")
            raise ValueError(f"unknown simulator {robot!r}; simulators: "
                             + ", ".join(registry.names()))
        try:
            return registry.create(robot, **options)
        except KeyError:
            raise ValueError(f"robot {robot!r} has no simulator; bind an object of your "
                             "own robot class instead") from None
    if options:
        raise ValueError("robot options go to a simulator's factory; "
                         "configure your own robot object directly")
    if not isinstance(robot, Robot):
        raise TypeError(f"{type(robot).__name__} is not a robot: it needs spec, reset(seed), "
                        "step(commands) and summary() (see sim2d.robot.Robot)")
    return robot


class Session:
    """A program bound to a robot: step it, run it, look inside.

    A thin wrapper around :class:`pcbl.runtime.scheduler.Runtime` (available as
    :attr:`runtime`) that also keeps the ``log`` lines it printed.
    """

    def __init__(self, program: Program, robot: Robot | None, *, seed: int = 0,
                 strict: bool = False, tracer: Any = None,
                 log: Callable[[str], None] | None = print,
                 on_fault: Callable[[RuntimeFault, int], None] | None = None):
        """``log`` receives each ``log`` line, and the line of each fault unless
        ``on_fault`` is given: then that receives the fault and its slice instead
        (to report it once, with its source line); :attr:`logs` keeps every line."""
        from pcbl.runtime.scheduler import Runtime

        self.program = program
        self.robot = robot
        self.seed = seed
        self.logs: list[str] = []
        self._echo = log
        self._report = on_fault
        self.runtime = Runtime(program.compiled, robot, seed=seed, strict=strict,
                               tracer=tracer, log=self._log,
                               on_fault=self._fault if on_fault is not None else None)

    def _log(self, line: str) -> None:
        self.logs.append(line)
        if self._echo is not None:
            self._echo(line)

    def _fault(self, fault: RuntimeFault, t: int, line: str) -> None:
        self.logs.append(line)
        self._report(fault, t)

    # -- running --------------------------------------------------------------
    def step(self) -> None:
        """Run one slice."""
        self.runtime.step()

    def run(self, slices: int) -> None:
        """Run ``slices`` slices."""
        self.runtime.run(slices)

    @property
    def slice(self) -> int:
        """The number of the next slice to run."""
        return self.runtime.slice

    # -- looking inside -------------------------------------------------------
    def register(self, instance: str, name: str) -> Any:
        return self.runtime.register(instance, name)

    def set_register(self, instance: str, name: str, value: Any) -> None:
        self.runtime.set_register(instance, name, value)

    def shared(self, name: str) -> Any:
        return self.runtime.shared(name)

    def input(self, instance: str, port: str) -> Any:
        """The current value of an input (its default until something is delivered)."""
        return self.runtime.input(instance, port)

    def inject(self, instance: str, port: str, value: Any) -> None:
        """Deliver ``value`` to an input in the next slice, above every connection."""
        self.runtime.inject(instance, port, value)

    @property
    def faults(self) -> list[RuntimeFault]:
        return list(self.runtime.faults)

    @property
    def stopped(self) -> set[str]:
        return set(self.runtime.stopped)

    @property
    def commands(self) -> dict[str, Any]:
        return dict(self.runtime.commands or {})

    @property
    def sensors(self) -> dict[str, Any]:
        return dict(self.runtime.sensors or {})

    def summary(self) -> dict[str, Any]:
        """The robot's own figures (``distance``, ``falls``, ...); zeros without one."""
        base: dict[str, Any] = {"distance": 0.0, "falls": 0}
        if self.robot is not None:
            base.update(self.robot.summary())
        return base

    def render_fault(self, fault: RuntimeFault, slice: int | None = None) -> str:
        return render_fault(fault, self.program.linked.sources, slice)

    @property
    def learners(self) -> dict[str, Any]:
        """The :class:`pcbl.runtime.arbiter.Arbiter` of each learner block, by name (its
        ``learner`` attribute is the :class:`~pcbl.learning.PartialRuleLearner`)."""
        return dict(self.runtime.arbiters)

    def learned_program(self, out_path: str) -> str:
        """The program's learner file with the rules learned so far, frozen
        (:func:`pcbl.learning.export.export`), its includes relative to ``out_path``."""
        from pcbl.learning.export import export

        linked = self.program.linked
        specs = [s for s in linked.learners if s.name in self.runtime.arbiters]
        if not specs:
            raise ValueError(f"{linked.path} has no learner block")
        elsewhere = sorted({s.span.path for s in specs} - {linked.path})
        if elsewhere:
            raise ValueError(f"the learners must be in {linked.path} itself, not in "
                             + ", ".join(elsewhere))
        text = linked.sources[linked.path].text
        for spec in specs:
            text = export(spec, self.runtime.arbiters[spec.name].learner, text, out_path)
        return text


def render_fault(fault: RuntimeFault, sources: dict[str, Source],
                 slice: int | None = None) -> str:
    """gcc-style text of a run-time fault: location, message (with the ``slice`` it
    stopped its instance in, if given), source line, caret."""
    who = f" in {fault.instance}" if fault.instance else ""
    when = f" at slice {slice}; behavior stopped" if slice is not None else ""
    diagnostic = Diagnostic(fault.span, "runtime error", f"{fault.message}{who}{when}")
    return diagnostic.render(sources)


__all__ = ["DECLARED", "JsonlTracer", "PCBLError", "Program", "RuntimeFault", "Session",
           "load", "loads", "register_robot"]
