"""Arguments (issue 10, class 8): every option of every command, experiment and
simulator has a declared valid range (:mod:`sim2d.options`), checked before any work
starts; a value outside it -- NaN, an infinity, a negative count, a number of
thousands of digits, a float where a whole number is meant, a huge size -- is bad
usage (exit 2) with a message naming the option, the value and the range."""
from __future__ import annotations

import dataclasses
import re

import pytest
from conftest import ROOT

from pcbl import experiments
from pcbl.cli import commands as cli
from pcbl.cli.usage import UsageError
from pcbl.core.limits import MAX_RECORDED_SLICES, MAX_SLICES, MAX_SOURCE_BYTES
from sim2d import cart, genghis, registry
from sim2d.options import SEED, OptionError, Range, ranges

FOLLOW = str(ROOT / "controllers" / "examples" / "cart_follow.pcbl")
GENGHIS = str(ROOT / "controllers" / "genghis" / "genghis.pcbl")
LEARNER = str(ROOT / "controllers" / "genghis" / "learned_gait.pcbl")
DIGITS = "9" * 4000


# -- the ranges -----------------------------------------------------------------------

@pytest.mark.parametrize("valid, value", [
    (Range(int, 0, 10), "-1"), (Range(int, 0, 10), "11"), (Range(int, 0, 10), "1.0"),
    (Range(int, 0, 10), 1.0), (Range(int, 0, 10), True), (Range(int, 0, 10), DIGITS),
    (Range(int, 0, 10), "٣"), (Range(float, 0, 1), "nan"), (Range(float, 0, 1), float("nan")),
    (Range(float, -1, 1), "-inf"), (Range(float, 0, 1), DIGITS), (Range(float, 0, 1), 10 ** 400),
    (Range(float, above=0, hi=1), 0), (Range(str, choices=("a",)), "b"), (Range(bool), "maybe"),
])
def test_a_value_outside_its_range_is_refused(valid, value):
    with pytest.raises(ValueError, match=f"must be {valid.describe()}, got"):
        valid.convert(value)


@pytest.mark.parametrize("valid, value, expected", [
    (Range(int, 0, 10), " 7", 7), (Range(float, 0, 1), "0.5", 0.5), (Range(float, 0, 1), 1, 1.0),
    (Range(bool), "off", False), (SEED, str(2 ** 63 - 1), 2 ** 63 - 1),
])
def test_a_value_inside_its_range_is_converted(valid, value, expected):
    assert valid.convert(value) == expected and type(valid.convert(value)) is type(expected)


def test_ranges_describe_themselves():
    assert Range(int, 1, 10).describe() == "a whole number in 1..10"
    assert Range(float, above=0.0, hi=1e4).describe() == "a number > 0 and <= 10000"
    assert Range(float, 0.0, 0.05).describe() == "a number in 0..0.05"
    assert Range(str, choices=("left", "right")).describe() == "one of left, right"


def test_a_long_value_is_cut_in_the_message():
    with pytest.raises(ValueError) as info:
        Range(int, 0, 10).convert(DIGITS)
    assert len(str(info.value)) < 150 and "(4000 characters)" in str(info.value)


# -- simulator options (--option KEY=VALUE) -----------------------------------------

SIMULATOR_OPTIONS = [(name, option, valid)
                     for name, options in (("cart", cart.CartOptions),
                                           ("genghis", genghis.GenghisOptions))
                     for option, valid in ranges(options).items()]


@pytest.mark.parametrize("sim, option, valid", SIMULATOR_OPTIONS,
                         ids=[f"{s}-{o}" for s, o, _ in SIMULATOR_OPTIONS])
def test_every_simulator_option_has_a_range_that_refuses_bad_values(sim, option, valid):
    bad = ["nan", "inf", DIGITS] if valid.kind in (int, float) else ["maybe"]
    if valid.hi is not None:
        bad.append(str(valid.hi * 2 + 1))
    if valid.kind is str and valid.choices:
        bad = ["mud"]
    for value in bad:
        with pytest.raises(OptionError, match=f"{sim} option '{option}' must be "):
            registry.create(sim, **{option: value})


def test_the_empty_robot_takes_no_options():
    with pytest.raises(OptionError, match="takes no options"):
        registry.create("none", length=1)


def test_parse_option_leaves_what_is_no_finite_number_as_text():
    many = "9" * 5000                  # past int()'s 4,300 digits: no ValueError of its own
    assert cli.parse_option(f"length={many}") == ("length", many)
    assert cli.parse_option("length=nan") == ("length", "nan")
    assert cli.parse_option("length=1e999") == ("length", "1e999")
    assert cli.parse_option("length=2.5") == ("length", 2.5)


# -- the command line ---------------------------------------------------------------

@pytest.mark.parametrize("argv, message", [
    (["run", FOLLOW, "--seed", "-1"], "--seed: must be a whole number in 0..9223372036854775807, got '-1'"),
    (["run", FOLLOW, "--seed", str(2 ** 63)], "--seed: must be a whole number"),
    (["run", FOLLOW, "--slices", "1e3"], "--slices: must be a whole number in 0..1000000"),
    (["run", FOLLOW, "--slices", str(MAX_SLICES + 1)], "--slices: must be a whole number in 0..1000000"),
    (["run", FOLLOW, "--option", f"length={DIGITS}"], "cart option 'length' must be a number in"),
    (["run", FOLLOW, "--option", "length=nan"], "cart option 'length' must be a number in -1000000..1000000, got 'nan'"),
    (["run", FOLLOW, "--option", "seed=2.5"], "cart option 'seed' must be a whole number"),
    (["run", FOLLOW, "--option", "=3"], "--option needs KEY=VALUE"),
    (["run", GENGHIS, "--option", "height=nan"], "genghis option 'height' must be a number > 0"),
    (["run", GENGHIS, "--terrain", "lava"], "genghis option 'terrain' must be one of"),
    (["run", FOLLOW, "--sim", "warp"], "unknown simulator 'warp'"),
    (["run", GENGHIS, "--scenario", "abrupt", "--slices", "10000"],
     f"10000 slices of 20 runs are more than the {MAX_RECORDED_SLICES}"),
    (["run", GENGHIS, "--scenario", "inversion", "--seed", "-5"], "--seed: must be"),
    (["learn", LEARNER, "--out", "l.pcbl", "--seed", "-1"], "--seed: must be"),
    (["learn", LEARNER, "--out", "l.pcbl", "--slices", "-1"], "--slices: must be"),
    (["bench", "sim", "--repeat", "0"], "--repeat: must be a whole number in 1..1000"),
    (["bench", "sim", "--slices", DIGITS], "--slices: must be a whole number"),
    (["bench", "compile", "--rules", "100000"], "--rules: must be a whole number in 1..7000"),
    (["experiment", "gait-incompatible", "--gamma", "nan"], "--gamma: must be a number in 0..1, got 'nan'"),
    (["experiment", "gait-incompatible", "--mu", "1000000000"], "--mu: must be a whole number in 1..1000000"),
    (["experiment", "gait-irrelevant", "--irrelevant", "100000"], "--irrelevant: must be a whole number in 0..100"),
    (["experiment", "free-gait", "--heading-every", "-1"], "--heading-every: must be a whole number in 0.."),
    (["experiment", "gait-incompatible", "--runs", "2.5"], "--runs: must be a whole number"),
    (["experiment", "gait-incompatible", "--evaluation", "fast"], "--evaluation: must be one of brute, tree"),
    (["experiment", "gait-incompatible", "--final", "5000"], "final must be in 1..slices (4000)"),
    (["experiment", "q-exploration", "--explorations", "0.1,nan"], "explorations must be in 0..1"),
    (["experiment", "gait-speed", "--holes", "1"], "not 1"),
    (["experiment", "tree-vs-brute", "--void-motors", "13"], "--void-motors: must be a whole number in 0..12"),
    (["experiment", "landmarks", "--late-first", "60"], "--late-first must be in 1..50"),
])
def test_a_bad_argument_is_bad_usage_with_its_range(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == cli.USAGE
    err = capsys.readouterr().err
    assert message in err, err
    assert "internal error" not in err and "Traceback" not in err


def test_plotting_more_slices_than_can_be_kept_is_refused(capsys):
    pytest.importorskip("matplotlib")
    assert cli.main(["run", FOLLOW, "--slices", str(MAX_RECORDED_SLICES + 1),
                     "--plot", "p.png"]) == cli.USAGE
    assert "--plot keeps every slice in memory" in capsys.readouterr().err


EXPERIMENT_OPTIONS = [(name, f.name, ranges(e.parameters)[f.name])
                      for name, e in experiments.experiments().items()
                      for f in dataclasses.fields(e.parameters)]


@pytest.fixture(scope="module")
def parser():
    return cli.build_parser()


@pytest.mark.parametrize("name, field, valid", EXPERIMENT_OPTIONS,
                         ids=[f"{n}-{f}" for n, f, _ in EXPERIMENT_OPTIONS])
def test_every_experiment_number_refuses_nan_and_huge_values(name, field, valid, parser):
    if valid.kind not in (int, float):
        return
    assert valid.lo is not None or valid.above is not None
    assert valid.hi is not None                       # every number is bounded
    option = experiments.option_name(field)
    for value in ("nan", "inf", DIGITS, str(valid.hi * 2 + 1)):
        with pytest.raises(UsageError, match=f"{option}: must be {re.escape(valid.describe())}"):
            parser.parse_args(["experiment", name, option, value])


def test_the_help_gives_each_range(capsys):
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["experiment", "gait-incompatible", "--help"])
    assert "a number in 0..1" in " ".join(capsys.readouterr().out.split())


@pytest.mark.slow
def test_the_largest_generated_learner_fits_a_pcbl_file():
    from pcbl.experiments import compile_bench

    assert len(compile_bench.learner_program(cli.RULES.hi).encode()) <= MAX_SOURCE_BYTES


def test_gait_task_options_are_checked():
    from pcbl.genghis.gait_task import GaitLearning, GaitLearningConfig

    with pytest.raises(OptionError, match="'heading_min' must be a number in 0..1, got nan"):
        GaitLearning(GaitLearningConfig(heading_min=float("nan")))


def test_landmark_task_options_are_checked():
    from sim2d.landmarks import LandmarkConfig, LandmarkNavigation

    with pytest.raises(OptionError, match="'max_steps' must be a whole number in 1.."):
        LandmarkNavigation(LandmarkConfig(max_steps=0))
