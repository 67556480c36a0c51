"""Trace output: one JSON object per slice (``pcbl run --trace OUT.jsonl``).

The runtime calls ``tracer.on_slice(record)`` after each slice when a tracer is given
(see :mod:`pcbl.runtime.scheduler`).  Keys are sorted and separators compact, so two runs of the
same program, simulator and seed write the same bytes (docs/language.md section 7: a run is
fully determined).
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import IO

from pcbl.core.limits import MAX_VALUE_DEPTH
from pcbl.core.values import TEXT_INT_BITS, Vec, format_value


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


def trace_value(value, depth: int = 0):
    """A JSON-ready value for trace records, always writable as strict JSON: NaN and
    infinities as the strings ``"nan"``, ``"inf"``, ``"-inf"`` (as
    :func:`pcbl.core.values.to_json`), an int too wide to write as digits
    (:data:`pcbl.core.values.TEXT_INT_BITS`) and values it does not know, such as
    transforms, as their printed text, lists, maps and sets nested deeper than
    MAX_VALUE_DEPTH cut there with the string ``"<deeper than 100>"`` (the run-time
    limits keep a program's own values within it; a host's set_register need not)."""
    cls = value.__class__
    if cls is float:
        return value if math.isfinite(value) else str(value)
    if cls is str or cls is bool or value is None:
        return value
    if cls is int:
        return value if value.bit_length() <= TEXT_INT_BITS else format_value(value)
    if isinstance(value, (tuple, dict, frozenset)) and cls is not Vec:
        if depth >= MAX_VALUE_DEPTH:
            return _TOO_DEEP
        if isinstance(value, dict):
            return {format_value(k): trace_value(v, depth + 1) for k, v in value.items()}
        items = [trace_value(v, depth + 1) for v in value]
        return sorted(items, key=repr) if isinstance(value, frozenset) else items
    if isinstance(value, Vec):
        return [trace_value(v) for v in value]
    return format_value(value)


_TOO_DEEP = f"<deeper than {MAX_VALUE_DEPTH}>"
