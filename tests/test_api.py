"""The embedding API (pcbl.load / loads, Program.bind, Session)."""
from __future__ import annotations

import pytest
from conftest import CONTROLLERS

import pcbl
from sim2d.robot import RobotSpec, Signal

FOLLOW = CONTROLLERS / "examples" / "cart_follow.pcbl"



COUNTER = """\
behavior Counter {
  input bump: int = 0
  output out: int
  register n: int = 0
  whenever true { n = n + 1 }
  whenever received(bump) { n = n + bump; log "bumped", bump }
  whenever n % 5 == 0 { out <- n }
}

behavior Listener {
  input heard: int = -1
  register last: int = -1
  whenever received(heard) { last = heard }
}

connect Counter.out -> Listener.heard
"""


class Lamp:
    """A user's own robot: one switch, one lamp; counts how long the lamp was on."""

    spec = RobotSpec("lamp", sensors=(Signal("switch", "bool"),), motors=(Signal("light", "bool"),))

    def __init__(self):
        self.reset(0)

    def reset(self, seed):
        self.t, self.lit = 0, 0
        return {"switch": False}

    def step(self, commands):
        self.t += 1
        self.lit += bool(commands.get("light", False))
        return {"switch": self.t % 4 >= 2}

    def summary(self):
        return {"distance": 0.0, "falls": 0, "lit": self.lit}


LAMP_PROGRAM = """\
robot lamp
behavior Follow {
  output light: bool
  whenever true { light <- sensor.switch }
}
connect Follow.light -> motor.light
"""


def test_loads_and_run_without_robot():
    program = pcbl.loads(COUNTER)
    assert program.robot_name is None
    assert program.instances == ["Counter", "Listener"]
    session = program.bind(None, log=None)
    session.run(12)
    assert session.slice == 12
    assert session.register("Counter", "n") == 12
    assert session.register("Listener", "last") == 10     # sent in slice 9, heard in 10
    assert session.faults == [] and session.stopped == set()


def test_step_and_set_register():
    session = pcbl.loads(COUNTER).bind(None, log=None)
    session.step()
    assert session.slice == 1 and session.register("Counter", "n") == 1
    session.set_register("Counter", "n", 100)
    session.step()
    assert session.register("Counter", "n") == 101


def test_inject_delivers_next_slice_and_logs_are_kept():
    session = pcbl.loads(COUNTER).bind(None, log=None)
    session.run(2)
    assert session.input("Counter", "bump") == 0
    session.inject("Counter", "bump", 7)
    session.step()
    assert session.input("Counter", "bump") == 7
    assert session.register("Counter", "n") == 3 + 7
    assert session.logs == ["t=2 Counter: bumped 7"]


def test_log_callback_receives_lines():
    seen = []
    session = pcbl.loads(COUNTER).bind(None, log=seen.append)
    session.inject("Counter", "bump", 1)
    session.run(2)
    assert seen == session.logs and len(seen) == 1


def test_load_from_path_binds_the_declared_robot():
    program = pcbl.load(FOLLOW)
    assert program.robot_name == "cart" and program.path == str(FOLLOW)
    session = program.bind(log=None)
    session.run(100)
    assert session.robot.spec.name == "cart"
    assert session.sensors["position"] > 1.0
    assert "force" in session.commands
    assert session.summary()["distance"] > 1.0


def test_bind_simulator_by_name_with_options():
    session = pcbl.load(FOLLOW).bind("cart", length=1.5, log=None)
    session.run(150)
    assert session.sensors["position"] <= 1.5


def test_bind_errors():
    program = pcbl.load(FOLLOW)
    with pytest.raises(ValueError, match="unknown simulator"):
        program.bind("warp")
    with pytest.raises(ValueError, match="unknown cart option"):
        program.bind("cart", lenght=2)
    with pytest.raises(TypeError, match="not a robot"):
        program.bind(object())


def test_own_robot_object():
    lamp = Lamp()
    program = pcbl.loads(LAMP_PROGRAM, robots=[Lamp.spec])
    session = program.bind(lamp, log=None)
    session.run(8)
    assert lamp.lit > 0
    assert session.summary()["lit"] == lamp.lit


def test_register_robot_makes_the_name_known(robot_registry):
    from sim2d import registry

    with pytest.raises(pcbl.PCBLError, match="lamp"):
        pcbl.loads(LAMP_PROGRAM)                          # not known yet
    pcbl.register_robot(Lamp.spec, lambda: Lamp())
    assert robot_registry["lamp"][0] is Lamp.spec and "lamp" in registry.names()
    session = pcbl.loads(LAMP_PROGRAM).bind(log=None)    # the declared robot, built by name
    session.run(4)
    assert isinstance(session.robot, Lamp)
    assert session.summary()["lit"] == 2                  # the light followed the switch


def test_native_functions():
    text = """\
behavior Scaled {
  register y: float = 0.0
  whenever true { y = triple(slice) + 0.5 }
}
"""
    calls = []

    def triple(x):
        calls.append(x)
        return 3.0 * x

    session = pcbl.loads(text, natives={"triple": triple}).bind(None, log=None)
    session.run(3)
    assert session.register("Scaled", "y") == 6.5
    assert calls == [0, 1, 2]


def test_unknown_native_is_a_checker_error():
    with pytest.raises(pcbl.PCBLError) as info:
        pcbl.loads("behavior A { register y: float = 0.0\n whenever true { y = triple(1) } }\n")
    assert "triple" in info.value.render()


def test_program_errors_carry_all_diagnostics():
    text = "behavior A {\n  whenever true { a = 1 }\n  whenever true { b = 2 }\n}\n"
    with pytest.raises(pcbl.PCBLError) as info:
        pcbl.loads(text, path="two.pcbl")
    errors = [d for d in info.value.diagnostics if d.is_error]
    assert [d.span.line for d in errors] == [2, 3]
    assert "two.pcbl:2:" in info.value.render()


def test_runtime_fault_stops_only_that_instance():
    text = """\
behavior Bad {
  register r: float = 0.0
  whenever slice == 1 { r = 1 / (slice - 1) }
}
behavior Good {
  register n: int = 0
  whenever true { n = n + 1 }
}
"""
    session = pcbl.loads(text, path="fault.pcbl").bind(None, log=None)
    session.run(5)
    assert [f.instance for f in session.faults] == ["Bad"]
    assert session.stopped == {"Bad"}
    assert session.register("Good", "n") == 5
    rendered = session.render_fault(session.faults[0])
    assert rendered.startswith("fault.pcbl:3:") and "runtime error" in rendered


def test_strict_raises_the_fault():
    text = "behavior Bad {\n  register r: float = 0.0\n  whenever true { r = 1 / slice }\n}\n"
    session = pcbl.loads(text).bind(None, log=None, strict=True)
    with pytest.raises(pcbl.RuntimeFault):
        session.run(3)


def test_tracer_gets_one_record_per_slice():
    records = []

    class Tracer:
        def on_slice(self, record):
            records.append(record)

    pcbl.loads(COUNTER).bind(None, log=None, tracer=Tracer()).run(6)
    assert len(records) == 6


def test_same_seed_same_run():
    def run(seed):
        session = pcbl.load(FOLLOW).bind("cart", noise=0.05, seed=seed, log=None)
        session.run(50)
        return session.sensors

    assert run(1) == run(1)
    assert run(1) != run(2)


def test_declared_robot_without_a_simulator_needs_an_object():
    program = pcbl.loads(LAMP_PROGRAM.replace("lamp", "lamp2"),
                         robots=[RobotSpec("lamp2", sensors=Lamp.spec.sensors,
                                           motors=Lamp.spec.motors)])
    with pytest.raises(ValueError, match="has no simulator"):
        program.bind()
    with pytest.raises(ValueError, match="no robot to pass them to"):
        program.bind(None, length=3)


def test_upto_keeps_the_lower_layers():
    program = pcbl.load(CONTROLLERS / "examples" / "cart_bumper.pcbl")
    assert program.layers == ["cruise", "avoid"]
    lower = program.upto("cruise")
    assert lower.instances == ["Cruise"] and lower.layers == ["cruise"]
    assert all(c.source == "Cruise" for c in lower.linked.channels)
    assert program.upto("avoid").instances == program.instances
    with pytest.raises(ValueError, match="unknown layer `nope`"):
        program.upto("nope")


def test_a_failing_native_is_a_fault_of_its_instance():
    def broken(x):
        raise RuntimeError("sensor offline")

    text = ("behavior Caller {\n  register y: float = 0.0\n"
            "  whenever slice == 1 { y = broken(1) }\n}\n"
            "behavior Other {\n  register n: int = 0\n  whenever true { n = n + 1 }\n}\n")
    session = pcbl.loads(text, path="native.pcbl", natives={"broken": broken}).bind(None, log=None)
    session.run(4)
    assert [(f.instance, f.message) for f in session.faults] == [
        ("Caller", "native function broken failed: sensor offline")]
    assert session.faults[0].span.line == 3
    assert session.register("Other", "n") == 4
