"""The parallel runner (pcbl.experiments.parallel): an experiment gives the same JSON,
but for its measured times, inline, over processes and over a local Ray cluster."""
from __future__ import annotations

import json
import operator
import sys

import pytest

from pcbl import cli
from pcbl.experiments import TIMINGS, parallel, untimed

GAIT = ["experiment", "gait-incompatible", "--runs", "3", "--slices", "150", "--mu", "2000"]
SPEED = ["experiment", "gait-speed", "--postures", "2", "--slices", "60", "--terrain", "abrupt",
         "--strategies", "tripod,tokens"]


def _report(capsys, argv: list[str]) -> dict:
    assert cli.main([*argv, "--json", "--quiet"]) == 0
    return json.loads(capsys.readouterr().out)


def _same(a: dict, b: dict) -> bool:
    return json.dumps(untimed(a), sort_keys=True) == json.dumps(untimed(b), sort_keys=True)


@pytest.mark.parametrize("argv", [GAIT, SPEED], ids=["gait-incompatible", "gait-speed"])
def test_processes_give_the_inline_report(argv, capsys):
    inline = _report(capsys, [*argv, "--workers", "1"])
    processes = _report(capsys, [*argv, "--workers", "2"])
    assert _same(inline, processes)
    assert untimed(inline) != inline                  # the times are what was left out
    assert not TIMINGS & set(json.dumps(untimed(inline)).split('"'))


SWEEP = ["sweep", "gait-incompatible", "--param", "gamma=0.1,0.5", "--set", "runs=1",
         "--set", "slices=120", "--set", "mu=2000", "--seeds", "0..1", "--no-plot", "--quiet"]


@pytest.mark.slow
def test_a_local_ray_cluster_gives_the_inline_results(capsys, tmp_path):
    ray = pytest.importorskip("ray")
    inline = _report(capsys, [*GAIT, "--workers", "1"])
    assert cli.main([*SWEEP, "--out", str(tmp_path / "inline"), "--workers", "1"]) == 0
    capsys.readouterr()
    ray.init(num_cpus=2, include_dashboard=False, logging_level="warning", log_to_driver=False)
    try:
        on_ray = _report(capsys, [*GAIT, "--ray"])
        assert cli.main([*SWEEP, "--out", str(tmp_path / "ray"), "--ray"]) == 0
        assert ray.is_initialized()                   # a cluster it did not start is left up
    finally:
        ray.shutdown()
    assert _same(inline, on_ray)
    for point in ("gamma=0.1.json", "gamma=0.5.json"):
        a, b = (json.loads((tmp_path / d / point).read_text()) for d in ("inline", "ray"))
        assert untimed(a) == untimed(b)


def test_results_in_job_order_and_progress_over_workers():
    lines: list[str] = []
    seen: list[int] = []
    runner = parallel.Runner("processes", workers=2)
    got = runner.map(operator.neg, range(7), lines.append, label="jobs ",
                     each=lambda i, result: seen.append(i))
    assert got == [-i for i in range(7)]
    assert lines == [f"jobs {n}/7" for n in range(1, 8)] and sorted(seen) == list(range(7))
    assert parallel.INLINE.map(operator.neg, [1, 2]) == [-1, -2]


@pytest.mark.parametrize("value", ["0", "-2", "1025", "99999999999", "two"])
def test_bad_workers_are_usage_errors_with_the_range(value, capsys):
    assert cli.main([*GAIT, "--workers", value, "--quiet"]) == 2
    assert "--workers: must be a whole number in 1..1024" in capsys.readouterr().err


def test_ray_missing_names_the_extra(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)      # import ray: ImportError
    assert cli.main([*GAIT, "--ray", "--quiet"]) == 2
    assert "pip install 'pcbl[ray]'" in capsys.readouterr().err


def test_workers_and_ray_exclude_each_other(capsys):
    assert cli.main([*GAIT, "--workers", "2", "--ray", "--quiet"]) == 2
    assert "--workers and --ray exclude each other" in capsys.readouterr().err


def test_default_workers_are_the_cores():
    runner = parallel.runner()
    assert runner.workers == min(parallel.cores(), parallel.WORKERS.hi)
    assert runner.backend == ("processes" if runner.workers > 1 else "inline")
    assert parallel.runner(1) == parallel.INLINE
