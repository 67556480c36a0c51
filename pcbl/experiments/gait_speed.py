"""The gait-speed experiment of section 3.7.2 (Figures 3.31 and 3.32).

Three gait generation strategies walk the simulated Genghis II from the same random
initial postures: the tripod gait controller (``tripod.pcbl``), the token-based gait
with the CCN adjustment (``genghis.pcbl``) and without it (``tokens_no_ccn.pcbl``).
Each runs ``slices`` slices from each of ``postures`` postures; its average speed is
distance / slices (and, to tell the start from the steady gait, the average speed
over the second half of the run).  The dissertation's expectations: on flat terrain the token gait
with CCN adjustment is as fast as the tripod, without it slower when the initial
gait state has a CCN other than 3; on abrupt terrain the token gait is never below
the tripod.

Each controller is compiled once and bound afresh for every posture (binding costs
about 2 ms).  Posture ``i`` uses the simulator seed :func:`posture_seed` (seed, i):
that seed fixes the random advance positions of the feet and, on abrupt terrain,
the ground profile, so every strategy meets the same posture on the same ground.
``holes`` is the fraction of the abrupt cells that are holes out of the legs' reach
(the simulator's default, 5 %; 0 for heights only): a foot that meets one must
search for a foothold, so the time each foot takes to find ground varies much more
(the premise of the dissertation's argument for the token gait on abrupt terrain).
"""
from __future__ import annotations

import functools
import statistics
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

from pcbl.core.limits import MAX_RUNS, MAX_SLICES
from pcbl.core.resources import controller
from pcbl.experiments import Experiment, Progress, register
from pcbl.genghis import gait
from pcbl.genghis.phases import ASSIGNED_BY, initial_advance, token_state
from sim2d import options
from sim2d.options import SEED, OptionError, Range, shown

CONTROLLERS = controller("genghis")

STRATEGIES = {
    "tripod": "tripod.pcbl",
    "tokens": "genghis.pcbl",
    "tokens_no_ccn": "tokens_no_ccn.pcbl",
}
"""Strategy name -> controller file in ``controllers/genghis`` (plot and table order)."""

TERRAINS = ("flat", "abrupt", "step", "hole", "obstacle")
HOLES = 0.05
"""The Genghis simulator's default ``hole_fraction`` (``sim2d.genghis.GenghisOptions``;
not imported here, so that listing the experiments does not load the simulator)."""


@dataclass
class GaitSpeedParameters:
    """Parameters of ``pcbl experiment gait-speed``."""

    terrain: str = "flat"
    """Ground of every run: flat or abrupt (Figures 3.31, 3.32); step, hole, obstacle too."""
    postures: int = 100
    """Number of random initial postures (the dissertation: 100)."""
    slices: int = 500
    """Slices each strategy runs from each posture (the dissertation: 500)."""
    seed: int = 0
    """Seed of the experiment; posture i runs with a simulator seed derived from it and i."""
    holes: float = HOLES
    """Fraction of the cells of abrupt terrain that are holes out of the legs' reach
    (the simulator's ``hole_fraction``, whose default this is; 0: heights only): feet
    that meet one need a foothold search, so the time to find ground varies much more
    from leg to leg.  Abrupt terrain only."""
    strategies: str = ",".join(STRATEGIES)
    """Comma-separated strategies to run (tripod, tokens, tokens_no_ccn)."""
    controllers: str = str(CONTROLLERS)
    """Directory holding tripod.pcbl, genghis.pcbl and tokens_no_ccn.pcbl."""

    RANGES: ClassVar[dict[str, Range]] = {
        "terrain": Range(str, choices=TERRAINS), "postures": Range(int, 1, MAX_RUNS),
        "slices": Range(int, 1, MAX_SLICES), "seed": SEED,
        "holes": Range(float, 0.0, 1.0)}     # check: not 1, ground is needed
    """The valid values of each parameter (:mod:`sim2d.options`)."""


def posture_seed(seed: int, posture: int) -> int:
    """The simulator seed of posture ``posture`` of an experiment seeded ``seed``:
    deterministic, and unrelated for neighbouring (seed, posture) pairs."""
    import numpy as np

    return int(np.random.SeedSequence([seed, posture]).generate_state(1)[0])


def initial_state(sensors: dict[str, Any]) -> str:
    """The gait state the initial token assignment gives (tokens to the leg more
    behind, ties to legs 1, 4, 5), before any CCN adjustment."""
    return gait.tokens_from_positions(initial_advance(sensors))


def _strategies(params: GaitSpeedParameters) -> list[str]:
    names = [s.strip() for s in params.strategies.split(",") if s.strip()]
    unknown = [s for s in names if s not in STRATEGIES]
    if unknown or not names:
        raise OptionError(f"unknown strategy {unknown[0] if unknown else '(none)'!r}; "
                         "strategies: " + ", ".join(STRATEGIES))
    return names


def check(params: GaitSpeedParameters) -> None:
    """OptionError for a parameter out of its range, an unknown strategy, a
    controllers directory without its file, or holes on a terrain other than abrupt."""
    options.check(params, "parameter")
    missing = [STRATEGIES[name] for name in _strategies(params)
               if not (Path(params.controllers) / STRATEGIES[name]).is_file()]
    if missing:
        raise OptionError(f"gait-speed controllers: {shown(params.controllers)} "
                          f"holds no {', '.join(missing)}")
    if params.holes == 1.0:
        raise OptionError("gait-speed holes is a fraction in 0..1, not 1 (no ground at all)")
    if params.holes != HOLES and params.terrain != "abrupt":
        raise OptionError("gait-speed holes applies to abrupt terrain only")


def run_one(program, terrain: str, sim_seed: int, slices: int,
            holes: float = HOLES) -> dict[str, Any]:
    """One strategy from one posture: a fresh robot and session of ``program``."""
    from pcbl import api
    from sim2d import registry

    # (hole_fraction shapes abrupt terrain only)
    robot = registry.create("genghis", terrain=terrain, seed=sim_seed, hole_fraction=holes)
    session = api.Session(program, robot, seed=sim_seed, log=None)
    start = session.sensors
    session.run(min(slices, ASSIGNED_BY))
    assigned = token_state(session)
    half = slices // 2
    session.run(max(half - session.slice, 0))
    halfway = session.summary()["distance"]
    session.run(slices - session.slice)
    summary = session.summary()
    result = {"speed": summary["distance"] / slices, "distance": summary["distance"],
              "second_half_speed": (summary["distance"] - halfway) / (slices - half),
              "falls": summary["falls"], "faults": len(session.faults),
              "min_stability_margin": summary.get("min_stability_margin"), "start": start}
    if assigned is not None:
        result["controller_state"] = assigned
    return result


def run(params: GaitSpeedParameters, progress: Progress | None = None,
        runner=None) -> dict[str, Any]:
    """Run the experiment, one job per posture mapped by ``runner`` (default:
    inline); a JSON-ready report (see :func:`format_report`)."""
    from pcbl.experiments.parallel import INLINE

    check(params)
    names = _strategies(params)
    began = time.perf_counter()
    for name in names:
        _program(Path(params.controllers) / STRATEGIES[name])
    compiled = time.perf_counter()
    runs = (runner or INLINE).map(run_posture, [(params, names, i) for i in range(params.postures)],
                                  progress, label=f"gait-speed {params.terrain}: posture ")
    wall = time.perf_counter() - compiled
    report = {"experiment": "gait-speed", "parameters": asdict(params),
              "strategies": {n: STRATEGIES[n] for n in names},
              "summary": summarize(runs, names), "by_ccn": by_ccn(runs, names),
              "comparison": compare(runs, names), "runs": runs,
              "compile_s": round(compiled - began, 3), "wall_s": round(wall, 3),
              "slices_per_s": round(len(names) * params.postures * params.slices / wall, 1)
              if wall > 0 else None}
    report["parameters"].pop("controllers")     # a local path: not part of the result
    return report


def run_posture(job: tuple) -> dict[str, Any]:
    """Every strategy from posture ``i``, ``job = (params, names, i)``: a job of
    :mod:`pcbl.experiments.parallel`, its randomness all from :func:`posture_seed`."""
    params, names, i = job
    sim_seed = posture_seed(params.seed, i)
    record: dict[str, Any] = {"posture": i, "sim_seed": sim_seed}
    for name in names:
        result = run_one(_program(Path(params.controllers) / STRATEGIES[name]), params.terrain,
                         sim_seed, params.slices, params.holes)
        start = result.pop("start")
        record.setdefault("state", initial_state(start))
        record[name] = {k: _round(v) for k, v in result.items()}
    record["ccn"] = gait.ccn(record["state"])
    return record


def _program(path: Path):
    """The compiled controller at ``path``, compiled once per process (and again when
    the file changes)."""
    return _compiled(str(path), path.stat().st_mtime_ns)


@functools.lru_cache(maxsize=16)
def _compiled(path: str, _mtime_ns: int):
    from pcbl import api

    return api.load(path)


def _round(value: Any) -> Any:
    return round(value, 6) if isinstance(value, float) else value


def summarize(runs: list[dict[str, Any]], names: list[str]) -> dict[str, dict[str, Any]]:
    """Mean, sample standard deviation, min and max of the average speed of each
    strategy over the postures, and its falls and faults (Figures 3.31, 3.32)."""
    speeds = {name: [run[name]["speed"] for run in runs] for name in names}
    out = {}
    for name, stats in gait.speed_summary(speeds).items():
        out[name] = {"mean": _round(stats.mean), "std": _round(stats.stdev),
                     "min": _round(stats.low), "max": _round(stats.high), "runs": stats.runs,
                     "second_half_mean": _round(statistics.fmean(
                         run[name]["second_half_speed"] for run in runs)),
                     "falls": sum(run[name]["falls"] for run in runs),
                     "postures_with_falls": sum(run[name]["falls"] > 0 for run in runs),
                     "faults": sum(run[name]["faults"] for run in runs)}
    return out


def by_ccn(runs: list[dict[str, Any]], names: list[str]) -> dict[str, dict[str, Any]]:
    """Mean speed of each strategy grouped by the CCN of the initial gait state."""
    groups: dict[int, list[dict[str, Any]]] = {}
    for run in runs:
        groups.setdefault(run["ccn"], []).append(run)
    return {str(c): {"postures": len(group),
                     **{name: _round(statistics.fmean(r[name]["speed"] for r in group))
                        for name in names}}
            for c, group in sorted(groups.items())}


def compare(runs: list[dict[str, Any]], names: list[str]) -> dict[str, Any]:
    """The figures the dissertation's claims are about, relative to the tripod."""
    if "tripod" not in names:
        return {}
    tripod = statistics.fmean(run["tripod"]["speed"] for run in runs)
    out: dict[str, Any] = {}
    for name in names:
        if name == "tripod":
            continue
        mean = statistics.fmean(run[name]["speed"] for run in runs)
        slower = [run["posture"] for run in runs if run[name]["speed"] < run["tripod"]["speed"]]
        entry = {"mean_ratio_to_tripod": _round(mean / tripod) if tripod else None,
                 "postures_below_tripod": len(slower),
                 "postures_below_tripod_by_5_percent": sum(
                     run[name]["speed"] < 0.95 * run["tripod"]["speed"] for run in runs)}
        for label, group in (("ccn_3", [r for r in runs if r["ccn"] == 3]),
                             ("ccn_not_3", [r for r in runs if r["ccn"] != 3])):
            if group:
                ratio = statistics.fmean(r[name]["speed"] for r in group) / \
                    statistics.fmean(r["tripod"]["speed"] for r in group)
                entry[f"{label}_ratio_to_tripod"] = _round(ratio)
        entry.update(_assignments(runs, name))
        out[name] = entry
    return out


def _assignments(runs: list[dict[str, Any]], name: str) -> dict[str, Any]:
    """How the token controller's own initial assignment relates to the state
    computed from the initial positions: how often it is the same state, and the
    CCN it has (3 for every posture with the CCN adjustment)."""
    states = [(run["state"], run[name].get("controller_state")) for run in runs]
    if not any(assigned for _, assigned in states):
        return {}
    counts: dict[str, int] = {}
    for _, assigned in states:
        key = str(gait.ccn(assigned)) if assigned else "none"
        counts[key] = counts.get(key, 0) + 1
    return {"assigned_same_as_initial_state": sum(a == b for a, b in states),
            "assigned_ccn": dict(sorted(counts.items()))}


def headline(report: dict[str, Any]) -> dict[str, float]:
    """What a sweep tabulates: each strategy's mean speed, its ratio to the tripod's
    and its falls."""
    out: dict[str, float] = {}
    for name, s in report["summary"].items():
        out[f"{name} speed"] = s["mean"]
    for name, entry in report["comparison"].items():
        out[f"{name} / tripod"] = entry["mean_ratio_to_tripod"]
    for name, s in report["summary"].items():
        out[f"{name} falls"] = s["falls"]
    return out


def _ground(p: dict[str, Any]) -> str:
    """The terrain of a report's parameters in words ("abrupt terrain (10% holes)")."""
    if p["terrain"] != "abrupt":
        return f"{p['terrain']} terrain"
    return f"abrupt terrain ({p['holes']:.0%} holes)" if p["holes"] else \
        "abrupt terrain (heights only, no holes)"


def format_report(report: dict[str, Any]) -> str:
    p = report["parameters"]
    lines = [(f"gait-speed on {_ground(p)}: {p['postures']} postures x "
              f"{p['slices']} slices, seed {p['seed']} (compile {report['compile_s']:.1f} s, "
              f"runs {report['wall_s']:.1f} s, {report['slices_per_s']:.0f} slices/s)"),
             (f"  {'strategy':<14} {'mean':>7} {'std':>7} {'min':>7} {'max':>7}"
              f" {'falls':>6} {'2nd half':>8}  (average speed, units/slice)")]
    for name, s in report["summary"].items():
        lines.append(f"  {name:<14} {s['mean']:7.3f} {s['std']:7.3f} {s['min']:7.3f}"
                     f" {s['max']:7.3f} {s['falls']:6d} {s['second_half_mean']:8.3f}")
    lines.append("  mean speed by initial CCN (postures):")
    for c, group in report["by_ccn"].items():
        speeds = "  ".join(f"{n} {group[n]:.3f}" for n in report["summary"])
        lines.append(f"    CCN {c} ({group['postures']}): {speeds}")
    for name, entry in report["comparison"].items():
        lines.append(f"  {name} / tripod: {entry['mean_ratio_to_tripod']}, below tripod in "
                     f"{entry['postures_below_tripod']} postures "
                     f"({entry['postures_below_tripod_by_5_percent']} by more than 5 %)")
        if "assigned_ccn" in entry:
            ccns = ", ".join(f"CCN {c}: {n}" for c, n in entry["assigned_ccn"].items())
            lines.append(f"    its initial assignment: {ccns}; the position rule's state in "
                         f"{entry['assigned_same_as_initial_state']} postures")
    return "\n".join(lines)


STRATEGY_NAMES = {"tripod": "tripod gait", "tokens": "token gait",
                  "tokens_no_ccn": "token gait, no CCN adjustment"}
"""Each strategy in words, for the figure."""


def plot(report: dict[str, Any], path: str) -> Path:
    """Figure 3.31 (flat) or 3.32 (abrupt): speed by strategy."""
    from pcbl.genghis.gaitplot import plot_speed_by_strategy

    p = report["parameters"]
    speeds = {STRATEGY_NAMES[name]: [run[name]["speed"] for run in report["runs"]]
              for name in report["summary"]}
    figure = "3.31" if p["terrain"] == "flat" else "3.32"
    return plot_speed_by_strategy(speeds, path, title=(
        f"Average speed on {_ground(p)} (Figure {figure}): {p['postures']} postures x "
        f"{p['slices']} slices"))


EXPERIMENT = register(Experiment(
    name="gait-speed",
    summary="tripod vs token gait with and without CCN adjustment from random postures "
            "(Figures 3.31, 3.32)",
    parameters=GaitSpeedParameters, run=run, format=format_report, plot=plot,
    check=check, parallel=True, headline=headline))
