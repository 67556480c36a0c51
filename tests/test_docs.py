"""The documentation tells the truth: its complete programs check and run, the
embedding example runs, and the reference lists every built-in and limit."""
from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest
from conftest import ROOT

DOCS = ROOT / "docs"
FENCE = re.compile(r"^```pcbl\n(.*?)^```", re.S | re.M)



def complete_blocks(name: str) -> list[tuple[str, str]]:
    """(label, text) of the ```pcbl blocks of docs/NAME (or README.md) that are whole
    programs: their first line is a `robot` line or a `# complete` comment."""
    text = (ROOT / name if name == "README.md" else DOCS / name).read_text(encoding="utf-8")
    out = []
    for match in FENCE.finditer(text):
        block = match.group(1)
        first = block.lstrip().splitlines()[0] if block.strip() else ""
        if first.startswith("robot ") or first.startswith("# complete"):
            line = text.count("\n", 0, match.start()) + 2
            prefix = "" if name == "README.md" else "docs/"
            out.append((f"{prefix}{name}:{line}", block))
    return out


BLOCKS = [b for doc in ("tutorial.md", "language.md", "README.md")
          for b in complete_blocks(doc)]


def test_there_are_complete_blocks():
    assert len(complete_blocks("tutorial.md")) >= 4
    assert len(complete_blocks("language.md")) >= 10


@pytest.mark.parametrize("label,text", BLOCKS, ids=[label for label, _ in BLOCKS])
def test_complete_block_checks(label, text):
    from pcbl.lang.checker import check_text

    linked = check_text(text, path=label)
    assert [d.render(linked.sources) for d in linked.diagnostics] == []   # no warnings


@pytest.mark.parametrize("label,text", BLOCKS, ids=[label for label, _ in BLOCKS])
def test_complete_block_runs(label, text):
    import pcbl

    session = pcbl.loads(text, path=label).bind(log=None)
    session.run(30)
    assert session.slice == 30
    if "Fragile" not in text:                    # the fault example faults on purpose
        assert session.faults == [], [session.render_fault(f) for f in session.faults]


def test_language_example_of_priority_and_suppression():
    import pcbl

    label, text = next(b for b in BLOCKS if "behavior Low" in b[1])
    session = pcbl.loads(text, path=label).bind(log=None)
    session.run(8)
    assert session.logs == [
        "t=0 Target: v 0 received false", "t=1 Target: v 1 received true",
        "t=2 Target: v 1 received true", "t=3 Target: v 100 received true",
        "t=4 Target: v 100 received false", "t=5 Target: v 100 received false",
        "t=6 Target: v 1 received true", "t=7 Target: v 1 received true"]


def test_tutorial_hello_output():
    import pcbl

    label, text = complete_blocks("tutorial.md")[0]
    session = pcbl.loads(text, path=label).bind(log=None)
    session.run(7)
    tutorial = (DOCS / "tutorial.md").read_text(encoding="utf-8")
    for line in session.logs:
        assert line in tutorial


def test_bumper_example_in_tutorial_is_the_shipped_controller():
    tutorial = (DOCS / "tutorial.md").read_text(encoding="utf-8")
    shipped = (ROOT / "controllers" / "examples" / "cart_bumper.pcbl").read_text()
    body = shipped[shipped.index("robot cart"):]
    assert body in tutorial


def test_embed_example_runs():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    done = subprocess.run([sys.executable, str(DOCS / "examples" / "embed.py")],
                          capture_output=True, text=True, env=env, timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "t=0 Thermostat: temperature 15.0 wanted 20.0"
    assert any(l.startswith("after 250 slices:") and "switches=" in l for l in lines)
    assert any(l.startswith("offset=2.0,") and l.endswith("faults=0") for l in lines)
    assert lines[-1].startswith("summary: {'distance': 0.0, 'falls': 0, 'heater_slices': ")
    temperature = float(re.search(r"after 250 slices: ([0-9.]+) C", done.stdout).group(1))
    assert 18.5 <= temperature <= 21.5                  # the thermostat holds 20 C


def test_reference_lists_every_builtin():
    from pcbl.core.builtins import BUILTINS

    reference = (DOCS / "language.md").read_text(encoding="utf-8")
    missing = [name for name in BUILTINS if f"`{name}`" not in reference]
    assert missing == []


def test_reference_lists_every_limit():
    from pcbl.core import limits

    reference = (DOCS / "language.md").read_text(encoding="utf-8")
    for name in dir(limits):
        if name.startswith("MAX_"):
            value = f"{getattr(limits, name):,}"
            assert f"| `{name}` | {value} |" in reference, name


def test_readme_starts_with_the_two_commands():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    start = lines.index("```")
    run, test = lines[start + 1], lines[start + 2]
    assert lines[start + 3] == "```"                  # exactly two commands
    assert run.startswith("python3 -m venv .venv && .venv/bin/pip install ")
    assert " && .venv/bin/pcbl run controllers/" in run
    for path in re.findall(r"controllers/\S+\.pcbl", run):
        assert (ROOT / path).exists(), path
    install, pytest_command = re.fullmatch(
        r'python3 -m venv \.venv && \.venv/bin/pip install (".\[[a-z,]+\]") && '
        r'\.venv/bin/python (-m pytest -q -n auto)', test).groups()
    ci = (ROOT / ".ci" / "run").read_text()
    assert f'pip" install --quiet {install}' in ci     # CI installs what the README says
    assert f'/bin/python" {pytest_command} ||' in ci  # and runs its command, all of it


def _logs_of(marker: str, slices: int) -> list[str]:
    import pcbl

    label, text = next(b for b in BLOCKS if marker in b[1])
    session = pcbl.loads(text, path=label).bind(log=None)
    session.run(slices)
    return session.logs


def test_language_example_of_timers_and_monostables():
    assert _logs_of("behavior Clocks", 8) == [
        "t=0 Clocks: kicked", "t=1 Clocks: kicked", "t=1 Clocks: settling",
        "t=2 Clocks: kicked", "t=2 Clocks: settling", "t=3 Clocks: settling",
        "t=4 Clocks: settling", "t=5 Clocks: settled"]


def test_language_example_of_waits():
    assert _logs_of("behavior Process", 13) == [
        "t=0 Process: phase 1", "t=4 Process: phase 2", "t=8 Process: phase 2",
        "t=12 Process: phase 1"]


def test_language_example_of_a_fault():
    logs = _logs_of("behavior Fragile", 6)
    assert logs[2].startswith("t=3 Fragile: runtime error at ")
    assert logs[2].endswith("division by zero; behavior stopped")
    assert logs.count("t=4 Sturdy: still running") == 1


def test_reference_lists_every_keyword():
    from pcbl.lang import parser

    _keyword_types = parser._keyword_types
    reference = (DOCS / "language.md").read_text(encoding="utf-8")
    start = reference.index("The keywords cannot be used as names")
    listed = reference[start:reference.index("`.", start + 60)].split("`")[-1].split()
    assert sorted(listed) == sorted(_keyword_types())


def test_tutorial_outputs_are_real():
    """Each `$ pcbl run FILE --slices N` shown in the tutorial prints the log lines shown
    (FILE is the tutorial's program of that name, or a shipped controller)."""
    import pcbl

    tutorial = (DOCS / "tutorial.md").read_text(encoding="utf-8")
    programs = dict(zip(["hello.pcbl", "cruise.pcbl", "bumper.pcbl", "patrol.pcbl"],
                        [text for _, text in complete_blocks("tutorial.md")]))
    shown = re.findall(r"^\$ pcbl run (\S+) --slices (\d+)[^\n]*\n(.*?)^```", tutorial,
                       re.S | re.M)
    assert len(shown) >= 4
    for name, slices, output in shown:
        if name.startswith("controllers/"):
            program = pcbl.load(ROOT / name)
        else:
            program = pcbl.loads(programs[name], path=name)
        session = program.bind(log=None)
        session.run(int(slices))
        for line in output.splitlines():
            if line.startswith("t="):
                assert line in session.logs, (name, line)


def test_language_example_of_replication_and_combine():
    assert _logs_of("behavior Leg[leg in LEGS]", 3) == [
        "t=1 Body: total 60.0 heaviest 30.0 any up true",
        "t=2 Body: total 60.0 heaviest 30.0 any up true"]


def test_language_example_of_inhibition():
    assert _logs_of("behavior Censor", 7) == [
        "t=0 Ear: heard -1 false", "t=1 Ear: heard 0 true", "t=2 Ear: heard 1 true",
        "t=3 Ear: heard 2 true", "t=4 Ear: heard 2 false", "t=5 Ear: heard 2 false",
        "t=6 Ear: heard 5 true"]
