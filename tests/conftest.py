"""Helpers shared by the tests: the repository root, golden files, the robot and
experiment registries, a session cache of compiled controllers, figures saved by
plots, the program generator of the property-based tests and their settings.

Tests import the constants and plain functions (``from conftest import ROOT``); the
rest are fixtures.
"""
from __future__ import annotations

import functools
import os
import warnings
from pathlib import Path

import pytest
from hypothesis import settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
"""The repository checkout: every path a test opens is under it (never relative to
the working directory, so the tests run from anywhere)."""

GOLDEN = ROOT / "tests" / "golden"
CONTROLLERS = ROOT / "controllers"

UPDATE_GOLDEN = "PCBL_UPDATE_GOLDEN"

# -- property-based tests ---------------------------------------------------------------
# Derandomized: the same examples in every run and every xdist worker, and no example
# database.  HYPOTHESIS_PROFILE=explore draws new examples each run (for a long fuzzing
# session, with PCBL_FUZZ_EXAMPLES).  Hypothesis's own caches go to the checkout's
# .hypothesis/ (git-ignored), not to the working directory.
os.environ.setdefault("HYPOTHESIS_STORAGE_DIRECTORY", str(ROOT / ".hypothesis"))
settings.register_profile("pcbl", derandomize=True, database=None, deadline=None)
settings.register_profile("explore", derandomize=False, database=None, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "pcbl"))


# -- golden files -----------------------------------------------------------------------

def check_golden(actual: str, path: Path, *, new: bool = False) -> None:
    """Assert that ``actual`` is the text of the golden file ``path``.

    - A missing golden file fails the test: a test never passes against a golden
      it has just written itself.
    - With ``PCBL_UPDATE_GOLDEN=1`` the file is rewritten with ``actual`` (and the
      test passes) when it already exists, or when the test names it as new with
      ``new=True``; review the diff before committing.  A missing golden that is
      not named as new still fails, so a case whose output regressed (or a file
      that moved) never silently becomes its own golden.
    - Without the variable nothing is ever written.
    """
    path = Path(path)
    shown = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
    update = os.environ.get(UPDATE_GOLDEN) == "1"
    if update and (path.exists() or new):
        if not path.exists() or path.read_text(encoding="utf-8") != actual:
            path.write_text(actual, encoding="utf-8")
            warnings.warn(f"{UPDATE_GOLDEN}=1: wrote {shown}; review the diff",
                          stacklevel=2)
        return
    if not path.exists():
        how = (f"write it with {UPDATE_GOLDEN}=1" if new else
               f"restore it; a new golden is named with new=True and written with "
               f"{UPDATE_GOLDEN}=1")
        pytest.fail(f"golden file {shown} is missing ({how})", pytrace=False)
    assert actual == path.read_text(encoding="utf-8"), f"output differs from {shown}"


# -- parsing ---------------------------------------------------------------------------

def parse_expr(text: str):
    """The AST of one expression."""
    from pcbl.lang.parser import parse

    (decl,) = parse(f"const X = {text}").decls
    return decl.value


def parse_members(text: str):
    """The members of ``behavior B { text }``."""
    from pcbl.lang.parser import parse

    (behavior,) = parse(f"behavior B {{\n{text}\n}}").decls
    return behavior.members


def parse_body(text: str):
    """The statements of an `on start` body."""
    (rule,) = parse_members(f"on start {{\n{text}\n}}")
    return rule.body


# -- compiling and reports ----------------------------------------------------------------

def compile_text(text: str, path: str = "t.pcbl", **options):
    """The :class:`pcbl.compile.codegen.CompiledProgram` of PCBL ``text`` (dedented),
    through each phase: checker (with ``options``: ``robots``, ``natives``), AFSM
    lowering, code generation; for tests of the runtime below the embedding API."""
    import textwrap

    from pcbl.compile import afsm, codegen
    from pcbl.lang import checker

    return codegen.generate(afsm.lower(checker.check_text(textwrap.dedent(text), path, **options)))


TIMINGS = frozenset({"compile_s", "wall_s", "slices_per_s", "steps_per_s"})
"""The keys of an experiment report that are measured times, not results."""


def untimed(report: dict) -> dict:
    """An experiment report without its measured times: what the same seed repeats."""
    return {k: v for k, v in report.items() if k not in TIMINGS}


# -- global state -------------------------------------------------------------------------

@pytest.fixture(autouse=True)
def robot_registry(monkeypatch):
    """The robot registry of :mod:`sim2d.registry` (``pcbl.register_robot``), restored
    after every test: what a test registers (directly or through the code it runs)
    is gone for the next one.  Returns the test's own copy, to register into."""
    from sim2d import registry

    monkeypatch.setattr(registry, "_REGISTERED", dict(registry._REGISTERED))
    return registry._REGISTERED


@pytest.fixture
def experiment_registry(monkeypatch):
    """The experiment registry of :mod:`pcbl.experiments`, restored after the test
    (the built-in experiments loaded first, so they stay registered)."""
    from pcbl import experiments

    experiments.experiments()
    monkeypatch.setattr(experiments, "_REGISTRY", dict(experiments._REGISTRY))
    return experiments


@pytest.fixture
def gym_registry(monkeypatch):
    """Gymnasium's environment registry (``gymnasium.register``, used by
    ``pcbl.experiments.gym.register``), restored after the test; None without the
    optional gymnasium."""
    try:
        import gymnasium
        from gymnasium.envs import registration
    except ImportError:
        return None
    own = dict(registration.registry)
    monkeypatch.setattr(registration, "registry", own)
    monkeypatch.setattr(gymnasium, "registry", own)
    return own


# -- compiled controllers -------------------------------------------------------------------

@pytest.fixture(scope="session")
def compiled():
    """``compiled(path, upto=None)``: ``pcbl.load(path)`` (path relative to the
    repository, or absolute), and ``.upto(upto)`` of it, compiled once per session
    (per xdist worker).  A :class:`pcbl.Program` is reusable -- every ``bind`` makes
    a fresh session and no run changes the program (tests/test_conftest.py checks
    it) -- so tests may share it; never mutate one."""
    import pcbl

    @functools.cache
    def load(path: Path, upto: str | None) -> pcbl.Program:
        if upto is not None:
            return load(path, None).upto(upto)
        return pcbl.load(path)

    def compiled_program(path: str | Path, upto: str | None = None) -> pcbl.Program:
        return load((ROOT / path).resolve(), upto)

    return compiled_program


# -- plots -----------------------------------------------------------------------------------

@pytest.fixture
def saved_figures(monkeypatch) -> dict[Path, object]:
    """Every matplotlib Figure saved during the test, by the path it was saved to (the
    file is written as usual), so that a plot is checked by what it draws: axes,
    lines, bars, texts, tick labels.  Skips the test without the optional matplotlib."""
    Figure = pytest.importorskip("matplotlib.figure").Figure

    saved: dict[Path, Figure] = {}
    real = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        saved[Path(os.fspath(fname))] = self
        return real(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return saved


def tick_labels(labels) -> list[str]:
    """The texts of matplotlib tick labels (``axes.get_xticklabels()``)."""
    return [label.get_text() for label in labels]


def drawn_gait_diagram(figure) -> dict[int, list]:
    """The gait diagram that ``figure``'s detailed panel (its first axes) draws
    (:func:`pcbl.genghis.gaitplot.plot_gait_diagram`), read back from its lines: leg ->
    its :class:`pcbl.genghis.gait.Segment` runs, the phase of each told by its line
    style, the leg by the row's tick label, the slices by the line's id
    (``leg3 step 20:21``).  A mark is drawn from its start to at least its stop (longer
    when the segment is shorter than the minimum mark).  Compare it with
    ``{row.leg: list(row.segments) for row in gait.gait_diagram(phases)}``."""
    from matplotlib.colors import to_rgba

    from pcbl.genghis import gait
    from pcbl.genghis.gaitplot import PHASE_STYLE

    axes = figure.axes[0]
    legs = {tick: int(label.get_text().removeprefix("leg ").split(",")[0])
            for tick, label in zip(axes.get_yticks(), axes.get_yticklabels())}
    phases = {(to_rgba(style["color"]), style["linewidth"]): phase
              for phase, style in PHASE_STYLE.items()}
    rows: dict[int, list] = {leg: [] for leg in legs.values()}
    for line in axes.lines:
        if line.get_gid() is None:              # the line parting right and left legs
            continue
        (start, stop), (y, y_end) = line.get_xdata(), line.get_ydata()
        assert y == y_end, "a gait diagram draws horizontal lines only"
        phase = phases[(to_rgba(line.get_color()), line.get_linewidth())]
        leg, name, span = line.get_gid().split()
        first, last = map(int, span.split(":"))
        assert (int(leg.removeprefix("leg")), name) == (legs[y], phase.value)
        assert start == first and stop >= last
        rows[legs[y]].append(gait.Segment(phase, first, last))
    return rows


# -- generated programs (tests/test_api_fuzz.py, tests/test_fuzz.py) ---------------------

MEMBERS = ["input a: int = 0", "input b: float combine sum", "input c: bool combine any",
           "input d: float = 1.0 combine max", "output o: int", "output p: float",
           "output q: bool", "register r: int = 0", "register f: float = 0.5",
           "register v: vec2 = vec(0, 0)", "register l: list = [1, 2, 3]", "timer t",
           "monostable m for 3"]
"""The members of both generated behaviors, A and B."""

INTS = ["1", "r + 1", "a * 2", "slice % 3", "min(a, r)", "l[r % 3]", "l[r]", "len(l)",
        "int(f)", "r ** 2", "N[0]", "1 if c else 2"]
"""Expressions of type int."""

FLOATS = ["f / 2", "b - 1.0", "abs(f)", "f / (slice - 2)", "sqrt(f)", "v.x",
          "clamp(f, 0, 1)", "d * b", "2 ** r"]
"""Expressions of type float (an int also goes where a float does)."""

SENSED = ["sensor.position"]
"""Float expressions that need the robot (the generated program names ``cart`` or none)."""

CONDS = ["true", "false", "received(a)", "received(c)", "expired(t)", "running(t)",
         "active(m)", "r > 2", "slice % 4 == 0", "c", "a == 1", "f < 0.3", "not c and r < 5"]

STMTS = ["r = {i}", "f = {x}", "o <- {i}", "p <- {x}", "q <- {c}", "start t 2", "stop t",
         "trigger m", "log {x}", "let z{k} = {x}", "v = v + vec(1, 0)",
         "if {c} {{ r = {i} }} else {{ f = {x} }}", "for k in N {{ r = r + k }}"]
"""Statements of any rule; ``{i}`` an int, ``{x}`` a float, ``{c}`` a condition."""

WAITS = ["wait 1", "wait until {c}"]
"""Statements of ``whenever`` rules only."""

WIRES = ["connect A.o -> B.a", "connect A.p -> B.b priority 1",
         "connect B.p -> A.b suppress for 2", "connect A.q -> B.c",
         "connect B.q -> A.c priority 2", "inhibit A.o by B.q for 2",
         "connect B.p -> A.d", "connect A.o -> A.a"]

MOTOR_WIRES = ["connect A.p -> motor.force"]
"""Wires that need the robot."""


@st.composite
def _rule(draw, robot: bool) -> str:
    head = draw(st.sampled_from(["whenever", "every 2", "on start"]))
    if head == "whenever":
        head = f"whenever {draw(st.sampled_from(CONDS))}"
    templates = STMTS + WAITS if head.startswith("whenever") else STMTS
    floats = FLOATS + INTS + (SENSED if robot else [])
    body = []
    for k in range(draw(st.integers(1, 4))):
        body.append(draw(st.sampled_from(templates)).format(
            i=draw(st.sampled_from(INTS)), x=draw(st.sampled_from(floats)),
            c=draw(st.sampled_from(CONDS)), k=k))
    return head + " {\n    " + "\n    ".join(body) + "\n  }"


@st.composite
def programs(draw) -> str:
    """Generated programs of two behaviors that exercise every kind of member,
    rule, statement, wire and expression.  Every one checks (the statements and
    expressions are type-correct, waits only in ``whenever`` rules, the robot's
    signals only when the program names the cart: tests/test_api_fuzz.py asserts
    it); a few fault at run time (a division by zero, an index out of range)."""
    robot = draw(st.booleans())
    text = ("robot cart\n" if robot else "") + "const N = [1, 2]\n"
    for name in ("A", "B"):
        rules = draw(st.lists(_rule(robot), max_size=4))
        text += f"behavior {name} {{\n  " + "\n  ".join(MEMBERS + rules) + "\n}\n"
    wires = WIRES + (MOTOR_WIRES if robot else [])
    return text + "\n".join(draw(st.lists(st.sampled_from(wires), max_size=5, unique=True)))
