"""The slice semantics of docs/language.md section 7, one test per rule.

Programs are checked from source text, lowered, generated and run with no robot (or
a tiny fake robot defined here); what the program observes is read back through
``log`` lines, the runtime API and the trace records.
"""
from __future__ import annotations

import io

import pytest
from conftest import compile_text as build

from pcbl.core.source import RuntimeFault
from pcbl.runtime.scheduler import Runtime
from pcbl.runtime.trace import JsonlTracer, ListTracer
from sim2d.robot import RobotSpec, Signal


def run(text: str, slices: int, robot=None, robots=None, **options):
    """(runtime, trace records, log lines) after ``slices`` slices."""
    lines: list[str] = []
    tracer = ListTracer()
    rt = Runtime(build(text, robots=robots), robot, tracer=tracer, log=lines.append, **options)
    rt.run(slices)
    return rt, tracer.records, lines


def logs_of(lines: list[str], instance: str) -> list[str]:
    return [ln for ln in lines if f" {instance}: " in ln]


def test_priority_higher_wins_and_lower_loses_in_trace():
    rt, records, lines = run("""
        behavior A {
          output o: int
          whenever true { o <- 1 }
        }
        behavior B {
          output o: int
          whenever true { o <- 2 }
        }
        behavior C {
          input x: int = 0
          whenever true { log x }
        }
        connect A.o -> C.x priority 2
        connect B.o -> C.x priority 1
        """, 3)
    assert lines == ["t=0 C: 0", "t=1 C: 1", "t=2 C: 1"]
    assert records[1]["delivered"] == [
        {"from": "A.o", "to": "C.x", "priority": 2, "won": True, "value": 1, "wire": 0,
         "at": "t.pcbl:14"},
        {"from": "B.o", "to": "C.x", "priority": 1, "won": False, "value": 2, "wire": 1,
         "at": "t.pcbl:15", "reason": "priority", "by": 0},
    ]


def test_suppress_blocks_lower_priorities_for_n_slices_even_while_silent():
    _, records, lines = run("""
        behavior S {
          output o: int
          on start { o <- 9 }
        }
        behavior L {
          output o: int
          whenever true { o <- slice }
        }
        behavior C {
          input x: int = 100
          whenever true { log x, received(x) }
        }
        connect S.o -> C.x priority 2 suppress for 3
        connect L.o -> C.x priority 1
        """, 6)
    # S delivers in slice 1; L is blocked in 1, 2, 3; L's send of slice 3 arrives in 4.
    assert lines == ["t=0 C: 100 false", "t=1 C: 9 true", "t=2 C: 9 false",
                     "t=3 C: 9 false", "t=4 C: 3 true", "t=5 C: 4 true"]
    lost = [d for d in records[2]["delivered"] if d["from"] == "L.o"]
    assert lost == [{"from": "L.o", "to": "C.x", "priority": 1, "won": False, "value": 1,
                     "wire": 1, "at": "t.pcbl:15", "reason": "suppressed", "by": 0,
                     "since": 1, "until": 3}]


def test_inhibit_drops_sends_for_n_slices_from_the_inhibitors_slice():
    _, records, lines = run("""
        behavior Y {
          output busy: bool
          whenever slice == 2 { busy <- true }
        }
        behavior X {
          output o: int
          whenever true { o <- slice }
        }
        behavior C {
          input x: int = 100
          whenever true { log x, received(x) }
        }
        connect X.o -> C.x
        inhibit X.o by Y.busy for 2
        """, 6)
    # X's sends of slices 2 (same slice as Y) and 3 are dropped.
    assert lines == ["t=0 C: 100 false", "t=1 C: 0 true", "t=2 C: 1 true",
                     "t=3 C: 1 false", "t=4 C: 1 false", "t=5 C: 4 true"]
    assert records[3]["delivered"] == [
        {"from": "X.o", "to": "C.x", "priority": 0, "won": False, "value": 2, "wire": 0,
         "at": "t.pcbl:14", "reason": "inhibited", "by": "Y.busy", "since": 2, "until": 3}]


@pytest.mark.parametrize("mode, type_, values, expected", [
    ("last", "int", ("3", "5", "4"), "5"),   # P2's wire is declared last
    ("sum", "int", ("3", "5", "4"), "12"),
    ("min", "int", ("3", "5", "4"), "3"),
    ("max", "int", ("3", "5", "4"), "5"),
    ("any", "bool", ("false", "true", "false"), "true"),
    ("all", "bool", ("true", "false", "true"), "false"),
])
def test_combine_modes_merge_survivors_of_one_priority(mode, type_, values, expected):
    senders = "".join(f"""
        behavior P{i + 1} {{
          output o: {type_}
          whenever true {{ o <- {v} }}
        }}""" for i, v in enumerate(values))
    _, _, lines = run(senders + f"""
        behavior C {{
          input x: {type_} combine {mode}
          whenever slice == 1 {{ log x }}
        }}
        connect P3.o -> C.x priority 1
        connect P1.o -> C.x priority 1
        connect P2.o -> C.x priority 1
        """, 2)
    assert lines == [f"t=1 C: {expected}"]


def test_received_exactly_in_the_delivery_slice_one_slice_per_hop():
    _, _, lines = run("""
        behavior A {
          output o: int
          on start { o <- 7 }
        }
        behavior B {
          input x: int
          output o: int
          whenever true { log received(x) }
          whenever received(x) { o <- x }
        }
        behavior C {
          input x: int
          whenever received(x) { log "got", x }
        }
        connect A.o -> B.x
        connect B.o -> C.x
        """, 4)
    assert lines == ["t=0 B: false", "t=1 B: true", "t=2 B: false", "t=2 C: got 7",
                     "t=3 B: false"]


def test_inputs_start_at_default_and_keep_the_last_delivered_value():
    rt, _, lines = run("""
        behavior A {
          output o: int
          whenever slice == 1 { o <- 42 }
        }
        behavior C {
          input x: int = 5
          input f: float
          input v: vec2
          input s: str
          input b: bool
          whenever true { log x, f, v, b }
        }
        connect A.o -> C.x
        """, 5)
    assert lines == ["t=0 C: 5 0.0 vec(0.0, 0.0) false", "t=1 C: 5 0.0 vec(0.0, 0.0) false",
                     "t=2 C: 42 0.0 vec(0.0, 0.0) false", "t=3 C: 42 0.0 vec(0.0, 0.0) false",
                     "t=4 C: 42 0.0 vec(0.0, 0.0) false"]
    assert rt.input("C", "x") == 42 and rt.input("C", "s") == ""


def test_timer_expired_at_s_plus_n_running_between_and_stop_cancels():
    _, _, lines = run("""
        behavior T {
          timer tm
          on start { start tm 3 }
          whenever true { log expired(tm), running(tm) }
        }
        behavior U {
          timer tm
          on start { start tm 3 }
          whenever slice == 1 { stop tm }
          whenever true { log expired(tm), running(tm) }
        }
        """, 5)
    assert logs_of(lines, "T") == ["t=0 T: false false", "t=1 T: false true",
                                   "t=2 T: false true", "t=3 T: true false",
                                   "t=4 T: false false"]
    assert logs_of(lines, "U") == ["t=0 U: false false"] + \
        [f"t={t} U: false false" for t in range(1, 5)]


def test_wait_n_resumes_n_slices_later():
    _, _, lines = run("""
        behavior W {
          whenever true { log "a"; wait 3; log "b" }
        }
        """, 8)
    assert lines == ["t=0 W: a", "t=3 W: b", "t=4 W: a", "t=7 W: b"]


def test_wait_until_always_gives_up_the_slice_and_tests_when_the_rule_runs():
    _, _, lines = run("""
        behavior W {
          register flag: bool = false
          whenever true { wait until true; log "yielded" }
          whenever slice == 3 { flag = true }
          whenever slice == 0 { wait until flag; log "resumed" }
        }
        """, 5)
    # 'yielded' each second slice; 'resumed' in slice 3 because the setter runs first.
    assert lines == ["t=1 W: yielded", "t=3 W: yielded", "t=3 W: resumed"]


def test_rule_tests_its_condition_again_from_the_next_slice():
    _, _, lines = run("""
        behavior R {
          whenever true { log "go"; wait 1 }
        }
        """, 6)
    # The body completes in slices 1, 3, 5 and the condition is tested again after.
    assert lines == ["t=0 R: go", "t=2 R: go", "t=4 R: go"]


def test_one_activation_at_a_time():
    _, _, lines = run("""
        behavior A {
          output o: int
          whenever true { o <- slice }
        }
        behavior R {
          input x: int
          whenever received(x) { log "start", x; wait 2; log "end" }
        }
        connect A.o -> R.x
        """, 7)
    assert lines == ["t=1 R: start 0", "t=3 R: end", "t=4 R: start 3", "t=6 R: end"]


def test_monostable_active_for_n_slices_and_retrigger_restarts():
    _, _, lines = run("""
        behavior M {
          monostable m for 3
          whenever slice == 1 or slice == 3 { trigger m }
          whenever true { log active(m) }
        }
        """, 8)
    assert lines == ["t=0 M: false"] + [f"t={t} M: true" for t in range(1, 6)] + \
        ["t=6 M: false", "t=7 M: false"]


def test_on_start_runs_in_slice_0_before_the_rules():
    _, _, lines = run("""
        behavior S {
          register r: int = 0
          whenever true { log "rule", r }
          on start { r = 7; log "start" }
        }
        """, 2)
    assert lines == ["t=0 S: start", "t=0 S: rule 7", "t=1 S: rule 7"]


def test_every_n_runs_in_slices_0_n_2n():
    _, _, lines = run("""
        behavior E {
          every 3 { log "e" }
        }
        """, 10)
    assert lines == ["t=0 E: e", "t=3 E: e", "t=6 E: e", "t=9 E: e"]


def test_register_writes_are_immediate_sends_are_buffered():
    _, _, lines = run("""
        behavior A {
          output o: int
          register r: int = 0
          whenever true { r = slice + 1; o <- r }
          whenever true { log "r", r }
        }
        behavior B {
          input x: int = 0
          whenever true { log "x", x }
        }
        connect A.o -> B.x
        """, 2)
    assert lines == ["t=0 A: r 1", "t=0 B: x 0", "t=1 A: r 2", "t=1 B: x 1"]


def test_shared_writes_are_seen_next_slice_later_instance_wins():
    rt, records, lines = run("""
        shared s: int = 0
        behavior A {
          whenever true { s = slice + 10; log s }
        }
        behavior B {
          whenever true { s = slice + 20; log s }
        }
        behavior C {
          whenever true { log s }
        }
        """, 2)
    assert lines == ["t=0 A: 0", "t=0 B: 0", "t=0 C: 0", "t=1 A: 20", "t=1 B: 20",
                     "t=1 C: 20"]
    assert rt.shared("s") == 21
    assert records[0]["shared"] == {"s": 20}


class FakeRobot:
    """A point on a line: sensor ``pos`` is the sum of the ``force`` commands so far."""

    spec = RobotSpec("fake", sensors=(Signal("pos", "float"),),
                     motors=(Signal("force", "float"),))

    def __init__(self):
        self.received: list[dict] = []
        self.pos = 0.0

    def reset(self, seed: int) -> dict:
        self.seed = seed
        return {"pos": self.pos}

    def step(self, commands: dict) -> dict:
        self.received.append(dict(commands))
        self.pos += commands.get("force", 0.0)
        return {"pos": self.pos}

    def summary(self) -> dict:
        return {"distance": self.pos, "falls": 0}


DRIVE = """
    robot fake
    behavior Drive {
      output force: float
      register big: float = 1e308
      whenever slice < 3 { force <- 1.0 * slice; log sensor.pos }
      whenever slice == 3 { force <- big * 10.0 }
    }
    connect Drive.force -> motor.force
    """


def test_motor_commands_are_the_sends_of_the_same_slice():
    robot = FakeRobot()
    rt, records, lines = run(DRIVE, 3, robot=robot, robots={"fake": FakeRobot.spec}, seed=4)
    assert robot.seed == 4
    assert robot.received == [{"force": 0.0}, {"force": 1.0}, {"force": 2.0}]
    assert rt.commands == {"force": 2.0}
    assert lines == ["t=0 Drive: 0.0", "t=1 Drive: 0.0", "t=2 Drive: 1.0"]
    assert records[2]["delivered"] == [{"from": "Drive.force", "to": "motor.force",
                                        "priority": 0, "won": True, "value": 2.0,
                                        "wire": 0, "at": "t.pcbl:9"}]


MOTORS = """
        robot fake
        behavior Cruise {
          output force: float
          whenever true { force <- 1.0 }
        }
        behavior Brake {
          output force: float
          whenever slice == 1 { force <- -5.0 }
        }
        behavior Quiet {
          output hush: bool
          whenever slice == 5 { hush <- true }
        }
        connect Cruise.force -> motor.force priority 1
        connect Brake.force -> motor.force priority 2 suppress for 2
        inhibit Cruise.force by Quiet.hush for 1
        """


def test_motor_wires_are_arbitrated_like_inputs():
    robot = FakeRobot()
    _, records, _ = run(MOTORS, 7, robot=robot, robots={"fake": FakeRobot.spec})
    # Brake wins in slice 1 and silences Cruise in slice 2; Quiet drops Cruise in 5.
    assert robot.received == [{"force": 1.0}, {"force": -5.0}, {}, {"force": 1.0},
                              {"force": 1.0}, {}, {"force": 1.0}]
    assert [d["won"] for d in records[1]["delivered"]] == [False, True]
    untraced = FakeRobot()
    Runtime(build(MOTORS, robots={"fake": FakeRobot.spec}), untraced, log=print).run(7)
    assert untraced.received == robot.received


def test_log_format():
    _, _, lines = run("""
        behavior L[i in 1..2] {
          on start { log "text", 1.5, 2.0, 3, true, vec(1, 2), [1, 2], "end" }
        }
        """, 1)
    assert lines == ['t=0 L[1]: text 1.5 2.0 3 true vec(1.0, 2.0) [1, 2] end',
                     't=0 L[2]: text 1.5 2.0 3 true vec(1.0, 2.0) [1, 2] end']


FAULTY = """\
behavior Bad {
  register d: int = 0
  whenever slice == 2 { log "before"; log 1 / d }
}
behavior Good {
  register n: int = 0
  whenever true { n = n + 1 }
}
"""


def test_fault_stops_only_that_instance_with_its_location():
    rt, records, lines = run(FAULTY, 5)
    assert rt.stopped == {"Bad"}
    assert rt.register("Good", "n") == 5
    column = FAULTY.splitlines()[2].index("log 1") + 1
    assert [(f.instance, str(f.span), f.message) for f in rt.faults] == \
        [("Bad", f"t.pcbl:3:{column}", "division by zero")]
    assert lines == ["t=2 Bad: before",
                     f"t=2 Bad: runtime error at t.pcbl:3:{column}: division by zero; "
                     "behavior stopped"]
    assert records[2]["faults"] == [{"instance": "Bad", "at": f"t.pcbl:3:{column}",
                                     "message": "division by zero"}]


def test_fault_in_strict_mode_raises():
    lines: list[str] = []
    rt = Runtime(build(FAULTY), strict=True, log=lines.append)
    rt.run(2)
    with pytest.raises(RuntimeFault) as info:
        rt.step()
    assert info.value.instance == "Bad" and info.value.span.line == 3
    assert isinstance(info.value.__cause__, ZeroDivisionError)
    assert lines == ["t=2 Bad: before"]


def test_non_finite_value_to_a_motor_is_a_fault():
    robot = FakeRobot()
    rt, _, lines = run(DRIVE, 5, robot=robot, robots={"fake": FakeRobot.spec})
    assert rt.stopped == {"Drive"}
    (fault,) = rt.faults
    assert fault.span.line == 7 and "non-finite" in fault.message
    assert robot.received[3:] == [{}, {}]


DETERMINISM = """
    const R = 1..3
    behavior Count[i in R] {
      output o: int
      register n: int = 0
      whenever true { n = n + i; o <- n }
      every 4 { log "n", n }
    }
    behavior Pick[i in R] {
      input x: int combine max
      register seen: int = 0
      monostable m for 2
      whenever received(x) and x % 3 == 0 { seen = seen + x; trigger m }
      whenever active(m) { log "active", seen }
    }
    connect Count[i].o -> Pick[i].x priority 1 for i in R
    """


def test_runs_are_deterministic_and_independent_of_declaration_order():
    def jsonl(text):
        buf = io.StringIO()
        rt = Runtime(build(text), tracer=JsonlTracer(buf), log=lambda line: None)
        rt.run(30)
        return buf.getvalue()

    assert jsonl(DETERMINISM) == jsonl(DETERMINISM)
    head, count, pick, wire = _split_behaviors(DETERMINISM)
    swapped = head + pick + count + wire

    def observed(text):
        rt, _, lines = run(text, 30)
        regs = {(lay.name, r): rt.register(lay.name, r) for lay in rt.compiled.layouts
                for r in lay.registers}
        return sorted(lines), regs

    lines_a, regs_a = observed(DETERMINISM)
    lines_b, regs_b = observed(swapped)
    assert lines_a == lines_b and regs_a == regs_b


def _split_behaviors(text: str):
    i = text.index("    behavior Count")
    j = text.index("    behavior Pick")
    k = text.index("    connect")
    return text[:i], text[i:j], text[j:k], text[k:]
