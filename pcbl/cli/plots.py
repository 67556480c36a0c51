"""The PNGs of ``pcbl run --plot``, ``--plot-position`` and ``pcbl experiment
--plot``, and the GIF of ``pcbl run --scenario NAME --animate`` (Argos).  matplotlib (the ``plot`` extra) is imported only when one is drawn; a
missing slice, sensor or writable file is a :class:`~pcbl.cli.usage.UsageError`."""
from __future__ import annotations

import os

from pcbl.cli.output import cannot_write
from pcbl.cli.usage import UsageError
from pcbl.core.figures import new_figure, save_png


def require_matplotlib(flag: str = "--plot") -> None:
    """Fail before a run whose plot (or animation, ``flag``) could not be drawn."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise UsageError(f"{flag} needs matplotlib: pip install 'pcbl[plot]'") from None


def plot_run(history: list[dict], path: str, title: str, state: str | None = None) -> None:
    """``--plot``: the gait diagram of a six-legged robot (genghis), else its numeric
    sensors over time."""
    if _has_six_legs(history):
        plot_gait(history, path, title, state)
    else:
        save(_draw_sensors, history, path, title=title)


def _draw_sensors(history: list[dict], path: str, *, title: str) -> None:
    """A PNG of every numeric sensor over the slices of the run."""
    keys = [k for k, v in (history[0] if history else {}).items()
            if isinstance(v, (int, float))]
    figure = new_figure(8.0, 4.5)
    axes = figure.add_subplot()
    for key in keys:
        axes.plot(range(len(history)), [float(s.get(key, 0.0)) for s in history],
                  label=key, linewidth=1)
    axes.set_xlabel("slice")
    axes.set_title(title if keys else f"{title}: no numeric sensors")
    if keys:
        axes.legend(fontsize="small", ncol=max(1, len(keys) // 8))
    save_png(figure, path)


def _has_six_legs(history: list[dict]) -> bool:
    """Whether the sensors are those of a six-legged robot (genghis): a gait diagram."""
    first = history[0] if history else {}
    return all(f"leg[{leg}].{field}" in first for leg in range(1, 7)
               for field in ("contact", "x", "z"))


def plot_gait(history: list[dict], path: str, title: str, state: str | None = None) -> None:
    """The gait diagram of the run (Figures 3.24-3.26), legs read by
    :mod:`pcbl.genghis.phases`.  With the controller's initial gait ``state``
    the gait type (A-D) after each group of steps is written above it, as long as
    every step the phases show is one rule 3.2 allows from that state."""
    from pcbl.genghis import gait
    from pcbl.genghis.gaitplot import plot_gait_diagram
    from pcbl.genghis.phases import leg_phases

    phases = leg_phases(history)
    if not phases:
        raise UsageError("--plot needs at least one slice")
    if state is not None:
        try:
            gait.states_along(phases, state)
        except ValueError:          # a step outside the token protocol: no types
            state = None
    save(plot_gait_diagram, phases, path, title=f"Gait diagram: {title}",
         initial_state=state)


def plot_position(history: list[dict], path: str, title: str) -> None:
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
    save(draw, positions, path, title=f"Position: {title}")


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
