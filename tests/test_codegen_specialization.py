"""Defs specialized for the types of their arguments (pcbl.compile.codegen.specialized):
a call whose arguments have known types (bool, int, float, vec2, vec3) runs a version of
the def generated with typed parameters, as instance code is; it gives the values and
the faults of the generic def, located at the calling statement."""
from __future__ import annotations

import re
import textwrap

from pcbl.compile import afsm, codegen
from pcbl.core.values import OVERFLOW
from pcbl.lang import checker
from pcbl.runtime.scheduler import Runtime
from sim2d.robot import RobotSpec, Signal, signal_key


class Legs:
    """Three legs whose ``x`` reads 10 * leg + slice."""

    spec = RobotSpec("legs", sensors=(Signal("leg", "float", field="x", indices=(1, 2, 3)),),
                     motors=(Signal("beep", "bool"),))

    def reset(self, seed: int) -> dict:
        self.t = 0
        return self.readings()

    def readings(self) -> dict:
        return {signal_key("leg", i, "x"): 10.0 * i + self.t for i in (1, 2, 3)}

    def step(self, commands: dict) -> dict:
        self.t += 1
        return self.readings()


def run(text: str, slices: int = 1):
    """(runtime, log lines, generated source) after ``slices`` slices on the Legs robot."""
    lines: list[str] = []
    linked = checker.check_text(textwrap.dedent(text), "t.pcbl", robots={"legs": Legs.spec})
    compiled = codegen.generate(afsm.lower(linked))
    rt = Runtime(compiled, Legs(), log=lines.append)
    rt.run(slices)
    return rt, lines, compiled.python_source


DEFS = """
    robot legs
    def foot(i) = sensor.leg[i].x
    def spread(p, q) = vec(p.x - q.x, p.y * q.y, p.z / q.z)
    def near(p, r) = p.x * p.x + p.y * p.y <= r * r
    def part(p, i) = p[i]
    def grow(n) = n * n * n
    def root(x) = sqrt(x)
"""


def _calls(args: str) -> str:
    return (f"log foot({args[0]}), spread({args[1]}, {args[2]}), near({args[1]}, {args[3]}), "
            f"part({args[1]}, {args[4]}), grow({args[5]}), root({args[6]})")


ARGUMENTS = (("i", "int", "2"), ("p", "vec3", "vec(1.5, -2.0, 3.0)"),
             ("q", "vec3", "vec(0.5, 4.0, -6.0)"), ("r", "float", "2.5"), ("k", "int", "1"),
             ("n", "int", "7"), ("x", "float", "2.0"))
"""The arguments of the calls: registers of their types in Typed, `any` inputs (named
with a leading a) in Untyped."""


def test_typed_and_any_arguments_give_the_same_values():
    typed = tuple(name for name, _, _ in ARGUMENTS)
    untyped = tuple(f"a{name}" for name in typed)
    registers = "\n".join(f"      register {n}: {t} = {v}" for n, t, v in ARGUMENTS)
    inputs = "\n".join(f"      input a{n}: any = {v}" for n, _, v in ARGUMENTS)
    _, lines, source = run(DEFS + f"""
    behavior Typed {{
{registers}
      on start {{ {_calls(typed)} }}
    }}
    behavior Untyped {{
{inputs}
      on start {{ {_calls(untyped)} }}
    }}
    """)
    expected = "20.0 vec(1.0, -8.0, -0.5) true -2.0 343 1.41421"
    assert [line.split(": ", 1)[1] for line in lines] == [expected] * 2
    # the typed calls run specialized defs (here written inline), with plain operators,
    # fields by position and sensor keys from a table
    typed = source[source.index("# ---- Typed"):source.index("# ---- Untyped")]
    assert "_sub(" not in typed and "_field(" not in typed and "(S[1][0] - S[2][0])" in typed
    assert re.search(r"sensors\[_k\d+\[S\[0\]\]\]", typed)


def test_typed_and_any_arguments_fault_alike_at_the_call():
    typed = ("register i: int = 5\n register p: vec3 = vec(1.0, 2.0, 3.0)\n"
             " register k: int = 3\n register n: int = 3000000\n register x: float = -1.0")
    untyped = ("input i: any = 5\n input p: any = vec(1.0, 2.0, 3.0)\n"
               " input k: any = 3\n input n: any = 3000000\n input x: any = -1.0")
    args = ("i", "p", "p", "x", "k", "n", "x")
    for name, members in {"typed": typed, "untyped": untyped}.items():
        calls = [f"log foot({args[0]})", f"log part({args[1]}, {args[4]})",
                 f"log grow({args[5]})", f"log root({args[6]})"]
        behaviors = "".join(f"behavior B{j} {{\n {members}\n on start {{ {call} }}\n}}\n"
                            for j, call in enumerate(calls))
        rt, _, _ = run(DEFS + behaviors)
        assert [(f.instance, f.message) for f in rt.faults] == [
            ("B0", "no entry 'leg[5].x'"),
            ("B1", "index 3 is out of range (0..2; indices are 0-based)"),
            ("B2", OVERFLOW),
            ("B3", "sqrt of a negative number (-1.0)")], name
        assert all(f.span.line > DEFS.count("\n") for f in rt.faults)   # at the call


def test_a_bool_index_is_not_taken_for_an_int():
    rt, _, _ = run("""
        robot legs
        def foot(i) = sensor.leg[i].x
        behavior B {
          input i: any = true
          on start { log foot(i) }
        }
        """)
    assert [f.message for f in rt.faults] == ["no entry 'leg[True].x'"]


def test_a_def_has_at_most_max_specializations():
    types = ("true", "1", "2.0", "vec(1.0, 2.0)", "vec(1.0, 2.0, 3.0)")
    calls = [f"log pair({a}, {b})" for a in types for b in types]
    assert len(calls) > codegen.MAX_SPECIALIZATIONS
    _, lines, source = run("def pair(a, b) = [a, b]\nbehavior B { on start { "
                           + "\n".join(calls) + " } }")
    assert len(re.findall(r"def _f_\d+_pair\(", source)) == codegen.MAX_SPECIALIZATIONS
    assert [line.split(": ", 1)[1] for line in lines] == [f"[{a}, {b}]" for a in types
                                                          for b in types]


def test_list_elements_of_one_type_give_the_values_and_faults_of_any_elements():
    uses = ("log ps[1].x + ps[2].z, min([p.y for p in ps]), sum([p.x for p in ps]), "
            "spread(ps[0], ps[1])\n log ps[k]")
    _, lines, source = run(DEFS + f"""
    behavior Typed {{
      register k: int = 3
      on start {{ let ps = [vec(1.5 * i, 2.0 - i, 3.0) for i in [1, 2, 3]]
        {uses} }}
    }}
    behavior Untyped {{
      input k: any = 3
      input ps: any = [vec(1.5, 1.0, 3.0), vec(3.0, 0.0, 3.0), vec(4.5, -1.0, 3.0)]
      on start {{ {uses} }}
    }}
    """)
    assert lines[0].split(": ", 1)[1] == lines[2].split(": ", 1)[1] == \
        "6.0 -1.0 9.0 vec(-1.5, 0.0, 1.0)"
    fault = "index 3 is out of range (0..2; indices are 0-based); behavior stopped"
    assert lines[1].endswith(fault) and lines[3].endswith(fault)
    typed = source[source.index("# ---- Typed"):source.index("# ---- Untyped")]
    assert "_field(" not in typed and "_sized(" not in typed     # the elements are vec3


def test_a_field_of_an_any_value_is_read_inline_and_faults_alike():
    rt, lines, source = run("""
        robot legs
        behavior B {
          input p: any = vec(1.0, 2.0)
          on start { log p.x, p.y
            log p.z }
        }
        """)
    assert lines[0] == "t=0 B: 1.0 2.0"
    assert [f.message for f in rt.faults] == ["a vec2 has no field `z`"]
    assert "(S[0][0] if S[0].__class__ is _Vec else _field(S[0], 'x'))" in source


def test_a_short_def_written_inline_gives_the_values_and_faults_of_its_call():
    rt, lines, source = run("""
        robot legs
        def foot(i) = sensor.leg[i].x
        def root(x) = sqrt(x)
        def either(c, a, b) = a if c else root(b)
        behavior B {
          register k: int = 4
          on start { let x = 4.0
            log foot(2), root(x), either(true, x, -1.0), either(false, x, x)
            log foot(k) }
        }
        behavior C {
          on start { let x = -1.0
            log either(false, x, x) }
        }
        """)
    assert lines[0] == "t=0 B: 20.0 2.0 4.0 2.0"
    assert [(f.instance, f.message, f.span.line) for f in rt.faults] == [
        ("B", "no entry 'leg[4].x'", 10), ("C", "sqrt of a negative number (-1.0)", 14)]
    run_code = source[source.index("def run"):]
    b_code = run_code.split("log(t, 'C'")[0].split("log(t, 'B'")[1]
    # foot and root inline; either calls a def (root), so it is a call of its
    # specialization (inlining a def that calls defs could grow without bound)
    assert re.findall(r"_f_\w+", b_code) == ["_f_0_either", "_f_0_either"]


def test_an_index_known_in_range_is_read_directly_and_one_that_may_not_be_is_checked():
    rt, lines, source = run("""
        robot legs
        behavior B {
          on start { let xs = [1.5 * i for i in [1, 2, 3]]
            log [xs[i - 1] for i in [1, 2, 3]]
            log [xs[i - 1] for i in [1, 2, 3, 4]] }
        }
        """)
    assert lines[0] == "t=0 B: [1.5, 3.0, 4.5]"
    assert [f.message for f in rt.faults] == ["index 3 is out of range (0..2; indices are 0-based)"]
    assert re.search(r"tuple\(\[l0_xs\[\(c\d+_i_2 - 1\)\] for", source)          # in range
    assert re.search(r"_at\(l0_xs, \(c\d+_i_3 - 1\)\)", source)               # maybe not
