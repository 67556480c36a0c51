"""Two language gaps closed (docs/language.md, `def` and "Element and field updates"):

- a ``def`` may read sensors (it is then not constant: an error where a constant is
  needed, at the call, with a note at the read); a rule's call reads the sensors of its
  own slice, and indexed reads are bounds-checked with the call's arguments;
- ``r[i] = v``, ``r.x = v``, ``r[i].x = v`` update a part of a register's (or shared
  register's) value: a new value is built, typed and range-checked at compile time
  where the index is constant, faulting at run time otherwise.

Programs are checked from text, compiled and run on a small fake robot with indexed
sensors; what they observe is read back from ``log`` lines, faults and traces.
"""
from __future__ import annotations

import re
import textwrap

import pytest

from pcbl.compile import afsm, codegen, operations
from pcbl.core.source import PCBLError, RuntimeFault
from pcbl.core.values import Vec
from pcbl.lang import ast, checker
from pcbl.lang.parser import parse
from pcbl.runtime.scheduler import Runtime
from pcbl.runtime.trace import ListTracer
from sim2d.robot import RobotSpec, Signal, signal_key


class Legs:
    """Three legs whose ``x`` reads 10 * leg + slice, and a ``tilt`` of 0.5 * slice."""

    spec = RobotSpec("legs", sensors=(Signal("leg", "float", field="x", indices=(1, 2, 3)),
                                      Signal("tilt", "float")),
                     motors=(Signal("beep", "bool"),))

    def __init__(self):
        self.t = 0

    def readings(self) -> dict:
        out = {signal_key("leg", i, "x"): 10.0 * i + self.t for i in (1, 2, 3)}
        out["tilt"] = 0.5 * self.t
        return out

    def reset(self, seed: int) -> dict:
        self.t = 0
        return self.readings()

    def step(self, commands: dict) -> dict:
        self.t += 1
        return self.readings()

    def summary(self) -> dict:
        return {"distance": 0.0, "falls": 0}


ROBOTS = {"legs": Legs.spec}


def check(text: str):
    return checker.check_text(textwrap.dedent(text), "t.pcbl", robots=ROBOTS)


def errors(text: str) -> list:
    with pytest.raises(PCBLError) as info:
        check(text)
    return [d for d in info.value.diagnostics if d.is_error]


def rendered(text: str) -> str:
    with pytest.raises(PCBLError) as info:
        check(text)
    return info.value.render()


def run(text: str, slices: int, **options):
    """(runtime, log lines, trace records) after ``slices`` slices on the Legs robot."""
    lines: list[str] = []
    tracer = ListTracer()
    compiled = codegen.generate(afsm.lower(check(text)))
    rt = Runtime(compiled, Legs(), tracer=tracer, log=lines.append, **options)
    rt.run(slices)
    return rt, lines, tracer.records


# ----------------------------------------------------------------------------
# defs that read sensors
# ----------------------------------------------------------------------------

def test_a_def_reads_the_sensors_of_the_calling_slice():
    _, lines, _ = run("""
        robot legs
        def foot(i) = sensor.leg[i].x
        def spread(a, b) = foot(b) - foot(a)     # through another def
        def level() = sensor.tilt
        behavior Watch {
          whenever slice < 3 { log foot(2), sensor.leg[2].x, spread(1, 3), level() }
        }
        """, 3)
    assert lines == ["t=0 Watch: 20.0 20.0 20.0 0.0", "t=1 Watch: 21.0 21.0 20.0 0.5",
                     "t=2 Watch: 22.0 22.0 20.0 1.0"]


def test_a_sensing_def_in_a_replicated_behavior_and_in_a_loop():
    _, lines, _ = run("""
        robot legs
        const LEGS = 1..3
        def foot(i) = sensor.leg[i].x
        behavior Leg[leg in LEGS] {
          every 5 { log foot(leg) }
        }
        behavior Sum {
          register total: float = 0.0
          on start {
            for i in LEGS { total = total + foot(i) }
            log total
          }
        }
        """, 1)
    assert sorted(lines) == ["t=0 Leg[1]: 10.0", "t=0 Leg[2]: 20.0", "t=0 Leg[3]: 30.0",
                             "t=0 Sum: 60.0"]


def test_the_generated_def_takes_the_slice_sensors():
    compiled = codegen.generate(afsm.lower(check("""
        robot legs
        def foot(i) = sensor.leg[i].x
        def twice(x) = 2 * x
        behavior W { every 1 { log foot(1), twice(2) } }
        """)))
    assert "def _f_foot(sensors, p_i):" in compiled.python_source
    assert "def _f_twice(p_x):" in compiled.python_source
    # the call reads the slice's sensors: this short def is written inline, typed for
    # its int (codegen.inlined), its key from a table
    assert re.search(r"\(sensors\[_k\d+\[1\]\]\)", compiled.python_source)


@pytest.mark.parametrize("use, context", [
    ("const X = 2 * foot(1)", "a constant cannot call `foot`"),
    ("behavior R[k in [foot(1)]] { every 1 { log k } }", "a replication collection cannot call `foot`"),
    ("behavior R { register r: float = foot(1)\n every 1 { log r } }",
     "the initial value of register `r` cannot call `foot`"),
    ("behavior R { every int(foot(1)) { log 1 } }", "the period of `every` cannot call `foot`"),
])
def test_a_sensing_def_is_not_constant(use, context):
    text = f"robot legs\ndef foot(i) = sensor.leg[i].x\n{use}\n"
    found = errors(text)
    assert len(found) == 1
    d = found[0]
    assert d.message.startswith("a def that reads a sensor is not constant: " + context)
    assert d.span.line == 3 and text.splitlines()[2][d.span.column - 1:].startswith("foot(1)")
    assert d.hint.startswith("call it from a rule")
    assert d.notes == ("`sensor.leg` is read here: t.pcbl:2:15",)


def test_a_sensing_def_through_another_def_names_both():
    found = errors("""
        robot legs
        def foot(i) = sensor.leg[i].x
        def ahead() = foot(2) - foot(1)
        behavior Sender { output o: int
          every 1 { o <- 1 } }
        behavior Box[k in 1..3] { input i: int }
        connect Sender.o -> Box[int(ahead())].i
        """)
    assert len(found) == 1
    assert "cannot call `ahead`, which reads `sensor.leg` (through `foot`)" in found[0].message
    assert (found[0].span.line, found[0].span.column) == (8, 29)
    assert found[0].notes == ("`sensor.leg` is read here: t.pcbl:3:15",)


def test_a_sensing_def_is_rendered_with_caret_hint_and_note():
    text = rendered("""
        robot legs
        def foot(i) = sensor.leg[i].x
        const START = foot(1)
        """)
    assert text == textwrap.dedent("""\
        t.pcbl:4:15: error: a def that reads a sensor is not constant: a constant cannot call `foot`, which reads `sensor.leg`
            const START = foot(1)
                          ^~~~~~~
            hint: call it from a rule, where sensors have values (constants are computed before the robot runs)
            note: `sensor.leg` is read here: t.pcbl:3:15""")


def test_defs_still_cannot_use_slice_predicates_or_natives():
    found = errors("""
        robot legs
        def now() = slice
        def heard() = received(x)
        behavior B { input x: int
          every 1 { log now(), heard() } }
        """)
    messages = sorted(d.message for d in found)
    assert any(m.startswith("`slice` cannot be used in a def") for m in messages)
    assert any(m.startswith("`received(...)` cannot be used in a def") for m in messages)
    with pytest.raises(PCBLError, match="native function `noise` cannot be used in a def"):
        checker.check_text("def f() = noise()\nbehavior B { every 1 { log f() } }\n",
                           natives={"noise": lambda: 1.0})


def test_a_def_cannot_read_an_unknown_sensor():
    found = errors("""
        robot legs
        def foot(i) = sensor.leg[i].y
        behavior B { every 1 { log foot(1) } }
        """)
    assert [d.message for d in found] == ["robot `legs` has no sensor `leg[].y`"]


def test_a_constant_sensor_index_in_a_def_is_checked_in_the_def():
    found = errors("""
        robot legs
        def fourth() = sensor.leg[4].x
        behavior B { every 1 { log 1 } }
        """)
    assert [(d.span.line, d.message) for d in found] == [
        (3, "sensor.leg[4]: index 4 is not in 1..3")]


def test_a_parameter_sensor_index_is_checked_at_each_call():
    found = errors("""
        robot legs
        const LEGS = 1..3
        def foot(i) = sensor.leg[i].x
        def next_foot(j) = foot(j + 1)
        behavior Leg[leg in LEGS] {
          every 1 { log foot(leg), next_foot(leg), foot(7) }
        }
        """)
    shown = sorted((d.span.column, d.message) for d in found)
    assert shown == [
        (28, "sensor.leg[4]: index 4 is not in 1..3 in this call of `next_foot` in Leg[3]"),
        (44, "sensor.leg[7]: index 7 is not in 1..3 in this call of `foot`")]
    inner = next(d for d in found if "next_foot" in d.message)
    assert inner.notes == ("`sensor.leg` is read here: t.pcbl:4:26 (in `foot`)",)
    assert inner.hint.startswith("`foot` reads sensor.leg[...]")


def test_a_run_time_sensor_index_in_a_def_faults_at_the_calling_statement():
    rt, lines, _ = run("""
        robot legs
        def foot(i) = sensor.leg[i].x
        behavior Walk {
          register k: int = 2
          whenever true { k = k + 1
            log foot(k) }
        }
        """, 3)
    assert lines[0] == "t=0 Walk: 30.0"
    assert lines[1] == "t=1 Walk: runtime error at t.pcbl:7:5: no entry 'leg[4].x'; behavior stopped"
    assert rt.stopped == {"Walk"}


# ----------------------------------------------------------------------------
# element and field updates: syntax and meaning
# ----------------------------------------------------------------------------

def test_updates_parse_into_assign_with_a_path():
    program = parse("behavior B {\n  whenever true { r[i].x = 1; m[\"k\"][0] = 2; v.y = 3; r = 4 }\n}\n")
    body = program.decls[0].members[0].body
    assert body == (
        ast.Assign("r", ast.Literal(1), (ast.Name("i"), "x")),
        ast.Assign("m", ast.Literal(2), (ast.Literal("k"), ast.Literal(0))),
        ast.Assign("v", ast.Literal(3), ("y",)),
        ast.Assign("r", ast.Literal(4)),
    )
    assert body[0].span.column == 19


def test_updates_of_lists_maps_vectors_and_nested_parts():
    _, lines, _ = run("""
        behavior U {
          register l: list = [1.0, 2.0, 3.0]
          register m: map = {"a": 1, "b": 2}
          register v: vec3 = vec(0, 0, 0)
          register grid: list = [[0, 0], [0, 0]]
          register path: list = [vec(0, 0), vec(1, 1)]
          register legs: map = {1: vec(0, 0), 2: vec(0, 0)}
          on start {
            l[1] = 5.5
            m["b"] = 20
            m["c"] = 30
            v.z = 1.5
            v[0] = 2.5
            grid[1][0] = 7
            path[1].y = 4.0
            legs[2].x = 9.0
            log l, m, v, grid, path, legs
          }
        }
        """, 1)
    assert lines == ["t=0 U: [1.0, 5.5, 3.0] {a: 1, b: 20, c: 30} vec(2.5, 0.0, 1.5) "
                     "[[0, 0], [7, 0]] [vec(0.0, 0.0), vec(1.0, 4.0)] "
                     "{1: vec(0.0, 0.0), 2: vec(9.0, 0.0)}"]


def test_an_update_is_immediate_and_builds_a_new_value():
    rt, lines, records = run("""
        behavior U {
          output o: list
          register l: list = [0, 0]
          whenever slice < 2 {
            let before = l
            o <- l
            l[slice] = slice + 1
            log before, l
          }
        }
        behavior Ear {
          input o: list
          whenever received(o) { log "heard", o }
        }
        connect U.o -> Ear.o
        """, 3)
    assert lines == ["t=0 U: [0, 0] [1, 0]", "t=1 U: [1, 0] [1, 2]",
                     "t=1 Ear: heard [0, 0]", "t=2 Ear: heard [1, 0]"]
    assert records[0]["registers"]["U.l"] == [1, 0]
    assert records[1]["registers"]["U.l"] == [1, 2]
    assert rt.register("U", "l") == (1, 2)


def test_an_int_into_a_float_part_becomes_a_float():
    rt, lines, _ = run("""
        behavior U {
          register gains: list = [0.5, 0.5]
          register rec: map = {"leg": 0, "load": 0.0}
          register v: vec2 = vec(0, 0)
          register k: int = 2
          on start {
            gains[0] = 2
            gains[1] = k
            rec["leg"] = 3
            rec["load"] = 4
            v.x = k
            log gains, rec, v
          }
        }
        """, 1)
    assert lines == ["t=0 U: [2.0, 2.0] {leg: 3, load: 4.0} vec(2.0, 0.0)"]
    gains = rt.register("U", "gains")
    assert all(type(g) is float for g in gains)
    assert type(rt.register("U", "rec")["leg"]) is int


def test_updates_of_shared_registers_are_seen_next_slice():
    _, lines, _ = run("""
        shared odo: vec2 = vec(0, 0)
        shared seen: map = {}
        behavior Writer {
          whenever slice < 3 {
            odo.x = odo.x + 1
            odo.y = 5.0          # from the value at the start of the slice: this one wins
            seen[slice] = odo.x
          }
        }
        behavior Reader {
          whenever slice < 4 { log odo, seen }
        }
        """, 4)
    assert lines == ["t=0 Reader: vec(0.0, 0.0) {}", "t=1 Reader: vec(0.0, 5.0) {0: 0.0}",
                     "t=2 Reader: vec(0.0, 5.0) {0: 0.0, 1: 0.0}",
                     "t=3 Reader: vec(0.0, 5.0) {0: 0.0, 1: 0.0, 2: 0.0}"]


def test_updates_in_a_replicated_behavior_and_across_a_wait():
    _, lines, _ = run("""
        behavior Cell[n in 0..1] {
          register marks: list = [false, false]
          whenever true {
            marks[n] = true
            wait 1
            marks[1 - n] = true
            log marks
          }
        }
        """, 2)
    assert sorted(lines) == ["t=1 Cell[0]: [true, true]", "t=1 Cell[1]: [true, true]"]


def test_afsm_text_shows_updates():
    text = afsm.dump(afsm.lower(check("""
        behavior U {
          register p: list = [vec(0, 0)]
          every 1 { p[0].y = 1.0; p[0] = p[0] * 2 }
        }
        """)))
    assert "p[0].y = 1.0  # line 4" in text
    assert "p[0] = p[0] * 2  # line 4" in text


# ----------------------------------------------------------------------------
# element and field updates: errors at check time
# ----------------------------------------------------------------------------

UPDATES = """
robot legs
const GAINS = [1.0, 2.0]
behavior B[k in 1..2] {
  input inp: list
  register l: list = [1.0, 2.0]
  register grows: list = [1.0, 2.0]
  register m: map = {"a": 1, "b": 2}
  register v: vec2 = vec(0, 0)
  register s: str = "abc"
  register n: int = 0
  register nest: list = [vec(0, 0), vec(1, 1)]
  whenever true {
    let q = [1, 2]
    for j in 0..1 { l[j] = 1.0; j[0] = 1 }
    grows[5] = 1.0
    l[k] = 1.0
    l[2] = 5
    l[-1] = 1.0
    l["x"] = 1.0
    l[0] = "s"
    m[3] = 1
    v.z = 1
    v[2] = 1.0
    s[0] = "x"
    n[0] = 1
    nest[0].y = "a"
    nest[0].q = 1.0
    GAINS[0] = 2.0
    q[0] = 2
    k[0] = 1
    inp[0] = 1
    zz[0] = 1
  }
  whenever slice == 3 { grows = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0] }
}
"""

EXPECTED = [                # (line, message); line 15 (`l[j]`) and 16 (`grows`) are fine
    (15, "cannot update part of loop variable `j`"),
    (17, "index 2 is out of range for `l` (0..1; lists are 0-based) in B[2]"),
    (18, "index 2 is out of range for `l` (0..1; lists are 0-based)"),
    (19, "index -1 is out of range for `l`: lists are 0-based, indices are 0, 1, ..."),
    (20, "an index of `l` must be int, got str"),
    (21, "cannot assign str to `l[0]`, which is float"),
    (22, "a key of `m` must be str, got int"),
    (23, "`v.z`: a vec2 has no field `z`"),
    (24, "index 2 is out of range for a vec2 (0..1)"),
    (25, "`s[...]`: cannot update a character of a str"),
    (26, "`n[...]`: cannot index an int"),
    (27, "cannot assign str to `nest[0].y`, which is float"),
    (28, "`nest[0].q`: a vec2 has no field `q`"),
    (29, "cannot update part of constant `GAINS`"),
    (30, "cannot update part of let-binding `q`"),
    (31, "cannot update part of replication variable `k`"),
    (32, "cannot update part of input `inp`"),
    (33, "unknown register `zz`"),
]


def test_update_errors_are_located_and_worded():
    found = errors(UPDATES)
    assert sorted((d.span.line, d.message) for d in found) == EXPECTED


def test_update_errors_have_hints():
    hints = {d.message: d.hint for d in errors(UPDATES)}
    assert hints["cannot assign str to `l[0]`, which is float"] == \
        "`l[0]` is float in the initial value of `l`, and an update keeps that type"
    assert hints["cannot update part of constant `GAINS`"] == \
        "a constant is fixed; keep a copy in a register (`register r: list = GAINS`) and update that"
    assert hints["cannot update part of let-binding `q`"].startswith("a let-binding is fixed")
    assert hints["index 2 is out of range for `l` (0..1; lists are 0-based)"].startswith(
        "`l` keeps the length of its initial value (2)")
    assert hints["`v.z`: a vec2 has no field `z`"] == "a vec2 has fields .x and .y"


def test_an_update_error_is_rendered_with_caret():
    text = rendered("""
        behavior B {
          register best: map = {"leg": 0, "load": 0.0}
          whenever true { best["leg"] = 2.5 }
        }
        """)
    assert text.splitlines() == [
        't.pcbl:4:33: error: cannot assign float to `best["leg"]`, which is int',
        '      whenever true { best["leg"] = 2.5 }',
        "                                    ^~~",
        '    hint: `best["leg"]` is int in the initial value of `best`, and an update keeps '
        'that type']


def test_an_untyped_or_empty_collection_takes_any_element():
    check("""
        behavior B {
          register bag: list = []
          register any_map: map = {}
          register mixed: list = [1, "a"]
          whenever true { bag = [1]; bag[0] = "x"; any_map["k"] = [1]; mixed[1] = 2.5 }
        }
        """)


# ----------------------------------------------------------------------------
# element and field updates: faults at run time
# ----------------------------------------------------------------------------

def test_a_run_time_index_out_of_range_faults_at_the_statement():
    rt, lines, records = run("""
        behavior U {
          register l: list = [1.0, 2.0]
          register i: int = 0
          whenever true { i = i + 1
            l[i] = 3.0 }
        }
        behavior Other { every 1 { log "on" } }
        """, 3)
    assert "t=1 U: runtime error at t.pcbl:6:5: index 2 is out of range (0..1; lists are " \
           "0-based); behavior stopped" in lines
    assert rt.register("U", "l") == (1.0, 3.0)
    assert rt.stopped == {"U"}
    assert records[1]["faults"] == [{"instance": "U", "at": "t.pcbl:6:5", "message":
                                     "index 2 is out of range (0..1; lists are 0-based)"}]
    assert [ln for ln in lines if "Other" in ln] == ["t=0 Other: on", "t=1 Other: on",
                                                     "t=2 Other: on"]


@pytest.mark.parametrize("update, message", [
    ('m["b"].x = 1.0', "no entry 'b'"),
    ("l[-1] = 1.0", "index -1 is out of range (0..1; lists are 0-based)"),
    ("a = {}; a[{1: 2}] = 1.0", "a map cannot be a map key"),
    ("a = []; a[0] = 1", "index 0 is out of range (the list is empty; lists are 0-based)"),
    ("a[0] = 1", "cannot update a character of a str"),
    ("a.x = 1.0", "a str has no field `x`"),
    ("a = 1; a[0] = 1", "cannot update part of an int"),
    ("a = vec(1, 2); a[2] = 1.0", "index 2 is out of range for a vec2 (0..1)"),
    ('a = vec(1, 2); a.y = "s"', "a vector component must be a number, got str"),
    ('a = [vec(1, 2)]; a[0].z = 1.0', "a vec2 has no field `z`"),
])
def test_dynamic_update_faults(update, message):
    rt, lines, _ = run(f"""
        behavior U {{
          register m: map = {{"a": vec(0, 0)}}
          register l: list = [1.0, 2.0]
          register e: list = []
          register a: any = "text"
          register k: int = -1
          on start {{
            {update.replace("-1", "k")}
          }}
        }}
        """, 1)
    assert len(rt.faults) == 1, lines
    assert rt.faults[0].message == message


def test_a_map_grown_beyond_the_value_limit_faults(monkeypatch):
    monkeypatch.setattr(operations, "MAX_VALUE_LENGTH", 3)
    rt, lines, _ = run("""
        behavior U {
          register m: map = {}
          whenever true { m[slice] = 0 }
        }
        """, 5)
    assert rt.faults[0].message == "a map of 4 elements is longer than 3"
    assert str(rt.faults[0].span) == "t.pcbl:4:19"
    assert rt.register("U", "m") == {0: 0, 1: 0, 2: 0}


def test_a_strict_run_raises_the_update_fault():
    with pytest.raises(RuntimeFault, match="index 5 is out of range"):
        run("""
            behavior U {
              register l: list = [1, 2]
              register i: int = 5
              on start { l[i] = 0 }
            }
            """, 1, strict=True)


def test_vectors_stay_vectors():
    rt, _, _ = run("""
        behavior U {
          register v: vec2 = vec(1, 2)
          on start { v.y = 7 }
        }
        """, 1)
    value = rt.register("U", "v")
    assert isinstance(value, Vec) and value == Vec(1.0, 7.0)
