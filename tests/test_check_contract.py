"""`pcbl check` on every .pcbl file under tests/ and controllers/ does what the file's
fixture says (the issue's "done when"), through the real command-line entry point.

What a file's fixture says, in this order:
- a ``.err`` file beside it: exit 1, and the diagnostics printed start with its text;
- ``# E:`` marks in it: exit 1 (the exact diagnostics are pinned by
  tests/test_checker_golden.py);
- a ``.check`` file beside it (parse fixtures that are not whole programs): exit 1 and
  exactly those diagnostics;
- otherwise (``# W:`` marks, controllers, compiler and trace fixtures): exit 0.
Files starting with ``_`` are only included by others and are checked through them.
Regenerate ``.check`` files with ``PCBL_UPDATE_GOLDEN=1`` (``conftest.check_golden``:
only existing ones are rewritten; for a new one, create it empty first).
"""
from __future__ import annotations

import pytest
from conftest import ROOT, check_golden
from test_checker_golden import HEXAPOD

from pcbl.cli import commands as cli

FILES = sorted(p.relative_to(ROOT).as_posix()
               for top in ("tests", "controllers") for p in (ROOT / top).rglob("*.pcbl")
               if not p.name.startswith("_"))


@pytest.fixture(autouse=True)
def in_repository_with_test_robot(monkeypatch, robot_registry):
    """Paths as the fixtures spell them, and the checker fixtures' hexapod known to
    the registry as a host program would register its own robot (for this test only)."""
    monkeypatch.chdir(ROOT)
    robot_registry[HEXAPOD.name] = (HEXAPOD, None)


@pytest.mark.parametrize("name", FILES)
def test_pcbl_check_behaves_as_the_fixture_says(name, capsys):
    path = ROOT / name
    code = cli.main(["check", name])
    printed = capsys.readouterr().err
    assert "Traceback" not in printed and "internal error" not in printed
    err, check = path.with_suffix(".err"), path.with_suffix(".check")
    if err.exists():
        assert code == 1 and printed.startswith(err.read_text(encoding="utf-8").rstrip("\n"))
    elif "# E:" in path.read_text(encoding="utf-8"):
        assert code == 1
    elif check.exists():
        assert code == 1, printed
        check_golden(printed, check)
    else:
        assert code == 0, printed
