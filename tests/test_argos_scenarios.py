"""The Argos scenarios (pcbl/argos/scenarios.py; section 3.7.2, Figures 3.19-3.21,
sections 3.5 and 3.7.1): the table, each scenario run briefly through the API and
its ``--json``, the criteria on runs made by hand, the pictures, and the CLI
(``pcbl run ... --scenario``, the name shared by two robots, ``pcbl scenarios``, the
installed ``pcbl`` end to end with ``--json --plot --animate``).

The scenarios' outcomes over their 20 seeds are measured from the CLI and reported
in docs/robots.md and docs/results.md, not here: a run of every seed takes minutes.
"""
from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
from conftest import CONTROLLERS

from pcbl import scenarios as machinery
from pcbl.argos import scenarios
from pcbl.argos.scenarios import SCENARIOS, Frame
from pcbl.cli import commands as cli
from pcbl.core.values import Vec
from pcbl.scenarios import LEGS, Command, Report, Run
from pcbl.trajectory import STRAIGHT
from sim2d.argos import ArgosOptions, create

ARGOS = str(CONTROLLERS / "argos" / "argos.pcbl")
GENGHIS = str(CONTROLLERS / "genghis" / "genghis.pcbl")


@pytest.fixture
def program(compiled):
    return compiled(ARGOS)


# -- the table ------------------------------------------------------------------------

def test_every_scenario_cites_the_dissertation_and_has_valid_options(program):
    for name, s in SCENARIOS.items():
        assert s.name == name and s.sim == "argos"
        assert re.fullmatch(r"Figure 3\.(19|20|21)|sections? 3\.[5-7][.0-9 and]*", s.figure), name
        assert s.seeds == tuple(range(20))
        create(**s.options)                                    # OptionError if not valid
        if s.upto is not None:
            assert s.upto in program.layers
        names = [c.name for c in s.criteria]
        assert names[:2] == ["falls", "least stability margin"], name     # the target
        for c in s.commands_of(0, s.slices):
            assert c.instance in program.instances and c.slice >= 1   # after InitialHeading's
    assert {s.figure: n for n, s in SCENARIOS.items() if s.figure.startswith("Figure")} == {
        "Figure 3.19": "step-climb", "Figure 3.20": "heading-sequence",
        "Figure 3.21": "random-headings"}
    assert SCENARIOS["random-headings"].options["robot"] == "spider"
    # Figure 3.19's step is 5 cm more than a leg raises its foot from the reference
    step = SCENARIOS["step-climb"].options["step_height"]
    assert step == create(robot="argos").geometry.z_up + 5.0


def test_random_headings_are_drawn_from_the_seed():
    drawn = scenarios.random_headings(4, 1500)
    assert drawn == scenarios.random_headings(4, 1500)
    assert drawn != scenarios.random_headings(5, 1500)
    gaps = [b.slice - a.slice for a, b in itertools.pairwise(drawn)]
    lo, hi = scenarios.RANDOM_EVERY
    assert lo <= drawn[0].slice <= hi and all(lo <= g <= hi for g in gaps)
    assert drawn[-1].slice < 1500
    for c in drawn:
        r, alpha = c.value
        assert r in (0.0, -0.001, STRAIGHT) or scenarios.RANDOM_RADIUS[0] <= abs(r) <= scenarios.RANDOM_RADIUS[1]
        assert abs(alpha) <= scenarios.RANDOM_CRAB
    kinds = {"turn" if abs(c.value[0]) < 1 else "straight" if c.value[0] == STRAIGHT else "arc"
             for seed in range(5) for c in scenarios.random_headings(seed, 1500)}
    assert kinds == {"turn", "straight", "arc"}


# -- each scenario, briefly -----------------------------------------------------------

SHORT = 40
"""Slices of a brief run; the heading scenarios run until their first command."""


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_each_scenario_runs_and_its_json_has_the_fields(program, name):
    s = SCENARIOS[name]
    commanded = bool(s.commands or s.commands_for)
    slices = 220 if commanded else SHORT
    report = machinery.run(program, s, seeds=(3,), slices=slices, log=None)
    out = json.loads(json.dumps(report.to_json(), allow_nan=False))
    assert out["scenario"] == name and out["seeds"] == [3] and out["slices"] == slices
    assert [c["name"] for c in out["criteria"]] == [c.name for c in s.criteria]
    assert all(set(c["values"]) == {"3"} for c in out["criteria"])
    (run,) = out["runs"]
    assert set(run) >= {"seed", "distance", "falls", "min_stability_margin"}
    assert ("heading_error" in run) == commanded
    assert ("climbed" in run) == (s.options["terrain"] == "step")
    assert len(report.runs[0].frames) == slices + 1
    if commanded:
        segments = run["heading_error"]["segments"]
        assert segments[0]["kind"] == "straight" and len(segments) >= 2   # a command was given


# -- criteria on runs made by hand ----------------------------------------------------

def sensors(contact=True, z=0.0, margin=10.0, pitch=0.0, roll=0.0, fallen=False):
    out = {"stability_margin": margin, "pitch": pitch, "roll": roll, "fallen": fallen,
           "workspace_z_min": -20.0, "workspace_z_max": 15.0}
    for leg in LEGS:
        out.update({f"leg[{leg}].contact": contact, f"leg[{leg}].load": 1 / 6 if contact else 0.0,
                    f"leg[{leg}].x": 0.0, f"leg[{leg}].y": 0.0, f"leg[{leg}].z": z,
                    f"leg[{leg}].ref_x": 40.0 * (1 - (leg - 1) // 2),
                    f"leg[{leg}].ref_y": 35.0 if leg % 2 else -35.0})
    return out


def frame(x=0.0, y=0.0, heading=0.0, height=20.0, ground=0.0, **readings) -> Frame:
    return Frame(sensors(**readings), x, y, heading, height, (ground,) * 6, feet=((0.0, 0.0),) * 6)


def hand_made(frames, given=(), falls=0, seed=0, **options) -> Run:
    robot = SimpleNamespace(options=ArgosOptions(**options))
    return Run(seed, frames, {"falls": falls}, SimpleNamespace(robot=robot), None, list(given))


def verdict(criterion, run):
    return criterion.measure(run)[1]


def test_climbed_needs_the_top_and_the_far_edge():
    step = {"terrain": "step", "feature_at": 80.0, "feature_length": 60.0, "step_height": 20.0}
    over = [frame(x=float(x), height=41.0 if 80 <= x <= 140 else 20.0) for x in range(0, 201, 10)]
    assert scenarios.climbed(hand_made(over, **step))
    assert not scenarios.climbed(hand_made([frame(x=float(x)) for x in range(0, 201, 10)], **step))
    assert not scenarios.climbed(hand_made(over[:13], **step))      # still on the top


def test_climbs_passes_on_its_share_of_the_seeds():
    step = {"terrain": "step", "feature_at": 80.0, "feature_length": 60.0, "step_height": 20.0}
    up = [frame(x=0.0), frame(x=100.0, height=41.0), frame(x=200.0)]
    stuck = [frame(x=0.0), frame(x=60.0)]
    scenario = dataclasses.replace(SCENARIOS["step-climb"], criteria=(scenarios.climbs(0.9),))

    def passed(good: int) -> bool:
        runs = [hand_made(up if k < good else stuck, seed=k, **step) for k in range(10)]
        (result,) = Report(scenario, runs, {}, 2, None).results
        assert result["seeds_passed"] == good
        assert result["seeds_failed"] == list(range(good, 10))
        return result["passed"]
    assert passed(9) and not passed(8)


def test_stable_needs_a_positive_margin_at_every_slice():
    assert verdict(scenarios.stable(), hand_made([frame(margin=5.0), frame(margin=0.1)]))
    assert not verdict(scenarios.stable(), hand_made([frame(margin=5.0), frame(margin=0.0)]))


def test_escapes_turns_away_before_the_edge():
    criterion = scenarios.escapes(math.radians(90), 50.0)
    edge = {"terrain": "cliff", "feature_at": 150.0}
    approach = [frame(x=float(x)) for x in range(0, 141, 10)]
    back = [frame(x=float(x), heading=math.pi) for x in range(130, 59, -10)]
    assert criterion.measure(hand_made(approach + back, **edge)) == (
        {"nearest": 10.0, "turned_deg": 180.0, "away": 80.0}, True)
    assert not verdict(criterion, hand_made(approach, **edge))               # stopped there
    past = approach + [frame(x=160.0)] + back
    assert not verdict(criterion, hand_made(past, **edge))                   # went over it
    sideways = approach + [frame(x=140.0, y=-float(y), heading=-math.pi / 2) for y in range(10, 200, 10)]
    assert not verdict(criterion, hand_made(sideways, **edge))               # not away from it


def circle_run(radius: float, commanded: float) -> Run:
    """The body going round a circle of ``radius`` after a command of ``commanded``."""
    frames = [frame()]
    for k in range(1, 301):
        a = 0.01 * k
        frames.append(frame(x=radius * math.sin(a), y=radius * (1 - math.cos(a)), heading=a))
    return hand_made(frames, [(0, Command(0, "HeadingControl", "command", (commanded, 0.0)))])


def test_follows_arcs_judges_the_walked_radius():
    criterion = scenarios.follows_arcs(0.1)
    assert criterion.measure(circle_run(150.0, 150.0)) == (0.0, True)
    assert criterion.measure(circle_run(180.0, 150.0)) == (0.2, False)
    straight = hand_made([frame(x=float(k)) for k in range(301)],
                         [(0, Command(0, "HeadingControl", "command", (STRAIGHT, 0.0)))])
    assert criterion.measure(straight) == ("no arc judged", False)


def test_the_settling_criteria():
    down, up = frame(), frame(contact=False)
    assert verdict(scenarios.all_feet_down(), hand_made([up, down]))
    assert not verdict(scenarios.all_feet_down(), hand_made([down, up]))
    assert verdict(scenarios.foot_on(1, 20.0), hand_made([frame(ground=20.0)]))
    assert not verdict(scenarios.foot_on(1, 20.0), hand_made([frame(ground=0.0)]))
    assert verdict(scenarios.room(3.0), hand_made([frame(z=11.0)]))
    assert not verdict(scenarios.room(3.0), hand_made([frame(z=13.0)]))      # 2 below the top
    assert verdict(scenarios.level(), hand_made([frame(pitch=0.01, roll=-0.015)]))
    assert not verdict(scenarios.level(), hand_made([frame(pitch=0.05)]))    # flat footholds
    still = [frame(z=1.0)] * 25
    assert verdict(scenarios.at_rest(), hand_made(still))
    assert not verdict(scenarios.at_rest(), hand_made(still + [frame(z=1.5)]))


# -- pictures -------------------------------------------------------------------------

def test_the_snapshots_draw_support_and_protraction_apart(program, tmp_path, saved_figures):
    from matplotlib.colors import to_rgba

    from pcbl.argos import pictures

    report = machinery.run(program, SCENARIOS["step-climb"], seeds=(0,), slices=30, log=None)
    run = report.runs[0]
    out = tmp_path / "snapshots.png"
    pictures.plot_snapshots(run, str(out), title="t")
    panels = saved_figures[out].axes
    assert len(panels) == pictures.SNAPSHOTS
    legs = panels[-1].lines[:6]                 # the last snapshot is the last slice's
    assert all(len(line.get_xdata()) == 2 for line in legs)       # hip to foot
    last = run.frames[-1]
    colours = [to_rgba(line.get_color()) for line in legs]
    assert colours == [to_rgba(pictures.SUPPORT if down else pictures.PROTRACTION)
                       for down in last.support]
    out = tmp_path / "trajectory.png"
    pictures.plot_trajectory(run, str(out), title="t")
    (axes, *_) = saved_figures[out].axes
    (path,) = [line for line in axes.lines if line.get_label() == "body centre"]
    assert list(path.get_xdata()) == [f.x for f in run.frames]


# -- the command line -----------------------------------------------------------------

def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("argv,sim", [
    ([ARGOS], "argos"), ([GENGHIS], "genghis"),                  # by the program's robot
])
def test_a_name_two_robots_share_is_the_programs_robots(argv, sim, capsys):
    assert cli.main(["run", *argv, "--scenario", "step-climb", "--slices", "3", "--json"]) == cli.ERRORS
    report = _json(capsys)
    assert report["sim"] == sim and report["scenario"] == "step-climb"


def test_a_program_without_a_robot_picks_the_scenario_by_sim(tmp_path, capsys):
    idle = tmp_path / "idle.pcbl"
    idle.write_text("behavior Idle {\n  whenever true { }\n}\n")
    assert cli.main(["run", str(idle), "--scenario", "step-climb", "--slices", "3"]) == cli.USAGE
    assert "exists for genghis and argos" in capsys.readouterr().err
    assert cli.main(["run", str(idle), "--scenario", "step-climb", "--sim", "argos",
                     "--slices", "3", "--json"]) == cli.ERRORS
    assert _json(capsys)["sim"] == "argos"
    assert cli.main(["run", str(idle), "--scenario", "cliff", "--slices", "3", "--json"]) == cli.ERRORS
    assert _json(capsys)["sim"] == "argos"                        # the only robot with a cliff


@pytest.mark.parametrize("argv,message", [
    (["--scenario", "stairs"], "obstacle-too-high"),              # the Argos names
    (["--scenario", "inversion"], "inversion is a scenario of genghis"),  # a Genghis one only
    (["--scenario", "cliff", "--sim", "genghis"], "cliff is a scenario of argos"),
    (["--scenario", "step-climb", "--sim", "genghis"], "is a program for argos"),
    (["--scenario", "cliff", "--option", "mud=1"], "unknown argos option"),
    (["--scenario", "cliff", "--animate", "a.png"], "does not end in .gif"),
    (["--animate", "a.gif"], "use it with --scenario"),
])
def test_argos_scenario_bad_usage(argv, message, capsys):
    assert cli.main(["run", ARGOS, *argv]) == cli.USAGE
    assert message in capsys.readouterr().err


def test_animate_is_for_argos_scenarios(capsys):
    assert cli.main(["run", GENGHIS, "--scenario", "inversion", "--animate", "a.gif"]) == cli.USAGE
    assert "Argos" in capsys.readouterr().err


def test_scenarios_are_listed_by_robot(capsys):
    assert cli.main(["scenarios"]) == 0
    out = capsys.readouterr().out
    argos = out[out.index("argos:\n"):].splitlines()[1:]
    assert [line.split(":")[0].strip() for line in argos] == list(SCENARIOS)
    assert "(Figure 3.19)" in argos[0]


def test_the_installed_pcbl_runs_a_scenario_with_json_plot_and_animation(tmp_path):
    pytest.importorskip("matplotlib")
    Image = pytest.importorskip("PIL.Image")
    beside = Path(sys.executable).parent / "pcbl"
    if not beside.exists():
        pytest.skip("no installed `pcbl` command (pip install . puts one next to python)")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    argv = [str(beside), "run", ARGOS, "--sim", "argos", "--scenario", "heading-sequence",
            "--seed", "1", "--slices", "24", "--json", "--plot", "out.png", "--animate", "out.gif"]
    done = subprocess.run(argv, capture_output=True, text=True, cwd=tmp_path, env=env,
                          timeout=120, check=False)
    assert done.returncode == cli.ERRORS, done.stderr     # 24 slices: no arc to judge
    report = json.loads(done.stdout)
    assert report["scenario"] == "heading-sequence" and report["seeds"] == [1]
    assert "Traceback" not in done.stderr
    written = re.findall(r"^wrote (\S+)$", done.stderr, re.MULTILINE)
    assert written == ["out.png", "out-snapshots.png", "out.gif"]
    for png in ("out.png", "out-snapshots.png"):
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "out.gif").read_bytes()[:6] == b"GIF89a"
    with Image.open(tmp_path / "out.gif") as gif:
        assert gif.n_frames == 6                   # slices 0, 5, ..., 20 and the last, 24


def test_the_commands_in_force_say_who_gave_them():
    """A command the scenario gave after slice 1 is in force from frame 3 on; a change
    nobody gave came from the controller (its path planner)."""
    straight, turn, back = (1e6, 0.0), (0.0, 0.0), (1e6, math.pi)
    commands = [straight, straight, straight, turn, turn, back, back]
    frames = [dataclasses.replace(frame(), command=c) for c in commands]
    given = [(1, Command(1, "HeadingControl", "command", Vec(*turn)))]
    assert scenarios.commands_in_force(hand_made(frames, given)) == [
        (3, 0.0, 0.0, True), (5, 1e6, math.pi, False)]
    assert scenarios.commands_in_force(hand_made([frame(), frame()])) == []   # no heading layer
