"""PNG plots of Figures 3.24-3.32 (needs the optional matplotlib, the `plot` extra)."""
from __future__ import annotations

import struct
import subprocess
import sys

import pytest

from pcbl.genghis import gait

pytest.importorskip("matplotlib")
from pcbl.genghis import gaitplot  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    assert width > 0 and height > 0 and len(data) > 1000


def test_gait_diagram_png(tmp_path):
    state = gait.initial_state({1: 3, 2: 1, 3: 2, 4: 0, 5: 5, 6: 4}, adjust=False)
    record = gait.token_gait_phases(state, 48, descent_slices=lambda leg, t: 2 + (leg * t) % 5)
    record[20][3] = gait.Phase.RETRACT
    path = gaitplot.plot_gait_diagram(record, tmp_path / "diagram.png", initial_state=state)
    assert path == tmp_path / "diagram.png"
    assert_png(path)


def test_gait_diagram_accepts_phase_names(tmp_path):
    record = [{leg: "stance" for leg in gait.LEGS}, {leg: "step" if leg in (1, 4, 5)
              else "contact" for leg in gait.LEGS}]
    assert_png(gaitplot.plot_gait_diagram(record, tmp_path / "names.png"))


def test_position_png(tmp_path):
    positions = [50 * (t // 6) for t in range(61)]
    assert_png(gaitplot.plot_position(positions, tmp_path / "position.png"))


def test_speed_by_strategy_png(tmp_path):
    results = {"tripod": [8.1, 8.3, 7.9, 8.0], "token": [8.0, 8.2, 8.1],
               "token, no CCN adjustment": [5.2, 5.6, 5.0]}
    assert_png(gaitplot.plot_speed_by_strategy(results, str(tmp_path / "speed.png")))


def test_importing_gaitplot_does_not_import_matplotlib():
    code = "import sys, pcbl.genghis.gaitplot; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
