"""Issue 10, class 7 (in part): a string in `log` output cannot forge or hide a line:
newlines, terminal control characters and bidi overrides are written as escapes."""
from __future__ import annotations

import pcbl
from pcbl.core.values import format_value, printable


def test_unprintable_characters_are_escaped():
    assert printable("a\nb\tc\rd") == "a\\nb\\tc\\rd"
    assert printable("\x1b[2J") == "\\x1b[2J"
    assert printable("left\u202eright") == "left\\u202eright"
    assert printable("plain text, 25 °C") == "plain text, 25 °C"
    assert format_value(("x\n", {"k\n": "v\x00"})) == "[x\\n, {k\\n: v\\x00}]"


def test_a_logged_newline_stays_on_its_line():
    lines = []
    program = pcbl.loads('robot none\nbehavior B { on start { log "a\\nt=5 X: runtime error" } }\n')
    session = program.bind(None, log=lines.append)
    session.run(1)
    assert lines == ["t=0 B: a\\nt=5 X: runtime error"]


def test_a_native_cannot_forge_a_line_either():
    lines = []
    program = pcbl.loads('robot none\nbehavior B { on start { log shout() } }\n',
                         natives={"shout": lambda: "\x1b[31mred\n\u202e"})
    program.bind(None, log=lines.append).run(1)
    assert lines == ["t=0 B: \\x1b[31mred\\n\\u202e"]
