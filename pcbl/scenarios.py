"""Named scenarios, whatever the robot: a run with a check (``pcbl run FILE --scenario
NAME``, ``pcbl scenarios``).

A :class:`Scenario` is the simulator's options, the layers to run (``upto``, as the
dissertation tests each level with the ones above it switched off), the slices and
seeds, the commands given from outside at given slices (``commands``: a driver's
heading command; or drawn per seed by ``commands_for``), and the criteria that say
whether the run went well.  A criterion reads the recorded run: one frame per slice,
made by the scenario's :class:`Robot` (its sensors, as the controller saw them, and
whatever ground truth that robot's criteria need).

The robots' scenarios are in :mod:`pcbl.genghis.scenarios` and
:mod:`pcbl.argos.scenarios`; this module is what they share: commands, criteria, the
run loop and the report.  Adding a scenario is one :class:`Scenario` in a robot's
table, its criteria made from the functions there.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pcbl.core.values import to_json
from sim2d.options import OptionError

LEGS = (1, 2, 3, 4, 5, 6)
"""Both robots are hexapods, legs numbered as in Figure 3.4."""


# -- the recorded run ---------------------------------------------------------------


@dataclass(frozen=True)
class Robot:
    """What a scenario needs to know of the robot it runs on."""

    sim: str
    """The simulator (``--sim``)."""
    frame: Callable[[Any], Any]
    """``frame(session)``: the record of one slice (an object with ``sensors``)."""
    run_json: Callable[["Run"], dict[str, Any]]
    """``run_json(run)``: the per-run fields of ``--json``."""


@dataclass
class Run:
    """A scenario run on one seed: frames from the reset on (one more than the
    slices), the simulator's summary and the session (for its registers)."""

    seed: int
    frames: list[Any]
    summary: dict[str, Any]
    session: Any
    inject_slice: int | None = None
    """The slice after which the first command was given (None: none was)."""
    given: list[tuple[int, "Command"]] = field(default_factory=list)
    """Every command given, with the slice after which it was given."""


@dataclass(frozen=True)
class Frame:
    """One slice of a run: the sensors, as the controller saw them, and the
    simulator's ground truth that the criteria read (a robot may add more)."""

    sensors: dict[str, Any]
    x: float
    """World x of the body centre."""
    y: float
    """World y of the body centre."""
    heading: float
    """The body's heading (radians, counter-clockwise, not wrapped)."""
    height: float
    """World height of the body's underside at its centre."""
    ground: tuple[float, ...]
    """Ground height under each foot (legs 1..6)."""


def contact(frame: Any, leg: int) -> bool:
    return bool(frame.sensors[f"leg[{leg}].contact"])


# -- criteria -----------------------------------------------------------------------


@dataclass(frozen=True)
class Criterion:
    """A named test of a run: ``measure(run)`` gives a value (JSON-able) and whether
    it passes; ``expect`` says in words what passing is.  It passes when it passes on
    every seed, or with ``share`` on at least that fraction of the seeds (the issue's
    "the step climbed in at least 90% of seeds")."""

    name: str
    expect: str
    measure: Callable[[Run], tuple[Any, bool]]
    share: float = 1.0


def no_falls() -> Criterion:
    def measure(run: Run) -> tuple[Any, bool]:
        falls = run.summary["falls"]
        return falls, falls == 0
    return Criterion("falls", "0", measure)


def all_feet_down() -> Criterion:
    """At the end every foot is on the ground and carries weight."""
    def measure(run: Run) -> tuple[Any, bool]:
        last = run.frames[-1].sensors
        down = sum(bool(last[f"leg[{leg}].contact"]) and last[f"leg[{leg}].load"] > 0
                   for leg in LEGS)
        return down, down == 6
    return Criterion("feet down at the end", "6", measure)


def foot_on(leg: int, ground: float) -> Criterion:
    """At the end ``leg`` stands on ground at height ``ground`` (a block's top, a
    hole's bottom), not somewhere else; the frames hold ``ground``, the height under
    each foot (legs 1..6)."""
    def measure(run: Run) -> tuple[Any, bool]:
        last = run.frames[-1]
        under = last.ground[leg - 1]
        return under, contact(last, leg) and under == ground
    return Criterion(f"ground under leg {leg}", f"{ground:g}", measure)


def level(footholds_tilt: Callable[[Run], tuple[float, float]],
          margin: float = 0.02) -> Criterion:
    """At the end the body is level: pitch and roll no larger than those of the plane
    through its footholds (``footholds_tilt(run)``, radians) plus ``margin``.  The
    balances keep the body parallel to its feet (equations 3.1-3.5), so with one foot
    on a block or in a hole a body exactly horizontal is not what the posture control
    aims at; a body tipped further than its footholds is a body not settled."""
    def measure(run: Run) -> tuple[Any, bool]:
        fit_p, fit_r = footholds_tilt(run)
        sensors = run.frames[-1].sensors
        pitch, roll = sensors["pitch"], sensors["roll"]
        value = {"pitch": round(pitch, 3), "roll": round(roll, 3),
                 "footholds_pitch": round(fit_p, 3), "footholds_roll": round(fit_r, 3)}
        return value, abs(pitch) <= abs(fit_p) + margin and abs(roll) <= abs(fit_r) + margin
    return Criterion("body tilt at the end", f"|pitch|, |roll| <= footholds' + {margin:g}",
                     measure)


def at_rest(still: float, axes: str, slices: int = 20) -> Criterion:
    """No foot moved ``still`` or more along any of ``axes`` (its sensors
    ``leg[i].x``, ``.y``, ``.z``) in the last ``slices`` slices: the settling is over."""
    def measure(run: Run) -> tuple[Any, bool]:
        tail = [f.sensors for f in run.frames[-slices - 1:]]
        moved = max(abs(s[f"leg[{leg}].{axis}"] - tail[0][f"leg[{leg}].{axis}"])
                    for s in tail for leg in LEGS for axis in axes)
        return round(moved, 3), moved < still
    return Criterion(f"foot motion over the last {slices} slices", f"< {still:g}", measure)


def follows_arcs(segments_of: Callable[[Run], list], tolerance: float, *,
                 need_arc: bool) -> Criterion:
    """Every arc long enough to be judged (:attr:`pcbl.trajectory.Segment.judged`,
    the segments ``segments_of(run)``) walked with a radius within ``tolerance`` of
    the commanded one; a run with no judged arc fails with ``need_arc``, else it has
    nothing to judge and passes."""
    def measure(run: Run) -> tuple[Any, bool]:
        judged = [s.relative for s in segments_of(run) if s.judged]
        if not judged:
            return "no arc judged", not need_arc
        worst = max(judged)
        return to_json(round(worst, 4)), worst <= tolerance      # an infinite radius as "inf"
    return Criterion("largest relative radius error of the judged arcs",
                     f"<= {tolerance:g}" + (" (some arc judged)" if need_arc else ""), measure)


def walks(distance: float) -> Criterion:
    def measure(run: Run) -> tuple[Any, bool]:
        d = run.summary["distance"]
        return round(d, 1), d >= distance
    return Criterion("distance", f">= {distance:g}", measure)


# -- scenarios ----------------------------------------------------------------------


@dataclass(frozen=True)
class Command:
    """A message given to a behavior's input from outside (a driver's command) after
    ``slice`` slices, or with ``after_lift`` at the first slice from then on in which
    a leg has just lifted off; it is delivered in the next slice."""

    slice: int
    instance: str
    port: str
    value: Any
    after_lift: bool = False

    def due(self, k: int, frames: list[Any]) -> bool:
        if k < self.slice:
            return False
        return not self.after_lift or len(frames) > 1 and any(
            contact(frames[-2], leg) and not contact(frames[-1], leg) for leg in LEGS)


@dataclass(frozen=True)
class Scenario:
    """A situation to get through, and how to tell that the controller did."""

    name: str
    summary: str
    options: dict[str, Any]
    """Simulator options (``--option``)."""
    slices: int
    criteria: tuple[Criterion, ...]
    """All must pass (each on every seed, or on its ``share`` of them)."""
    robot: Robot
    seeds: tuple[int, ...] = (0,)
    upto: str | None = None
    """Run only the layers up to this one (None: all)."""
    commands: tuple[Command, ...] = ()
    commands_for: Callable[[int, int], tuple[Command, ...]] | None = None
    """``commands_for(seed, slices)``: commands drawn for each seed (random headings),
    given besides ``commands``."""
    figure: str = ""
    """The dissertation's figure or section it reproduces (for ``pcbl scenarios``)."""

    @property
    def sim(self) -> str:
        return self.robot.sim

    def commands_of(self, seed: int, slices: int) -> list[Command]:
        drawn = self.commands_for(seed, slices) if self.commands_for else ()
        return sorted((*self.commands, *drawn), key=lambda c: c.slice)


def get(table: dict[str, Scenario], name: str) -> Scenario:
    """The scenario called ``name`` in ``table``; OptionError naming the others."""
    try:
        return table[name]
    except KeyError:
        raise OptionError(f"unknown scenario {name!r}; scenarios: "
                          + ", ".join(table)) from None


# -- running ------------------------------------------------------------------------


@dataclass
class Report:
    """The outcome of a scenario: its runs and, per criterion (``results``), its
    value on each seed and whether it passed."""

    scenario: Scenario
    runs: list[Run]
    options: dict[str, Any]
    slices: int
    upto: str | None
    """The last layer run (the scenario's, or the one ``run`` was given)."""
    results: list[dict[str, Any]] = field(init=False)

    def __post_init__(self) -> None:
        self.results = []
        for c in self.scenario.criteria:
            measured = [c.measure(run) for run in self.runs]
            good = sum(ok for _, ok in measured)
            self.results.append({"name": c.name, "expect": c.expect,
                                 "passed": good >= c.share * len(measured),
                                 "seeds_passed": good,
                                 "seeds_failed": [run.seed for run, (_, ok)
                                                  in zip(self.runs, measured) if not ok],
                                 "values": {str(run.seed): value
                                            for run, (value, _) in zip(self.runs, measured)}})

    @property
    def passed(self) -> bool:
        return all(r["passed"] for r in self.results)

    def to_json(self) -> dict[str, Any]:
        return {"scenario": self.scenario.name, "summary": self.scenario.summary,
                "sim": self.scenario.sim, "passed": self.passed, "slices": self.slices,
                "options": self.options, "upto": self.upto,
                "seeds": [run.seed for run in self.runs], "criteria": self.results,
                "runs": [self.scenario.robot.run_json(run) for run in self.runs]}


def run(program, scenario: Scenario, *, seeds: tuple[int, ...] | None = None,
        slices: int | None = None, options: dict[str, Any] | None = None,
        upto: str | None = None, strict: bool = False,
        log: Callable[[str], None] | None = None,
        on_fault: Callable[[Any, int], None] | None = None,
        on_slice: Callable[[], None] | None = None) -> Report:
    """Run ``scenario`` with ``program`` (a :class:`pcbl.api.Program`) on each of its
    seeds (or ``seeds``); ``slices``, ``options`` (over the scenario's) and ``upto``
    override the scenario's.  ``log`` and ``on_fault`` are those of each
    :class:`pcbl.api.Session`; ``on_slice`` is called after each slice of each run
    (a progress display).  OptionError for an unknown layer or simulator option
    (before anything runs), or a command to an input the program lacks (when it is
    due); any other exception is a bug."""
    from pcbl.api import Session, make_robot

    options = {**scenario.options, **(options or {})}
    slices = scenario.slices if slices is None else slices
    layer = upto if upto is not None else scenario.upto
    if layer is not None:
        try:
            program = program.upto(layer)
        except ValueError as exc:                 # an unknown layer (Program.upto)
            raise OptionError(str(exc)) from None
    frame = scenario.robot.frame
    runs = []
    for seed in seeds if seeds is not None else scenario.seeds:
        robot = make_robot(program, scenario.sim, options)
        session = Session(program, robot, seed=seed, strict=strict, log=log,
                          on_fault=on_fault)
        frames = [frame(session)]
        pending, given = scenario.commands_of(seed, slices), []
        for k in range(slices):
            for c in [c for c in pending if c.due(k, frames)]:
                try:
                    session.inject(c.instance, c.port, c.value)
                except KeyError:                 # no such input (Session.inject)
                    raise OptionError(f"scenario {scenario.name} commands {c.instance}.{c.port}, "
                                      f"which {program.path} does not have") from None
                pending.remove(c)
                given.append((k, c))
            session.step()
            frames.append(frame(session))
            if on_slice is not None:
                on_slice()
        runs.append(Run(seed, frames, session.summary(), session,
                        given[0][0] if given else None, given))
    return Report(scenario, runs, options, slices, layer)


def format_report(report: Report) -> str:
    """The report as text: the scenario, each criterion with its values, the verdict."""
    s = report.scenario
    lines = [f"scenario {s.name}: {s.summary}",
             f"  {len(report.runs)} run{'s' * (len(report.runs) != 1)} x {report.slices} "
             f"slices" + (f", layers up to {report.upto}" if report.upto else "")]
    for r in report.results:
        values = list(r["values"].values())
        shown = values[0] if len(values) == 1 else r["values"]
        seeds = (f", {r['seeds_passed']} of {len(values)} seeds passed"
                 if len(values) > 1 else "")
        lines.append(f"  [{'pass' if r['passed'] else 'FAIL'}] {r['name']}: {shown} "
                     f"(expected {r['expect']}{seeds})")
    lines.append(f"{s.name}: {'passed' if report.passed else 'FAILED'}")
    return "\n".join(lines)
