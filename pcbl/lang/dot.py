"""The behavior network as Graphviz DOT text (``pcbl compile --emit dot``).

The same :class:`pcbl.lang.network.Network` that ``pcbl graph`` draws: one cluster
per layer holding its behaviors (tables: inputs | name | outputs), the sensors in
the first rank and the motors in the last, suppressors and inhibitors as circles
labelled ``S``/``I`` and their duration in slices.  Edges carry the bundled count
(``x6``) and, at the head, the priority where an input has wires of several
priorities (as the numbers "close to connections" of Figure 3.11).  ``dot -Tpng``
draws it; PCBL itself needs no Graphviz.
"""
from __future__ import annotations

from html import escape

from pcbl.lang.network import (BEHAVIOR, INHIBITOR, MOTOR, SENSOR, SUPPRESSOR, Network,
                               Node, Wire, contested)

_FILL = "#dde8f5"
_CONTEXT = "#e6e6e6"


def dot(net: Network, name: str) -> str:
    """The DOT text of ``net``, a digraph called ``name``."""
    lines = [f"digraph {_quote(name)} {{",
             "  rankdir=LR;",
             '  node [fontname="Helvetica", fontsize=10];',
             '  edge [fontname="Helvetica", fontsize=9, arrowsize=0.6];']
    for layer in net.layers:
        members = [n for n in net.boxes() if n.layer == layer]
        if not members:
            continue
        lines.append(f"  subgraph {_quote('cluster_' + layer)} {{")
        lines.append(f"    label={_quote('layer ' + layer)};")
        lines.append('    style="rounded"; color="#888888";')
        lines += [f"    {_node(n)}" for n in members]
        lines.append("  }")
    lines += [f"  {_node(n)}" for n in net.boxes() if n.layer is None]
    for kind, rank in ((SENSOR, "source"), (MOTOR, "sink")):
        nodes = net.boxes(kind)
        if nodes:
            lines.append(f"  subgraph {{ rank={rank};")
            lines += [f"    {_node(n)}" for n in nodes]
            lines.append("  }")
    lines += [f"  {_node(n)}" for n in net.nodes if n.kind in (SUPPRESSOR, INHIBITOR)]
    several = contested(net)
    sensors = {n.id for n in net.boxes(SENSOR)}
    lines += [f"  {_edge(w, several, w.source in sensors)}" for w in net.wires]
    lines.append("}")
    return "\n".join(lines) + "\n"


def _node(n: Node) -> str:
    if n.kind in (SUPPRESSOR, INHIBITOR):
        return (f"{_quote(n.id)} [shape=circle, width=0.3, fixedsize=true, "
                f"label={_quote(f'{n.label}{chr(10)}{n.duration}')}];")
    title = n.label + (f" x{n.count}" if n.kind == BEHAVIOR and n.count > 1 else "")
    cells = [_ports("i", n.inputs), f"<TD><B>{escape(title)}</B></TD>", _ports("o", n.outputs)]
    fill = _CONTEXT if n.context else "#ffffff" if n.kind != BEHAVIOR else _FILL
    table = (f'<TABLE BORDER="0" CELLBORDER="1" CELLSPACING="0" CELLPADDING="3" '
             f'BGCOLOR="{fill}"><TR>{"".join(c for c in cells if c)}</TR></TABLE>')
    return f"{_quote(n.id)} [shape=plaintext, label=<{table}>];"


def _ports(side: str, ports) -> str:
    """A column of port cells (inputs left, outputs right: rankdir=LR).  HTML-like
    labels, not records: Graphviz cannot route edges between records of one rank."""
    if not ports:
        return ""
    rows = "".join(f'<TR><TD PORT="{side}_{p}">{escape(p)}</TD></TR>' for p in ports)
    return f'<TD><TABLE BORDER="0" CELLBORDER="1" CELLSPACING="0">{rows}</TABLE></TD>'


def _edge(w: Wire, several: set, sensor: bool) -> str:
    tail = _quote(w.source) + (f":o_{w.source_port}" if w.source_port else "")
    head = _quote(w.target) + (f":i_{w.target_port}" if w.target_port else "")
    attrs = []
    label = (f"x{w.count}" if w.count > 1 else "") + (f" [{', '.join(w.only)}]" if w.only else "")
    if label:
        attrs.append(f"label={_quote(label.strip())}")
    if (w.target, w.target_port) in several or w.side:
        attrs.append(f"headlabel={_quote(str(w.priority))}")
    if w.count > 1:
        attrs.append("penwidth=2")
    if sensor:
        attrs.append('color="#999999"')
    if w.where:
        attrs.append(f"tooltip={_quote(w.where)}")
    return f"{tail} -> {head}" + (f" [{', '.join(attrs)}]" if attrs else "") + ";"


def _quote(text: str) -> str:
    """A DOT string."""
    return '"' + text.replace('"', '\\"').replace("\n", "\\n") + '"'
