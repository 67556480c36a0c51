"""``pcbl run`` on the Genghis simulator (JSON, gait diagram, position plot),
``pcbl experiment`` and ``pcbl bench sim|genghis``, in-process through ``main(argv)``
on tiny sizes (no timing assertions)."""
from __future__ import annotations

import json

import pytest
from conftest import CONTROLLERS, drawn_gait_diagram, tick_labels

from pcbl.cli import commands as cli
from pcbl.genghis import gait

GENGHIS = str(CONTROLLERS / "genghis" / "genghis.pcbl")
TRIPOD = str(CONTROLLERS / "genghis" / "tripod.pcbl")
FOLLOW = str(CONTROLLERS / "examples" / "cart_follow.pcbl")


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def test_run_json_has_the_genghis_figures(capsys):
    assert cli.main(["run", GENGHIS, "--sim", "genghis", "--slices", "40", "--seed", "2",
                     "--json"]) == 0
    summary = _json(capsys)
    assert set(summary) >= {"sim", "slices", "seed", "distance", "falls", "wall_s",
                            "slices_per_s", "min_stability_margin", "steps_per_leg", "speed"}
    assert (summary["sim"], summary["slices"], summary["seed"]) == ("genghis", 40, 2)
    assert summary["speed"] == pytest.approx(summary["distance"] / 40, abs=1e-5)
    assert set(summary["steps_per_leg"]) == {"1", "2", "3", "4", "5", "6"}


def test_run_plot_draws_the_gait_diagram(tmp_path, capsys, monkeypatch, saved_figures):
    from pcbl.genghis import gaitplot

    drawn = {}
    real = gaitplot.plot_gait_diagram

    def spy(phases, path, **options):
        drawn["phases"], drawn["state"] = phases, options.get("initial_state")
        return real(phases, path, **options)

    monkeypatch.setattr(gaitplot, "plot_gait_diagram", spy)
    gait_png, position_png = tmp_path / "gait.png", tmp_path / "pos.png"
    assert cli.main(["run", GENGHIS, "--sim", "genghis", "--slices", "30", "--plot",
                     str(gait_png), "--plot-position", str(position_png)]) == 0
    assert len(drawn["phases"]) == 30 and set(drawn["phases"][0]) == {1, 2, 3, 4, 5, 6}
    assert drawn["state"] is not None and gait.ccn(drawn["state"]) == 3   # CCN adjusted
    diagram = saved_figures[gait_png]
    assert drawn_gait_diagram(diagram) == {
        row.leg: list(row.segments) for row in gait.gait_diagram(drawn["phases"])}
    assert any(s.phase is gait.Phase.STEP for row in drawn_gait_diagram(diagram).values()
               for s in row)                                        # it walked
    (axes,) = diagram.axes
    assert axes.get_title() == "Gait diagram: genghis.pcbl on genghis"
    letters = [text for text in axes.texts if len(text.get_text()) == 1]
    assert len(letters) == len(gait.step_starts(drawn["phases"])) > 0   # gait types
    (position,) = saved_figures[position_png].axes
    odometry = position.lines[0].get_ydata()
    assert len(odometry) == 31 and odometry[-1] > odometry[0]        # the start and 30 slices
    assert position.get_title() == "Position: genghis.pcbl on genghis"


def test_the_tripod_controller_has_no_token_state(compiled):
    from pcbl.genghis.phases import token_state

    session = compiled(TRIPOD).bind(log=None)
    session.run(2)
    assert token_state(session) is None


def test_run_plot_keeps_the_sensor_plot_for_other_sims(tmp_path, capsys, saved_figures):
    out, position = tmp_path / "cart.png", tmp_path / "cartpos.png"
    assert cli.main(["run", FOLLOW, "--slices", "20", "--plot", str(out),
                     "--plot-position", str(position)]) == 0
    axes = saved_figures[out].axes[0]
    assert "position" in [line.get_label() for line in axes.lines]     # sensors, not legs
    assert not axes.get_title().startswith("Gait diagram")
    (axes,) = saved_figures[position].axes
    assert axes.get_title().startswith("Position: cart_follow.pcbl on cart")
    assert len(axes.lines[0].get_ydata()) == 21


def test_plot_position_needs_a_position_sensor(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    program = tmp_path / "idle.pcbl"
    program.write_text("behavior Idle {\n  whenever true { }\n}\n")
    assert cli.main(["run", str(program), "--slices", "3", "--plot-position",
                     str(tmp_path / "p.png")]) == cli.USAGE
    assert "odometry" in capsys.readouterr().err


def test_experiment_list(capsys):
    assert cli.main(["experiment", "--list"]) == 0
    assert "gait-speed:" in capsys.readouterr().out


def test_experiment_needs_a_name(capsys):
    assert cli.main(["experiment"]) == cli.USAGE
    assert "--list" in capsys.readouterr().err


@pytest.mark.slow
def test_experiment_gait_speed_json_and_plot(tmp_path, capsys, saved_figures):
    out = tmp_path / "speed.png"
    argv = ["experiment", "gait-speed", "--terrain", "abrupt", "--postures", "2",
            "--slices", "40", "--seed", "5", "--json", "--plot", str(out)]
    assert cli.main(argv) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert captured.err == f"wrote {out}\n"         # no progress off a terminal
    assert report["parameters"]["terrain"] == "abrupt"
    assert set(report["summary"]) == {"tripod", "tokens", "tokens_no_ccn"}
    assert all(set(r) >= {"posture", "sim_seed", "state", "ccn"} for r in report["runs"])
    (axes,) = saved_figures[out].axes
    assert tick_labels(axes.get_xticklabels()) == [
        "tripod gait", "token gait", "token gait, no CCN adjustment"]
    assert [bar.get_height() for bar in axes.patches] == pytest.approx(
        [report["summary"][name]["mean"] for name in ("tripod", "tokens", "tokens_no_ccn")],
        abs=1e-3)
    assert "abrupt" in axes.get_title() and "2 postures x 40 slices" in axes.get_title()


def test_experiment_text_and_quiet(capsys):
    assert cli.main(["experiment", "gait-speed", "--postures", "1", "--slices", "10",
                     "--strategies", "tripod", "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "gait-speed on flat terrain: 1 postures x 10 slices" in captured.out
    assert captured.err == ""


@pytest.mark.parametrize("argv", [["--terrain", "mud"], ["--strategies", "wave"],
                                  ["--postures", "0"], ["--slices", "many"]])
def test_experiment_bad_usage(argv, capsys):
    assert cli.main(["experiment", "gait-speed", "--quiet", *argv]) == cli.USAGE
    assert "pcbl: error:" in capsys.readouterr().err


@pytest.mark.parametrize("what", ["sim", "genghis"])
def test_bench_genghis_json(what, capsys):
    assert cli.main(["bench", what, "--slices", "20", "--repeat", "1", "--json"]) == 0
    report = _json(capsys)
    assert report["bench"] == what and report["slices"] == 20
    assert report["slices_per_s"] > 0 and report["goal_slices_per_s"] > 0


def test_bench_text_and_bad_terrain(capsys):
    assert cli.main(["bench", "sim", "--slices", "10", "--repeat", "1"]) == 0
    assert "slices/s" in capsys.readouterr().out
    assert cli.main(["bench", "sim", "--slices", "10", "--terrain", "mud"]) == cli.USAGE


# -- scenarios (pcbl run --scenario, pcbl scenarios) ------------------------------------

def test_scenarios_are_listed(capsys):
    from pcbl.genghis import scenarios

    assert cli.main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "genghis:"              # each robot's under its name
    mine = lines[1:lines.index("argos:")]
    assert [line.split(":")[0].strip() for line in mine] == list(scenarios.SCENARIOS)


def test_run_scenario_json_reports_the_check(capsys):
    assert cli.main(["run", GENGHIS, "--sim", "genghis", "--scenario", "inversion",
                     "--json"]) == 0
    report = _json(capsys)
    assert report["scenario"] == "inversion" and report["passed"] is True
    assert report["seeds"] == [0] and report["slices"] == 250
    assert report["runs"][0]["falls"] == 0
    assert {c["name"] for c in report["criteria"]} >= {"falls", "token assignments"}


def test_run_scenario_text_and_exit_code_1_when_its_check_fails(capsys):
    assert cli.main(["run", GENGHIS, "--scenario", "step-climb", "--slices", "40"]) == cli.ERRORS
    out = capsys.readouterr().out
    assert "[FAIL] final x" in out and out.rstrip().endswith("step-climb: FAILED")


def test_run_scenario_overrides_seed_slices_and_options(capsys):
    assert cli.main(["run", GENGHIS, "--scenario", "abrupt", "--seed", "3", "--slices", "30",
                     "--option", "roughness=5", "--json"]) == cli.ERRORS
    report = _json(capsys)
    assert report["passed"] is False              # 30 slices are too few for its check
    assert report["seeds"] == [3] and report["slices"] == 30
    assert report["options"]["roughness"] == 5 and report["options"]["terrain"] == "abrupt"


def test_run_scenario_plot_draws_the_gait_diagram(tmp_path, capsys, saved_figures):
    out = tmp_path / "inversion.png"
    assert cli.main(["run", GENGHIS, "--scenario", "inversion", "--slices", "120",
                     "--plot", str(out)]) == cli.ERRORS       # too short to walk back
    printed = capsys.readouterr()
    assert printed.out.rstrip().splitlines()[-1] == "inversion: FAILED"
    assert printed.err.splitlines()[-1] == f"wrote {out}"
    rows = drawn_gait_diagram(saved_figures[out])
    assert sorted(rows) == list(gait.LEGS)
    assert all(sum(s.stop - s.start for s in row) == 120 for row in rows.values())
    assert all(any(s.phase is gait.Phase.STEP for s in row) for row in rows.values())


@pytest.mark.parametrize("argv,message", [
    (["--scenario", "stairs"], "step-climb"),
    (["--scenario", "obstacle", "--sim", "cart"], "runs on genghis"),
    (["--scenario", "obstacle", "--trace", "t.jsonl"], "--trace"),
    (["--scenario", "obstacle", "--upto", "gaits"], "unknown layer"),
    (["--scenario", "obstacle", "--option", "mud=1"], "unknown genghis option"),
])
def test_run_scenario_bad_usage(argv, message, capsys):
    assert cli.main(["run", GENGHIS, *argv]) == cli.USAGE
    assert message in capsys.readouterr().err


def test_run_scenario_inversion_needs_a_heading_layer(capsys):
    assert cli.main(["run", TRIPOD, "--scenario", "inversion"]) == cli.USAGE
    assert "HeadingControl.command" in capsys.readouterr().err


def test_run_window_draws_those_slices_in_detail(tmp_path, capsys, saved_figures):
    out = tmp_path / "window.svg"
    assert cli.main(["run", GENGHIS, "--sim", "genghis", "--slices", "600", "--plot", str(out),
                     "--window", "100:160"]) == 0
    assert out.read_bytes().startswith(b"<?xml")                      # the suffix's format
    detail, overview, _bar = saved_figures[out].axes
    assert detail.get_xlim() == (100, 160) and overview.get_xlim() == (0, 600)
    rows = drawn_gait_diagram(saved_figures[out])
    assert all(sum(s.stop - s.start for s in row) == 60 for row in rows.values())
    assert min(s.start for row in rows.values() for s in row) == 100


@pytest.mark.parametrize("window, message", [
    ("10:5", "0 <= A < B"), ("5:5", "0 <= A < B"), ("-1:5", "0 <= A < B"),
    ("a:5", "two integers"), ("7", "two integers"), ("2.5:9", "two integers"),
    ("0:31", "0 <= A < B <= 30 (the slices run)"),
])
def test_a_bad_window_is_a_usage_error(window, message, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "w.png"
    assert cli.main(["run", GENGHIS, "--sim", "genghis", "--slices", "30", "--plot", str(out),
                     f"--window={window}"]) == cli.USAGE
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and not out.exists()


def test_a_window_needs_a_plot_and_fits_the_detailed_panel(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert cli.main(["run", GENGHIS, "--slices", "30", "--window", "0:10"]) == cli.USAGE
    assert "use it with --plot" in capsys.readouterr().err
    assert cli.main(["run", GENGHIS, "--slices", "3000", "--plot", str(tmp_path / "w.png"),
                     "--window", "0:1500"]) == cli.USAGE
    assert "shows at most 1000" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["run", GENGHIS, "--slices", "3", "--plot", "{dir}/gait.jpg"],
    ["run", GENGHIS, "--slices", "3", "--plot-position", "{dir}/position"],
    ["run", GENGHIS, "--scenario", "inversion", "--plot", "{dir}/gait.gif"],
    ["experiment", "gait-speed", "--postures", "1", "--plot", "{dir}/speed.eps"],
])
def test_a_plot_suffix_that_names_no_format_is_a_usage_error(argv, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    argv = [a.replace("{dir}", str(tmp_path)) for a in argv]
    assert cli.main(argv) == cli.USAGE
    err = capsys.readouterr().err
    assert "use .png, .svg or .pdf" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []                              # refused before the run


@pytest.mark.parametrize("suffix, magic", [("png", b"\x89PNG"), ("svg", b"<?xml"),
                                           ("pdf", b"%PDF-")])
def test_run_plot_writes_the_format_its_name_says(suffix, magic, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    gait_out, position_out = tmp_path / f"g.{suffix}", tmp_path / f"p.{suffix}"
    assert cli.main(["run", GENGHIS, "--slices", "20", "--plot", str(gait_out),
                     "--plot-position", str(position_out)]) == 0
    assert gait_out.read_bytes().startswith(magic)
    assert position_out.read_bytes().startswith(magic)
