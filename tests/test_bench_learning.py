"""``pcbl bench learning``: its report (numbers are printed, never asserted) and its usage errors."""
from __future__ import annotations

import json

import pytest

from pcbl.cli import commands as cli


def test_learning_bench_needs_a_step(capsys):
    assert cli.main(["bench", "learning", "--slices", "0"]) == cli.USAGE
    err = capsys.readouterr().err
    assert "--slices must be at least 1 for learning" in err and "Traceback" not in err


@pytest.mark.slow
def test_learning_bench_reports_every_learner(capsys):
    assert cli.main(["bench", "learning", "--slices", "20", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [(r["algorithm"], r["evaluation"]) for r in report["partial_rule"]] == [
        ("6.5", "brute"), ("6.5", "tree"), ("6.1", "brute"), ("6.1", "tree")]
    assert all(r["rules"] > 9_900 and r["steps"] == 20 for r in report["partial_rule"])
    assert report["qlearning"]["steps"] == 1000
    assert report["evaluation"]["combinations"] == 4096 and report["evaluation"]["mismatches"] == 0
    xcs = pytest.importorskip("xcs")
    assert report["xcs"]["version"] == xcs.__version__ and 0 < report["xcs"]["rules"] <= 200
