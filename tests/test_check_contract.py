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
Regenerate ``.check`` files with ``PCBL_UPDATE_GOLDEN=1``.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from pcbl.cli import commands as cli
from sim2d import registry

from test_checker_golden import HEXAPOD

ROOT = Path(__file__).resolve().parent.parent
FILES = sorted(p.relative_to(ROOT).as_posix()
               for top in ("tests", "controllers") for p in (ROOT / top).rglob("*.pcbl")
               if not p.name.startswith("_"))
UPDATE = os.environ.get("PCBL_UPDATE_GOLDEN") == "1"


@pytest.fixture(autouse=True)
def in_repository_with_test_robot(monkeypatch):
    """Paths as the fixtures spell them, and the checker fixtures' hexapod known to
    the registry as a host program would register its own robot."""
    monkeypatch.chdir(ROOT)
    monkeypatch.setitem(registry._REGISTERED, HEXAPOD.name, (HEXAPOD, None))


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
    elif check.exists() or (UPDATE and code == 1):
        if UPDATE:
            check.write_text(printed, encoding="utf-8")
        assert code == 1 and printed == check.read_text(encoding="utf-8")
    else:
        assert code == 0, printed
