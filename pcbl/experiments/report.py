"""Markdown tables (and a sweep's CSV and plot) from stored results, for ``pcbl report``
and ``pcbl sweep``: the tables of docs/results.md are made by this module from
results stored in the repository, each under the command that made it.

Three kinds of stored result are read:

* a sweep directory (:mod:`~pcbl.experiments.sweep`): one row per point, the
  experiment's headline numbers as mean, sample standard deviation and range over
  the seeds, then each seed's value;
* the output of ``pcbl experiment NAME --json`` for a gait-learning experiment
  (section 6.4): one row per algorithm (final mean reward and its spread over the
  runs, falls, rules, values stored, steps per second), then each algorithm's
  smoothed reward curve; or for gait-speed (Figures 3.31, 3.32): one row per strategy;
* the output of ``pcbl run FILE --scenario NAME --json`` (a scenario's report) or of
  ``pcbl run FILE --json`` (a run's summary; a file of one a line, a series of runs):
  the scenarios given in one command in one table, a row each (a heading table for
  the heading scenarios), the series in another, a row per file.
"""
from __future__ import annotations

import csv
import io
import json
import statistics
from collections import Counter
from pathlib import Path
from typing import Any

from sim2d.options import OptionError, shown


def load(path: str | Path) -> tuple[str, Any]:
    """``("sweep", (manifest, points))`` for a sweep directory (its points in grid
    order; None for one not run yet), ``("experiment", report)`` or
    ``("gait-speed", report)`` for an experiment's report file, ``("scenario",
    report)`` for a scenario's, ``("runs", summaries)`` for a file of run summaries
    (one a line); OptionError for anything else."""
    from pcbl.experiments.sweep import MANIFEST

    path = Path(path)
    if path.is_dir():
        manifest = _json(path / MANIFEST)
        if not _is_manifest(manifest):
            raise OptionError(f"{shown(str(path / MANIFEST))} is not the manifest of a sweep")
        points = []
        for entry in manifest.get("points", []):
            point = path / entry["file"]
            points.append(_json(point) if point.is_file() else None)
        return "sweep", (manifest, points)
    report = _json(path, lines=True)
    if is_scenario(report):
        return "scenario", report
    if isinstance(report, list) and report and all(map(is_run, report)):
        return "runs", report
    if is_run(report):
        return "runs", [report]
    if is_gait_speed(report):
        return "gait-speed", report
    if not isinstance(report, dict) or not isinstance(report.get("algorithms"), dict):
        raise OptionError(f"{shown(str(path))} is neither a sweep directory nor the --json "
                          "output of a gait-learning or gait-speed experiment, of a scenario "
                          "(`pcbl run FILE --scenario NAME --json`) or of runs (`pcbl run FILE "
                          "--json`, one a line)")
    return "experiment", report


def _is_manifest(manifest: Any) -> bool:
    return (isinstance(manifest, dict)
            and all(isinstance(manifest.get(k), t) for k, t in
                    (("experiment", str), ("grid", dict), ("fixed", dict), ("seeds", list),
                     ("points", list)))
            and all(isinstance(e, dict) and isinstance(e.get("file"), str)
                    and isinstance(e.get("point"), dict) for e in manifest["points"]))


def _json(path: Path, lines: bool = False) -> Any:
    """The JSON value in ``path``; with ``lines``, a file of several values, one a line
    (JSON Lines, as a loop of ``pcbl run --json`` writes), as the list of them."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise OptionError(f"cannot read {shown(str(path))}: {exc.strerror or exc}") from None
    except ValueError as exc:                       # not UTF-8
        raise OptionError(f"{shown(str(path))} is not JSON: {exc}") from None
    try:
        return json.loads(text)
    except ValueError as exc:
        error = exc
    if lines and len(text.splitlines()) > 1:
        try:
            return [json.loads(line) for line in text.splitlines() if line.strip()]
        except ValueError:
            pass
    raise OptionError(f"{shown(str(path))} is not JSON: {error}") from None


def markdown(paths: list[str | Path], compare: bool = False) -> str:
    """The Markdown of every stored result in ``paths``, one block each, but the
    scenario reports in one block (a row each) and the series of runs in one, the
    falls of the gait-speed reports given with them as its columns; with ``compare``,
    gait-learning reports of one experiment in one table (:func:`comparison_markdown`)."""
    if compare:
        reports = [load(path) for path in paths]
        if any(kind != "experiment" for kind, _ in reports):
            raise OptionError("--compare takes gait-learning reports (--json outputs), not "
                              "sweep directories")
        return comparison_markdown([report for _, report in reports]) + "\n"
    loaded = [(Path(path), *load(path)) for path in paths]
    scenarios = [value for _, kind, value in loaded if kind == "scenario"]
    series = [(path, value) for path, kind, value in loaded if kind == "runs"]
    # gait-speed reports given with series of runs are columns of the runs' table
    speeds = [value for _, kind, value in loaded if kind == "gait-speed"] if series else []
    blocks = []
    for _, kind, value in loaded:
        if kind == "scenario":
            if value is scenarios[0]:
                blocks.append(scenario_markdown(scenarios))
        elif kind == "runs":
            if value is series[0][1]:
                blocks.append(runs_markdown(series, speeds))
        elif kind == "gait-speed":
            if not series:
                blocks.append(gait_speed_markdown(value))
        else:
            blocks.append(sweep_markdown(*value) if kind == "sweep" else learning_markdown(value))
    return "\n\n".join(blocks) + "\n"


# -- sweeps --------------------------------------------------------------------------------

def _number(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    return str(int(value)) if float(value).is_integer() else f"{value:.3f}"


def _setting(value: Any) -> str:
    """A parameter's value as given: 0.1, not 0.100."""
    return format(value, "g") if isinstance(value, float) else _number(value)


def seeds_text(seeds: list[int]) -> str:
    """``0..19`` for consecutive seeds, else runs of them separated by commas."""
    runs: list[list[int]] = []
    for s in seeds:
        if runs and s == runs[-1][-1] + 1:
            runs[-1].append(s)
        else:
            runs.append([s])
    return ", ".join(f"{r[0]}..{r[-1]}" if len(r) > 2 else ", ".join(map(str, r)) for r in runs)


def _keys(points: list) -> list[str]:
    done = [p for p in points if p is not None]
    return list(done[0]["headline"]) if done else []


def sweep_markdown(manifest: dict[str, Any], points: list) -> str:
    """A sweep as a Markdown table: a row per point, a cell per headline number
    (mean ± standard deviation over the seeds, min .. max), then the values per seed."""
    grid, keys = list(manifest["grid"]), _keys(points)
    fixed = ", ".join(f"{k} {_setting(v)}" for k, v in manifest["fixed"].items())
    title = (f"#### {manifest['experiment']} sweep: {len(points)} points x seeds "
             f"{seeds_text(manifest['seeds'])}" + (f" ({fixed})" if fixed else ""))
    head = [*grid, *keys] if grid else ["point", *keys]
    lines = [title, "", "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for entry, point in zip(manifest["points"], points):
        values = [_setting(v) for v in entry["point"].values()] if grid else ["defaults"]
        cells = [(f"{_number(h['mean'])} ± {_number(h['std'])} ({_number(h['min'])} .. "
                  f"{_number(h['max'])})") for h in (point["headline"][k] for k in keys)] \
            if point else ["(not run yet)"] * len(keys)
        lines.append("| " + " | ".join(values + cells) + " |")
    lines.append("")
    lines.append(f"(mean ± sample standard deviation over the seeds (min .. max); per seed, in "
                 f"the order {seeds_text(manifest['seeds'])}:)")
    lines.append("")
    for point in points:
        if point is None:
            continue
        where = ", ".join(f"{k}={_setting(v)}" for k, v in point["point"].items()) or "defaults"
        for k in keys:
            lines.append(f"- {where}, {k}: "
                         + ", ".join(_number(v) for v in point["headline"][k]["per_seed"]))
    return "\n".join(lines)


def sweep_csv(manifest: dict[str, Any], points: list) -> str:
    """A sweep as CSV: a row per point run, the grid's values, then per headline
    number its mean, std, min, max and the values per seed (separated by spaces)."""
    grid, keys = list(manifest["grid"]), _keys(points)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([*grid, "seeds", *(f"{k} {s}" for k in keys
                                        for s in ("mean", "std", "min", "max", "per seed"))])
    for point in points:
        if point is None:
            continue
        row = [point["point"][g] for g in grid] + [" ".join(map(str, point["seeds"]))]
        for k in keys:
            h = point["headline"][k]
            row += [h["mean"], h["std"], h["min"], h["max"], " ".join(map(str, h["per_seed"]))]
        writer.writerow(row)
    return out.getvalue()


def sweep_plot(manifest: dict[str, Any], points: list, path: str | Path) -> Path:
    """One panel per headline number: its mean over the seeds against the first grid
    parameter, a line per combination of the others, shaded one standard deviation
    of the seeds either side."""
    from pcbl.core.figures import new_figure, save_figure

    grid, keys = list(manifest["grid"]), _keys(points)
    done = [p for p in points if p is not None]
    x_name = grid[0] if grid else None
    xs = manifest["grid"][x_name] if x_name else ["defaults"]
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xs)
    figure = new_figure(max(5.0 * min(len(keys), 3), 7.0), 3.8 * ((len(keys) + 2) // 3 or 1) + 0.4)
    for n, key in enumerate(keys):
        axes = figure.add_subplot((len(keys) + 2) // 3, min(len(keys), 3), n + 1)
        lines: dict[str, list] = {}
        for p in done:
            rest = ", ".join(f"{k}={_setting(v)}" for k, v in p["point"].items() if k != x_name)
            lines.setdefault(rest, []).append(p)
        for rest, group in lines.items():
            at = [xs.index(p["point"][x_name]) if x_name else 0 for p in group]
            x = [xs[i] for i in at] if numeric else at
            mean = [p["headline"][key]["mean"] for p in group]
            std = [p["headline"][key]["std"] for p in group]
            (line,) = axes.plot(x, mean, "o-", label=rest or None, linewidth=1.5)
            axes.fill_between(x, [m - s for m, s in zip(mean, std)],
                              [m + s for m, s in zip(mean, std)], color=line.get_color(),
                              alpha=0.18, linewidth=0)
        if not numeric:
            axes.set_xticks(range(len(xs)), [str(v) for v in xs])
        axes.set_xlabel(x_name or "")
        axes.set_title(key, fontsize=10)
        axes.grid(color="0.92", linewidth=0.6)
        if any(lines):
            axes.legend(fontsize="x-small", frameon=False)
    figure.suptitle(f"{manifest['experiment']}: the mean over seeds {seeds_text(manifest['seeds'])}\n"
                    "band: one standard deviation of the seeds either side", fontsize=10)
    return save_figure(figure, path)


TABLES = ("table.md", "table.csv", "plot.png")
"""What :func:`write_sweep` writes into a sweep directory."""


def write_sweep(directory: str | Path, plot: bool = True) -> list[Path]:
    """Write the Markdown table, the CSV and (with ``plot``) the plot of the sweep in
    ``directory`` into it (:data:`TABLES`); the paths written."""
    directory = Path(directory)
    _, (manifest, points) = load(directory)
    md, table, figure = (directory / name for name in TABLES)
    md.write_text(sweep_markdown(manifest, points) + "\n", encoding="utf-8")
    table.write_text(sweep_csv(manifest, points), encoding="utf-8")
    if not plot:
        return [md, table]
    return [md, table, sweep_plot(manifest, points, figure)]


# -- gait-learning reports -----------------------------------------------------------------

def learning_markdown(report: dict[str, Any]) -> str:
    """A gait-learning report (``pcbl experiment NAME --json``) as docs/results.md shows
    it: a row per algorithm, then each algorithm's curve at ten points."""
    p = report["parameters"]
    timing = p.get("reward_timing", "next")       # the text's, unnamed in older reports
    timing = "" if timing == "next" else f", reward timing {timing}"
    lines = [f"#### {report['experiment']}: {p['runs']} runs x {p['slices']} slices{timing} "
             f"(final window: last {p['final']}; wall {report['wall_s']:.0f} s)", "",
             "| algorithm | final mean | std over runs | min .. max | falls after slice "
             f"{p['falls_after']} | rules | values stored | steps/s (with env) | learner steps/s |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for label, a in report["algorithms"].items():
        extra = [format(a[k], ".0f") if a.get(k) is not None else "-"
                 for k in ("rules", "values_stored", "steps_per_s", "learner_steps_per_s")]
        lines.append(f"| {label} | {a['final_mean']:.2f} | {a['final_std']:.2f} | "
                     f"{a['final_min']:.2f} .. {a['final_max']:.2f} | "
                     f"{a['falls_fraction_after']:.3f} | " + " | ".join(extra) + " |")
    lines.append("")
    for label, a in report["algorithms"].items():
        step = max(1, len(a["curve"]) // 10)
        lines.append(f"- {label} curve (mean reward per block of {p['smooth']} slices, every "
                     f"{step * p['smooth']}): " + ", ".join(f"{v:.1f}" for v in a["curve"][::step]))
    return "\n".join(lines)


# -- gait-speed reports --------------------------------------------------------------------

def gait_speed_markdown(report: dict[str, Any]) -> str:
    """A gait-speed report (``pcbl experiment gait-speed --json``; Figures 3.31, 3.32) as
    docs/results.md shows it: a row per strategy (its speed over the postures, falls,
    and against the tripod), then the mean speed by the posture's initial CCN."""
    from pcbl.experiments.gait_speed import STRATEGIES

    p, compared = report["parameters"], report.get("comparison", {})
    summary = {n: report["summary"][n] for n in STRATEGIES if n in report["summary"]}
    lines = [f"#### {_ground_title(p)}: {p['postures']} postures x {p['slices']} slices, "
             f"seed {p['seed']}", "",
             f"(runs {report['wall_s']:.0f} s after {report['compile_s']:.1f} s of compiling, "
             f"{report['slices_per_s']:.0f} slices/s)", "",
             "| strategy | mean | std | min | max | 2nd half mean | falls (postures with falls) "
             "| mean / tripod | postures below tripod (by > 5 %) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, r in summary.items():
        c = compared.get(name)
        versus = ("1 | -" if name == "tripod" else "- | -" if c is None else
                  f"{c['mean_ratio_to_tripod']:.3f} | {c['postures_below_tripod']} "
                  f"({c['postures_below_tripod_by_5_percent']})")
        lines.append(f"| {name} | {r['mean']:.3f} | {r['std']:.3f} | {r['min']:.3f} | "
                     f"{r['max']:.3f} | {r['second_half_mean']:.3f} | {r['falls']} "
                     f"({r['postures_with_falls']}) | {versus} |")
    others = [n for n in summary if n != "tripod"] if "tripod" in summary else []
    lines += ["", "| initial CCN | postures | " + " | ".join(summary)
              + "".join(f" | {n} / tripod" for n in others) + " |",
              "| " + " | ".join(["---"] * (2 + len(summary) + len(others))) + " |"]
    for ccn, group in report["by_ccn"].items():
        lines.append(f"| {ccn} | {group['postures']} | "
                     + " | ".join(f"{group[n]:.3f}" for n in summary)
                     + "".join(f" | {group[n] / group['tripod']:.3f}" for n in others) + " |")
    return "\n".join(lines)


def _ground_title(p: dict[str, Any]) -> str:
    from pcbl.experiments.gait_speed import HOLES

    if p["terrain"] != "abrupt":
        return f"{p['terrain'].capitalize()} terrain"
    if p["holes"] == HOLES:
        return f"Abrupt terrain ({p['holes'] * 100:g} % holes, the default)"
    if p["holes"] == 0:
        return "Abrupt terrain, heights only (`--holes 0`)"
    return f"Abrupt terrain, {p['holes'] * 100:g} % holes"


# -- comparisons of gait-learning reports --------------------------------------------------

REACHED = 22.0
"""A run counted as having learned the gait (the column ``runs >= 22`` of
:func:`comparison_markdown`): its final mean reward is at least this, the level the
reproduction's targets for the gait tasks use (docs/results.md, "The reward timing")."""


def comparison_markdown(reports: list[dict[str, Any]]) -> str:
    """Gait-learning reports of one experiment side by side (``pcbl report --compare``):
    one table, a row per algorithm of each report, led by the parameters in which the
    reports differ (the algorithms run aside: reports that differ only in them are
    merged, as a run of Q-learning alone next to the learners')."""
    names = {r.get("experiment") for r in reports}
    if len(names) != 1:
        raise OptionError("--compare takes reports of one experiment, got "
                          + ", ".join(sorted(map(str, names))))
    params = [r["parameters"] for r in reports]
    keys = sorted({k for p in params for k in p} - {"algorithms"})
    differ = [k for k in keys if len({repr(p.get(k)) for p in params}) > 1]
    rows: dict[tuple, dict[str, Any]] = {}
    for r in reports:
        rows.setdefault(tuple(r["parameters"].get(k) for k in differ), {}).update(r["algorithms"])
    p = params[0]
    same = ", ".join(f"{k} {p[k]}" for k in ("seed",) if k not in differ)
    head = (f"#### {names.pop()}: {p['runs']} runs x {p['slices']} slices, {same} (final "
            f"window: slices {p['slices'] - p['final']}-{p['slices']})")
    lines = [head, "",
             "| " + " | ".join([*differ, "algorithm", "final mean", "std", "min .. max",
                                f"runs >= {REACHED:g}", f"falls after slice {p['falls_after']}"])
             + " |",
             "| " + " | ".join(["---"] * (len(differ) + 6)) + " |"]
    for values, algorithms in rows.items():
        for label in sorted(algorithms):
            a = algorithms[label]
            finals = a.get("final_per_run", [])
            reached = sum(v >= REACHED for v in finals)
            lines.append("| " + " | ".join([*map(_setting, values), label,
                                            f"{a['final_mean']:.2f}", f"{a['final_std']:.2f}",
                                            f"{a['final_min']:.2f} .. {a['final_max']:.2f}",
                                            f"{reached}/{len(finals)}",
                                            f"{a['falls_fraction_after']:.3f}"]) + " |")
    return "\n".join(lines)


# -- pcbl run outputs: scenario reports and series of runs -------------------------------
#
# ``pcbl run FILE --scenario NAME --json`` (:meth:`pcbl.scenarios.Report.to_json`): the
# reports given together make one table, a row per scenario; those whose every run has
# a heading error (both robots' heading scenarios) a table of the walked turning radius
# (Figures 3.20, 3.21).  ``pcbl run FILE --json``, one summary a line (a loop over
# seeds): the files given together make one table, a row per file, named after it
# (``genghis.jsonl``: ``genghis.pcbl``); gait-speed reports given with them add their
# falls per strategy as columns (``genghis.pcbl`` is the strategy ``tokens``).
# Nothing in them depends on when they are printed: wall times stay in the files.

FALLS = "falls"
MARGIN = "least stability margin"
"""The criteria (:func:`pcbl.scenarios.no_falls`, :func:`pcbl.argos.scenarios.stable`)
that have columns of their own in a scenario table."""

RUN_KEYS = ("sim", "seed", "slices", "falls")
"""What every ``pcbl run --json`` summary holds (pcbl.cli's ``_summary``)."""


# -- pcbl run outputs: recognising them ---------------------------------------------------

def is_scenario(report: Any) -> bool:
    """Whether ``report`` is a ``pcbl run --scenario NAME --json`` output, with what its
    table reads."""
    return (isinstance(report, dict)
            and all(isinstance(report.get(k), t) for k, t in
                    (("scenario", str), ("sim", str), ("passed", bool), ("seeds", list),
                     ("criteria", list), ("runs", list)))
            and all(map(_count, report["seeds"]))
            and all(isinstance(c, dict) and isinstance(c.get("name"), str)
                    and isinstance(c.get("passed"), bool) and isinstance(c.get("values"), dict)
                    and isinstance(c.get("seeds_failed"), list)
                    and all(map(_count, c["seeds_failed"])) for c in report["criteria"])
            and all(isinstance(r, dict) and _count(r.get("falls"))
                    and isinstance(r.get("heading_error", {}), dict) for r in report["runs"]))


def is_run(summary: Any) -> bool:
    """Whether ``summary`` is a ``pcbl run --json`` output (without ``--scenario``)."""
    return (isinstance(summary, dict) and isinstance(summary.get("sim"), str)
            and all(_count(summary.get(k)) for k in RUN_KEYS[1:])
            and (summary.get("speed") is None or _real(summary["speed"]))
            and isinstance(summary.get("terrain", ""), str))


def is_gait_speed(report: Any) -> bool:
    """Whether ``report`` is a ``pcbl experiment gait-speed --json`` output, with the
    parameters its titles read and a summary per strategy."""
    p = report.get("parameters") if isinstance(report, dict) else None
    return (isinstance(report, dict) and report.get("experiment") == "gait-speed"
            and isinstance(p, dict) and isinstance(p.get("terrain"), str)
            and _count(p.get("seed")) and _real(p.get("holes"))
            and isinstance(report.get("summary"), dict)
            and all(isinstance(r, dict) and _count(r.get("falls"))
                    and _count(r.get("postures_with_falls")) for r in report["summary"].values()))


def _count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _real(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _values_text(values: list) -> str:
    """Values of one criterion over the seeds, in short: how many are true, the range
    of numbers, each key's range for records, how often each other value came."""
    if values and all(isinstance(v, bool) for v in values):
        return f"{sum(values)}/{len(values)}"
    if values and all(isinstance(v, dict) for v in values) \
            and all(v.keys() == values[0].keys() for v in values):
        return ", ".join(f"{k} {_values_text([v[k] for v in values])}" for k in values[0])
    numbers = [v for v in values if _real(v)]
    parts = []
    if numbers:
        low, high = min(numbers), max(numbers)
        parts.append(f"{low:g}" if low == high else f"{low:g} .. {high:g}")
    others = Counter(str(v) for v in values if not _real(v))
    parts += [f"{v} on {n}" for v, n in others.items()]
    return ", ".join(parts)


# -- scenario tables -----------------------------------------------------------------------

def _verdict(report: dict[str, Any]) -> str:
    if report["passed"]:
        return "pass"
    return "FAIL: " + ", ".join(c["name"] for c in report["criteria"] if not c["passed"])


def _title(what: str, reports: list[dict[str, Any]]) -> str:
    sims = sorted({r["sim"] for r in reports})
    seeds = {tuple(r["seeds"]) for r in reports}
    where = f" on {', '.join(sims)}"
    return (f"#### {what}{where}: seeds {seeds_text(list(seeds.pop()))}" if len(seeds) == 1
            else f"#### {what}{where}")


def scenario_markdown(reports: list[dict[str, Any]]) -> str:
    """Scenario reports (``pcbl run ... --scenario NAME --json``) as one table, a row
    per scenario in the order given; heading scenarios alone as
    :func:`heading_markdown`."""
    if all(r["runs"] and all(isinstance(run.get("heading_error"), dict) for run in r["runs"])
           for r in reports):
        return heading_markdown(reports)
    lines = [_title("Scenarios", reports), "",
             "| scenario | verdict | runs without a fall | falls in all | least stability "
             "margin | what else |", "| --- | --- | ---: | ---: | ---: | --- |"]
    for r in reports:
        criteria = {c["name"]: c for c in r["criteria"]}
        runs = r["runs"]
        margin = criteria.get(MARGIN)
        least = [v for v in margin["values"].values() if _real(v)] if margin else []
        lines.append(f"| `{r['scenario']}` | {_verdict(r)} | "
                     f"{sum(run['falls'] == 0 for run in runs)}/{len(runs)} | "
                     f"{sum(run['falls'] for run in runs)} | "
                     f"{format(min(least), 'g') if least else '-'} | {_else(r)} |")
    return "\n".join(lines)


def _else(report: dict[str, Any]) -> str:
    """The "what else" cell: every criterion but the falls and the margin, then the
    judged arcs and the largest drifts where the runs have heading errors."""
    parts = []
    for c in report["criteria"]:
        if c["name"] in (FALLS, MARGIN):
            continue
        failed = f" (failed on seeds {seeds_text(c['seeds_failed'])})" if c["seeds_failed"] else ""
        parts.append(f"{c['name']}: {_values_text(list(c['values'].values()))}{failed}")
    errors = [run["heading_error"] for run in report["runs"]
              if isinstance(run.get("heading_error"), dict)]
    if errors:
        h = _heading(errors)
        parts.append(f"{h['arcs']} judged arcs; straight heading drift at most "
                     f"{h['straight'][1]} rad; turn-in-place drift at most {h['turn'][1]}")
    return "; ".join(parts) or "-"


def _numbers(values: list) -> list[float]:
    """The numbers of a heading error's field over the runs (None: no such segment;
    ``"inf"``: an arc walked straight)."""
    return [float(v) for v in values if _real(v) or v == "inf"]


def _median_max(values: list[float], digits: int) -> tuple[str, str]:
    if not values:
        return "-", "-"
    return tuple(format(v, f".{digits}f") for v in (statistics.median(values), max(values)))


def _heading(errors: list[dict[str, Any]]) -> dict[str, Any]:
    """Median and max over the runs of each run's largest radius error (of its judged
    arcs), straight heading drift and turn-in-place drift; the judged arcs, and the
    runs with one."""
    arcs = [sum(isinstance(s, dict) and s.get("judged") is True for s in segments)
            if isinstance(segments := e.get("segments"), list) else 0 for e in errors]
    return {"radius": _median_max(_numbers([e.get("radius") for e in errors]), 4),
            "straight": _median_max(_numbers([e.get("straight_drift") for e in errors]), 4),
            "turn": _median_max(_numbers([e.get("turn_drift") for e in errors]), 1),
            "arcs": sum(arcs), "judged_runs": sum(a > 0 for a in arcs)}


def heading_markdown(reports: list[dict[str, Any]]) -> str:
    """Heading scenarios (every run has a heading error, :func:`pcbl.trajectory.heading_error`)
    as one table, a row per scenario: per run the largest relative radius error of its
    judged arcs, the largest heading drift (rad) of its straight segments and position
    drift of its turns in place; median and max over the runs."""
    lines = [_title("Heading scenarios", reports), "",
             "| scenario | falls | judged arcs (runs with one) | radius error, median / max "
             "| straight drift (rad), median / max | turn-in-place drift, median / max "
             "| verdict |", "| --- | ---: | ---: | --- | --- | --- | --- |"]
    for r in reports:
        h = _heading([run["heading_error"] for run in r["runs"]])
        lines.append(f"| `{r['scenario']}` | {sum(run['falls'] for run in r['runs'])} | "
                     f"{h['arcs']} ({h['judged_runs']}/{len(r['runs'])}) | "
                     + " | ".join(" / ".join(h[k]) for k in ("radius", "straight", "turn"))
                     + f" | {_verdict(r)} |")
    return "\n".join(lines)


# -- series of runs ------------------------------------------------------------------------

def _ground(p: dict[str, Any]) -> str:
    from pcbl.experiments.gait_speed import HOLES

    if p["terrain"] != "abrupt":
        return p["terrain"]
    if p["holes"] == 0:
        return "heights only"
    return f"{p['holes'] * 100:g} % holes" + (" (default)" if p["holes"] == HOLES else "")


def runs_markdown(series: list[tuple[Path, list[dict[str, Any]]]],
                  speeds: list[dict[str, Any]]) -> str:
    """Series of runs (``pcbl run FILE --json``, a file each) as one table, a row per
    file: its runs, falls, runs with a fall and speed over the seeds; then, for each
    gait-speed report in ``speeds``, the falls (postures with falls) of the strategy
    whose controller the file is named after."""
    from pcbl.experiments.gait_speed import STRATEGIES

    kinds = {(run["sim"], run.get("terrain"), run["slices"]) for _, runs in series for run in runs}
    seeds = {tuple(run["seed"] for run in runs) for _, runs in series}
    if len(kinds) != 1 or len(seeds) != 1:
        got = "; ".join(f"{shown(str(path))}: {_setting_text(runs)}" for path, runs in series)
        raise OptionError("the runs given together must share simulator, terrain, slices and "
                          f"seeds, got {got}")
    (sim, terrain, slices), = kinds
    strategy = {controller: name for name, controller in STRATEGIES.items()}
    lines = [f"#### {sim}{f', {terrain} terrain' if terrain else ''}: {slices} slices, seeds "
             f"{seeds_text(list(seeds.pop()))}", ""]
    head = ["controller", "runs", "falls", "runs with a fall", "mean speed",
            "speed, min .. max"]
    head += [f"gait-speed seed {s['parameters']['seed']}, {_ground(s['parameters'])}"
             for s in speeds]
    lines += ["| " + " | ".join(head) + " |", "| --- |" + " ---: |" * (len(head) - 1)]
    for path, runs in series:
        name = f"{path.stem}.pcbl"
        speed = [run["speed"] for run in runs if run.get("speed") is not None]
        label = f"`{name}`" + (f" ({strategy[name]})" if name in strategy else "")
        cells = [label, str(len(runs)), str(sum(run["falls"] for run in runs)),
                 str(sum(run["falls"] > 0 for run in runs)),
                 f"{statistics.fmean(speed):.3f}" if speed else "-",
                 f"{min(speed):.3f} .. {max(speed):.3f}" if speed else "-"]
        for s in speeds:
            r = s["summary"].get(strategy.get(name, ""))
            cells.append(f"{r['falls']} ({r['postures_with_falls']})" if r else "-")
        lines.append("| " + " | ".join(cells) + " |")
    if speeds:
        lines += ["", "(gait-speed columns: the falls (postures with falls) of the strategy "
                  "that runs the controller, in each report's postures)"]
    return "\n".join(lines)


def _setting_text(runs: list[dict[str, Any]]) -> str:
    kinds = sorted({f"{r['sim']} {r.get('terrain') or ''} {r['slices']} slices".replace("  ", " ")
                    for r in runs})
    return f"{', '.join(kinds)}, seeds {seeds_text([r['seed'] for r in runs])}"


__all__ = ["FALLS", "MARGIN", "REACHED", "RUN_KEYS", "TABLES", "comparison_markdown",
           "gait_speed_markdown", "heading_markdown", "is_gait_speed", "is_run", "is_scenario",
           "learning_markdown", "load", "markdown",
           "runs_markdown", "scenario_markdown", "seeds_text", "sweep_csv", "sweep_markdown",
           "sweep_plot", "write_sweep"]
