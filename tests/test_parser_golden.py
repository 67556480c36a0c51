"""Golden tests of the parser: AST dumps and rendered syntax errors.

``tests/golden/parse/*.pcbl`` must parse; their ``dump()`` is compared with the
``.ast`` file next to them.  ``tests/golden/parse/errors/*.pcbl`` must not parse; the
rendered diagnostics (paths relative to the repository) are compared with ``.err``.
Regenerate with ``PCBL_UPDATE_GOLDEN=1 pytest tests/test_parser_golden.py`` and read
the diff before keeping it (see ``conftest.check_golden``).
"""
from __future__ import annotations

from pathlib import Path

import pytest
from conftest import GOLDEN as GOLDEN_ROOT
from conftest import ROOT, check_golden

from pcbl.core.source import PCBLError
from pcbl.lang.astdump import dump
from pcbl.lang.parser import parse

GOLDEN = GOLDEN_ROOT / "parse"


def _relative(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


@pytest.mark.parametrize("fixture", sorted(GOLDEN.glob("*.pcbl")), ids=lambda p: p.stem)
def test_ast_dump(fixture: Path):
    program = parse(fixture.read_text(encoding="utf-8"), _relative(fixture))
    check_golden(dump(program), fixture.with_suffix(".ast"))


@pytest.mark.parametrize("fixture", sorted((GOLDEN / "errors").glob("*.pcbl")),
                         ids=lambda p: p.stem)
def test_syntax_error(fixture: Path):
    with pytest.raises(PCBLError) as caught:
        parse(fixture.read_text(encoding="utf-8"), _relative(fixture))
    assert all(d.is_error for d in caught.value.diagnostics)
    check_golden(caught.value.render() + "\n", fixture.with_suffix(".err"))


def test_there_are_enough_error_fixtures():
    assert len(list((GOLDEN / "errors").glob("*.pcbl"))) >= 12
