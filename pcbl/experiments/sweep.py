"""Sweeps: an experiment over a grid of parameter values, each point over seeds
(``pcbl sweep NAME --param gamma=0.1,0.2 --seeds 0..19 --out DIR``).

The grid is every combination of the values given per parameter (``--param``, in
the order given), each point run once per seed (the experiment's ``seed``); other
parameters may be fixed (``--set``).  Every (point, seed) is one job of
:mod:`pcbl.experiments.parallel`, all fanned out together, each an inline run of the
experiment.  As the last seed of a point finishes, its result is written to the
output directory (:func:`point_file`; written whole, then renamed, so a file there is
always complete): the grid's values, every parameter, the seeds, each seed's report
(without its measured times, :func:`pcbl.experiments.untimed`) and headline numbers
(the experiment's ``headline``), their mean, spread and range over the seeds, the
package version and the seconds its jobs took (``wall_s``, summed over the seeds,
which may have run side by side).  A rerun skips the points whose
file holds the same experiment, parameters, seeds and version, so an interrupted
sweep resumes where it stopped.  :mod:`pcbl.experiments.report` makes the table and
the plot of a sweep directory.
"""
from __future__ import annotations

import dataclasses
import difflib
import hashlib
import itertools
import json
import os
import re
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pcbl.core.limits import MAX_RUNS
from sim2d import options
from sim2d.options import SEED, OptionError, shown

MANIFEST = "sweep.json"
"""The file of a sweep directory that names its experiment, grid and seeds."""
MAX_POINTS = MAX_RUNS
"""Most points of one grid (and most seeds)."""


@dataclass(frozen=True)
class Sweep:
    """What to run: ``experiment`` (a name), ``grid`` ((parameter, values), in order),
    ``fixed`` parameter values and ``seeds``."""

    experiment: str
    grid: tuple[tuple[str, tuple[Any, ...]], ...]
    fixed: tuple[tuple[str, Any], ...]
    seeds: tuple[int, ...]

    def points(self) -> list[dict[str, Any]]:
        """Every combination of the grid's values (the last parameter varying fastest)."""
        names = [name for name, _ in self.grid]
        return [dict(zip(names, values))
                for values in itertools.product(*(values for _, values in self.grid))]

    def parameters(self, point: dict[str, Any], seed: int):
        """The experiment's parameters at ``point`` with ``seed``."""
        from pcbl import experiments

        return experiments.get(self.experiment).parameters(**dict(self.fixed), **point, seed=seed)


def _field(experiment, name: str, flag: str):
    """The parameter ``name`` (``gamma``, ``reward-timing``) of ``experiment``: its
    field name and range; OptionError with the nearest names otherwise."""
    known = options.ranges(experiment.parameters)
    field = name.strip().replace("-", "_")
    if field == "seed":
        raise OptionError(f"{flag} seed: give the seeds with --seeds")
    if field not in known:
        near = difflib.get_close_matches(field, list(known), n=3)
        hint = f"; did you mean {', '.join(near)}?" if near else ""
        raise OptionError(f"{flag}: {experiment.name} has no parameter {shown(name)}{hint} "
                          f"(its parameters: {', '.join(k for k in known if k != 'seed')})")
    return field, known[field]


def _value(name: str, valid, text: str, flag: str) -> Any:
    try:
        return valid.convert(text)
    except ValueError as exc:
        raise OptionError(f"{flag} {name}: {exc}") from None


def parse_param(experiment, text: str) -> tuple[str, tuple[Any, ...]]:
    """``--param NAME=V1,V2,...`` of ``experiment`` -> (field, values), each value
    converted and checked by the parameter's range; OptionError otherwise."""
    name, sep, values = text.partition("=")
    if not sep or not name.strip():
        raise OptionError(f"--param needs NAME=V1,V2,..., got {shown(text)}")
    field, valid = _field(experiment, name, "--param")
    parsed = tuple(_value(field, valid, v, "--param") for v in values.split(","))
    if len(set(parsed)) != len(parsed):
        raise OptionError(f"--param {field}: a value is given twice in {shown(values)}")
    return field, parsed


def parse_set(experiment, text: str) -> tuple[str, Any]:
    """``--set NAME=VALUE`` (one value, commas and all: ``algorithms=partial_rule,qlearning``)."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise OptionError(f"--set needs NAME=VALUE, got {shown(text)}")
    field, valid = _field(experiment, name, "--set")
    return field, _value(field, valid, value, "--set")


def parse_seeds(text: str) -> tuple[int, ...]:
    """``A..B`` (inclusive) and single seeds, separated by commas (``0..9,20``), each
    a seed (:data:`sim2d.options.SEED`), none twice; OptionError otherwise."""
    seeds: list[int] = []
    for part in text.split(","):
        first, dots, last = part.strip().partition("..")
        try:
            a = SEED.convert(first)
            b = SEED.convert(last) if dots else a
        except ValueError as exc:
            raise OptionError(f"--seeds: {exc} (A..B or seeds separated by commas)") from None
        if b < a:
            raise OptionError(f"--seeds {part.strip()}: A..B needs A <= B")
        if len(seeds) + b - a + 1 > MAX_POINTS:
            raise OptionError(f"--seeds: at most {MAX_POINTS} seeds")
        seeds.extend(range(a, b + 1))
    if len(set(seeds)) != len(seeds):
        raise OptionError(f"--seeds {shown(text)}: a seed is given twice")
    return tuple(seeds)


def make(name: str, params: list[str], sets: list[str], seeds: str) -> Sweep:
    """The sweep of the command line's options, every value checked (the parameters of
    every point too, by the experiment's own check); OptionError otherwise."""
    from pcbl import experiments

    try:
        experiment = experiments.get(name)
    except KeyError as exc:                  # an unknown name: the known ones in its message
        raise OptionError(exc.args[0]) from None
    if experiment.headline is None:
        raise OptionError(f"{name} cannot be swept: it has no headline numbers to tabulate")
    grid = [parse_param(experiment, p) for p in params]
    names = [n for n, _ in grid]
    if len(set(names)) != len(names):
        raise OptionError("--param: a parameter is given twice")
    fixed = [parse_set(experiment, s) for s in sets]
    clash = sorted(set(names) & {n for n, _ in fixed})
    if clash or len({n for n, _ in fixed}) != len(fixed):
        raise OptionError(f"--set: {clash[0] if clash else 'a parameter'} is given twice")
    sweep = Sweep(name, tuple(grid), tuple(fixed), parse_seeds(seeds))
    points = sweep.points()
    if len(points) > MAX_POINTS:
        raise OptionError(f"the grid has {len(points)} points, more than {MAX_POINTS}")
    for point in points:
        experiment.check(sweep.parameters(point, sweep.seeds[0]))
    return sweep


def point_file(point: dict[str, Any]) -> str:
    """The file name of a point's result: ``gamma=0.1,eta=5.json`` (``default.json``
    without a grid), or a hash where a value would not make a portable name."""
    if not point:
        return "default.json"
    name = ",".join(f"{k}={_text(v)}" for k, v in point.items())
    if len(name) > 120 or not re.fullmatch(r"[A-Za-z0-9_.,=+-]+", name):
        name = "point-" + hashlib.sha256(json.dumps(point, sort_keys=True).encode()).hexdigest()[:16]
    return name + ".json"


def _text(value: Any) -> str:
    return json.dumps(value) if isinstance(value, bool) else str(value)


def run_job(job: tuple) -> dict[str, Any]:
    """One seed of one point, ``job = (experiment name, parameters)``: a job of
    :mod:`pcbl.experiments.parallel`, the experiment run inline."""
    from pcbl import experiments

    name, params = job
    began = time.perf_counter()
    report = experiments.get(name).run(params)
    return {"report": experiments.untimed(report), "wall_s": time.perf_counter() - began}


def run(sweep: Sweep, out: Path, runner=None, progress=None) -> dict[str, int]:
    """Run the points of ``sweep`` that ``out`` has no result for, writing each as it
    completes; ``{"points": ..., "skipped": ..., "jobs": ...}``."""
    from pcbl import __version__, experiments
    from pcbl.experiments.parallel import INLINE

    experiment = experiments.get(sweep.experiment)
    out.mkdir(parents=True, exist_ok=True)
    _write_json(out / MANIFEST, _manifest(sweep))
    todo = []
    for point in sweep.points():
        params = [sweep.parameters(point, s) for s in sweep.seeds]
        head = {"experiment": sweep.experiment, "version": __version__, "point": point,
                "parameters": _without_seed(params[0]), "seeds": list(sweep.seeds)}
        if not _complete(out / point_file(point), head):
            todo.append((point, params, head))
    jobs = [(sweep.experiment, p) for _, params, _ in todo for p in params]
    per_point = len(sweep.seeds)
    got: dict[int, dict[int, Any]] = {}

    def each(i: int, result: dict[str, Any]) -> None:
        k = i // per_point
        got.setdefault(k, {})[i % per_point] = result
        if len(got[k]) == per_point:
            point, _, head = todo[k]
            seeds = got.pop(k)
            results = [seeds[j] for j in range(per_point)]
            _write_json(out / point_file(point), _result(head, results, experiment.headline))

    (runner or INLINE).map(run_job, jobs, progress, label=f"sweep {sweep.experiment}: job ",
                           each=each)
    return {"points": len(sweep.points()), "skipped": len(sweep.points()) - len(todo),
            "jobs": len(jobs)}


def _manifest(sweep: Sweep) -> dict[str, Any]:
    return {"experiment": sweep.experiment, "grid": {n: list(v) for n, v in sweep.grid},
            "fixed": dict(sweep.fixed), "seeds": list(sweep.seeds),
            "points": [{"file": point_file(p), "point": p} for p in sweep.points()]}


def _without_seed(params) -> dict[str, Any]:
    values = dataclasses.asdict(params)
    values.pop("seed")
    values.pop("controllers", None)          # gait-speed: a local path, not a result
    return values


def _complete(path: Path, head: dict[str, Any]) -> bool:
    """``path`` holds this point's result (same experiment, parameters, seeds, version)."""
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(stored, dict) and all(stored.get(k) == v for k, v in head.items()) \
        and len(stored.get("per_seed", ())) == len(head["seeds"])


def _result(head: dict[str, Any], results: list[dict[str, Any]], headline) -> dict[str, Any]:
    per_seed = [{"seed": seed, "headline": headline(r["report"]), "report": r["report"]}
                for seed, r in zip(head["seeds"], results)]
    keys = list(per_seed[0]["headline"])
    return {**head, "headline": {k: aggregate([s["headline"][k] for s in per_seed]) for k in keys},
            "per_seed": per_seed, "wall_s": round(sum(r["wall_s"] for r in results), 2)}


def aggregate(values: list[float]) -> dict[str, Any]:
    """Mean, sample standard deviation (0 for one value), min, max and the values."""
    return {"mean": round(statistics.fmean(values), 6),
            "std": round(statistics.stdev(values), 6) if len(values) > 1 else 0.0,
            "min": min(values), "max": max(values), "per_seed": values}


def _write_json(path: Path, value: Any) -> None:
    """Write ``value`` whole to a temporary file, then rename it to ``path``: a reader
    (or a rerun after Ctrl-C) sees the old file or the new, never part of one."""
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(value, indent=1) + "\n", encoding="utf-8")   # keys in order made
    os.replace(partial, path)


__all__ = ["MANIFEST", "Sweep", "aggregate", "make", "parse_param", "parse_seeds", "parse_set",
           "point_file", "run", "run_job"]
