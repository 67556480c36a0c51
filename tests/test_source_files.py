"""Issue 10, class 3: only regular files of at most limits.MAX_SOURCE_BYTES are read
as PCBL source, and `include` names only `.pcbl` files; anything else is a located
error, never a hang, a crash or a system file echoed into diagnostics."""
from __future__ import annotations

import os

import pytest

from conftest import ROOT
from pcbl.cli import commands as cli
from pcbl.core import limits
from pcbl.core.source import NotASourceFile, PCBLError, Source
from pcbl.lang.checker import check_file

PROGRAM = 'robot none\nbehavior B { every 1 { log 1 } }\n'


@pytest.mark.parametrize("path, reason", [
    ("/dev/zero", "not a regular file"),
    ("/dev/null", "not a regular file"),
    (str(ROOT / "controllers"), "it is a directory"),
    ("a\0b.pcbl", "NUL byte"),
])
def test_only_regular_files_are_read(path, reason):
    with pytest.raises(NotASourceFile) as info:
        Source.from_path(path)
    assert reason in info.value.strerror


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.pcbl"
    os.mkfifo(fifo)                      # no writer: a blocking open would never return
    with pytest.raises(NotASourceFile, match="not a regular file"):
        Source.from_path(fifo)


def test_the_size_is_checked_before_reading(tmp_path):
    big = tmp_path / "big.pcbl"
    with open(big, "wb") as f:
        f.truncate(limits.MAX_SOURCE_BYTES + 1)    # sparse: nothing to read, all to refuse
    with pytest.raises(NotASourceFile, match="larger than"):
        Source.from_path(big)


def test_the_check_command_reports_a_device_as_a_located_error(capsys):
    assert cli.main(["check", "/dev/zero"]) == cli.ERRORS
    err = capsys.readouterr().err
    assert "/dev/zero:1:1: error: cannot read /dev/zero: not a regular file" in err


def test_include_names_only_pcbl_files(tmp_path):
    main = tmp_path / "main.pcbl"
    main.write_text('include "/etc/passwd"\n' + PROGRAM)
    with pytest.raises(PCBLError) as info:
        check_file(str(main))
    (problem,) = info.value.diagnostics
    assert (problem.span.line, problem.message) == (
        1, 'cannot include "/etc/passwd": only `.pcbl` files can be included')
    assert "root:" not in info.value.render()           # nothing of the file was read


@pytest.mark.parametrize("make, reason", [
    (lambda p: os.mkfifo(p), "not a regular file"),
    (lambda p: os.mkdir(p), "it is a directory"),
])
def test_an_included_fifo_or_directory_is_a_located_error(tmp_path, make, reason):
    make(tmp_path / "lib.pcbl")
    main = tmp_path / "main.pcbl"
    main.write_text('include "lib.pcbl"\n' + PROGRAM)
    with pytest.raises(PCBLError) as info:
        check_file(str(main))
    (problem,) = info.value.diagnostics
    assert problem.span.line == 1
    assert problem.message.startswith(f'cannot include "lib.pcbl": {reason}')
