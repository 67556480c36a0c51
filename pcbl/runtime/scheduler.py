"""The runtime: a cooperative scheduler running a compiled program slice by slice.

One slice ``t`` (docs/language.md section 7, normative):

1. ``sensors`` holds the robot's values for t;
2. the messages of slice t-1 (and injections) are delivered (:mod:`pcbl.runtime.channels`);
3. every running instance's generated ``run(t, sensors)`` runs once, in declaration
   order; its sends and shared-register writes go to buffers;
4. shared writes are committed (the later instance in declaration order wins), the
   messages of slice t are collected, the motor ones arbitrated into the commands of
   slice t, and ``robot.step(commands)`` gives the sensors of t+1.

A fault (an exception raised by a rule) stops only its instance: the generated
line in the traceback's innermost frame of ``run`` is mapped back to the ``.pcbl``
statement (:attr:`pcbl.compile.codegen.CompiledProgram.spans`), so locating faults costs
nothing while nothing fails.  So do the faults the router finds (messages an input
cannot combine) and those of native functions.
The kinds of exception that only a bug of PCBL raises (NameError, AttributeError,
AssertionError, ...: :data:`INTERNAL`) are no fault of the program: they end the run
as an :class:`InternalError`.  Tracing is chosen once, at construction: without a
tracer the plain step and :class:`~pcbl.runtime.channels.Router` run, with one the traced
step and :class:`~pcbl.runtime.channels.TracedRouter`.

Decisions the slice rules leave open (documented for users in the trace and API docs):

- an input of type ``any`` with no default starts as None; other types start at
  false, 0, 0.0, vec(0, 0), vec(0, 0, 0), "", [], {}, the empty set, the identity;
- an output that sends several times in one slice sends one message: the last value;
- two instances writing one shared register in a slice: the later instance in
  declaration order wins (its write is buffered last);
- a ``suppress for N`` wire "delivers" when its message survives arbitration; it
  blocks wires of strictly lower priority; ``sum`` adds survivors in wire order;
- ``on start`` machines come first in their behavior in every slice (also when they
  resume after a wait); motor tables combine ``last``;
- an injection counts as a wire above all priorities (several in one slice: the last
  wins) and never starts a suppression;
- a fault stops its instance at the failing statement: what it did earlier in that
  slice stands (register writes, sends already made are delivered).
"""
from __future__ import annotations

from typing import Any, Callable

from pcbl.compile.codegen import CompiledProgram
from pcbl.compile.operations import fits, kind_of
from pcbl.core.source import NO_SPAN, RuntimeFault, Span
from pcbl.core.values import BadIndex, ValueTooLarge, format_value
from pcbl.runtime.boundary import to_value
from pcbl.runtime.channels import NOTHING, Router, TracedRouter
from pcbl.runtime.trace import TRACE_SCHEMA, trace_value

INTERNAL = (NameError, AttributeError, SyntaxError, AssertionError, ImportError,
            SystemError, NotImplementedError)
"""Exceptions that no program raises through correct generated code: a bug of PCBL's
code generator or runtime (a native's own exceptions arrive as NativeError)."""


class InternalError(Exception):
    """A bug of PCBL met while running a program (an :data:`INTERNAL` exception from the
    generated code or the router): not the program's fault; the CLI reports it as an
    internal error (exit 3)."""


def explain(exc: BaseException) -> str:
    """A user's message for a Python exception raised by generated code."""
    if isinstance(exc, ZeroDivisionError):
        return "division by zero"
    if isinstance(exc, KeyError):
        return f"no entry {exc.args[0]!r}" if exc.args else "no such entry"
    if isinstance(exc, IndexError):
        return str(exc) if isinstance(exc, BadIndex) else "index out of range"
    if isinstance(exc, ValueTooLarge):
        return str(exc)
    if isinstance(exc, OverflowError):
        return "number too large"
    if isinstance(exc, RecursionError):
        return "recursion too deep"
    if isinstance(exc, MemoryError):
        return "out of memory"
    return str(exc) or type(exc).__name__


def _absent_motors(compiled: CompiledProgram, robot) -> dict[int, tuple]:
    """(sender, wire, motor key) of each wire to a motor ``robot`` lacks (a program
    for another robot, run with ``--sim``), by the number of the output it leaves;
    none without a robot (its commands are still computed: :attr:`Runtime.commands`)."""
    if robot is None:
        return {}
    has = {key for signal in robot.spec.motors for key in signal.keys()}
    out_index = {o: k for k, o in enumerate(compiled.outputs)}
    absent: dict[int, tuple] = {}
    for table in compiled.afsm.tables:
        key = getattr(table.end, "key", None)
        if key is None or key in has:
            continue
        for c in table.channels:
            k = out_index[(c.source, c.output)]
            absent[k] = (*absent.get(k, ()), (c.source, c.span or NO_SPAN, key))
    return absent


class Runtime:
    """Runs a :class:`~pcbl.compile.codegen.CompiledProgram` on a robot (or on none)."""

    def __init__(self, compiled: CompiledProgram, robot=None, *, seed: int = 0,
                 strict: bool = False, tracer=None, log: Callable[[str], None] | None = None,
                 on_fault: Callable[[RuntimeFault, int, str], None] | None = None):
        self.compiled = compiled
        self.robot = robot
        self.seed = seed
        self.strict = strict
        self.tracer = tracer
        self._out = log if log is not None else print
        self._on_fault = on_fault
        """Receives (fault, slice, its log line) instead of ``log`` (a caller that
        reports faults its own way); the line is in the trace either way."""
        self._sink = self._out
        self.faults: list[RuntimeFault] = []
        self.stopped: set[str] = set()
        self.commands: dict[str, Any] = {}
        self._t = 0
        self._names = [lay.name for lay in compiled.layouts]
        self._index = {name: i for i, name in enumerate(self._names)}
        self._logs: list[str] = []
        self._slice_faults: list[dict] = []
        if tracer is not None:
            self._sink = self._traced_log
        self._setup_buffers()
        self._setup_instances()
        self._router = (TracedRouter if tracer is not None else Router)(compiled, self._states)
        self._absent = _absent_motors(compiled, robot)
        self._inbox: list = []
        self._injects: list = []
        self.sensors: dict[str, Any] = robot.reset(seed) if robot is not None else {}
        if tracer is not None:
            self._watched = _RegisterWatch(compiled, self._states)
            self._last_shared = list(self._shared)
            self.step = self._step_traced
        else:
            self.step = self._step_fast

    # -- construction --------------------------------------------------------
    def _setup_buffers(self) -> None:
        self._values = [NOTHING] * len(self.compiled.outputs)
        self._sent: list[int] = []
        linked = self.compiled.afsm.linked
        self._shared = [linked.shared[name] for name in self.compiled.shared]
        self._shared_next = list(self._shared)
        self._shared_written: list[int] = []

    def _setup_arbiters(self) -> dict:
        """One :class:`pcbl.runtime.arbiter.Arbiter` per learner block, each with its own
        generator stream spawned from the seed (docs/language.md section 11)."""
        specs = [s for s in self.compiled.afsm.linked.learners if s.name in self._index]
        if not specs:
            return {}
        import numpy as np

        from pcbl.runtime.arbiter import Arbiter

        streams = np.random.default_rng(self.seed).spawn(len(specs))
        return {s.name: Arbiter(s, rng) for s, rng in zip(specs, streams)}

    def _setup_instances(self) -> None:
        ns = self.compiled.namespace
        self._states: list[list] = []
        self.arbiters = self._setup_arbiters()
        runs = []
        init_faults = []
        for i, name in enumerate(self._names):
            try:
                state = ns[f"_init_{i}"]()
            except Exception as exc:  # an initial value that cannot be computed
                state = [None] * self.compiled.layouts[i].size
                init_faults.append((i, exc))
            self._states.append(state)
            extra = (self.arbiters[name],) if name in self.arbiters else ()
            runs.append(ns[f"_make_{i}"](state, self._values, self._sent.append,
                                         self._shared, self._shared_next,
                                         self._shared_written.append, self._log, *extra))
        self._all_runs = tuple(runs)
        self._run_index = {id(r): i for i, r in enumerate(runs)}
        self._runs = self._all_runs
        for i, exc in init_faults:
            self._fault(i, exc, 0)

    # -- the slice -----------------------------------------------------------
    def step(self) -> None:
        """Run one slice (replaced at construction by the plain or the traced step)."""
        raise AssertionError("replaced in __init__")

    @property
    def slice(self) -> int:
        """The number of the next slice to run."""
        return self._t

    def _step_fast(self) -> None:
        t = self._t
        if self._inbox or self._injects:
            self._router.deliver(self._inbox, self._injects, t)
            if self._router.faults:
                self._router_faults(t)
        self._run_instances(t)
        self._end_slice(t)

    def _run_instances(self, t: int) -> None:
        """Every instance once (docs/language.md section 7, step 3); a fault stops only its own."""
        sensors = self.sensors
        for run in self._runs:
            try:
                run(t, sensors)
            except Exception as exc:
                self._fault(self._run_index[id(run)], exc, t)

    def _end_slice(self, t: int) -> None:
        if self._shared_written:
            self._commit_shared()
        if self._sent:
            msgs = self._router.collect(self._sent, self._values, t)
            self.commands = self._router.motors(msgs, t) if self._router.has_motors else {}
            self._inbox = msgs
            if self._absent:
                self._absent_faults(msgs, t)
        else:
            self._inbox = []
            self.commands = {}
        if self.robot is not None:
            self.sensors = self.robot.step(self.commands)
        self._t = t + 1

    def _commit_shared(self) -> None:
        shared, nxt = self._shared, self._shared_next
        for k in self._shared_written:
            shared[k] = nxt[k]
        self._shared_written.clear()

    def run(self, slices: int) -> None:
        """Run ``slices`` slices."""
        step = self.step
        for _ in range(slices):
            step()

    # -- the traced slice ----------------------------------------------------
    def _step_traced(self) -> None:
        t = self._t
        self._router.deliver(self._inbox, self._injects, t)
        if self._router.faults:
            self._router_faults(t)
        self._run_instances(t)
        self._end_slice(t)
        self.tracer.on_slice(self._record(t))

    def _record(self, t: int) -> dict:
        shared = {name: trace_value(self._shared[k]) for k, name in enumerate(self.compiled.shared)
                  if not _same(self._shared[k], self._last_shared[k])}
        self._last_shared = list(self._shared)
        record = {"schema": TRACE_SCHEMA, "slice": t, "delivered": self._router.take_entries(),
                  "registers": self._watched.changed(), "shared": shared, "logs": self._logs,
                  "faults": self._slice_faults}
        self._logs, self._slice_faults = [], []
        return record

    def _traced_log(self, line: str) -> None:
        self._logs.append(line)
        self._out(line)

    # -- log and faults ------------------------------------------------------
    def _log(self, t: int, instance: str, *values) -> None:
        self._sink(f"t={t} {instance}: " + " ".join(format_value(v) for v in values))

    def _fault(self, i: int, exc: Exception, t: int, span: Span | None = None,
               what: str | None = None) -> None:
        """Stop instance ``i`` for ``exc``, located at ``span`` (default: the statement
        that raised it), its message beginning with ``what``; an INTERNAL exception
        raises :class:`InternalError` instead."""
        name = self._names[i]
        span = span or self._locate(exc)
        if isinstance(exc, INTERNAL):
            raise InternalError(f"{type(exc).__name__} running {name} at {span}: {exc}") from exc
        message = explain(exc) if what is None else f"{what}: {explain(exc)}"
        fault = RuntimeFault(span, message, name)
        self.faults.append(fault)
        self.stopped.add(name)
        self._runs = tuple(r for r in self._runs if self._run_index[id(r)] != i)
        if self.strict:
            raise fault from exc
        line = f"t={t} {name}: runtime error at {fault.span}: {fault.message}; behavior stopped"
        if self._on_fault is None:
            self._sink(line)
        else:
            if self.tracer is not None:
                self._logs.append(line)
            self._on_fault(fault, t, line)
        if self.tracer is not None:
            self._slice_faults.append({"instance": name, "at": str(fault.span),
                                       "message": fault.message})

    def _absent_faults(self, msgs: list, t: int) -> None:
        """A message on a wire to a motor the robot lacks: a fault of its sender, at
        the wire (docs/language.md section 8); the command goes nowhere."""
        for k, _ in msgs:
            for instance, span, key in self._absent.get(k, ()):
                self.commands.pop(key, None)
                if instance not in self.stopped:
                    self._fault(self._index[instance], LookupError(
                        f"robot `{self.robot.spec.name}` has no motor `{key}`"), t, span)

    def _router_faults(self, t: int) -> None:
        """Stop the instances of the faults the router found (a stopped instance's
        input may still be delivered to: it is not faulted twice)."""
        faults, self._router.faults = self._router.faults, []
        for instance, span, exc, what in faults:
            if instance not in self.stopped:
                self._fault(self._index[instance], exc, t, span or NO_SPAN, what)

    def _locate(self, exc: BaseException):
        """The span of the PCBL statement whose generated line raised ``exc``: the
        innermost frame of an instance's ``run`` (or initialiser) in the generated module,
        or of a comprehension in it (a def's frames, its comprehensions' included, are
        passed over: the fault is located at the call)."""
        filename, span = self.compiled.filename, NO_SPAN
        tb = exc.__traceback__
        while tb is not None:
            code = tb.tb_frame.f_code
            if code.co_filename == filename and \
                    not getattr(code, "co_qualname", code.co_name).startswith("_f_"):
                span = self.compiled.spans.get(tb.tb_lineno, span)
            tb = tb.tb_next
        return span

    # -- looking inside --------------------------------------------------------
    def _layout(self, instance: str):
        i = self._index[instance]
        return self.compiled.layouts[i], self._states[i]

    def register(self, instance: str, name: str) -> Any:
        lay, state = self._layout(instance)
        return state[lay.registers[name]]

    def set_register(self, instance: str, name: str, value: Any) -> None:
        """Write a register (TypeError or ValueError for a value it cannot hold, as for
        :meth:`inject`)."""
        lay, state = self._layout(instance)
        slot = lay.registers[name]
        state[slot] = self._host_value(instance, "register", name, value)

    def shared(self, name: str) -> Any:
        return self._shared[self.compiled.shared.index(name)]

    def input(self, instance: str, port: str) -> Any:
        """The current value of an input: the last delivered, or its default."""
        lay, state = self._layout(instance)
        return state[lay.inputs[port][0]]

    def inject(self, instance: str, input: str, value: Any) -> None:
        """Deliver ``value`` to an input in the next slice, above all priorities."""
        table = self._router.by_input.get((instance, input))
        if table is None:
            raise KeyError(f"{instance} has no input {input!r}")
        self._injects.append((table, self._host_value(instance, "input", input, value)))

    def _host_value(self, instance: str, kind: str, port: str, value: Any) -> Any:
        """``value`` from the host as a PCBL value of the port's declared type
        (:func:`pcbl.runtime.boundary.to_value`; an int for a float becomes a float):
        TypeError for a value of another type or none of PCBL's, ValueError for one
        over the run-time limits."""
        try:
            value = to_value(value)
        except ValueTooLarge as exc:
            raise ValueError(f"{instance}.{port}: {exc}") from None
        except TypeError as exc:
            raise TypeError(f"{instance}.{port}: {exc}") from None
        declared = self._declared(instance, kind, port)
        if declared == "float" and value.__class__ is int:
            return float(value)
        if not fits(value, declared):
            raise TypeError(f"{instance}.{port} is a {declared} {kind}; "
                            f"a {kind_of(value)} does not fit")
        return value

    def _declared(self, instance: str, kind: str, port: str) -> str:
        inst = self.compiled.afsm.instances[self._index[instance]]
        ports = inst.inputs if kind == "input" else inst.registers
        return next((p.type for p in ports if p.name == port), "any")


def _same(a, b) -> bool:
    return type(a) is type(b) and (a is b or a == b)


class _RegisterWatch:
    """The registers that changed in a slice (the trace's ``registers``).  Tracing must
    stay cheap (docs/performance.md), so the comparison of every register with its last
    value is generated as one straight-line function, as the rules are."""

    def __init__(self, compiled: CompiledProgram, states: list[list]):
        env: dict[str, Any] = {"trace_value": trace_value}
        self._last: list = []
        lines = ["def changed():", "    out = {}"]
        for i, (lay, state) in enumerate(zip(compiled.layouts, states)):
            env[f"S{i}"] = state
            for name, slot in lay.registers.items():
                j = len(self._last)
                self._last.append(state[slot])
                lines += [f"    v = S{i}[{slot}]; w = L[{j}]",
                          "    if v is not w and not (v.__class__ is w.__class__ and v == w):",
                          f"        out[{f'{lay.name}.{name}'!r}] = trace_value(v); L[{j}] = v"]
        lines.append("    return out")
        env["L"] = self._last
        exec(compile("\n".join(lines), "<pcbl register watch>", "exec"), env)
        self.changed = env["changed"]
        """The registers changed since the last call, with their new values."""

