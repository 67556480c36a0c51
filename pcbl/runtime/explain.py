"""Traces read back and told in words (``pcbl explain TRACE --slice T``).

A trace (docs/trace.md) records every message of every slice with its wire and, for
a message that lost, the reason.  This module reads a trace file, checks its schema
and says for one slice (or a range) what each input and motor got and why the other
messages did not get through::

    motor.wheel[1].target = -0.6 from Avoid.speed (#2, cart_bumper.pcbl:31, priority 1)
      Cruise.speed = 0.8 lost: suppressed by #2 since slice 140, until 146 (#0, ...)

With ports named, it says only what reached those ports; a port nothing reached in
the slice is answered with the last slice something did.
"""
from __future__ import annotations

import json
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from functools import lru_cache

from pcbl.core.values import printable
from pcbl.runtime.trace import TRACE_SCHEMA


class TraceError(ValueError):
    """A trace file that cannot be read: ``path:line: what is wrong``."""


@dataclass(frozen=True)
class Query:
    """Slices ``first`` .. ``last`` (inclusive) and the ports asked about (none: all)."""

    first: int
    last: int
    ports: tuple[str, ...] = ()

    def wants(self, target: str) -> bool:
        return not self.ports or any(_port_pattern(p).fullmatch(target) for p in self.ports)

    def wants_instance(self, name: str) -> bool:
        """Whether registers, logs and faults of instance ``name`` are asked about."""
        return not self.ports or any(p == name or p.startswith(name + ".")
                                     or _port_pattern(p).fullmatch(name) for p in self.ports)


@lru_cache(maxsize=64)
def _port_pattern(port: str) -> re.Pattern:
    """A port, an instance (all its inputs), or a pattern where ``*`` matches any text;
    brackets are literal (``Step[3].go``)."""
    body = ".*".join(re.escape(part) for part in port.split("*"))
    return re.compile(f"{body}(\\..*)?")


def read(path: str) -> Iterator[dict]:
    """The records of a trace file, each checked to be a slice record of this schema."""
    try:
        stream = open(path, encoding="utf-8")
    except OSError as exc:
        raise TraceError(f"{printable(path)}: cannot read: {exc.strerror}") from None
    with stream:
        try:
            for number, line in enumerate(stream, 1):
                yield _record(path, number, line)
        except UnicodeDecodeError:
            raise TraceError(f"{printable(path)}: not UTF-8 text: not a trace") from None


def _record(path: str, number: int, line: str) -> dict:
    where = f"{printable(path)}:{number}"
    try:
        record = json.loads(line)
    except (ValueError, RecursionError):
        raise TraceError(f"{where}: not a JSON line: not a trace written by pcbl run "
                         "--trace") from None
    if not isinstance(record, dict) or not isinstance(record.get("slice"), int):
        raise TraceError(f"{where}: not a slice record (a JSON object with a \"slice\")")
    schema = record.get("schema")
    if schema != TRACE_SCHEMA:
        got = "no schema field (written before traces named their wires)" \
            if schema is None else f"schema {printable(str(schema))}"
        raise TraceError(f"{where}: {got}; this pcbl reads schema {TRACE_SCHEMA}: run the "
                         "program again with --trace")
    if not isinstance(record.get("delivered"), list) or \
            not all(isinstance(d, dict) and isinstance(d.get("to"), str)
                    for d in record["delivered"]):
        raise TraceError(f"{where}: \"delivered\" is not a list of deliveries")
    return record


def explain(records: Iterable[dict], query: Query) -> list[str]:
    """The lines that answer ``query`` from a trace's records."""
    lines: list[str] = []
    last_seen: dict[str, dict] = {}   # target -> its last delivery so far, with its slice
    answered, final = False, None
    for record in records:
        final = t = record["slice"]
        if t > query.last:
            break
        if t >= query.first:
            lines += _slice_lines(record, query, last_seen)
            answered = True
        elif query.ports:
            for d in record["delivered"]:
                if query.wants(d["to"]):
                    last_seen[d["to"]] = {**d, "slice": t}
    if not answered:
        asked = f"slice {query.first}" if query.last == query.first else \
            f"slices {query.first}..{query.last}"
        ends = "it is empty" if final is None else f"its last slice is {final}"
        raise TraceError(f"no {asked} in the trace: {ends}")
    return lines


def _slice_lines(record: dict, query: Query, last_seen: dict) -> list[str]:
    t = record["slice"]
    out = [f"slice {t}: inputs get what was sent in slice {t - 1}, motors what was sent "
           f"in slice {t}"]
    by_target: dict[str, list[dict]] = {}
    for d in record["delivered"]:
        if query.wants(d["to"]):
            by_target.setdefault(d["to"], []).append(d)
    for target, arrivals in by_target.items():
        out += _target_lines(target, arrivals)
    if query.ports:                                   # asked about, silent now
        out += [_silent_line(target, t, last) for target, last in last_seen.items()
                if target not in by_target]
    for port in query.ports:
        if not any(_port_pattern(port).fullmatch(target)
                   for target in (*by_target, *last_seen)):
            out.append(f"{printable(port)}: no message in slice {t}, nor before it in the "
                       "trace")
    for target, arrivals in by_target.items():
        last_seen[target] = {**arrivals[-1], "slice": t}
    out += _instance_lines(record, query)
    return out


def _target_lines(target: str, arrivals: list[dict]) -> list[str]:
    won = [d for d in arrivals if d.get("won")]
    lost = [d for d in arrivals if not d.get("won")]
    name = printable(target)
    if not won:
        head = f"{name}: nothing delivered"
    elif len(won) == 1:
        head = f"{name} = {_value(won[0])} from {_sender(won[0])} ({_wire(won[0])})"
    else:
        head = f"{name}: combine {printable(str(won[0].get('combine')))} of " + \
            ", ".join(f"{_sender(d)} = {_value(d)} ({_wire(d)})" for d in won)
    return [head] + [f"  {_sender(d)} = {_value(d)} lost: {_reason(d)} ({_wire(d)})"
                     for d in lost]


def _silent_line(target: str, t: int, last: dict) -> str:
    """An input or motor asked about that got no message in slice t, and its last one."""
    verdict = "delivered" if last.get("won") else f"lost: {_reason(last)}"
    return (f"{printable(target)}: no message in slice {t}; the last one was in slice "
            f"{last['slice']}: {_value(last)} from {_sender(last)} ({_wire(last)}), {verdict}")


def _instance_lines(record: dict, query: Query) -> list[str]:
    out = []
    changed: dict[str, list[str]] = {}
    for key, value in (record.get("registers") or {}).items():
        instance, _, register = key.rpartition(".")
        if query.wants_instance(instance):
            changed.setdefault(instance, []).append(f"{register} = {_json(value)}")
    out += [f"registers of {printable(instance)}: {printable(', '.join(values))}"
            for instance, values in changed.items()]
    for line in record.get("logs") or []:
        instance = str(line).split(" ", 1)[-1].split(":", 1)[0]
        if query.wants_instance(instance):
            out.append(f"log: {printable(str(line))}")
    for fault in record.get("faults") or []:
        if isinstance(fault, dict) and query.wants_instance(str(fault.get("instance"))):
            out.append(f"fault: {printable(str(fault.get('at')))}: "
                       f"{printable(str(fault.get('message')))} in "
                       f"{printable(str(fault.get('instance')))}; behavior stopped")
    return out


_REASONS = {
    "priority": lambda d: f"lower priority than #{d.get('by')}",
    "suppressed": lambda d: f"suppressed by #{d.get('by')} since slice {d.get('since')}, "
                            f"until {d.get('until')}",
    "inhibited": lambda d: f"inhibited by {printable(str(d.get('by')))} since slice "
                           f"{d.get('since')}, until {d.get('until')}",
    "combined": lambda d: f"combined: combine last keeps #{d.get('by')}, declared later",
    "injected": lambda d: "a host injection outranks every wire",
    "fault": lambda d: f"combine {d.get('combine')} could not merge the messages (a fault "
                       "of the receiver)",
}


def _reason(d: dict) -> str:
    why = _REASONS.get(d.get("reason"))
    return why(d) if why else f"reason {printable(str(d.get('reason')))}"


def _sender(d: dict) -> str:
    return "a host injection" if d.get("wire") is None else printable(str(d.get("from")))


def _wire(d: dict) -> str:
    if d.get("wire") is None:
        return "above every wire"
    at = f", {printable(str(d['at']))}" if d.get("at") else ""
    return f"#{d['wire']}{at}, priority {d.get('priority')}"


def _value(d: dict) -> str:
    return _json(d.get("value"))


def _json(value) -> str:
    """A value as the trace has it: strict JSON, control and bidi characters escaped."""
    return json.dumps(value)
