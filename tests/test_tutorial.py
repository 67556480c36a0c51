"""The tutorial's shown commands print what it shows (docs/tutorial.md), run as its
reader runs them.

The rules, also stated in a comment at the top of docs/tutorial.md:

- In a code block, a line that starts with ``$ `` is a command; the lines after it, up
  to the next ``$ `` line or the end of the block, are what it prints: its standard
  output and standard error together, as a terminal shows them.
- ``<!-- file: NAME -->`` on the line before a ```` ```pcbl ```` block makes the block
  the file NAME the reader creates; ``<!-- edit: NAME: OLD => NEW -->`` is a change the
  text asks the reader to make (the first OLD in NAME becomes NEW).
- In a shown output, a line ``...`` stands for any number of lines (none too), and
  ``...`` inside a line for any text (a time, a rate); everything else must match
  exactly, line by line.
- The commands run in the order shown, in one temporary directory (where the reader's
  files are created), with the repository's ``controllers/`` linked in, by ``sh``; the
  ``pcbl`` they find is the console script installed beside this Python (else
  ``python -m pcbl``), running this checkout (first on PYTHONPATH).
"""
from __future__ import annotations

import os
import re
import subprocess
import sys

from conftest import ROOT

TUTORIAL = ROOT / "docs" / "tutorial.md"
FILE = re.compile(r"<!-- file: (\S+) -->")
EDIT = re.compile(r"<!-- edit: (\S+): (.+?) => (.+?) -->")
ELIDED = "..."


def steps(text: str) -> list[tuple]:
    """The tutorial in order: ("file", NAME, TEXT), ("edit", NAME, OLD, NEW) and
    ("run", COMMAND, SHOWN OUTPUT LINES, LINE NUMBER)."""
    lines, out, pending, i = text.splitlines(), [], None, 0
    while i < len(lines):
        line = lines[i]
        if match := FILE.fullmatch(line.strip()):
            pending = match.group(1)
        elif match := EDIT.fullmatch(line.strip()):
            out.append(("edit", *match.groups()))
        elif line.startswith("```"):
            end = lines.index("```", i + 1)
            body = lines[i + 1:end]
            if pending is not None:
                assert line == "```pcbl", f"docs/tutorial.md:{i + 1}: a file is a pcbl block"
                out.append(("file", pending, "\n".join(body) + "\n"))
                pending = None
            else:
                out += _commands(body, i + 2)
            i = end
        i += 1
    return out


def _commands(body: list[str], first: int) -> list[tuple]:
    out = []
    for k, line in enumerate(body):
        if line.startswith("$ "):
            out.append(["run", line[2:], [], first + k])
        elif out:
            out[-1][2].append(line)
    return [tuple(step) for step in out]


def matches(shown: list[str], printed: str) -> bool:
    """Whether ``printed`` is what ``shown`` shows, by the rules above."""
    pattern = "".join(r"(?:.*\n)*?" if line == ELIDED else
                      ".*?".join(map(re.escape, line.split(ELIDED))) + r"\n"
                      for line in shown)
    return re.fullmatch(pattern, printed) is not None


def _environment(tmp_path) -> dict[str, str]:
    beside = os.path.join(os.path.dirname(sys.executable), "pcbl")
    if os.path.exists(beside):
        bin_dir = os.path.dirname(beside)
    else:
        bin_dir = str(tmp_path / "bin")
        os.mkdir(bin_dir)
        shim = os.path.join(bin_dir, "pcbl")
        with open(shim, "w", encoding="utf-8") as f:
            f.write(f'#!/bin/sh\nexec "{sys.executable}" -m pcbl "$@"\n')
        os.chmod(shim, 0o755)
    return {**os.environ, "PATH": bin_dir + os.pathsep + os.environ.get("PATH", ""),
            "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1"}


def test_the_rules_see_the_whole_tutorial():
    found = steps(TUTORIAL.read_text(encoding="utf-8"))
    runs = [s for s in found if s[0] == "run"]
    assert {s[1] for s in found if s[0] == "file"} == {"hello.pcbl", "cruise.pcbl", "patrol.pcbl"}
    assert len(runs) >= 7 and all(s[2] for s in runs)      # each shows what it prints
    assert "pcbl check hello.pcbl" in [s[1] for s in runs]


def test_matching_is_strict_but_for_the_elisions():
    assert matches(["a", "b"], "a\nb\n")
    assert not matches(["a", "b"], "a\nb\nc\n") and not matches(["a"], "a \n")
    assert matches(["a", "...", "z"], "a\nz\n") and matches(["a", "..."], "a\nb\nc\n")
    assert matches(['{"wall_s": ...}'], '{"wall_s": 0.25}\n')
    assert not matches(["x ... y"], "x 1 z\n")
    assert not matches(["t=1 a"], "t=1 b\n")


def test_tutorial_commands_print_what_it_shows(tmp_path):
    os.symlink(ROOT / "controllers", tmp_path / "controllers")
    env = _environment(tmp_path)
    wrong = []
    for step in steps(TUTORIAL.read_text(encoding="utf-8")):
        if step[0] == "file":
            (tmp_path / step[1]).write_text(step[2], encoding="utf-8")
        elif step[0] == "edit":
            path, old, new = tmp_path / step[1], step[2], step[3]
            text = path.read_text(encoding="utf-8")
            assert old in text, step
            path.write_text(text.replace(old, new, 1), encoding="utf-8")
        else:
            _, command, shown, line = step
            done = subprocess.run(["sh", "-c", command], cwd=tmp_path, env=env, timeout=120,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            assert done.returncode in (0, 1), (command, done.stdout)    # no usage or bug
            if not matches(shown, done.stdout):
                wrong.append(f"docs/tutorial.md:{line}: $ {command}\n--- shown\n"
                             + "\n".join(shown) + "\n--- printed\n" + done.stdout)
    assert not wrong, "\n".join(wrong)
