"""pcbl sweep (pcbl.experiments.sweep): the grid, the seeds, one result per point,
resuming, the table; and the same results whatever the runner."""
from __future__ import annotations

import json

import pytest

from pcbl import cli
from pcbl.experiments import sweep, untimed
from sim2d.options import OptionError

TINY = ["--set", "runs=1", "--set", "slices=120", "--set", "mu=2000",
        "--set", "algorithms=partial_rule,qlearning", "--no-plot", "--quiet"]


def _sweep(tmp_path, *argv: str, name: str = "out") -> int:
    return cli.main(["sweep", "gait-incompatible", "--param", "gamma=0.1,0.5", "--seeds", "0..1",
                     "--out", str(tmp_path / name), *TINY, *argv])


@pytest.mark.parametrize("text, seeds", [("0..3", (0, 1, 2, 3)), ("7", (7,)),
                                         ("0..2, 5,9..10", (0, 1, 2, 5, 9, 10))])
def test_seeds(text, seeds):
    assert sweep.parse_seeds(text) == seeds


@pytest.mark.parametrize("text, message", [("3..1", "A..B needs A <= B"), ("a", "whole number"),
                                           ("-1", "whole number"), ("0,0", "given twice"),
                                           ("0..20000", "at most 10000 seeds"), ("", "whole number")])
def test_bad_seeds(text, message):
    with pytest.raises(OptionError, match=message):
        sweep.parse_seeds(text)


def test_a_sweep_writes_a_result_per_point_and_resumes(tmp_path, capsys):
    assert _sweep(tmp_path, "--workers", "2") == 0
    out = capsys.readouterr()
    assert "2 points x 2 seeds, 0 points already" in out.err and "4 jobs run" in out.err
    files = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert files == ["gamma=0.1.json", "gamma=0.5.json", "sweep.json", "table.csv", "table.md"]
    point = json.loads((tmp_path / "out" / "gamma=0.5.json").read_text())
    assert point["point"] == {"gamma": 0.5} and point["seeds"] == [0, 1]
    assert point["parameters"]["gamma"] == 0.5 and point["parameters"]["runs"] == 1
    assert point["version"] and point["wall_s"] > 0
    values = [s["headline"]["partial_rule final"] for s in point["per_seed"]]
    assert values == [s["report"]["algorithms"]["partial_rule"]["final_mean"] for s in point["per_seed"]]
    assert point["headline"]["partial_rule final"]["per_seed"] == values
    assert out.out == (tmp_path / "out" / "table.md").read_text()
    assert out.out.splitlines()[2] == "| gamma | partial_rule final | qlearning final |"
    assert len((tmp_path / "out" / "table.csv").read_text().splitlines()) == 3

    assert _sweep(tmp_path) == 0                      # nothing left to run
    assert "2 points already in" in capsys.readouterr().err
    (tmp_path / "out" / "gamma=0.1.json").write_text('{"experiment": "gait-inc')   # cut short
    assert _sweep(tmp_path, "--workers", "1") == 0
    assert "1 points already in" in capsys.readouterr().err and \
        json.loads((tmp_path / "out" / "gamma=0.1.json").read_text())["point"] == {"gamma": 0.1}
    (tmp_path / "out" / "gamma=0.5.json").unlink()                 # a point not run yet
    assert cli.main(["report", str(tmp_path / "out")]) == 0
    assert "| 0.5 | (not run yet) | (not run yet) |" in capsys.readouterr().out


def test_the_same_results_inline_and_over_processes(tmp_path, capsys):
    assert _sweep(tmp_path, "--workers", "1", name="inline") == 0
    assert _sweep(tmp_path, "--workers", "2", name="processes") == 0
    for name in ("gamma=0.1.json", "gamma=0.5.json"):
        a, b = (untimed(json.loads((tmp_path / d / name).read_text())) for d in ("inline", "processes"))
        assert a == b
    assert (tmp_path / "inline" / "table.md").read_text() == (tmp_path / "processes" / "table.md").read_text()


@pytest.mark.parametrize("argv, message", [
    (["--param", "gama=0.1"], "gait-incompatible has no parameter 'gama'; did you mean gamma"),
    (["--param", "gamma=0.1,2"], "--param gamma: must be a number in 0..1, got '2'"),
    (["--param", "gamma"], "--param needs NAME=V1,V2"),
    (["--param", "seed=1,2"], "give the seeds with --seeds"),
    (["--param", "gamma=0.1,0.1"], "given twice"),
    (["--set", "runs=0"], "--set runs: must be a whole number in 1..10000"),
    (["--set", "algorithms=nope"], "unknown algorithm 'nope'"),
    (["--seeds", "5..1"], "A..B needs A <= B"),
])
def test_bad_sweeps_are_usage_errors(argv, message, tmp_path, capsys):
    base = ["sweep", "gait-incompatible", "--seeds", "0", "--out", str(tmp_path / "o"), "--no-plot"]
    assert cli.main([*base, *argv]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "o" / "sweep.json").exists()


def test_unknown_and_unsweepable_experiments(tmp_path, capsys):
    assert cli.main(["sweep", "nope", "--seeds", "0", "--out", str(tmp_path)]) == 2
    assert "unknown experiment 'nope'" in capsys.readouterr().err
    assert cli.main(["sweep", "tree-vs-brute", "--seeds", "0", "--out", str(tmp_path)]) == 2
    assert "cannot be swept" in capsys.readouterr().err


def test_the_plot(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    argv = ["sweep", "gait-speed", "--param", "holes=0,0.05", "--set", "postures=1",
            "--set", "slices=30", "--set", "terrain=abrupt", "--set", "strategies=tripod,tokens",
            "--seeds", "0..1", "--out", str(tmp_path), "--workers", "1", "--quiet"]
    assert cli.main(argv) == 0
    assert (tmp_path / "plot.png").stat().st_size > 10_000
    table = capsys.readouterr().out
    assert "| holes | tripod speed | tokens speed | tokens / tripod | tripod falls | tokens falls |" in table
