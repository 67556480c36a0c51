"""docs/robots.md describes the Genghis simulator completely: every signal and every
option (with its default), so the reference cannot fall behind the simulator."""
from __future__ import annotations

import dataclasses

from conftest import ROOT

from sim2d.genghis import SPEC, GenghisOptions, create

DOC = (ROOT / "docs" / "robots.md").read_text(encoding="utf-8")
SECTION = DOC[DOC.index("## `genghis`"):]


def test_robots_doc_lists_every_genghis_signal():
    for kind, signals in (("sensor", SPEC.sensors), ("motor", SPEC.motors)):
        for s in signals:
            index = "[i]" if s.indices else ""
            field = f".{s.field}" if s.field else ""
            assert f"| `{kind}.{s.name}{index}{field}` | {s.type} |" in SECTION, s


def test_robots_doc_lists_every_genghis_option_with_its_default():
    for f in dataclasses.fields(GenghisOptions):
        assert f"| `{f.name}` | {f.default} |" in SECTION, f.name


def test_robots_doc_names_every_genghis_summary_figure():
    summary = SECTION[SECTION.index("Summary:"):]
    for key in create().summary():
        assert f"`{key}`" in summary, key
