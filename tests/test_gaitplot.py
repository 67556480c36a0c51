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


LABELS = ["leg 1, left front", "leg 3, left middle", "leg 5, left rear", "leg 6, right rear",
          "leg 4, right middle", "leg 2, right front"]
"""Rows from the bottom: Figure 3.6's order (2, 4, 6, 5, 3, 1 from the top), named with
their side as in Figure 6.9."""


def letters(axes) -> list[str]:
    """The gait-type letters written above a diagram."""
    return [text.get_text() for text in axes.texts if len(text.get_text()) == 1]


def test_gait_diagram_png(tmp_path, saved_figures):
    state = gait.initial_state({1: 3, 2: 1, 3: 2, 4: 0, 5: 5, 6: 4}, adjust=False)
    record = gait.token_gait_phases(state, 48, descent_slices=lambda leg, t: 2 + (leg * t) % 5)
    record[20][3] = gait.Phase.RETRACT
    path = gaitplot.plot_gait_diagram(record, tmp_path / "diagram.png", initial_state=state)
    assert path == tmp_path / "diagram.png"
    figure = saved_figures[path]
    assert_png_of(path, figure)
    (axes,) = figure.axes                      # short: the whole run, no overview
    assert drawn_gait_diagram(figure) == rows_of(record)
    assert gait.Segment(gait.Phase.RETRACT, 20, 21) in drawn_gait_diagram(figure)[3]
    assert tick_labels(axes.get_yticklabels()) == LABELS     # neighbours adjacent
    assert axes.get_xlim() == (0, 48) and axes.get_title() == "Gait diagram"
    assert axes.get_xlabel() == "time (slice); slices 0 to 47 of 48"
    states = gait.states_along(record, state)
    assert letters(axes) == [gait.gait_type(states[t]) for t, _ in gait.step_starts(record)]
    assert gaitplot.TYPE_LEGEND in [text.get_text() for text in axes.texts]
    assert tick_labels(axes.get_legend().get_texts()) == [
        "step (lift and advance)", "descent (no contact)", "retract", "ground contact"]


def test_gait_diagram_accepts_phase_names(tmp_path, saved_figures):
    record = [{leg: "stance" for leg in gait.LEGS}, {leg: "step" if leg in (1, 4, 5)
              else "contact" for leg in gait.LEGS}]
    path = gaitplot.plot_gait_diagram(record, tmp_path / "names.png", title="Two slices")
    figure = saved_figures[path]
    assert drawn_gait_diagram(figure) == rows_of(
        [{leg: gait.Phase.parse(name) for leg, name in r.items()} for r in record])
    assert drawn_gait_diagram(figure)[1] == [gait.Segment(gait.Phase.STANCE, 0, 1),
                                             gait.Segment(gait.Phase.STEP, 1, 2)]
    axes = figure.axes[0]
    texts = [text.get_text() for text in axes.texts]
    assert axes.get_title() == "Two slices" and letters(axes) == []     # no state: no types
    assert gaitplot.TYPE_LEGEND not in texts and texts == ["right side", "left side"]


def test_leg_names_give_the_side():
    assert [gaitplot.leg_label(leg) for leg in (1, 2, 3, 4, 5, 6)] == [
        "leg 1, left front", "leg 2, right front", "leg 3, left middle",
        "leg 4, right middle", "leg 5, left rear", "leg 6, right rear"]


def test_the_detailed_window():
    assert gaitplot.detail_window(48) == (0, 48)
    assert gaitplot.detail_window(gaitplot.WHOLE_SLICES) == (0, 500)    # whole at 2 px
    assert gaitplot.detail_window(501) == (0, gaitplot.DETAIL_SLICES)   # + an overview
    assert gaitplot.detail_window(5000, (1200, 1400)) == (1200, 1400)
    for bad in ((10, 10), (20, 10), (-1, 5), (0, 5001), (0, 1001)):
        with pytest.raises(ValueError):
            gaitplot.detail_window(5000, bad)
    with pytest.raises(ValueError, match="at least one slice"):
        gaitplot.detail_window(0)
    for window in ((0, 10), (0, 250), (0, 500), (0, 1000), (3, 7)):
        assert gaitplot.px_per_slice(window) >= gaitplot.MIN_PX_PER_SLICE
    assert gaitplot.px_per_slice((0, 1000)) == 2 and gaitplot.px_per_slice((0, 250)) == 4


def test_a_one_slice_step_is_never_narrower_than_the_minimum_mark():
    step = gait.Segment(gait.Phase.STEP, 7, 8)
    for scale in (2, 2.5, 4, 20):
        start, stop = gaitplot.mark_span(step, scale)
        assert start == 7 and (stop - start) * scale >= gaitplot.MARK_PX - 1e-9 and stop >= 8
    assert gaitplot.mark_span(gait.Segment(gait.Phase.STEP, 7, 17), 2) == (7, 17)
    assert gaitplot.mark_span(gait.Segment(gait.Phase.STANCE, 7, 8), 2) == (7, 8)


def long_record(slices: int) -> list[dict]:
    """Legs 1, 4, 5 step one slice in every 10, the others never."""
    return [{leg: "step" if leg in (1, 4, 5) and t % 10 == 3 else "stance" for leg in gait.LEGS}
            for t in range(slices)]


def test_a_one_slice_step_is_drawn_at_least_the_minimum_width(tmp_path, saved_figures):
    path = gaitplot.plot_gait_diagram(long_record(500), tmp_path / "thin.png")  # 2 px a slice
    figure = saved_figures[path]
    axes = figure.axes[0]
    steps = [line for line in axes.lines if line.get_gid() and " step " in line.get_gid()]
    assert len(steps) == 3 * 50
    for line in steps:
        (x0, _), (x1, _) = axes.transData.transform(list(zip(line.get_xdata(), line.get_ydata())))
        assert x1 - x0 >= gaitplot.MARK_PX - 1e-6


def test_duty_factors_per_block():
    record = long_record(25)                 # steps at slices 3, 13, 23
    factors = gait.duty_factors(record, 10)
    assert list(factors) == list(gait.DIAGRAM_ORDER)
    assert factors[1] == factors[4] == factors[5] == [0.9, 0.9, 0.8]    # last block: 4 of 5
    assert factors[2] == factors[3] == factors[6] == [1.0, 1.0, 1.0]
    record[0][2] = record[1][2] = "descent"
    assert gait.duty_factors(record, 10)[2][0] == 0.8
    assert gait.duty_factors(record, 10, phase=gait.Phase.DESCENT)[2] == [0.2, 0.0, 0.0]
    assert gait.duty_factors(record, 25)[1] == [22 / 25]
    with pytest.raises(ValueError):
        gait.duty_factors(record, 0)


def test_the_overview_block_is_round_and_keeps_at_most_200_blocks():
    assert [gait.overview_block(n) for n in (501, 5000, 10_000, 10_001, 100_000)] == [
        50, 50, 50, 100, 500]
    assert gait.overview_block(100, max_blocks=200, min_block=1) == 1
    assert gait.overview_block(1000, max_blocks=200, min_block=1) == 5
    for n in (501, 999, 5000, 12_345, 100_000):
        assert -(-n // gait.overview_block(n)) <= 200
        assert -(-n // gait.overview_block(n, period=14)) <= 200
    assert gait.overview_block(5000, period=14) == 56           # whole cycles: 4 of 14
    assert gait.overview_block(5000, period=10) == 50
    assert gait.overview_block(100_000, period=14) == 504


def test_the_step_period_is_the_median_cycle_of_the_legs():
    assert gait.step_period(long_record(100)) == 10
    assert gait.step_period(long_record(10)) is None            # one step each: no cycle
    state = gait.initial_state({1: 3, 2: 1, 3: 2, 4: 0, 5: 5, 6: 4})
    assert gait.step_period(gait.token_gait_phases(state, 200)) == 12


def test_an_overview_in_whole_cycles_shows_a_steady_gait_steady():
    # without whole cycles, blocks of 50 slices of a 14-slice gait hold 3 or 4 steps:
    # duty factors 0.7 and 0.6 in a checkerboard that the gait does not have
    record = [{leg: "step" if t % 14 == 3 + 2 * (leg % 2) else "stance" for leg in gait.LEGS}
              for t in range(5000)]
    assert len(set(gait.duty_factors(record, 50)[1][:-1])) == 2
    block = gait.overview_block(len(record), period=gait.step_period(record))
    assert block == 56 and set(gait.duty_factors(record, block)[1][:-1]) == {13 / 14}


def test_a_long_run_gets_a_window_and_an_overview(tmp_path, saved_figures):
    record = long_record(5000)
    record[2000][6] = "retract"
    path = gaitplot.plot_gait_diagram(record, tmp_path / "long.png")
    detail, overview, bar = saved_figures[path].axes
    assert detail.get_xlim() == (0, gaitplot.DETAIL_SLICES)
    assert overview.get_xlim() == (0, 5000)
    assert overview.get_xlabel() == ("time (slice); one column per block of 50 slices "
                                     "(5 step cycles of 10)")
    assert "5000 slices" in overview.get_title() and "duty factor" in overview.get_title()
    (image,) = overview.images
    factors = gait.duty_factors(record, 50)
    rows = image.get_array()
    assert rows.shape == (6, 100)
    for y, leg in enumerate(reversed(gait.DIAGRAM_ORDER)):       # leg 1 at the bottom
        assert list(rows[y]) == pytest.approx(factors[leg])
    assert rows[tick_labels(overview.get_yticklabels()).index("leg 6, right rear")][40] == 0.98
    (retracts,) = [line for line in overview.lines if line.get_gid() == "retracts"]
    assert list(retracts.get_xdata()) == [40.5 * 50]              # leg 6's, in block 40
    assert list(retracts.get_ydata()) == [list(reversed(gait.DIAGRAM_ORDER)).index(6)]
    (frame,) = overview.patches                                    # the detailed window
    assert (frame.get_x(), frame.get_width()) == (0, gaitplot.DETAIL_SLICES)
    assert "duty factor" in bar.get_ylabel()


def test_a_chosen_window(tmp_path, saved_figures):
    record = long_record(5000)
    path = gaitplot.plot_gait_diagram(record, tmp_path / "w.png", window=(1200, 1400))
    figure = saved_figures[path]
    detail, overview, _bar = figure.axes
    assert detail.get_xlim() == (1200, 1400)
    rows = drawn_gait_diagram(figure)
    assert rows[1][0] == gait.Segment(gait.Phase.STANCE, 1200, 1203)
    assert all(sum(s.stop - s.start for s in row) == 200 for row in rows.values())
    assert overview.patches[0].get_x() == 1200
    whole = gaitplot.plot_gait_diagram(record[:300], tmp_path / "all.png", window=(0, 300))
    assert len(saved_figures[whole].axes) == 1                   # the whole run: no overview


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
    assert tick_labels(axes.get_legend().get_texts()) == [
        "position", "average speed 8.33 units/slice"]
    assert (axes.get_xlabel(), axes.get_ylabel(), axes.get_title()) == (
        "time (slice)", "position (units)", "First steps")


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
    assert axes.get_ylabel() == "average speed (units/slice)"
    assert tick_labels(axes.get_legend().get_texts()) == [
        "mean of the runs (3/4 per strategy)", "error bar: one standard deviation of the runs",
        "one run"]


def test_importing_gaitplot_does_not_import_matplotlib():
    code = "import sys, pcbl.genghis.gaitplot; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT, timeout=60)
    assert out.stdout.strip() == "False"


MAGIC = {"png": PNG_SIGNATURE, "svg": b"<?xml", "pdf": b"%PDF-"}


def small_figure():
    from pcbl.core.figures import new_figure

    figure = new_figure(3.0, 2.0)
    axes = figure.add_subplot()
    axes.plot([0, 1, 2], [2, 0, 1], label="a line")
    axes.fill_between([0, 1, 2], [0, 0, 0], [1, 1, 1], alpha=0.3)
    axes.legend()
    return figure


@pytest.mark.parametrize("name", ["f.png", "f.svg", "f.pdf", "F.SVG"])
def test_the_suffix_names_the_format(tmp_path, name):
    from pcbl.core.figures import save_figure

    path = save_figure(small_figure(), tmp_path / name)
    assert path.read_bytes().startswith(MAGIC[name.rsplit(".", 1)[1].lower()])


@pytest.mark.parametrize("name", ["f.jpg", "f", "f.png.gz"])
def test_an_unknown_suffix_is_refused(tmp_path, name):
    from pcbl.core.figures import figure_format, save_figure

    with pytest.raises(ValueError, match=r"use \.png, \.svg or \.pdf"):
        figure_format(name)
    with pytest.raises(ValueError):
        save_figure(small_figure(), tmp_path / name)
    assert not (tmp_path / name).exists()


@pytest.mark.parametrize("suffix", ["svg", "pdf", "png"])
def test_the_same_figure_gives_the_same_bytes(tmp_path, suffix, monkeypatch):
    from pcbl.core.figures import save_figure

    first = save_figure(small_figure(), tmp_path / f"a.{suffix}").read_bytes()
    # another clock: matplotlib would write the date of saving into SVG and PDF
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1000000000")
    second = save_figure(small_figure(), tmp_path / f"b.{suffix}").read_bytes()
    assert first == second
    assert b"CreationDate" not in first and b"<dc:date>" not in first
