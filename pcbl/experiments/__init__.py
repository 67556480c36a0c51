"""Experiments of the dissertation, by name, for ``pcbl experiment NAME``.

An :class:`Experiment` is a parameter dataclass (one field per option, a docstring
under each field, as CleanRL's ``Args``), a ``run`` function from parameters to a
JSON-ready report, a ``format`` function giving the report as text and, optionally,
a ``plot`` function drawing it.  An experiment made of independent runs (seeds,
postures, algorithms) maps them with a :class:`~pcbl.experiments.parallel.Runner`
given to ``run`` (``pcbl experiment NAME --workers N`` or ``--ray``), and
:mod:`~pcbl.experiments.sweep` runs it over a grid of parameters and seeds.
:func:`register` adds one; the command line builds
each experiment's options from its dataclass (``--postures 100`` for a field
``postures: int = 100``), so a new experiment needs no change to :mod:`pcbl.cli`.

Modules listed in :data:`MODULES` are imported on first use of the registry; a new
experiment module registers itself at import and is added to that tuple.  Besides
the experiments: the benchmarks of ``pcbl bench`` (:mod:`~pcbl.experiments.benchmarks`,
:mod:`~pcbl.experiments.compile_bench`, :mod:`~pcbl.experiments.learning_bench`) and
the Gymnasium wrappers of the learning tasks (:mod:`~pcbl.experiments.gym`).

May use: :mod:`pcbl.genghis`, :mod:`pcbl.api` and everything below, :mod:`sim2d`;
only the CLI imports it.
"""
from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import textwrap
from dataclasses import dataclass
from typing import Any, Callable

from sim2d import options

MODULES = ("pcbl.experiments.gait_speed", "pcbl.experiments.gait_learning", "pcbl.experiments.landmarks",
           "pcbl.experiments.tree_vs_brute")
"""Modules that register experiments (imported lazily by :func:`experiments`)."""

Progress = Callable[[str], None]
"""Receives one line of progress text (the command line shows it on stderr)."""

TIMINGS = frozenset({
    "compile_s", "wall_s", "slices_per_s", "steps_per_s", "learner_steps_per_s",
    # tree-vs-brute: its rows are measured times, besides its decisions and steps
    "brute_us_per_decision", "tree_us_per_decision", "speedup", "learning_tree_s",
    "learning_brute_s", "learning_speedup", "learning_brute62_s", "learning_speedup62"})
"""The keys, at any depth of a report, that hold measured times: they differ from
run to run, and between the backends of :mod:`~pcbl.experiments.parallel`."""


def untimed(report: Any) -> Any:
    """``report`` without its :data:`TIMINGS` at any depth: what the same
    parameters and seeds repeat bit for bit, whatever the runner."""
    if isinstance(report, dict):
        return {k: untimed(v) for k, v in report.items() if k not in TIMINGS}
    if isinstance(report, list):
        return [untimed(v) for v in report]
    return report


@dataclass(frozen=True)
class Experiment:
    """One experiment the command line can run."""

    name: str
    """The name on the command line (``gait-speed``)."""
    summary: str
    """One line for ``pcbl experiment --list``."""
    parameters: type
    """A dataclass of the experiment's parameters; every field has a default."""
    run: Callable[..., dict[str, Any]]
    """``run(parameters, progress=None) -> report`` (a JSON-ready dict); with
    ``parallel``, ``run(parameters, progress=None, runner=None)``."""
    format: Callable[[dict[str, Any]], str]
    """The report as text (what ``pcbl experiment NAME`` prints without --json)."""
    plot: Callable[[dict[str, Any], str], Any] | None = None
    """``plot(report, path)`` draws the report (``--plot OUT.png``; PNG, SVG or PDF by
    the suffix, :func:`pcbl.core.figures.save_figure`), or None."""
    check: Callable[[Any], None] = lambda parameters: None
    """Raises :class:`~sim2d.options.OptionError` for parameters out of range, before
    anything runs (the command line reports it as bad usage); every number field of
    ``parameters`` has its range declared in ``RANGES`` (:mod:`sim2d.options`)."""
    parallel: bool = False
    """``run`` takes ``runner=`` (:class:`~pcbl.experiments.parallel.Runner`, None:
    inline) and maps its independent jobs with it, the report the same whatever the
    runner but for its :data:`TIMINGS`."""
    headline: Callable[[dict[str, Any]], dict[str, float]] | None = None
    """The numbers of a report that a sweep tabulates and plots per seed (``{"name":
    value}``; :mod:`~pcbl.experiments.sweep`), or None: the experiment cannot be swept."""


_REGISTRY: dict[str, Experiment] = {}
_loaded = False


def register(experiment: Experiment) -> Experiment:
    """Add ``experiment`` (replacing one of the same name)."""
    if not dataclasses.is_dataclass(experiment.parameters):
        raise TypeError(f"experiment {experiment.name!r}: parameters must be a dataclass")
    options.ranges(experiment.parameters)        # TypeError for a number without a range
    _REGISTRY[experiment.name] = experiment
    return experiment


def experiments() -> dict[str, Experiment]:
    """Every registered experiment by name, sorted."""
    global _loaded
    if not _loaded:
        _loaded = True
        for module in MODULES:
            importlib.import_module(module)
    return dict(sorted(_REGISTRY.items()))


def get(name: str) -> Experiment:
    """The experiment ``name``; KeyError naming the known ones otherwise."""
    known = experiments()
    if name not in known:
        raise KeyError(f"unknown experiment {name!r}; experiments: " + ", ".join(known))
    return known[name]


def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each field of dataclass ``cls`` or of the dataclasses it
    derives from (empty when the source cannot be read), for ``--help``."""
    docs: dict[str, str] = {}
    for base in reversed(cls.__mro__):
        if dataclasses.is_dataclass(base):
            docs.update(_own_field_docs(base))
    fields = {f.name for f in dataclasses.fields(cls)}       # not RANGES
    return {name: doc for name, doc in docs.items() if name in fields}


def _own_field_docs(cls: type) -> dict[str, str]:
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError, SyntaxError):
        return {}
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    docs: dict[str, str] = {}
    for node, after in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)):
            docs[node.target.id] = " ".join(after.value.value.split())
    return docs


def option_name(field_name: str) -> str:
    """``--slices`` for ``slices``, ``--sim-seed`` for ``sim_seed``."""
    return "--" + field_name.replace("_", "-")


__all__ = ["Experiment", "Progress", "TIMINGS", "experiments", "field_docs", "get", "option_name",
           "register", "untimed"]
