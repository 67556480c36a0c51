"""The figures of ``pcbl run --plot``, ``--plot-position`` and ``pcbl experiment
--plot`` (PNG, SVG or PDF by the file's suffix), and the GIF of ``pcbl run --scenario
NAME --animate`` (Argos).  matplotlib (the ``plot`` extra) is imported only when one is
drawn; a missing slice, sensor or writable file, or a suffix that names no figure
format, is a :class:`~pcbl.cli.usage.UsageError`."""
from __future__ import annotations

import itertools
import os
import re

from pcbl.cli.output import cannot_write
from pcbl.cli.usage import UsageError
from pcbl.core.figures import figure_format, new_figure, save_figure


def require_matplotlib(flag: str = "--plot") -> None:
    """Fail before a run whose plot (or animation, ``flag``) could not be drawn."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise UsageError(f"{flag} needs matplotlib: pip install 'pcbl[plot]'") from None


def figure_path(flag: str, path: str) -> str:
    """``path`` if its suffix names a figure format (:data:`pcbl.core.figures.FORMATS`),
    else a usage error naming the allowed suffixes."""
    try:
        figure_format(path)
    except ValueError as exc:
        raise UsageError(f"{flag}: {exc}") from None
    return path


def plot_run(history: list[dict], path: str, title: str, state: str | None = None, *,
             sim: str | None = None, window: tuple[int, int] | None = None) -> None:
    """``--plot``: the gait diagram of a six-legged robot (genghis), else its numeric
    sensors over time in panels by unit (the units of simulator ``sim``'s sensors);
    ``window`` (``--window A:B``) the slices drawn in detail."""
    if _has_six_legs(history):
        plot_gait(history, path, title, state, window=window)
    else:
        save(_draw_sensors, history, path, title=title, units=_sensor_units(sim),
             window=window)


_LINE_STYLES = ("-", "--", ":", "-.")
"""Line styles in turn within a panel, so that equal curves (two wheels) both show."""


def _sensor_units(sim: str | None) -> dict[str, str]:
    """Each sensor key's unit, read from the simulator's sensor documentation (``pcbl
    sims``: the first word in parentheses, ``m`` in "Distance from the start line
    (m)"), ``0/1`` for a bool."""
    from sim2d import registry

    spec = registry.robot_spec(sim) if sim else None
    units = {}
    for signal in spec.sensors if spec else ():
        found = re.search(r"\(([^),;]+)", signal.doc)
        unit = "0/1" if signal.type == "bool" else found.group(1).strip() if found else ""
        for key in signal.keys():
            units[key] = {"radians": "rad"}.get(unit, unit)
    return units


def _draw_sensors(history: list[dict], path: str, *, title: str, units: dict[str, str],
                  window: tuple[int, int] | None) -> None:
    """Every numeric sensor over the slices of the run (or of ``window``), one panel
    per unit, so that a position in m and a bumper's 0/1 each get their own scale."""
    first = history[0] if history else {}
    keys = [k for k, v in first.items() if isinstance(v, (int, float))]
    panels: dict[str, list[str]] = {}
    for key in keys:
        unit = units.get(key) or ("0/1" if isinstance(first[key], bool) else "")
        panels.setdefault(unit, []).append(key)
    a, b = window or (0, len(history))
    figure = new_figure(9.0, 1.0 + 1.9 * max(1, len(panels)))
    if not panels:
        figure.suptitle(f"Sensors: {title}: no numeric sensors")
    axes = None
    for n, (unit, names) in enumerate(panels.items()):
        axes = figure.add_subplot(len(panels), 1, n + 1, sharex=axes)
        for key, style in zip(names, itertools.cycle(_LINE_STYLES)):
            values = [float(s.get(key, 0.0)) for s in history[a:b]]
            axes.plot(range(a, b), values, label=key, linewidth=1.4, linestyle=style,
                      drawstyle="steps-post" if unit == "0/1" else "default")
        if unit == "0/1":
            axes.set_yticks([0, 1], ["false", "true"])
            axes.set_ylim(-0.15, 1.15)
        label = names[0] if len(names) == 1 else ""
        axes.set_ylabel(f"{label} ({unit})".strip() if unit and unit != "0/1" else label)
        axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
                    frameon=False)
        axes.grid(color="0.9", linewidth=0.6)
        axes.tick_params(labelbottom=n == len(panels) - 1)
        if n == 0:
            axes.set_title(f"Sensors: {title}")
    if axes is not None:
        axes.set_xlabel("time (slice)")
        axes.set_xlim(a, max(b - 1, a + 1))
    save_figure(figure, path)


def _has_six_legs(history: list[dict]) -> bool:
    """Whether the sensors are those of a six-legged robot (genghis): a gait diagram."""
    first = history[0] if history else {}
    return all(f"leg[{leg}].{field}" in first for leg in range(1, 7)
               for field in ("contact", "x", "z"))


def plot_gait(history: list[dict], path: str, title: str, state: str | None = None, *,
              window: tuple[int, int] | None = None) -> None:
    """The gait diagram of the run (Figures 3.24-3.26), legs read by
    :mod:`pcbl.genghis.phases`, ``window`` in detail
    (:func:`pcbl.genghis.gaitplot.detail_window`).  With the controller's initial gait ``state``
    the gait type (A-D) after each group of steps is written above it, as long as
    every step the phases show is one rule 3.2 allows from that state."""
    from pcbl.genghis import gait
    from pcbl.genghis.gaitplot import detail_window, plot_gait_diagram
    from pcbl.genghis.phases import leg_phases

    phases = leg_phases(history)
    if not phases:
        raise UsageError("--plot needs at least one slice")
    if state is not None:
        try:
            gait.states_along(phases, state)
        except ValueError:          # a step outside the token protocol: no types
            state = None
    if window is not None:
        try:
            detail_window(len(phases), window)
        except ValueError as exc:
            raise UsageError(f"--window: {exc}") from None
    save(plot_gait_diagram, phases, path, title=f"Gait diagram: {title}",
         initial_state=state, window=window)


def plot_position(history: list[dict], path: str, title: str, sim: str | None = None) -> None:
    """Position against slice, average speed dashed (Figures 3.28-3.30): the
    ``odometry`` sensor (genghis) or ``position`` (cart)."""
    from pcbl.genghis.gaitplot import plot_position as draw

    key = next((k for k in ("odometry", "position") if history and k in history[0]), None)
    if key is None:
        raise UsageError("--plot-position needs a robot with an 'odometry' or 'position' "
                         "sensor (genghis, cart)")
    if len(history) < 2:
        raise UsageError("--plot-position needs at least one slice")
    positions = [float(record[key]) for record in history]
    save(draw, positions, path, title=f"Position: {title}",
         unit=_sensor_units(sim).get(key) or "units")


def save(draw, data, path: str, **options) -> None:
    """``draw(data, path, **options)``, an unwritable ``path`` being a usage error."""
    try:
        draw(data, path, **options)
    except OSError as exc:
        raise cannot_write(path, exc) from None


def snapshots_path(path: str) -> str:
    """Where ``--plot OUT.png`` of an Argos scenario puts its snapshots: OUT-snapshots.png."""
    root, ext = os.path.splitext(path)
    return f"{root}-snapshots{ext or '.png'}"


def plot_argos(run, path: str, title: str) -> list[str]:
    """``--plot`` of an Argos scenario run (:mod:`pcbl.argos.pictures`): the trajectory
    plot at ``path``, the snapshots at :func:`snapshots_path`; returns both paths."""
    from pcbl.argos import pictures

    snapshots = snapshots_path(path)
    save(pictures.plot_trajectory, run, path, title=title)
    save(pictures.plot_snapshots, run, snapshots, title=title)
    return [path, snapshots]


def animate_argos(run, path: str, title: str) -> None:
    """``--animate``: the top view of an Argos scenario run as a GIF."""
    from pcbl.argos import pictures

    save(pictures.animate, run, path, title=title)
