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

from pcbl.core.values import format_value, to_json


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


def trace_value(value):
    """A JSON-ready value for trace records (:func:`pcbl.core.values.to_json`, with values it
    does not know, such as transforms, as their printed text)."""
    value = to_json(value)
    if isinstance(value, list):
        return [trace_value(v) for v in value]
    if isinstance(value, dict):
        return {k: trace_value(v) for k, v in value.items()}
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return format_value(value)
