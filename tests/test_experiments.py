"""The experiment registry, the gait-speed experiment on a tiny size, and the leg
phases read from Genghis sensors (no timing assertions)."""
from __future__ import annotations

import dataclasses
from typing import ClassVar

import pytest
from conftest import tick_labels, untimed

from pcbl import experiments
from pcbl.experiments import gait_speed
from pcbl.genghis import gait
from pcbl.genghis.gait import Phase
from pcbl.genghis.phases import PhaseReader, initial_advance, leg_phases, text_diagram
from sim2d.options import Range

TINY = gait_speed.GaitSpeedParameters(postures=3, slices=60, seed=7)


@pytest.fixture(scope="module")
def tiny_report():
    return gait_speed.run(TINY)


# -- registry ---------------------------------------------------------------------

def test_registry_has_gait_speed():
    known = experiments.experiments()
    assert "gait-speed" in known
    assert known["gait-speed"].plot is gait_speed.plot
    with pytest.raises(KeyError, match="gait-speed"):
        experiments.get("no-such-experiment")


def test_register_a_new_experiment(experiment_registry):
    @dataclasses.dataclass
    class Params:
        size: int = 2
        """How many."""
        RANGES: ClassVar[dict] = {"size": Range(int, 1, 10)}

    added = experiments.register(experiments.Experiment(
        "tiny-test", "a test experiment", Params,
        run=lambda p, progress=None: {"size": p.size}, format=str))
    assert experiments.get("tiny-test") is added
    assert list(experiments.experiments()).count("tiny-test") == 1
    assert experiments.field_docs(Params) == {"size": "How many."}


def test_register_needs_a_range_for_every_number(experiment_registry):
    @dataclasses.dataclass
    class Params:
        size: int = 2

    with pytest.raises(TypeError, match="Params.size has no declared range"):
        experiments.register(experiments.Experiment(
            "unranged", "", Params, run=lambda p, progress=None: {}, format=str))
    assert "unranged" not in experiments.experiments()


def test_register_needs_a_dataclass(experiment_registry):
    with pytest.raises(TypeError):
        experiments.register(experiments.Experiment("bad", "", dict, run=dict, format=str))
    assert "bad" not in experiments.experiments()


def test_parameters_are_documented():
    docs = experiments.field_docs(gait_speed.GaitSpeedParameters)
    assert {f.name for f in dataclasses.fields(gait_speed.GaitSpeedParameters)} == set(docs)


# -- gait speed -------------------------------------------------------------------

def test_posture_seeds_are_deterministic_and_distinct():
    seeds = [gait_speed.posture_seed(3, i) for i in range(50)]
    assert seeds == [gait_speed.posture_seed(3, i) for i in range(50)]
    assert len(set(seeds)) == 50
    assert gait_speed.posture_seed(4, 0) not in seeds


def test_tiny_report_has_the_fields(tiny_report):
    names = list(gait_speed.STRATEGIES)
    assert tiny_report["experiment"] == "gait-speed"
    assert tiny_report["parameters"] == {"terrain": "flat", "postures": 3, "slices": 60,
                                         "seed": 7, "holes": 0.05,
                                         "strategies": ",".join(names)}
    assert list(tiny_report["summary"]) == names
    for stats in tiny_report["summary"].values():
        assert set(stats) >= {"mean", "std", "min", "max", "runs", "falls"}
        assert stats["runs"] == 3 and stats["min"] <= stats["mean"] <= stats["max"]
    assert len(tiny_report["runs"]) == 3
    for run in tiny_report["runs"]:
        assert run["ccn"] == gait.ccn(run["state"])
        assert 1 <= run["ccn"] <= 5           # the position rule is always consistent
        for name in names:
            assert run[name]["speed"] == pytest.approx(run[name]["distance"] / 60, abs=1e-5)
    assert sum(g["postures"] for g in tiny_report["by_ccn"].values()) == 3
    assert set(tiny_report["comparison"]) == {"tokens", "tokens_no_ccn"}


def test_the_robot_walks_forward(tiny_report):
    assert all(s["mean"] > 0 for s in tiny_report["summary"].values())


@pytest.mark.slow
def test_same_seed_same_numbers(tiny_report):
    again = gait_speed.run(TINY)
    assert untimed(again) == untimed(tiny_report)


def test_strategies_meet_the_same_postures_and_terrain():
    from sim2d import registry

    seed = gait_speed.posture_seed(0, 1)
    a = registry.create("genghis", terrain="abrupt", seed=seed)
    b = registry.create("genghis", terrain="abrupt", seed=seed)
    assert a.reset(seed) == b.reset(seed)
    points = [(x, y) for x in range(-300, 3000, 37) for y in (-130, 0, 130)]
    assert [a.terrain.height(*p) for p in points] == [b.terrain.height(*p) for p in points]
    other = registry.create("genghis", terrain="abrupt", seed=gait_speed.posture_seed(0, 2))
    assert [other.terrain.height(*p) for p in points] != [a.terrain.height(*p) for p in points]


def test_one_strategy_and_progress():
    lines = []
    params = gait_speed.GaitSpeedParameters(postures=2, slices=10, strategies="tripod")
    report = gait_speed.run(params, progress=lines.append)
    assert list(report["summary"]) == ["tripod"] and report["comparison"] == {}
    assert lines == ["gait-speed flat: posture 1/2", "gait-speed flat: posture 2/2"]


@pytest.mark.parametrize("change", [{"terrain": "mud"}, {"strategies": "wave"},
                                    {"postures": 0}, {"slices": 0}, {"strategies": ""},
                                    {"holes": 1.0}, {"holes": -0.1},
                                    {"holes": 0.1, "terrain": "flat"}])
def test_bad_parameters(change):
    with pytest.raises(ValueError):
        gait_speed.check(dataclasses.replace(gait_speed.GaitSpeedParameters(), **change))


def test_holes_are_in_the_abrupt_ground_of_every_strategy():
    # The same posture seed on abrupt ground with and without holes: the holes make
    # the feet search for footholds, and the report says which ground it ran on.
    params = gait_speed.GaitSpeedParameters(terrain="abrupt", postures=1, slices=150,
                                            seed=3, strategies="tripod", holes=0.3)
    report = gait_speed.run(params)
    plain = gait_speed.run(dataclasses.replace(params, holes=0.0))
    assert report["runs"][0]["tripod"]["speed"] != plain["runs"][0]["tripod"]["speed"]
    assert "abrupt terrain (30% holes)" in gait_speed.format_report(report)
    assert "abrupt terrain (heights only, no holes)" in gait_speed.format_report(plain)


def test_the_default_holes_are_the_simulators():
    from sim2d.genghis import GenghisOptions

    assert gait_speed.GaitSpeedParameters().holes == GenghisOptions().hole_fraction > 0


def test_plot_draws_the_speed_of_every_strategy(tiny_report, tmp_path, saved_figures):
    out = gait_speed.plot(tiny_report, str(tmp_path / "speed.png"))
    (axes,) = saved_figures[out].axes
    names = list(gait_speed.STRATEGIES)
    assert tick_labels(axes.get_xticklabels()) == [
        "tripod gait", "token gait", "token gait, no CCN adjustment"]      # words, not keys
    assert [bar.get_height() for bar in axes.patches] == pytest.approx(
        [tiny_report["summary"][name]["mean"] for name in names], abs=1e-3)
    dots = [line for line in axes.lines if line.get_marker() == "."]
    assert [list(d.get_ydata()) for d in dots] == [
        [run[name]["speed"] for run in tiny_report["runs"]] for name in names]
    assert axes.get_title() == ("Average speed on flat terrain (Figure 3.31): 3 postures x "
                                "60 slices")


def test_format_report(tiny_report):
    text = gait_speed.format_report(tiny_report)
    assert "tripod" in text and "tokens_no_ccn" in text and "CCN" in text


# -- leg phases -------------------------------------------------------------------

def _sensors(**legs) -> dict:
    """Sensors of six legs on the ground at x 0, z -80, with changes for some legs:
    ``leg3=dict(contact=False, z=-40)``."""
    out = {}
    for leg in range(1, 7):
        values = {"x": 0.0, "z": -80.0, "contact": True, "collision": False}
        values.update(legs.get(f"leg{leg}", {}))
        out.update({f"leg[{leg}].{k}": v for k, v in values.items()})
    return out


def test_phases_of_a_scripted_step_with_a_retract():
    air = {"contact": False}
    history = [
        _sensors(),
        _sensors(leg1=dict(air, x=25.0, z=-40.0)),                 # lift and advance
        _sensors(leg1=dict(air, x=25.0, z=-48.0)),                 # descend
        _sensors(leg1=dict(air, x=25.0, z=-56.0, collision=True)),  # hits a step edge
        _sensors(leg1=dict(air, x=17.0, z=-31.0)),                 # retract: back, up
        _sensors(leg1=dict(air, x=25.0, z=-31.0)),                 # steps again higher
        _sensors(leg1=dict(air, x=25.0, z=-39.0)),                 # descends
        _sensors(leg1=dict(air, x=25.0, z=-39.0)),                 # waits, no contact
        _sensors(leg1={"x": 25.0, "z": -47.0}),                      # ground
    ]
    phases = leg_phases(history)
    assert len(phases) == len(history) - 1
    assert [p[1] for p in phases] == [Phase.STEP, Phase.DESCENT, Phase.RETRACT,
                                      Phase.RETRACT, Phase.RETRACT, Phase.DESCENT,
                                      Phase.DESCENT, Phase.STANCE]
    assert all(p[leg] is Phase.STANCE for p in phases for leg in range(2, 7))
    assert text_diagram(phases).splitlines()[-1] == "leg 1  SdRRRdd."


def test_a_new_step_after_landing_is_a_step_again():
    reader = PhaseReader(_sensors())
    assert reader.read(_sensors(leg2={"contact": False, "collision": True}))[2] is Phase.RETRACT
    assert reader.read(_sensors())[2] is Phase.STANCE
    assert reader.read(_sensors(leg2={"contact": False, "z": -40.0}))[2] is Phase.STEP


def test_a_missed_contact_reading_is_a_descent_not_a_step():
    """Mark C of Figure 3.24: a grounded foot reads no contact while the posture
    balances move it a little (up 3, back 8): gray, not a step."""
    reader = PhaseReader(_sensors())
    phase = reader.read(_sensors(leg4={"contact": False, "x": -8.0, "z": -77.0}))[4]
    assert phase is Phase.DESCENT


def test_phases_of_the_scripted_tripod_gait_on_the_simulator():
    from sim2d import genghis

    robot = genghis.create(posture="neutral")
    history = [robot.reset(0)]
    script = genghis.tripod_script()
    for k in range(3 * len(script)):
        history.append(robot.step(script[k % len(script)]))
    phases = leg_phases(history)
    starts = gait.step_starts(phases)
    assert [legs for _, legs in starts[:2]] == [frozenset({1, 4, 5}), frozenset({2, 3, 6})]
    for record in phases:                                       # rule 3.1
        assert gait.rule_3_1_holds(leg for leg, p in record.items() if p in gait.UP_PHASES)
    assert {p for record in phases for p in record.values()} >= {
        Phase.STEP, Phase.DESCENT, Phase.STANCE}


def test_initial_advance_feeds_the_token_assignment():
    sensors = _sensors(leg1={"x": -30.0}, leg2={"x": 10.0}, leg3={"x": 20.0},
                       leg4={"x": -5.0}, leg5={"x": 0.5}, leg6={"x": 40.0})
    advance = initial_advance(sensors)
    assert advance == {1: -30.0, 2: 10.0, 3: 20.0, 4: -5.0, 5: 0.5, 6: 40.0}
    assert gait_speed.initial_state(sensors) == gait.tokens_from_positions(advance)
