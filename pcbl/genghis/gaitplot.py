"""PNG plots of gaits and speeds, in the style of the dissertation's Figures 3.24-3.32.

matplotlib is an optional dependency (the ``plot`` extra), imported only when a plot
is drawn (:mod:`pcbl.core.figures`).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from pcbl.core.figures import new_figure, save_png
from pcbl.genghis import gait
from pcbl.genghis.gait import Phase

PHASE_STYLE = {
    Phase.STEP: {"color": "black", "linewidth": 5, "solid_capstyle": "butt"},
    Phase.DESCENT: {"color": "0.65", "linewidth": 5, "solid_capstyle": "butt"},
    Phase.RETRACT: {"color": "0.3", "linewidth": 5, "solid_capstyle": "butt"},
    Phase.STANCE: {"color": "black", "linewidth": 0.8, "linestyle": (0, (3, 3))},
}
"""Line styles of Figures 3.24-3.26: black step, gray descent, dark gray retract,
thin dashed ground contact."""


def plot_gait_diagram(phases: gait.PhaseRecord, path: str | Path, *,
                      initial_state: str | None = None, title: str | None = None) -> Path:
    """Gait diagram (Figures 3.24-3.26): one line per leg, neighbours adjacent.

    With ``initial_state`` the type (A-D) of the gait state after each group of step
    starts is written above the diagram, as under Figure 3.6.
    """
    figure = new_figure(8.0, 0.45 * 6 + 1.8)
    axes = figure.add_subplot()
    rows = gait.gait_diagram(phases)
    for y, row in enumerate(reversed(rows)):
        for segment in row.segments:
            axes.plot([segment.start, segment.stop], [y, y], **PHASE_STYLE[segment.phase])
    axes.set_yticks(range(6), [f"leg {row.leg}" for row in reversed(rows)])
    axes.set_ylim(-0.7, 6.0 if initial_state else 5.7)
    axes.set_xlim(0, len(phases))
    axes.set_xlabel("time slice")
    if initial_state is not None:
        _annotate_types(axes, phases, initial_state)
    axes.set_title(title or "Gait diagram")
    _phase_legend(axes)
    return save_png(figure, path)


def _phase_legend(axes) -> None:
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], **PHASE_STYLE[phase]) for phase in PHASE_STYLE]
    labels = ["step", "descent (no contact)", "retract", "ground contact"]
    axes.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.17),
                ncol=4, frameon=False, fontsize=8)


def _annotate_types(axes, phases: gait.PhaseRecord, state: str) -> None:
    states = gait.states_along(phases, state)
    for t, _legs in gait.step_starts(phases):
        axes.text(t + 0.5, 5.55, gait.gait_type(states[t]), ha="center", fontsize=8)


def plot_position(positions: Sequence[float], path: str | Path, *,
                  title: str | None = None) -> Path:
    """Body position against time slice, with the average speed dashed (Figs 3.28-3.30)."""
    figure = new_figure(6.0, 4.0)
    axes = figure.add_subplot()
    slices = range(len(positions))
    speed = gait.average_speed(positions)
    axes.plot(slices, positions, color="black", linewidth=1.2, label="position")
    axes.plot([0, len(positions) - 1], [positions[0], positions[0] + speed * (len(positions) - 1)],
              color="black", linestyle="--", linewidth=1, label=f"average speed {speed:.2f}/slice")
    axes.set_xlabel("time slice")
    axes.set_ylabel("position")
    axes.legend(loc="upper left", frameon=False)
    axes.set_title(title or "First steps")
    return save_png(figure, path)


def plot_speed_by_strategy(results: Mapping[str, Sequence[float]], path: str | Path, *,
                           title: str | None = None) -> Path:
    """Mean and spread of average speed per gait strategy (Figures 3.31, 3.32).

    ``results`` maps a strategy name to the average speed of each run; bars show the
    mean, error bars one standard deviation, dots the individual runs.
    """
    summary = gait.speed_summary(results)
    figure = new_figure(1.8 + 1.6 * len(summary), 4.0)
    axes = figure.add_subplot()
    for x, (name, stats) in enumerate(summary.items()):
        axes.bar(x, stats.mean, width=0.6, color="0.8", edgecolor="black")
        axes.errorbar(x, stats.mean, yerr=stats.stdev, color="black", capsize=6)
        speeds = results[name]
        offsets = [0.4 * (i / max(len(speeds) - 1, 1) - 0.5) for i in range(len(speeds))]
        axes.plot([x + o for o in offsets], speeds, ".", color="0.35", markersize=3)
    axes.set_xticks(range(len(summary)), list(summary))
    axes.set_ylabel("average speed (units / slice)")
    axes.set_title(title or "Average speed by gait strategy")
    return save_png(figure, path)
