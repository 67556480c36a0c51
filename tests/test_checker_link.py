"""The checker's product (LinkedProgram) and its never-raise guarantee."""
from __future__ import annotations

import random

import pytest
from conftest import GOLDEN

from pcbl.core.source import PCBLError
from pcbl.core.values import Vec
from pcbl.lang import ast
from pcbl.lang.checker import Checker, check_file, check_program, check_text
from pcbl.lang.model import InputEnd, MotorEnd

HERE = GOLDEN / "check"

PROGRAM = """
robot cart
const WHEELS = [1, 2]
const GAIN = 0.5 * 3
shared total: float = 0
layer drive {
  behavior Wheel[w in WHEELS] {
    input  demand: float = 1
    output target: float
    register scale: float = w * GAIN
    every 1 { target <- demand * scale; total = total + 1 }
  }
}
behavior Axis[a in ["x", "y"]] {
  output push: float
  every 1 { push <- 1.0 }
}
connect Axis[a].push -> Wheel[1].demand priority 1 for a in ["x", "y"]
connect Axis["y"].push -> Wheel[2].demand
connect Wheel[w].target -> motor.wheel[w].target for w in WHEELS
inhibit Wheel[1].target by Axis["x"].push for 3
"""


def test_linked_program_contents():
    linked = check_text(PROGRAM, "prog.pcbl")
    assert [i.name for i in linked.instances] == ["Wheel[1]", "Wheel[2]", "Axis[x]", "Axis[y]"]
    wheel2 = linked.instance("Wheel[2]")
    assert wheel2.layer == "drive" and wheel2.bindings == (("w", 2),)
    assert wheel2.types == {"demand": "float", "target": "float", "scale": "float"}
    assert wheel2.initial == {"demand": 1.0, "scale": 3.0}
    assert isinstance(wheel2.initial["demand"], float)
    assert linked.constants == {"WHEELS": (1, 2), "GAIN": 1.5}
    assert linked.shared == {"total": 0.0} and linked.shared_types == {"total": "float"}
    assert linked.layers == ("drive",)
    assert linked.robot is not None and linked.robot.name == "cart"
    numbers = [c.number for c in linked.channels]
    assert numbers == list(range(len(linked.channels)))
    first, second, third = linked.channels[:3]
    assert (first.source, first.target, first.priority) == ("Axis[x]", InputEnd("Wheel[1]", "demand"), 1)
    assert second.source == "Axis[y]"
    assert third.target == InputEnd("Wheel[2]", "demand")
    assert linked.channels[3].target == MotorEnd("wheel[1].target")
    (inh,) = linked.inhibitions
    assert (inh.instance, inh.output, inh.by_instance, inh.by_output, inh.duration) == \
        ("Wheel[1]", "target", "Axis[x]", "push", 3)
    assert linked.diagnostics == ()
    assert "prog.pcbl" in linked.sources


def test_natives_are_callable_with_any_arguments():
    text = """
behavior Noisy {
  register r: float = 0.0
  every 1 { r = noise(1, "a", r) + 1.0 }
}
"""
    linked = check_text(text, natives={"noise": lambda *a: 0.0})
    assert "noise" in linked.natives
    with pytest.raises(PCBLError, match="unknown function `noise`"):
        check_text(text)


def test_native_in_constant_is_an_error():
    with pytest.raises(PCBLError, match="native function `noise` cannot be used"):
        check_text("const A = noise()", natives={"noise": lambda: 1})


def test_warnings_are_kept_on_success():
    linked = check_text("behavior B {\n  input i: float\n  output o: float\n}\n")
    messages = [d.message for d in linked.diagnostics]
    assert messages == ["input `i` of `B` is never connected",
                        "output `o` of `B` is connected to nothing"]


def test_reserved_names_in_hand_built_ast():
    program = ast.Program((
        ast.ConstDecl("__secret", ast.Literal(1)),
        ast.Behavior("__B", None, ()),
        ast.Behavior("B", None, (ast.RegisterDecl("__r", ast.TypeRef("int")),)),
        ast.ConstDecl("C", ast.Name("__x")),
    ))
    with pytest.raises(PCBLError) as info:
        check_program(program, parse=lambda text, path: None)
    found = [d.message for d in info.value.diagnostics]
    assert sum("reserved" in m for m in found) == 4, found


def test_a_bug_in_a_checker_pass_propagates(monkeypatch):
    """A bug of PCBL is not dressed as a diagnostic of the program (exit 1 at a stale
    location): it propagates, and the CLI reports it as an internal error (exit 3)."""
    def broken(self, *args):
        raise RuntimeError("boom")

    monkeypatch.setattr(Checker, "check_shared", broken)
    with pytest.raises(RuntimeError, match="boom"):
        check_text("const A = 1")


def test_include_relative_to_the_including_file(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "a.pcbl").write_text('include "b.pcbl"\nconst A = B + 1\n')
    (tmp_path / "lib" / "b.pcbl").write_text("const B = 41\n")
    (tmp_path / "main.pcbl").write_text('include "lib/a.pcbl"\nconst C = A\n')
    linked = check_file(str(tmp_path / "main.pcbl"))
    assert linked.constants == {"B": 41, "A": 42, "C": 42}
    assert len(linked.sources) == 3


def test_missing_root_file_is_a_diagnostic(tmp_path):
    with pytest.raises(PCBLError, match="cannot read"):
        check_file(str(tmp_path / "nope.pcbl"))


def test_syntax_error_in_included_file_stops_before_checking(tmp_path):
    (tmp_path / "bad.pcbl").write_text("const = 1\n")
    (tmp_path / "main.pcbl").write_text('include "bad.pcbl"\nconst C = UNKNOWN\n')
    with pytest.raises(PCBLError) as info:
        check_file(str(tmp_path / "main.pcbl"))
    paths = {d.span.path for d in info.value.diagnostics}
    assert paths == {str(tmp_path / "bad.pcbl")}


def test_vectors_and_transforms_in_constants():
    linked = check_text("const P = apply(compose(Tx(1), Rz(0)), vec(1, 2, 3))\nconst V = vec(1, 2) * 2")
    assert linked.constants["P"] == Vec(2, 2, 3)
    assert linked.constants["V"] == Vec(2, 4)


@pytest.mark.parametrize("seed", range(40))
def test_mangled_programs_never_raise_anything_but_pcbl_errors(seed):
    """Delete, duplicate and swap random tokens of real fixtures: the checker must
    answer with diagnostics, never with a Python exception."""
    rng = random.Random(seed)
    files = sorted(HERE.glob("*.pcbl"))
    words = files[seed % len(files)].read_text().split(" ")
    for _ in range(rng.randint(1, 6)):
        i, j = rng.randrange(len(words)), rng.randrange(len(words))
        op = rng.choice(("drop", "dup", "swap"))
        if op == "drop":
            del words[i]
        elif op == "dup":
            words.insert(i, words[j])
        else:
            words[i], words[j] = words[j], words[i]
    text = " ".join(words)
    try:
        check_text(text, str(HERE / "mangled.pcbl"))
    except PCBLError as exc:
        assert not any("internal error" in d.message for d in exc.diagnostics), exc.render()


def test_include_limit(tmp_path, monkeypatch):
    import pcbl.lang.loader

    monkeypatch.setattr(pcbl.lang.loader, "MAX_INCLUDES", 2)
    for i in range(5):
        (tmp_path / f"f{i}.pcbl").write_text(f'include "f{i + 1}.pcbl"\nconst C{i} = {i}\n')
    (tmp_path / "f5.pcbl").write_text("const C5 = 5\n")
    with pytest.raises(PCBLError, match="too many included files"):
        check_file(str(tmp_path / "f0.pcbl"))


def test_instance_and_channel_limits(monkeypatch):
    import pcbl.lang.wiring

    text = """
behavior B[i in 1..10] {
  input x: float
  output o: float
  every 1 { o <- x }
}
connect B[i].o -> B[j].x for i in 1..10 for j in 1..10
"""
    assert len(check_text(text).channels) == 100
    monkeypatch.setattr(pcbl.lang.wiring, "MAX_CHANNELS", 50)
    with pytest.raises(PCBLError, match="more than 50 channels"):
        check_text(text)
    monkeypatch.setattr(pcbl.lang.wiring, "MAX_INSTANCES", 5)
    with pytest.raises(PCBLError, match="more than 5 behavior instances"):
        check_text(text)


def test_sets_replicate_in_sorted_order_and_strings_show_bare():
    linked = check_text('behavior A[k in {"b", "c", "a"}] {\n  output o: str\n  every 1 { o <- k }\n}\n'
                        'connect A[k].o -> A2.i for k in {"a", "b", "c"}\n'
                        'behavior A2 {\n  input i: str combine last\n}\n')
    assert [i.name for i in linked.instances] == ["A[a]", "A[b]", "A[c]", "A2"]
    assert [c.source for c in linked.channels] == ["A[a]", "A[b]", "A[c]"]


def test_wait_rules():
    ok = """
behavior W {
  input go: bool
  output o: int
  whenever received(go) {
    wait 2
    if go { wait until go } elif not go { wait 1 } else { o <- 1 }
  }
}
"""
    check_text(ok)
    with pytest.raises(PCBLError, match="inside a `for` loop"):
        check_text(ok.replace("o <- 1", "for i in 1..2 { if go { wait 1 } }"))


def test_long_chains_of_constants_do_not_overflow():
    text = "\n".join(["const A0 = 0"] + [f"const A{i} = A{i - 1} + 1" for i in range(1, 3000)])
    assert check_text(text + "\nconst LAST = A2999\nbehavior B {\n  register r: int = LAST\n}\n"
                      ).constants["A2999"] == 2999


def test_deep_def_chains_are_an_error():
    text = "\n".join(["def f0(x) = x"] + [f"def f{i}(x) = f{i - 1}(x) + 1" for i in range(1, 60)])
    with pytest.raises(PCBLError, match="calls of defs nest deeper than 32"):
        check_text(text + "\nconst Z = f59(1)\n")


def test_def_errors_name_the_root_cause_once():
    text = ("def f0(x) = x + 1\ndef f1(x) = f0(x)\nbehavior B {\n  register r: bool = true\n"
            "  output o: float\n  every 1 { o <- f1(r) }\n}\n")
    with pytest.raises(PCBLError) as info:
        check_text(text)
    (d,) = info.value.diagnostics
    assert d.message == "`f1` cannot be called with (bool): arithmetic `+` on a bool"
