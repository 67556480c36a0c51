"""Trace output: one JSON object per slice (``pcbl run --trace OUT.jsonl``).

The runtime calls ``tracer.on_slice(record)`` after each slice when a tracer is given
(see :mod:`pcbl.runtime.scheduler`).  Keys are sorted and separators compact, so two runs of the
same program, simulator and seed write the same bytes (docs/language.md section 7: a run is
fully determined).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import IO

from pcbl.core.values import to_json

TRACE_SCHEMA = 1
"""The version of the record format (docs/trace.md), in every record's ``schema``."""


def dumps(record: dict) -> str:
    """The one-line JSON text of a trace record."""
    return json.dumps(record, sort_keys=True, separators=(",", ":"))


class JsonlTracer:
    """Writes each slice record as one line to a text stream or a file path."""

    def __init__(self, file: IO[str] | str | Path):
        self._owned = isinstance(file, (str, Path))
        self.stream = open(file, "w", encoding="utf-8") if self._owned else file

    def on_slice(self, record: dict) -> None:
        self.stream.write(dumps(record) + "\n")

    def close(self) -> None:
        if self._owned:
            self.stream.close()


class ListTracer:
    """Keeps the records in memory (tests, the API)."""

    def __init__(self):
        self.records: list[dict] = []

    def on_slice(self, record: dict) -> None:
        self.records.append(record)


_WORD = 1 << 63


def trace_value(value):
    """A JSON-ready value for trace records, always writable as strict JSON
    (:func:`pcbl.core.values.to_json`, which ``--json`` uses too); the common scalars,
    which it returns as they are, are passed straight through."""
    cls = value.__class__
    if cls is str or cls is bool or cls is int and -_WORD < value < _WORD \
            or cls is float and value - value == 0.0:        # finite
        return value
    return to_json(value)
