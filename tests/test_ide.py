"""pcbl.lang.ide, the editor's queries without a protocol: diagnostics as the checker
gives them, definitions, hover text, completion candidates and the outline."""
from __future__ import annotations

import pytest
from conftest import CONTROLLERS

from pcbl.core.source import Diagnostic, PCBLError, Source, Span
from pcbl.lang import ide
from pcbl.lang.checker import check_text
from pcbl.lang.ide import Position, Range

PROGRAM = """\
robot cart
const GAIN = 0.8
def scaled(x, k) = x * k * GAIN

layer cruise {
  behavior Cruise {
    input boost: float = 0.5 combine max
    output speed: float
    register ticks = 0
    whenever true {
      let v = scaled(boost, 2.0)
      speed <- v   # speed
      ticks = ticks + 1
    }
  }
  connect Cruise.speed -> motor.wheel[w].target for w in 1..2
}

behavior Booster {
  output more: float
  every 10 { more <- 0.1 }
}
connect Booster.more -> Cruise.boost
"""


def at(text: str, needle: str, offset: int = 0, nth: int = 0) -> Position:
    """Where the ``nth`` occurrence of ``needle`` starts, plus ``offset``."""
    i = -1
    for _ in range(nth + 1):
        i = text.index(needle, i + 1)
    i += offset
    return Position(text.count("\n", 0, i), i - (text.rfind("\n", 0, i) + 1))


def word(text: str, needle: str, nth: int = 0) -> Range:
    return Range(at(text, needle, nth=nth), at(text, needle, len(needle), nth=nth))


@pytest.fixture(scope="module")
def program() -> ide.Analysis:
    analysis = ide.analyse(PROGRAM, "prog.pcbl")
    assert analysis.diagnostics == [] and analysis.linked is not None
    return analysis


# -- diagnostics --------------------------------------------------------------------

def test_the_diagnostics_are_the_checkers():
    text = PROGRAM.replace("ticks + 1", "tikcs + 1").replace("every 10", "every 10.5")
    with pytest.raises(PCBLError) as raised:
        check_text(text, "prog.pcbl")
    found = ide.analyse(text, "prog.pcbl").diagnostics
    assert [(d.span, d.severity, d.message, d.hint) for d in found] == \
        [(d.span, d.severity, d.message, d.hint) for d in raised.value.diagnostics]
    assert len(found) == 2


def test_warnings_of_a_good_program_are_kept():
    analysis = ide.analyse(PROGRAM.replace("const GAIN = 0.8\n", "const GAIN = 0.8\nconst UNUSED = 1\n"),
                           "prog.pcbl")
    assert [(d.severity, d.message) for d in analysis.diagnostics] == \
        [("warning", "constant `UNUSED` is never used")]


def test_a_span_becomes_a_zero_based_range_with_an_exclusive_end():
    assert ide.span_range(Span("a", 3, 5, 3, 9)) == Range(Position(2, 4), Position(2, 9))
    assert ide.span_range(Span("a", 3, 5)) == Range(Position(2, 4), Position(2, 5))
    assert ide.span_range(Span("<builtin>", 0, 0)) == Range(Position(0, 0), Position(0, 1))


def test_the_message_carries_the_hint_and_the_notes():
    d = Diagnostic(Span("a", 1, 1), "error", "unknown name `x`", "did you mean `y`?",
                   ("included from b.pcbl:2:1",))
    assert ide.diagnostic_text(d) == ("unknown name `x`\nhint: did you mean `y`?\n"
                                      "note: included from b.pcbl:2:1")


def test_diagnostics_go_to_the_file_they_point_into(tmp_path):
    (tmp_path / "_lib.pcbl").write_text("const K = 1 +\n")
    root = tmp_path / "main.pcbl"
    analysis = ide.analyse('include "_lib.pcbl"\n' + PROGRAM, str(root))
    files = ide.by_file(analysis)
    assert files[str(root)] == []
    [d] = files[str(tmp_path / "_lib.pcbl")]
    assert d.message.startswith("expected an expression")


def test_an_included_file_is_read_with_read(tmp_path):
    """An editor's unsaved text of an included file is what gets checked."""
    (tmp_path / "_lib.pcbl").write_text("const K = 1\n")
    unsaved = {str(tmp_path / "_lib.pcbl"): "const K = 1 +\n"}

    def read(path: str) -> Source:
        return Source(path, unsaved[path]) if path in unsaved else Source.from_path(path)

    text = 'include "_lib.pcbl"\n' + PROGRAM.replace("ticks + 1", "ticks + K")
    assert ide.analyse(text, str(tmp_path / "main.pcbl")).diagnostics == []
    [d] = ide.analyse(text, str(tmp_path / "main.pcbl"), read).diagnostics
    assert d.span.path == str(tmp_path / "_lib.pcbl")


# -- definitions --------------------------------------------------------------------

@pytest.mark.parametrize("needle, offset, nth, declared, length", [
    ("Cruise.speed", 0, 0, "Cruise {", 6),           # a behavior in a connect line
    ("Cruise.speed", 8, 0, "speed: float", 5),       # its output
    ("Cruise.boost", 8, 0, "boost: float", 5),       # an input, as a wire's target
    ("speed <- v", 0, 0, "speed: float", 5),         # a port inside its behavior
    ("ticks + 1", 2, 0, "ticks = 0", 5),             # a register
    ("GAIN", 0, 1, "GAIN = 0.8", 4),                 # a constant (used in a def)
    ("scaled(boost", 1, 0, "scaled(x", 6),           # a def
    ("k * GAIN", 0, 0, "k)", 1),                     # a def's parameter
    ("v   #", 0, 0, "v = scaled", 1),                # a let
    ("w].target", 0, 0, "w in 1..2", 1),             # a connect's loop variable
    ("Booster.more", 0, 0, "Booster {", 7),          # a behavior declared later
])
def test_definition_is_the_declared_name(program, needle, offset, nth, declared, length):
    found = ide.definition(program, at(PROGRAM, needle, offset, nth))
    assert found == ide.Location("prog.pcbl", Range(at(PROGRAM, declared),
                                                    at(PROGRAM, declared, length)))


@pytest.mark.parametrize("needle, offset", [
    ("# speed", 3),                   # in a comment
    ("motor.wheel", 0),               # a keyword
    ("true {", 0),
    ("combine max", 9),               # a combine mode is no declared name
])
def test_no_definition(program, needle, offset):
    assert ide.definition(program, at(PROGRAM, needle, offset)) is None


def test_definition_in_an_included_file_and_of_the_include(tmp_path):
    lib = tmp_path / "_lib.pcbl"
    lib.write_text("# constants\nconst K = 1\n")
    text = 'include "_lib.pcbl"\n' + PROGRAM.replace("ticks + 1", "ticks + K")
    analysis = ide.analyse(text, str(tmp_path / "main.pcbl"))
    found = ide.definition(analysis, at(text, "K\n"))
    assert (found.path, found.range) == (str(lib), Range(Position(1, 6), Position(1, 7)))
    include = ide.definition(analysis, at(text, "_lib"))
    assert (include.path, include.range) == (str(lib), Range(Position(0, 0), Position(0, 0)))
    missing = ide.analyse('include "_none.pcbl"\n' + PROGRAM, str(tmp_path / "m.pcbl"))
    assert ide.definition(missing, Position(0, 12)) is None


# -- hover --------------------------------------------------------------------------

def test_hover_of_a_register_shows_its_resolved_type_and_initial_value(program):
    text = ide.hover(program, at(PROGRAM, "ticks + 1"))
    assert text == ("```pcbl\nregister ticks = 0\n```\n\n"
                    "register of `Cruise`; type `int`; initial value `0`")


def test_hover_of_an_input_shows_its_type_and_default(program):
    text = ide.hover(program, at(PROGRAM, "boost, 2.0"))
    assert "input boost: float = 0.5 combine max" in text
    assert "input of `Cruise`; type `float`; default `0.5`" in text


def test_hover_of_a_behavior_lists_its_inputs_and_outputs(program):
    text = ide.hover(program, at(PROGRAM, "Cruise.boost"))
    assert text == ("```pcbl\nbehavior Cruise\n```\n\ninputs: `boost: float`\n\n"
                    "outputs: `speed: float`\n\nlayer `cruise`")


def test_hover_of_a_constant_and_a_def(program):
    assert ide.hover(program, at(PROGRAM, "GAIN", nth=1)) == \
        "```pcbl\nconst GAIN = 0.8\n```\n\nconstant; value `0.8`"
    assert ide.hover(program, at(PROGRAM, "scaled(boost")) == \
        "```pcbl\ndef scaled(x, k) = x * k * GAIN\n```\n\ndef; parameters: `x`, `k`"


def test_hover_of_a_robot_signal_and_a_builtin(program):
    motor = ide.hover(program, at(PROGRAM, "wheel["))
    assert "`motor.wheel[i].target: float`" in motor and "indices: 1, 2" in motor
    text = "robot cart\nbehavior B {\n  output o: float\n  whenever sensor.bumper { o <- abs(-1.0); log o }\n}\n"
    analysis = ide.analyse(text, "b.pcbl")
    assert "`sensor.bumper: bool`" in ide.hover(analysis, at(text, "bumper"))
    assert ide.hover(analysis, at(text, "abs")).endswith("absolute value")
    assert ide.hover(analysis, at(text, "log")) is None     # the statement, not log(x)


def test_hover_of_the_robot_lists_its_sensors_and_motors(program):
    text = ide.hover(program, Position(0, 7))
    assert text.startswith("robot `cart`: ")
    assert "motors: `motor.force`, `motor.wheel`, `motor.led`" in text
    assert ide.definition(program, Position(0, 7)) is None


def test_hover_without_a_checked_program_shows_the_declaration(program):
    text = PROGRAM.replace("ticks + 1", "ticks + nope")
    analysis = ide.analyse(text, "prog.pcbl")
    assert analysis.linked is None
    assert ide.hover(analysis, at(text, "ticks +")) == \
        "```pcbl\nregister ticks = 0\n```\n\nregister of `Cruise`"


# -- completion ---------------------------------------------------------------------

def labels(analysis: ide.Analysis, pos: Position) -> list[str]:
    return [c.label for c in ide.completions(analysis, pos)]


def test_completion_after_connect_names_the_behaviors():
    text = PROGRAM + "connect \n"
    analysis = ide.analyse(text, "prog.pcbl")
    assert analysis.diagnostics                       # the line is unfinished
    end = Position(PROGRAM.count("\n"), 8)
    assert labels(analysis, end) == ["Cruise", "Booster"]
    assert "Cruise" not in labels(analysis, Position(end.line, 7))   # `connect` itself


def test_completion_of_ports_outputs_before_the_arrow_and_inputs_after():
    text = PROGRAM + "connect Booster.\nconnect Booster.more -> Cruise.\n"
    analysis = ide.analyse(text, "prog.pcbl")
    line = PROGRAM.count("\n")
    assert labels(analysis, Position(line, 16)) == ["more"]
    assert labels(analysis, Position(line + 1, 31)) == ["boost"]
    assert labels(analysis, Position(line + 1, 24)) == ["Cruise", "Booster", "motor"]


def test_completion_of_the_robots_sensors_and_motors():
    text = PROGRAM.replace("  }\n  connect", "    whenever sensor.\n  }\n  connect")
    analysis = ide.analyse(text, "prog.pcbl")
    sensors = labels(analysis, at(text, "sensor.", 7))
    assert "bumper" in sensors and "position" in sensors
    assert labels(analysis, at(text, "wheel[")) == ["force", "wheel", "led"]
    assert labels(analysis, at(text, "target")) == ["target"]
    text = text.replace("robot cart\n", "")
    assert labels(ide.analyse(text, "prog.pcbl"), at(text, "sensor.", 7)) == []


def test_completion_in_an_expression_names_what_is_in_scope(program):
    found = {c.label: c.kind for c in ide.completions(program, at(PROGRAM, "ticks + 1", 8))}
    assert {k: found[k] for k in ("ticks", "boost", "speed", "v", "GAIN", "scaled", "abs")} == {
        "ticks": "register", "boost": "input", "speed": "output", "v": "variable",
        "GAIN": "const", "scaled": "def", "abs": "builtin"}
    assert "more" not in found                        # Booster's
    in_def = labels(program, at(PROGRAM, "x * k"))
    assert in_def[:2] == ["x", "k"] and "ticks" not in in_def


def test_no_completion_in_a_comment_or_a_string(program):
    assert ide.completions(program, at(PROGRAM, "# speed", 3)) == []


# -- outline ------------------------------------------------------------------------

def test_the_outline_nests_behaviors_in_their_layer(program):
    layer, booster = ide.outline(program)
    assert (layer.name, layer.kind, [c.name for c in layer.children]) == \
        ("cruise", "layer", ["Cruise"])
    assert layer.range == Range(at(PROGRAM, "layer cruise"), at(PROGRAM, "}\n\nbehavior", 1))
    assert layer.selection == word(PROGRAM, "cruise")
    assert (booster.name, booster.kind, booster.children) == ("Booster", "behavior", ())
    assert booster.selection == word(PROGRAM, "Booster")


def test_a_file_that_does_not_parse_still_has_an_outline_when_its_bad_lines_go():
    text = PROGRAM.replace("every 10 {", "every 10 { more <- (")
    analysis = ide.analyse(text, "prog.pcbl")
    assert analysis.diagnostics and analysis.linked is None
    assert [s.name for s in ide.outline(analysis)] == ["cruise", "Booster"]
    hopeless = ide.analyse("behavior {{{", "bad.pcbl")
    assert ide.outline(hopeless) == []
    assert ide.hover(hopeless, Position(0, 3)) is None


# -- hostile and broken text --------------------------------------------------------

@pytest.mark.parametrize("name", ["genghis/gait.pcbl", "genghis/learned_gait.pcbl",
                                  "argos/legs.pcbl"])
def test_queries_never_fail_on_a_controller_cut_anywhere(name):
    """Every query at every few positions of a controller and of that controller cut
    off at six places (an unfinished edit) answers without raising."""
    text = (CONTROLLERS / name).read_text(encoding="utf-8")
    cuts = [len(text)] + [len(text) * k // 7 for k in range(1, 7)]
    for cut in cuts:
        analysis = ide.analyse(text[:cut], str(CONTROLLERS / name))
        ide.outline(analysis)
        for line, content in enumerate(analysis.lines[:200]):
            for character in range(0, len(content) + 2, 4):
                pos = Position(line, character)
                ide.hover(analysis, pos)
                ide.definition(analysis, pos)
                ide.completions(analysis, pos)
