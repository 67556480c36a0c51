"""Golden tests of the parser: AST dumps and rendered syntax errors.

``tests/golden/parse/*.pcbl`` must parse; their ``dump()`` is compared with the
``.ast`` file next to them.  ``tests/golden/parse/errors/*.pcbl`` must not parse; the
rendered diagnostics (paths relative to the repository) are compared with ``.err``.
Regenerate with ``PCBL_UPDATE_GOLDEN=1 pytest tests/test_parser_golden.py`` and read
the diff before keeping it.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from pcbl.lang.astdump import dump
from pcbl.lang.parser import parse
from pcbl.core.source import PCBLError

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "golden" / "parse"
UPDATE = os.environ.get("PCBL_UPDATE_GOLDEN") == "1"


def _relative(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _compare(actual: str, expected_file: Path) -> None:
    if UPDATE or not expected_file.exists():
        expected_file.write_text(actual, encoding="utf-8")
        if not UPDATE:
            pytest.fail(f"{_relative(expected_file)} was missing; written, check it")
    assert actual == expected_file.read_text(encoding="utf-8")


@pytest.mark.parametrize("fixture", sorted(GOLDEN.glob("*.pcbl")), ids=lambda p: p.stem)
def test_ast_dump(fixture: Path):
    program = parse(fixture.read_text(encoding="utf-8"), _relative(fixture))
    _compare(dump(program), fixture.with_suffix(".ast"))


@pytest.mark.parametrize("fixture", sorted((GOLDEN / "errors").glob("*.pcbl")),
                         ids=lambda p: p.stem)
def test_syntax_error(fixture: Path):
    with pytest.raises(PCBLError) as caught:
        parse(fixture.read_text(encoding="utf-8"), _relative(fixture))
    assert all(d.is_error for d in caught.value.diagnostics)
    _compare(caught.value.render() + "\n", fixture.with_suffix(".err"))


def test_there_are_enough_error_fixtures():
    assert len(list((GOLDEN / "errors").glob("*.pcbl"))) >= 12
