"""Includes and layers across files (issue 9): a layer that spans files, diagnostics
that say where their file was included from, the warning of a program that does
nothing, and `pcbl check` of several files (included files checked through their
includers, each diagnostic printed once)."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import pcbl
from pcbl.cli import commands as cli
from pcbl.core.source import Diagnostic, PCBLError, Span, error
from pcbl.lang import layers
from pcbl.lang.checker import check_file, check_files, check_text

ROOT = Path(__file__).resolve().parent.parent
GENGHIS = ROOT / "controllers" / "genghis"
DOC = ROOT / "docs" / "language.md"


def write(folder: Path, name: str, text: str) -> str:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return str(path)


def diagnostics_of(path: str):
    try:
        linked = check_file(path)
    except PCBLError as exc:
        return exc.diagnostics, exc.sources
    return list(linked.diagnostics), linked.sources


def layer(name: str, behavior: str, motor: str = "motor.force", priority: int = 0) -> str:
    return (f"layer {name} {{\n"
            f"  behavior {behavior} {{\n"
            f"    output o: float\n"
            f"    every 1 {{ o <- 1.0 }}\n"
            f"  }}\n"
            f"  connect {behavior}.o -> {motor} priority {priority}\n"
            f"}}\n")


# -- 1. a layer spans files -------------------------------------------------------------

def test_two_included_files_add_to_one_layer(tmp_path):
    write(tmp_path, "low.pcbl", layer("base", "Low1"))
    write(tmp_path, "more.pcbl", layer("base", "Low2", priority=1) + layer("top", "High", priority=2))
    main = write(tmp_path, "main.pcbl", 'robot cart\ninclude "low.pcbl"\ninclude "more.pcbl"\n')
    linked = check_file(main)
    assert linked.layers == ("base", "top")
    assert {i.name: i.layer for i in linked.instances} == {"Low1": "base", "Low2": "base",
                                                           "High": "top"}
    cut = layers.upto(linked, "base")
    assert [i.name for i in cut.instances] == ["Low1", "Low2"]
    assert cut.layers == ("base",)
    assert {c.source for c in cut.channels} == {"Low1", "Low2"}


def test_a_layer_continued_by_the_including_file_keeps_its_first_place(tmp_path):
    write(tmp_path, "lib.pcbl", layer("legs", "Leg") + layer("posture", "Balance", priority=1))
    main = write(tmp_path, "main.pcbl",
                 'robot cart\ninclude "lib.pcbl"\n' + layer("gait", "Gait", priority=2)
                 + layer("legs", "LegExtra", priority=3))
    program = pcbl.load(main)
    assert program.layers == ["legs", "posture", "gait"]
    assert program.upto("legs").instances == ["Leg", "LegExtra"]
    assert program.upto("posture").instances == ["Leg", "Balance", "LegExtra"]
    assert program.upto("gait").instances == program.instances


def test_a_layer_opened_before_the_include_that_continues_it(tmp_path):
    write(tmp_path, "lib.pcbl", layer("early", "Extra", priority=1))
    main = write(tmp_path, "main.pcbl", "robot cart\n" + layer("late", "Late", priority=2)
                 + layer("early", "Early") + 'include "lib.pcbl"\n')
    # The include is after both blocks: `early` first appears in main.pcbl, after `late`.
    assert check_file(main).layers == ("late", "early")


def test_reopening_a_layer_in_the_same_file_is_a_located_error(tmp_path):
    main = write(tmp_path, "main.pcbl", "robot cart\n" + layer("base", "A") + layer("base", "B"))
    found, _ = diagnostics_of(main)
    assert [(d.span.line, d.span.column, d.is_error) for d in found] == [(9, 1, True)]
    assert found[0].message == "layer `base` is already defined (first defined here: line 2)"
    assert "another file may add to `base`" in found[0].hint
    assert str(found[0].span) == f"{main}:9:1"


def test_reopening_a_layer_in_the_same_included_file_is_an_error_there(tmp_path):
    lib = write(tmp_path, "lib.pcbl", layer("base", "A") + layer("base", "B", priority=1))
    main = write(tmp_path, "main.pcbl", 'robot cart\ninclude "lib.pcbl"\n')
    found, _ = diagnostics_of(main)
    assert [(d.span.path, d.span.line) for d in found] == [(lib, 8)]
    assert found[0].notes == (f"included from {main}:2:1",)


def test_run_upto_a_layer_that_spans_files(tmp_path, capsys):
    write(tmp_path, "low.pcbl", "robot cart\n" + layer("cruise", "Cruise", "motor.wheel[1].target"))
    main = write(tmp_path, "main.pcbl", 'include "low.pcbl"\n'
                 + layer("cruise", "Cruise2", "motor.wheel[2].target")
                 + layer("steer", "Steer", "motor.wheel[1].target", priority=1))
    assert cli.main(["run", main, "--slices", "5", "--upto", "cruise", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["slices"] == 5
    assert pcbl.load(main).upto("cruise").instances == ["Cruise", "Cruise2"]


# -- 2. where an included file was included from ---------------------------------------

@pytest.fixture
def nested(tmp_path, monkeypatch):
    """main.pcbl includes lib/mid.pcbl (line 2), which includes leaf.pcbl (line 3);
    paths relative to the current directory, as a user types them."""
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "main.pcbl", 'robot cart\ninclude "lib/mid.pcbl"\n'
          "behavior Main {\n  output o: float\n  every 1 { o <- 1.0 }\n}\n"
          "connect Main.o -> motor.force\n")
    write(tmp_path, "lib/mid.pcbl", "# the middle\nconst M = 1\n  include \"leaf.pcbl\"\n"
          "behavior Mid {\n  register r: float = M\n  every 1 { r = r + 1 }\n}\n")
    return tmp_path


def test_error_in_a_nested_include_notes_every_level(nested):
    write(nested, "lib/leaf.pcbl", "const BAD = 1 / 0\n")
    found, sources = diagnostics_of("main.pcbl")
    assert len(found) == 1
    d = found[0]
    assert str(d.span) == "lib/leaf.pcbl:1:13"
    assert d.notes == ("included from lib/mid.pcbl:3:3", "included from main.pcbl:2:1")
    assert d.render(sources).splitlines() == [
        "lib/leaf.pcbl:1:13: error: division by zero",
        "    const BAD = 1 / 0",
        "                ^~~~~",
        "    note: included from lib/mid.pcbl:3:3",
        "    note: included from main.pcbl:2:1",
    ]


def test_notes_come_after_the_hint_and_the_cli_prints_them(nested, capsys):
    write(nested, "lib/leaf.pcbl", "const SPEED = 2\nconst USE = SPED\n")
    assert cli.main(["check", "main.pcbl"]) == 1
    err = capsys.readouterr().err.splitlines()
    start = err.index("lib/leaf.pcbl:2:13: error: unknown name `SPED`")
    assert err[start + 3:start + 6] == ["    hint: did you mean `SPEED`?",
                                        "    note: included from lib/mid.pcbl:3:3",
                                        "    note: included from main.pcbl:2:1"]
    assert err[-1] == "main.pcbl: 1 error"


def test_a_warning_in_an_include_is_noted_too(nested):
    write(nested, "lib/leaf.pcbl", "const UNUSED = 3\n")
    linked = check_file("main.pcbl")
    [d] = linked.diagnostics
    assert d.message == "constant `UNUSED` is never used"
    assert d.notes == ("included from lib/mid.pcbl:3:3", "included from main.pcbl:2:1")
    assert "note: included from main.pcbl:2:1" in pcbl.load("main.pcbl").render_warnings()


def test_syntax_error_and_missing_file_in_an_include_are_noted(nested):
    write(nested, "lib/leaf.pcbl", "const = 1\n")
    found, _ = diagnostics_of("main.pcbl")
    assert {d.span.path for d in found} == {"lib/leaf.pcbl"}
    assert all(d.notes == ("included from lib/mid.pcbl:3:3", "included from main.pcbl:2:1")
               for d in found)
    write(nested, "lib/leaf.pcbl", 'include "gone.pcbl"\n')
    [d] = diagnostics_of("main.pcbl")[0]
    assert str(d.span) == "lib/leaf.pcbl:1:1" and "cannot include" in d.message
    assert d.notes == ("included from lib/mid.pcbl:3:3", "included from main.pcbl:2:1")


def test_diagnostics_in_the_root_file_have_no_notes(nested):
    write(nested, "lib/leaf.pcbl", "const L = 1\n")
    write(nested, "main.pcbl", 'robot cart\ninclude "lib/mid.pcbl"\nconst X = L + nope\n')
    [d] = diagnostics_of("main.pcbl")[0]
    assert d.span.path == "main.pcbl" and d.notes == ()
    assert "note:" not in d.render()


def test_a_file_included_through_two_paths_is_noted_through_the_first(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "lib/common.pcbl", "const SPARE = 1\n")
    write(tmp_path, "lib/a.pcbl", 'include "common.pcbl"\n')
    write(tmp_path, "b.pcbl", 'include "lib/../lib/common.pcbl"\n')
    write(tmp_path, "main.pcbl", 'include "lib/a.pcbl"\ninclude "b.pcbl"\n'
          "behavior M {\n  every 5 { log 1 }\n}\n")
    linked = check_file("main.pcbl")
    assert [(str(d.span), d.notes) for d in linked.diagnostics] == [
        ("lib/common.pcbl:1:1", ("included from lib/a.pcbl:1:1", "included from main.pcbl:1:1"))]


def test_rendering_without_notes_is_unchanged():
    d = error(Span("x.pcbl", 1, 1), "boom", "try again")
    assert d.render() == "x.pcbl:1:1: error: boom\n    hint: try again"
    assert d.with_notes(("included from y.pcbl:2:1",)).render().endswith(
        "    hint: try again\n    note: included from y.pcbl:2:1")
    assert d.with_notes(()) is d
    assert d == d.with_notes(("n",))           # notes do not change identity or order
    assert isinstance(d.with_notes(("n",)), Diagnostic)


# -- 3. a program that does nothing --------------------------------------------------------

@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n"])
def test_an_empty_program_is_a_warning_at_its_start(text):
    linked = check_text(text, "empty.pcbl")
    [d] = linked.diagnostics
    assert (str(d.span), d.severity) == ("empty.pcbl:1:1", "warning")
    assert d.message.startswith("the program is empty")
    assert "behavior Hello" in d.hint


def test_a_program_without_behaviors_is_one_warning_at_its_robot_line():
    linked = check_text("# gains\nrobot cart\nconst A = 1\nconst B = A + 1\n", "gains.pcbl")
    [d] = linked.diagnostics                    # and no "constant is never used"
    assert (str(d.span), d.severity) == ("gains.pcbl:2:1", "warning")
    assert d.message == "the program has no behaviors: it does nothing when run"
    assert "include" in d.hint


def test_a_program_without_behaviors_and_robot_is_warned_at_line_1(tmp_path, capsys):
    path = write(tmp_path, "defs.pcbl", "\ndef twice(x) = 2 * x\nshared s: int = 0\n")
    assert cli.main(["check", path]) == 0
    captured = capsys.readouterr()
    assert f"{path}:1:1: warning: the program has no behaviors" in captured.err
    assert f"{path}: ok (1 warning)" in captured.out


def test_robot_line_of_an_included_file_is_not_the_place(tmp_path):
    write(tmp_path, "body.pcbl", "robot cart\nconst W = 2\n")
    main = write(tmp_path, "main.pcbl", '# top\ninclude "body.pcbl"\n')
    [d] = check_file(main).diagnostics
    assert str(d.span) == f"{main}:1:1" and d.notes == ()


def test_one_behavior_is_enough():
    assert check_text("behavior A {\n  every 5 { log 1 }\n}\n").diagnostics == ()


# -- 4. the shipped controllers ---------------------------------------------------------------

def test_shipped_controllers_check_with_zero_warnings(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    files = sorted(str(p.relative_to(ROOT)) for p in GENGHIS.glob("*.pcbl")) + \
        sorted(str(p.relative_to(ROOT)) for p in (ROOT / "controllers" / "examples").glob("*.pcbl"))
    assert cli.main(["check", *files]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    lines = captured.out.splitlines()
    assert len(lines) == len(files)
    ok = {line.split(":")[0] for line in lines if line.endswith(": ok")}
    assert ok == {f"controllers/genghis/{n}.pcbl"
                  for n in ("genghis", "learned_gait", "tokens_no_ccn", "tripod")} | \
        {f"controllers/examples/{n}.pcbl" for n in ("cart_bumper", "cart_follow", "cart_patrol")}
    for name in ("body", "legs", "posture2dof", "posture", "terrain", "gait", "heading", "path"):
        assert f"controllers/genghis/{name}.pcbl: checked as part of " \
               "controllers/genghis/genghis.pcbl" in lines


def test_whole_controllers_have_no_warnings():
    for name in ("genghis", "learned_gait", "tokens_no_ccn", "tripod"):
        assert check_file(str(GENGHIS / f"{name}.pcbl")).diagnostics == (), name


def test_the_body_file_alone_says_it_has_no_behaviors():
    body = GENGHIS / "body.pcbl"
    [d] = check_file(str(body)).diagnostics
    robot = body.read_text("utf-8").splitlines().index("robot genghis") + 1
    assert d.message.startswith("the program has no behaviors") and d.span.line == robot


# -- 5. each diagnostic once ----------------------------------------------------------------

@pytest.fixture
def shared_include(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "lib/c.pcbl", "const C = 1\nconst SPARE = 2\n")
    for name in ("a", "b"):
        write(tmp_path, f"{name}.pcbl", f'include "lib/c.pcbl"\nbehavior {name.upper()} {{\n'
              "  register r: int = C\n  every 5 { log r }\n}\n")
    return tmp_path


def test_a_warning_of_a_shared_include_is_printed_once(shared_include, capsys):
    assert cli.main(["check", "a.pcbl", "b.pcbl"]) == 0
    captured = capsys.readouterr()
    assert captured.err.count("warning: constant `SPARE` is never used") == 1
    assert "note: included from a.pcbl:1:1" in captured.err
    assert captured.out.splitlines() == ["a.pcbl: ok (1 warning)",
                                         "b.pcbl: ok (1 warning, shown above)"]


def test_an_error_of_a_shared_include_is_printed_once(shared_include, capsys):
    write(shared_include, "lib/c.pcbl", "const C = 1 / 0\n")
    assert cli.main(["check", "a.pcbl", "b.pcbl"]) == 1
    err = capsys.readouterr().err
    assert err.count("error: division by zero") == 1
    assert err.splitlines()[-2:] == ["a.pcbl: 1 error", "b.pcbl: 1 error (shown above)"]


def test_an_included_file_on_the_command_line_is_checked_through_its_includer(shared_include,
                                                                            capsys):
    assert cli.main(["check", "lib/c.pcbl", "b.pcbl", "a.pcbl"]) == 0
    captured = capsys.readouterr()
    assert captured.out.splitlines() == ["lib/c.pcbl: checked as part of b.pcbl",
                                         "b.pcbl: ok (1 warning)",
                                         "a.pcbl: ok (1 warning, shown above)"]
    assert "no behaviors" not in captured.err


def test_check_files_mutual_includes_and_repeats(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "x.pcbl", 'include "y.pcbl"\nbehavior X {\n  every 5 { log 1 }\n}\n')
    write(tmp_path, "y.pcbl", 'include "x.pcbl"\nbehavior Y {\n  every 5 { log 2 }\n}\n')
    results = check_files(["y.pcbl", "x.pcbl", "y.pcbl"])
    assert [(r.path, r.part_of) for r in results] == [("y.pcbl", None), ("x.pcbl", "y.pcbl"),
                                                      ("y.pcbl", None)]
    assert results[0].errors == 0 and results[1].diagnostics == []


def test_check_files_with_a_file_that_does_not_parse(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "bad.pcbl", 'include "lib.pcbl"\nbehavior {\n')
    write(tmp_path, "lib.pcbl", "const L = 1\n")
    results = check_files(["bad.pcbl", "lib.pcbl"])
    assert results[0].errors >= 1
    assert results[1].part_of is None            # bad.pcbl never got as far as its include
    assert results[1].fresh[0].message.startswith("the program has no behaviors")


# -- the examples of docs/language.md --------------------------------------------------------

NAMED_BLOCK = re.compile(r"^```pcbl\n(# (\S+\.pcbl)\n.*?)^```", re.S | re.M)


def test_the_layer_spanning_example_of_the_reference(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = {m.group(2): m.group(1) for m in NAMED_BLOCK.finditer(DOC.read_text("utf-8"))}
    assert {"cart_base.pcbl", "cart_more.pcbl"} <= set(blocks)
    for name in ("cart_base.pcbl", "cart_more.pcbl"):
        write(tmp_path, name, blocks[name])
    program = pcbl.load("cart_more.pcbl")
    assert not program.warnings
    assert program.layers == ["cruise", "avoid", "wander"]
    assert program.upto("cruise").instances == ["Cruise", "Report"]
    session = program.upto("cruise").bind(log=None)
    session.run(60)
    assert session.faults == []


def test_the_include_note_example_of_the_reference(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "main.pcbl", 'robot cart\ninclude "lib/drive.pcbl"\n')
    write(tmp_path, "lib/drive.pcbl", 'include "gains.pcbl"\nbehavior Drive {\n'
          "  output force: float\n  every 1 { force <- GIAN * 0.5 }\n}\n"
          "connect Drive.force -> motor.force\n")
    write(tmp_path, "lib/gains.pcbl", "const GAIN = 2.0\n")
    assert cli.main(["check", "main.pcbl"]) == 1
    shown = capsys.readouterr().err.rsplit("\n", 2)[0]
    text = DOC.read_text("utf-8")
    assert shown in text, shown
