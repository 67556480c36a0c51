"""Plots of gaits and speeds, in the style of the dissertation's Figures 3.24-3.32
(PNG, SVG or PDF by the file's suffix, :func:`pcbl.core.figures.save_figure`).

matplotlib is an optional dependency (the ``plot`` extra), imported only when a plot
is drawn (:mod:`pcbl.core.figures`).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from pcbl.core.figures import new_figure, save_figure
from pcbl.genghis import gait
from pcbl.genghis.gait import Phase
from sim2d.legs import leg_name

PHASE_STYLE = {
    Phase.STEP: {"color": "black", "linewidth": 6, "solid_capstyle": "butt"},
    Phase.DESCENT: {"color": "0.65", "linewidth": 6, "solid_capstyle": "butt"},
    Phase.RETRACT: {"color": "tab:red", "linewidth": 6, "solid_capstyle": "butt"},
    Phase.STANCE: {"color": "black", "linewidth": 0.8, "linestyle": (0, (3, 3))},
}
"""Line styles of Figures 3.24-3.26: black step, gray descent, thin dashed ground
contact; the retract, dark gray there, is red here so that it stands apart from a step."""


DETAIL_SLICES = 250
"""Slices the detailed panel of a long run shows when no window is chosen: the first
ones (a run of up to :data:`WHOLE_SLICES` is shown whole)."""
MIN_PX_PER_SLICE = 2
"""The detailed panel never draws a slice narrower than this (pixels)."""
_PANEL_PX = 1000                 # width of the panels but for a long window
WHOLE_SLICES = _PANEL_PX // MIN_PX_PER_SLICE
"""The longest run drawn whole without a window (500 slices); a longer one gets the
first :data:`DETAIL_SLICES` and an overview."""
MAX_WINDOW = 1000
"""The longest window of ``--window A:B`` (slices): 2,000 pixels at two per slice."""
MARK_PX = 3
"""Shortest drawn length of a step, retract or descent mark (pixels): a step of one
slice stays visible whatever the scale."""
MAX_BLOCKS = 200
"""Most blocks in the overview of a long run (:func:`pcbl.genghis.gait.overview_block`)."""
DPI = 100
_LEFT, _RIGHT = 1.45, 1.25       # inches beside the panels: leg names; sides and colour bar
TYPE_LEGEND = ("Letters above the diagram: the type of the gait state after each group of "
               "steps (section 3.6.1, Table 3.1): A, one leg may step; B, two legs with a "
               "common neighbour; C, two legs without one; D, three legs.")
"""What the gait-type letters mean (the letters under Figure 3.6)."""


def detail_window(slices: int, window: tuple[int, int] | None = None) -> tuple[int, int]:
    """The slices ``A <= t < B`` of the detailed panel: ``window``, else the whole run
    up to :data:`WHOLE_SLICES`, else the first :data:`DETAIL_SLICES`; ValueError for no
    slices, or a window outside ``0..slices`` or longer than :data:`MAX_WINDOW`."""
    if slices < 1:
        raise ValueError("a gait diagram needs at least one slice")
    if window is None:
        return 0, slices if slices <= WHOLE_SLICES else DETAIL_SLICES
    a, b = window
    if not 0 <= a < b <= slices:
        raise ValueError(f"the window must satisfy 0 <= A < B <= {slices} (the slices run), "
                         f"got {a}:{b}")
    if b - a > MAX_WINDOW:
        raise ValueError(f"a window is at most {MAX_WINDOW} slices (at {MIN_PX_PER_SLICE} pixels "
                         f"each), got {a}:{b}; the overview summarizes the whole run")
    return a, b


def px_per_slice(window: tuple[int, int]) -> float:
    """Pixels per slice in the detailed panel of ``window``: the default width, widened
    so that no slice is narrower than :data:`MIN_PX_PER_SLICE`."""
    length = window[1] - window[0]
    return max(_PANEL_PX, MIN_PX_PER_SLICE * length) / length


def mark_span(segment: gait.Segment, scale: float) -> tuple[float, float]:
    """Where the mark of ``segment`` starts and stops (slices) at ``scale`` pixels per
    slice: at least :data:`MARK_PX` long unless it is ground contact."""
    if segment.phase is Phase.STANCE:
        return segment.start, segment.stop
    return segment.start, max(segment.stop, segment.start + MARK_PX / scale)


def leg_label(leg: int) -> str:
    """A row's name: ``leg 1, left front`` (the sides of Figure 6.9)."""
    return f"leg {leg}, {leg_name(leg)}"


def plot_gait_diagram(phases: gait.PhaseRecord, path: str | Path, *,
                      initial_state: str | None = None, title: str | None = None,
                      window: tuple[int, int] | None = None) -> Path:
    """Gait diagram (Figures 3.24-3.26): one line per leg, neighbours adjacent, right
    legs above left ones in the order of Figure 3.6.

    The detailed panel shows the slices of ``window`` (:func:`detail_window`) at
    :func:`px_per_slice`; when that is not the whole run an overview below it shows
    each leg's duty factor per block of slices (:func:`pcbl.genghis.gait.duty_factors`)
    over the whole run, the detailed window framed.  With ``initial_state`` the type
    (A-D) of the gait state after each group of step starts is written above the
    detail, as under Figure 3.6, and explained under it.
    """
    slices = len(phases)
    shown = detail_window(slices, window)
    scale = px_per_slice(shown)
    panel = scale * (shown[1] - shown[0]) / DPI
    overview = shown != (0, slices)
    detail_h, below = 2.2, 0.85 + (0.25 if initial_state else 0.0)
    overview_h = 2.6 if overview else 0.0
    height = 0.55 + detail_h + below + overview_h
    figure = new_figure(_LEFT + panel + _RIGHT, height)
    axes = figure.add_axes([_LEFT / figure.get_figwidth(), (height - 0.55 - detail_h) / height,
                            panel / figure.get_figwidth(), detail_h / height])
    _draw_detail(axes, phases, shown, scale, initial_state)
    axes.set_title(title or "Gait diagram", fontsize=10, pad=14 if initial_state else 6)
    _phase_legend(axes, initial_state is not None)
    if overview:
        under = figure.add_axes([_LEFT / figure.get_figwidth(), 0.55 / height,
                                 panel / figure.get_figwidth(), 1.55 / height])
        _draw_overview(figure, under, phases, shown)
    return save_figure(figure, path, layout=False)


def _leg_axis(axes) -> None:
    """Rows in DIAGRAM_ORDER from the top, named with their side; right and left
    legs parted by a thin line."""
    axes.set_yticks(range(6), [leg_label(leg) for leg in reversed(gait.DIAGRAM_ORDER)],
                    fontsize=8)
    axes.tick_params(axis="y", length=0)
    axes.axhline(2.5, color="0.75", linewidth=0.6, zorder=0)


def _draw_detail(axes, phases, shown, scale, initial_state) -> None:
    a, b = shown
    for y, row in enumerate(reversed(gait.gait_diagram(phases[a:b]))):
        for segment in row.segments:
            moved = gait.Segment(segment.phase, segment.start + a, segment.stop + a)
            start, stop = mark_span(moved, scale)
            axes.plot([start, stop], [y, y], **PHASE_STYLE[segment.phase],
                      gid=f"leg{row.leg} {segment.phase.value} {moved.start}:{moved.stop}",
                      zorder=1 if segment.phase is Phase.STANCE else 2)
    _leg_axis(axes)
    axes.set_ylim(-0.6, 5.6)
    axes.set_xlim(a, b)
    axes.set_xlabel(f"time (slice); slices {a} to {b - 1} of {len(phases)}", fontsize=9)
    axes.tick_params(axis="x", labelsize=8)
    for y, text in ((4, "right"), (1, "left")):
        axes.text(1.01, (y + 0.6) / 6.2, f"{text} side", transform=axes.transAxes,
                  rotation=90, va="center", fontsize=8, color="0.35")
    if initial_state is not None:
        states = gait.states_along(phases, initial_state)
        for t, _legs in gait.step_starts(phases):
            if a <= t < b:
                axes.text(t + 0.5, 5.75, gait.gait_type(states[t]), ha="center",
                          va="bottom", fontsize=7, clip_on=False)


def _draw_overview(figure, axes, phases, shown) -> None:
    import numpy as np
    from matplotlib.patches import Rectangle

    slices = len(phases)
    period = gait.step_period(phases)
    block = gait.overview_block(slices, MAX_BLOCKS, period=period)
    shares = gait.phase_shares(phases, block, (Phase.STANCE, Phase.RETRACT))
    factors, retracts = shares[Phase.STANCE], shares[Phase.RETRACT]
    image = axes.imshow(np.array([factors[leg] for leg in reversed(gait.DIAGRAM_ORDER)]),
                        aspect="auto", origin="lower", interpolation="nearest",
                        cmap="viridis", vmin=0.0, vmax=1.0,
                        extent=(0, block * len(factors[gait.DIAGRAM_ORDER[0]]), -0.5, 5.5))
    axes.add_patch(Rectangle((shown[0], -0.5), shown[1] - shown[0], 6, fill=False,
                             edgecolor="red", linewidth=1.5))
    marks = [((k + 0.5) * block, y) for y, leg in enumerate(reversed(gait.DIAGRAM_ORDER))
             for k, share in enumerate(retracts[leg]) if share > 0]
    if marks:
        axes.plot(*zip(*marks), linestyle="none", marker="o", markersize=4,
                  markerfacecolor="white", markeredgecolor="tab:red", gid="retracts")
    _leg_axis(axes)
    axes.set_xlim(0, slices)
    axes.tick_params(axis="x", labelsize=8)
    cycles = f" ({block // period} step cycles of {period})" if period else ""
    axes.set_xlabel(f"time (slice); one column per block of {block} "
                    f"slice{'s' if block > 1 else ''}{cycles}", fontsize=9)
    axes.set_title(f"Whole run, {slices} slices: duty factor per leg and block (red frame: "
                   "the slices drawn above; red circle: a retract in the block)", fontsize=9)
    bar = figure.add_axes([(axes.get_position().x1 * figure.get_figwidth() + 0.45)
                           / figure.get_figwidth(), axes.get_position().y0, 0.12
                           / figure.get_figwidth(), axes.get_position().height])
    figure.colorbar(image, cax=bar)
    bar.tick_params(labelsize=7)
    bar.set_ylabel("duty factor (share of the\nblock on the ground)", fontsize=8)


def _phase_legend(axes, with_types: bool) -> None:
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], **PHASE_STYLE[phase]) for phase in PHASE_STYLE]
    labels = ["step (lift and advance)", "descent (no contact)", "retract",
              "ground contact"]
    axes.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.2),
                ncol=4, frameon=False, fontsize=8)
    if with_types:
        axes.text(0.5, -0.36, TYPE_LEGEND, transform=axes.transAxes, ha="center",
                  va="top", fontsize=7.5, wrap=True)


def plot_position(positions: Sequence[float], path: str | Path, *,
                  title: str | None = None, unit: str = "units") -> Path:
    """Body position against time slice, with the average speed dashed (Figs 3.28-3.30);
    ``unit`` that of the positions (the Genghis simulator's lengths are units)."""
    figure = new_figure(7.0, 4.2)
    axes = figure.add_subplot()
    slices = range(len(positions))
    speed = gait.average_speed(positions)
    axes.plot(slices, positions, color="black", linewidth=1.2, label="position")
    axes.plot([0, len(positions) - 1], [positions[0], positions[0] + speed * (len(positions) - 1)],
              color="black", linestyle="--", linewidth=1,
              label=f"average speed {speed:.2f} {unit}/slice")
    axes.set_xlabel("time (slice)")
    axes.set_ylabel(f"position ({unit})")
    axes.grid(color="0.92", linewidth=0.6)
    axes.legend(loc="upper left", frameon=False)
    axes.set_title(title or "First steps")
    return save_figure(figure, path)


def plot_speed_by_strategy(results: Mapping[str, Sequence[float]], path: str | Path, *,
                           title: str | None = None) -> Path:
    """Mean and spread of average speed per gait strategy (Figures 3.31, 3.32).

    ``results`` maps a strategy name to the average speed of each run; bars show the
    mean, error bars one standard deviation, dots the individual runs (the legend,
    below the axes, says so).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    summary = gait.speed_summary(results)
    figure = new_figure(2.6 + 1.6 * len(summary), 4.6)
    axes = figure.add_subplot()
    for x, (name, stats) in enumerate(summary.items()):
        axes.bar(x, stats.mean, width=0.6, color="0.8", edgecolor="black")
        axes.errorbar(x, stats.mean, yerr=stats.stdev, color="black", capsize=6)
        speeds = results[name]
        offsets = [0.4 * (i / max(len(speeds) - 1, 1) - 0.5) for i in range(len(speeds))]
        axes.plot([x + o for o in offsets], speeds, ".", color="0.35", markersize=3)
    runs = sorted({stats.runs for stats in summary.values()})
    handles = [Patch(facecolor="0.8", edgecolor="black"),
               Line2D([], [], color="black", marker="_", markersize=12, linewidth=1),
               Line2D([], [], color="0.35", marker=".", linestyle="none")]
    labels = [f"mean of the runs ({'/'.join(map(str, runs))} per strategy)",
              "error bar: one standard deviation of the runs", "one run"]
    axes.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=1,
                fontsize="small", frameon=False)
    axes.set_xticks(range(len(summary)), list(summary))
    axes.set_ylabel("average speed (units/slice)")
    axes.set_title(title or "Average speed by gait strategy", fontsize=10)
    return save_figure(figure, path)
