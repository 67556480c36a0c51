"""The cart and the empty robot: invariants a controller relies on."""
from __future__ import annotations

import dataclasses
import math

import pytest
from conftest import ROOT

from sim2d import registry
from sim2d.options import OptionError
from sim2d.robot import Robot


def run(cart, commands, slices):
    trajectory = [cart.reset(0)]
    for _ in range(slices):
        trajectory.append(cart.step(dict(commands)))
    return trajectory


def test_registry_knows_cart_and_none():
    assert {"cart", "none"} <= set(registry.names())
    spec = registry.robot_spec("cart")
    assert spec.find("sensor", "wheel", "speed").keys() == ["wheel[1].speed", "wheel[2].speed"]
    assert spec.find("motor", "force", None).type == "float"
    assert isinstance(registry.create("cart"), Robot)
    assert isinstance(registry.create("none"), Robot)


def test_sensor_keys_match_spec():
    cart = registry.create("cart")
    keys = {k for s in cart.spec.sensors for k in s.keys()}
    assert set(cart.reset(0)) == keys


def test_at_rest_without_commands():
    trajectory = run(registry.create("cart"), {}, 20)
    assert all(s["position"] == 0.0 and s["velocity"] == 0.0 for s in trajectory)
    assert not any(s["bumper"] for s in trajectory)


def test_force_moves_it_forward():
    trajectory = run(registry.create("cart"), {"force": 2.0}, 10)
    positions = [s["position"] for s in trajectory]
    assert positions[-1] > 0.1
    assert positions == sorted(positions)


def test_wheels_follow_targets_with_rate_limit():
    cart = registry.create("cart", wheel_rate=0.2)
    cart.reset(0)
    s = cart.step({"wheel[1].target": 1.0, "wheel[2].target": 1.0})
    assert s["wheel[1].speed"] == pytest.approx(0.2)
    for _ in range(10):
        s = cart.step({"wheel[1].target": 1.0, "wheel[2].target": 1.0})
    assert s["wheel[1].speed"] == pytest.approx(1.0)
    assert s["velocity"] == pytest.approx(1.0)


def test_wall_stops_it_and_sets_bumper():
    cart = registry.create("cart", length=2.0)
    trajectory = run(cart, {"force": 5.0, "wheel[1].target": 1.0}, 100)
    assert max(s["position"] for s in trajectory) <= 2.0
    assert trajectory[-1]["bumper"] is True
    assert trajectory[-1]["velocity"] == 0.0
    assert cart.summary()["bumps"] > 0


def test_backing_off_the_wall_clears_bumper():
    cart = registry.create("cart", length=1.0)
    run(cart, {"force": 5.0}, 30)
    assert cart.bumper
    for _ in range(10):
        s = cart.step({"force": -5.0})
    assert s["bumper"] is False and s["position"] < 1.0


@pytest.mark.parametrize("bad", [math.nan, math.inf, "x", None])
def test_no_nan_from_bad_commands(bad):
    trajectory = run(registry.create("cart"), {"force": bad, "wheel[2].target": bad}, 20)
    assert all(math.isfinite(v) for s in trajectory for v in s.values())


def test_same_seed_same_trajectory_with_noise():
    a = run(registry.create("cart", noise=0.05), {"force": 1.0}, 50)
    b = run(registry.create("cart", noise=0.05), {"force": 1.0}, 50)
    assert a == b
    cart = registry.create("cart", noise=0.05)
    cart.reset(1)
    assert cart.step({"force": 1.0}) != b[1]


def test_summary_fields():
    cart = registry.create("cart")
    run(cart, {"force": 1.0, "led": True}, 10)
    summary = cart.summary()
    assert summary["falls"] == 0
    assert summary["distance"] == pytest.approx(cart.position)
    assert summary["led_slices"] == 10


def test_options_from_strings_and_errors():
    assert registry.create("cart", length="3.5").options.length == 3.5
    with pytest.raises(ValueError, match="unknown cart option"):
        registry.create("cart", lenght=3)
    with pytest.raises(OptionError, match=r"cart option 'length' must be a number in "
                       r"-1000000\.\.1000000, got 'far'"):
        registry.create("cart", length="far")
    with pytest.raises(ValueError):
        registry.create("none", length=1)


def test_none_robot():
    robot = registry.create("none")
    assert robot.reset(0) == {} and robot.step({}) == {}
    assert robot.summary()["distance"] == 0.0


# ---------------------------------------------------------------- properties

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st

finite = st.floats(min_value=-50, max_value=50, allow_nan=False)
command = st.fixed_dictionaries({}, optional={
    "force": st.one_of(finite, st.just(math.nan)),
    "wheel[1].target": finite, "wheel[2].target": finite, "led": st.booleans()})


@settings(max_examples=60, deadline=None)
@given(st.lists(command, max_size=60), st.floats(min_value=0.5, max_value=20))
def test_any_commands_keep_the_cart_sane(commands, length):
    cart = registry.create("cart", length=length)
    sensors = cart.reset(0)
    for c in commands:
        sensors = cart.step(c)
        assert all(math.isfinite(v) for k, v in sensors.items() if k != "bumper")
        assert sensors["position"] <= length
        assert sensors["bumper"] == (sensors["position"] >= length)
        for i in (1, 2):
            assert abs(sensors[f"wheel[{i}].speed"]) <= 50.0 + 1e-9
    again = registry.create("cart", length=length)
    again.reset(0)
    replay = [again.step(c) for c in commands]
    assert replay[-1:] == ([sensors] if commands else [])


def test_robots_doc_lists_every_cart_option_and_signal():
    from sim2d.cart import SPEC, CartOptions

    doc = (ROOT / "docs" / "robots.md").read_text()
    for f in dataclasses.fields(CartOptions):
        default = "none" if f.default is None else str(f.default)
        assert f"| `{f.name}` | {default} |" in doc, f.name
    for kind, signals in (("sensor", SPEC.sensors), ("motor", SPEC.motors)):
        for s in signals:
            index = "[i]" if s.indices else ""
            field = f".{s.field}" if s.field else ""
            assert f"`{kind}.{s.name}{index}{field}`" in doc
