"""PNG plots of Figures 3.24-3.32 (needs the optional matplotlib, the `plot` extra),
checked by what they draw (``conftest.saved_figures``) and by the file written."""
from __future__ import annotations

import struct
import subprocess
import sys

import pytest
from conftest import ROOT, drawn_gait_diagram, tick_labels

from pcbl.genghis import gait

pytest.importorskip("matplotlib")
from pcbl.genghis import gaitplot  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_png_of(path, figure):
    """``path`` holds a PNG of ``figure``'s size in pixels."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == tuple(round(v) for v in figure.get_size_inches() * figure.dpi)


def rows_of(record) -> dict[int, list]:
    return {row.leg: list(row.segments) for row in gait.gait_diagram(record)}


def test_gait_diagram_png(tmp_path, saved_figures):
    state = gait.initial_state({1: 3, 2: 1, 3: 2, 4: 0, 5: 5, 6: 4}, adjust=False)
    record = gait.token_gait_phases(state, 48, descent_slices=lambda leg, t: 2 + (leg * t) % 5)
    record[20][3] = gait.Phase.RETRACT
    path = gaitplot.plot_gait_diagram(record, tmp_path / "diagram.png", initial_state=state)
    assert path == tmp_path / "diagram.png"
    figure = saved_figures[path]
    assert_png_of(path, figure)
    (axes,) = figure.axes
    assert drawn_gait_diagram(figure) == rows_of(record)
    assert gait.Segment(gait.Phase.RETRACT, 20, 21) in drawn_gait_diagram(figure)[3]
    assert tick_labels(axes.get_yticklabels()) == [
        "leg 1", "leg 3", "leg 5", "leg 6", "leg 4", "leg 2"]      # neighbours adjacent
    assert axes.get_xlim() == (0, 48) and axes.get_title() == "Gait diagram"
    states = gait.states_along(record, state)
    assert [text.get_text() for text in axes.texts] == [
        gait.gait_type(states[t]) for t, _ in gait.step_starts(record)]
    assert tick_labels(axes.get_legend().get_texts()) == [
        "step", "descent (no contact)", "retract", "ground contact"]


def test_gait_diagram_accepts_phase_names(tmp_path, saved_figures):
    record = [{leg: "stance" for leg in gait.LEGS}, {leg: "step" if leg in (1, 4, 5)
              else "contact" for leg in gait.LEGS}]
    path = gaitplot.plot_gait_diagram(record, tmp_path / "names.png", title="Two slices")
    figure = saved_figures[path]
    assert drawn_gait_diagram(figure) == rows_of(
        [{leg: gait.Phase.parse(name) for leg, name in r.items()} for r in record])
    assert drawn_gait_diagram(figure)[1] == [gait.Segment(gait.Phase.STANCE, 0, 1),
                                             gait.Segment(gait.Phase.STEP, 1, 2)]
    assert figure.axes[0].get_title() == "Two slices" and len(figure.axes[0].texts) == 0


def test_position_png(tmp_path, saved_figures):
    positions = [50 * (t // 6) for t in range(61)]
    path = gaitplot.plot_position(positions, tmp_path / "position.png")
    figure = saved_figures[path]
    assert_png_of(path, figure)
    (axes,) = figure.axes
    position, speed = axes.lines
    assert list(position.get_xdata()) == list(range(61)) and list(position.get_ydata()) == positions
    assert list(speed.get_xdata()) == [0, 60] and list(speed.get_ydata()) == pytest.approx([0, 500])
    assert speed.get_linestyle() == "--"
    assert tick_labels(axes.get_legend().get_texts()) == ["position", "average speed 8.33/slice"]
    assert (axes.get_xlabel(), axes.get_ylabel(), axes.get_title()) == (
        "time slice", "position", "First steps")


def test_speed_by_strategy_png(tmp_path, saved_figures):
    results = {"tripod": [8.1, 8.3, 7.9, 8.0], "token": [8.0, 8.2, 8.1],
               "token, no CCN adjustment": [5.2, 5.6, 5.0]}
    path = gaitplot.plot_speed_by_strategy(results, str(tmp_path / "speed.png"))
    figure = saved_figures[tmp_path / "speed.png"]
    assert_png_of(path, figure)
    (axes,) = figure.axes
    assert [bar.get_height() for bar in axes.patches] == pytest.approx([8.075, 8.1, 5.2667],
                                                                        abs=1e-4)
    assert tick_labels(axes.get_xticklabels()) == list(results)
    dots = [line for line in axes.lines if line.get_marker() == "."]
    assert [list(d.get_ydata()) for d in dots] == list(results.values())   # every run
    assert axes.get_title() == "Average speed by gait strategy"


def test_importing_gaitplot_does_not_import_matplotlib():
    code = "import sys, pcbl.genghis.gaitplot; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT, timeout=60)
    assert out.stdout.strip() == "False"
