"""Golden checker fixtures: ``tests/golden/check/*.pcbl``.

Each offending line carries ``# E: substring`` or ``# W: substring`` (several may
follow each other on one line), as in mypy's test-data; the diagnostics the
checker reports must be exactly the marked ones: same file, line and severity,
with the substring in the message.  ``ok_*.pcbl`` fixtures carry no marks and must
check clean.  Files starting with ``_`` are only included by other fixtures.
``render_*.pcbl`` fixtures have a ``.err`` golden file: their full rendered output
(caret, hints and notes; ``conftest.check_golden``, so a missing one fails).
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest
from conftest import GOLDEN, ROOT, check_golden

from pcbl.core.source import ERROR, PCBLError
from pcbl.lang.checker import check_file
from sim2d.robot import RobotSpec, Signal

HERE = GOLDEN / "check"
FIXTURES = sorted(p for p in HERE.glob("*.pcbl") if not p.name.startswith("_"))
RENDERED = sorted(HERE.glob("render_*.pcbl"))
MARK = re.compile(r"#\s*([EW]):\s*(.*?)\s*(?=#\s*[EW]:|$)")

#: A six-legged test robot (the real genghis lives in sim2d; this keeps the
#: fixtures independent of it).
HEXAPOD = RobotSpec(
    "hexapod",
    sensors=(Signal("leg", "float", field="x", indices=tuple(range(1, 7))),
             Signal("leg", "float", field="z", indices=tuple(range(1, 7))),
             Signal("pitch", "float")),
    motors=(Signal("leg", "vec2", field="target", indices=tuple(range(1, 7))),
            Signal("beep", "bool")),
)
ROBOTS = {"hexapod": HEXAPOD}


def expectations(path: Path) -> set[tuple[str, int, str, str]]:
    out = set()
    for number, line in enumerate(path.read_text().splitlines(), 1):
        comment = line.find("#")
        for sev, text in MARK.findall(line[comment:] if comment >= 0 else ""):
            out.add((str(path), number, "error" if sev == "E" else "warning", text))
    return out


def diagnostics(path: Path):
    try:
        linked = check_file(str(path), robots=ROBOTS)
    except PCBLError as exc:
        return exc.diagnostics, exc.sources
    return list(linked.diagnostics), linked.sources


def rendered(path: Path) -> str:
    try:
        linked = check_file(str(path), robots=ROBOTS)
    except PCBLError as exc:
        return exc.render()
    return "\n".join(d.render(linked.sources) for d in linked.diagnostics)


@pytest.mark.parametrize("path", FIXTURES, ids=lambda p: p.stem)
def test_fixture(path: Path, monkeypatch):
    monkeypatch.chdir(ROOT)
    found, sources = diagnostics(path.relative_to(ROOT))
    expected = set()
    for name in sources:
        if not name.startswith("<"):
            expected |= expectations(Path(name))
    unmatched = set(expected)
    extra = []
    for d in found:
        hit = {e for e in expected if (e[0], e[1], e[2]) == (d.span.path, d.span.line, d.severity)
               and e[3] in d.message}
        if not hit:
            extra.append(f"{d.span}: {d.severity}: {d.message}")
        unmatched -= hit
    missing = [f"{p}:{line}: {sev}: {text}" for p, line, sev, text in sorted(unmatched)]
    assert not extra and not missing, "\nunexpected:\n  " + "\n  ".join(extra) + \
        "\nmissing:\n  " + "\n  ".join(missing)
    if path.name.startswith("ok_"):
        assert not [d for d in found if d.severity == ERROR]


def test_enough_distinct_mistakes():
    marks = set()
    for path in HERE.glob("*.pcbl"):
        marks |= {text for _, _, _, text in expectations(path)}
    assert len(marks) >= 25


def test_every_err_file_belongs_to_a_render_fixture():
    assert sorted(HERE.glob("*.err")) == [p.with_suffix(".err") for p in RENDERED]


@pytest.mark.parametrize("source", RENDERED, ids=lambda p: p.stem)
def test_rendered_output(source: Path, monkeypatch):
    monkeypatch.chdir(ROOT)
    check_golden(rendered(source.relative_to(ROOT)) + "\n", source.with_suffix(".err"))
