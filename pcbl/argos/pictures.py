"""Pictures of an Argos scenario run (``pcbl run ... --scenario NAME --plot OUT.png
--animate OUT.gif``), top views of the X-Y plane in which heading control lives:

* the **trajectory plot** (Figure 3.21's trace): the body centre's path over the
  ground (its height map shaded, walls outlined), where each heading command came
  into force (the scenario's and the path planner's), falls, and where each snapshot
  was taken;
* the **snapshots** (Figures 3.19 and 3.20): the robot at a few slices, legs in
  support drawn black with filled feet and legs in protraction yellow with hollow
  feet (Figure 3.19's colours), the support polygon of the feet in support dashed,
  the body outline;
* the **animation**: the same top view every few slices over the whole run, with
  the trajectory so far (matplotlib's PillowWriter).

They read the run's frames (:class:`pcbl.argos.scenarios.Frame`) and, from the
simulator, the robot's geometry (legs' hips, body outline) and the ground.
matplotlib is imported only when a picture is drawn (:mod:`pcbl.core.figures`).
"""
from __future__ import annotations

import math
import string

import numpy as np

from pcbl import trajectory
from pcbl.argos.scenarios import Frame, commands_in_force
from pcbl.core.figures import new_figure, save_figure
from pcbl.scenarios import Run
from sim2d.stability import convex_hull

SUPPORT = "black"
PROTRACTION = "gold"
"""Figure 3.19: "legs in black are in support phase and legs in yellow are in protraction"."""
POLYGON = "tab:blue"
PATH = "tab:red"
SNAPSHOTS = 8
"""Snapshots per run (:func:`_snapshot_slices`)."""
EVERY = 5
"""Slices per frame of the animation (half a second)."""
FPS = 10
"""Frames per second of the animation: five times faster than the robot."""
_GROUND_SAMPLES = 300
"""Height-map samples along the longer side of a view."""


# -- what is drawn ------------------------------------------------------------------


def _world(frame: Frame, points) -> np.ndarray:
    """Body-frame (u, v) points in the world at ``frame``'s pose."""
    c, s = math.cos(frame.heading), math.sin(frame.heading)
    p = np.asarray(points, float).reshape(-1, 2)
    return np.column_stack([frame.x + c * p[:, 0] - s * p[:, 1],
                            frame.y + s * p[:, 0] + c * p[:, 1]])


def _reach(geometry) -> float:
    """How far from the body centre a foot can be (cm)."""
    return max(math.hypot(*leg.reference[:2]) for leg in geometry.legs) + geometry.workspace_radius


def _extent(run: Run, frames: list[Frame]) -> tuple[float, float, float, float]:
    """A view around ``frames``' body centres and their feet: (x0, x1, y0, y1)."""
    margin = _reach(run.session.robot.geometry) + 10.0
    xs, ys = [f.x for f in frames], [f.y for f in frames]
    return min(xs) - margin, max(xs) + margin, min(ys) - margin, max(ys) + margin


def _heights(run: Run, extent) -> np.ndarray:
    """The ground's heights sampled over ``extent`` (rows along y)."""
    height = run.session.robot.terrain.height
    x0, x1, y0, y1 = extent
    step = max(x1 - x0, y1 - y0) / _GROUND_SAMPLES
    return np.array([[height(x, y) for x in np.arange(x0, x1 + step, step)]
                     for y in np.arange(y0, y1 + step, step)])


def _scale(run: Run) -> tuple[float, float]:
    """The ground heights' range over the whole run's view, so that every panel shades
    the same height alike."""
    heights = _heights(run, _extent(run, run.frames))
    return float(heights.min()), float(heights.max())


def _ground(axes, run: Run, extent, scale: tuple[float, float]):
    """The ground's height map over ``extent`` shaded on ``scale`` (darker is lower),
    the walls outlined; returns the image (for a colour bar)."""
    low, high = scale
    if high - low < 1e-9:                   # flat: one light grey
        low, high = low - 1.0, high + 1.0
    image = axes.imshow(_heights(run, extent), origin="lower", extent=extent, cmap="Greys_r",
                        vmin=low - 0.5 * (high - low), vmax=high, interpolation="nearest",
                        zorder=0)
    for block in run.session.robot.terrain.blocks:
        xy = np.array(block + block[:1])
        axes.plot(xy[:, 0], xy[:, 1], color="tab:brown", linewidth=2, zorder=1)
    return image


def _size(extent, width: float, extra: float) -> tuple[float, float]:
    """A figure ``width`` wide whose axes have the view's aspect (plus ``extra``
    inches for titles and labels)."""
    x0, x1, y0, y1 = extent
    return width, min(9.0, max(2.5, width * (y1 - y0) / (x1 - x0) + extra))


class TopView:
    """The robot drawn on ``axes`` at a frame (:meth:`show`), its artists made once and
    updated, so that an animation redraws only what moves."""

    def __init__(self, axes, geometry) -> None:
        self.geometry = geometry
        outline = np.array(geometry.outline)
        self.body = axes.fill(outline[:, 0], outline[:, 1], facecolor="lightgrey",
                              edgecolor="black", linewidth=1, alpha=0.9, zorder=3)[0]
        self.legs = [axes.plot([], [], linewidth=2, solid_capstyle="round", zorder=4)[0]
                     for _ in geometry.legs]
        self.feet = axes.scatter(np.zeros(6), np.zeros(6), s=36, zorder=5, linewidths=1.5)
        self.polygon = axes.plot([], [], color=POLYGON, linestyle="--", linewidth=1.2,
                                 zorder=4)[0]
        self.centre = axes.plot([], [], marker="+", color="black", zorder=6)[0]

    def show(self, frame: Frame) -> None:
        self.body.set_xy(_world(frame, self.geometry.outline))
        hips = _world(frame, [leg.hip for leg in self.geometry.legs])
        support = frame.support
        for line, hip, foot, down in zip(self.legs, hips, frame.feet, support):
            line.set_data([hip[0], foot[0]], [hip[1], foot[1]])
            line.set_color(SUPPORT if down else PROTRACTION)
        self.feet.set_offsets(np.array(frame.feet))
        self.feet.set_facecolors([SUPPORT if down else "none" for down in support])
        self.feet.set_edgecolors([SUPPORT if down else PROTRACTION for down in support])
        hull = convex_hull([foot for foot, down in zip(frame.feet, support) if down])
        closed = hull + hull[:1]
        self.polygon.set_data([p[0] for p in closed], [p[1] for p in closed])
        self.centre.set_data([frame.x], [frame.y])


FEATURES = ("slope", "step", "hole", "rocks", "obstacle", "cliff")
"""Terrains with one feature from ``feature_at`` on (:mod:`sim2d.heightmap`)."""


def _snapshot_slices(run: Run) -> list[int]:
    """``SNAPSHOTS`` slices evenly spaced over those in which a foot can reach the
    terrain's feature (the climb of Figure 3.19), or over the whole run."""
    o = run.session.robot.options
    frames = run.frames
    window = range(len(frames))
    if o.terrain in FEATURES:
        reach = _reach(run.session.robot.geometry)
        near = [k for k, f in enumerate(frames)
                if o.feature_at - reach <= f.x <= o.feature_at + o.feature_length + reach]
        window = near or window
    first, last = window[0], window[-1]
    return sorted({first + round(n * (last - first) / (SNAPSHOTS - 1)) for n in range(SNAPSHOTS)})


def _command_label(r: float, alpha: float) -> str:
    kind = trajectory.kind_of(r)
    text = {"straight": "straight", "turn": "turn in place"}.get(kind, f"r={r:.0f}")
    return text + (f", a={alpha:.2f}" if alpha and kind != "turn" else "")


# -- the pictures -------------------------------------------------------------------


def plot_trajectory(run: Run, path: str, *, title: str) -> None:
    """The body centre's path, the heading commands (numbered where they were given,
    listed beside), the falls, the snapshots' places (their letters) and the
    ground."""
    frames = run.frames
    extent = _extent(run, frames)
    figure = new_figure(*_size(extent, 9.0, 1.2))
    axes = figure.add_subplot()
    scale = _scale(run)
    image = _ground(axes, run, extent, scale)
    if scale[1] > scale[0]:
        # below the view: the list of commands stands at its right
        figure.colorbar(image, ax=axes, shrink=0.5, aspect=40, location="bottom", pad=0.3,
                        label="ground height (cm)")
    axes.plot([f.x for f in frames], [f.y for f in frames], color=PATH, linewidth=1.5,
              label="body centre", zorder=3)
    axes.plot([frames[0].x], [frames[0].y], "o", color=PATH, label="start", zorder=4)
    axes.plot([frames[-1].x], [frames[-1].y], "s", color=PATH, label="end", zorder=4)
    commands = commands_in_force(run)
    for given, colour, label in ((True, "tab:blue", "heading command"),
                                 (False, "tab:purple", "path planner's command")):
        at = [frames[k] for k, _, _, by in commands if by == given]
        if at:
            axes.plot([f.x for f in at], [f.y for f in at], "^", color=colour,
                      label=label, zorder=5)
    for n, (k, _, _, given) in enumerate(commands, 1):   # alternate sides: several at one place
        axes.annotate(str(n), (frames[k].x, frames[k].y), fontsize=7, zorder=6,
                      color="tab:blue" if given else "tab:purple",
                      xytext=(5, 5) if n % 2 else (5, -11), textcoords="offset points")
    if commands:
        listed = "\n".join(f"{n}: slice {k}, {_command_label(r, alpha)}"
                            + ("" if given else " (path planner)")
                            for n, (k, r, alpha, given) in enumerate(commands, 1))
        axes.text(1.02, 1.0, listed, transform=axes.transAxes, fontsize=7, va="top")
    falls = [f for f in frames if f.sensors["fallen"]]
    if falls:
        axes.plot([f.x for f in falls], [f.y for f in falls], "x", color="magenta",
                  markersize=8, label=f"fall ({len(falls)})", zorder=5)
    shots = _snapshot_slices(run)
    axes.plot([frames[k].x for k in shots], [frames[k].y for k in shots], ".",
              color="tab:green", label="snapshot", zorder=4)
    for letter, k in zip(string.ascii_uppercase, shots):
        axes.annotate(letter, (frames[k].x, frames[k].y), fontsize=8, color="tab:green",
                      xytext=(-10, -10), textcoords="offset points", zorder=6)
    _frame_axes(axes, extent)
    axes.set_xlabel("x (cm)")
    axes.set_ylabel("y (cm)")
    axes.set_title(f"Trajectory: {title}", fontsize=9, pad=22)
    # above the view, in one row: inside it the legend would cover the path or ground
    handles, _labels = axes.get_legend_handles_labels()
    axes.legend(fontsize="small", loc="lower left", bbox_to_anchor=(0.0, 1.0),
                ncol=len(handles), frameon=False, borderaxespad=0.2, handletextpad=0.4,
                columnspacing=1.2)
    save_figure(figure, path, crop=True)          # the list of commands stands beside the view


def _frame_axes(axes, extent) -> None:
    axes.set_xlim(extent[0], extent[1])
    axes.set_ylim(extent[2], extent[3])
    axes.set_aspect("equal")


def plot_snapshots(run: Run, path: str, *, title: str) -> None:
    """The robot at ``SNAPSHOTS`` slices, each panel centred on it at one scale, with
    the trajectory up to it."""
    slices = _snapshot_slices(run)
    columns = 4
    rows = math.ceil(len(slices) / columns)
    figure = new_figure(3.0 * columns, 3.0 * rows + 0.5)
    geometry = run.session.robot.geometry
    half = _reach(geometry) + 10.0
    scale = _scale(run)
    for n, (letter, k) in enumerate(zip(string.ascii_uppercase, slices)):
        frame = run.frames[k]
        axes = figure.add_subplot(rows, columns, n + 1)
        extent = (frame.x - half, frame.x + half, frame.y - half, frame.y + half)
        _ground(axes, run, extent, scale)
        TopView(axes, geometry).show(frame)
        axes.plot([f.x for f in run.frames[:k + 1]], [f.y for f in run.frames[:k + 1]],
                  color=PATH, linewidth=1, zorder=2)
        _frame_axes(axes, extent)
        axes.tick_params(labelsize=6)
        axes.set_title(f"{letter}: slice {k}, underside {frame.height:.1f} cm, "
                       f"margin {frame.margin:.1f} cm", fontsize=7)
    figure.suptitle(f"Snapshots: {title}\nblack: support, yellow: protraction, dashed: "
                    "support polygon; axes: x and y over the ground (cm)", fontsize=9)
    save_figure(figure, path)


def animate(run: Run, path: str, *, title: str) -> None:
    """The top view every ``EVERY`` slices as a GIF (matplotlib's PillowWriter): the
    robot, its support polygon and the trajectory so far over the ground of the
    whole run."""
    from matplotlib.animation import PillowWriter

    frames = run.frames
    extent = _extent(run, frames)
    figure = new_figure(*_size(extent, 6.0, 0.9))
    figure.set_dpi(80)
    axes = figure.add_subplot()
    _ground(axes, run, extent, _scale(run))
    _frame_axes(axes, extent)
    axes.tick_params(labelsize=7)
    view = TopView(axes, run.session.robot.geometry)
    track = axes.plot([], [], color=PATH, linewidth=1, zorder=2)[0]
    caption = axes.set_title("\n", fontsize=8)
    # placed by hand: with a layout engine every frame would be drawn twice
    figure.subplots_adjust(left=0.1, right=0.97, bottom=0.07, top=0.88)
    shown = list(range(0, len(frames), EVERY))
    if shown[-1] != len(frames) - 1:
        shown.append(len(frames) - 1)
    writer = PillowWriter(fps=FPS)
    with writer.saving(figure, path, figure.get_dpi()):
        for k in shown:
            frame = frames[k]
            view.show(frame)
            track.set_data([f.x for f in frames[:k + 1]], [f.y for f in frames[:k + 1]])
            caption.set_text(f"{title}\nslice {k}, underside {frame.height:.1f} cm, "
                             f"margin {frame.margin:.1f} cm")
            writer.grab_frame()
