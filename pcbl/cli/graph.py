"""``pcbl graph``: the behavior network as a picture (PNG, SVG or PDF).

Drawn in the style of the dissertation's figures of the complete controller
(section 3.7.1, Figures 3.9-3.16) and of Brooks' subsumption diagrams: the layers
as bands stacked bottom to top, the sensors on the left edge and the motors on the
right; in each band the behaviors as boxes with their inputs on the left and their
outputs on the right, a replicated behavior as one box with a stack behind it and
its count (``x6``); a column per step of the flow towards the motors, so that most
wires run left to right (a wire back up, such as a retraction reported to the path
planner, curves back); the replicated wires bundled into one thick wire; at an input
reached by wires of several priorities, each wire's priority beside it (as in
Figure 3.11); suppressors and inhibitors as the classic small circles, ``S`` on the
wire into the suppressed input, ``I`` on the wire out of the inhibited output, with
their duration in slices.  Neighbours outside a ``--layer`` or ``--behavior``
neighbourhood are grey.

The model is :mod:`pcbl.lang.network`; networkx orders the columns (the feedback
wires removed first), matplotlib draws; both are imported only here, when drawing.
"""
from __future__ import annotations

import math
import os
import textwrap
from dataclasses import dataclass, field, replace

from pcbl.cli.output import cannot_write
from pcbl.cli.plots import require_matplotlib
from pcbl.core.figures import save_figure
from pcbl.cli.usage import UsageError
from pcbl.lang import network
from pcbl.lang.network import (BEHAVIOR, INHIBITOR, MOTOR, SENSOR, SUPPRESSOR, Network,
                               Node, Wire, contested)

# Sizes in inches (the axes span the figure, one data unit an inch, so that text
# in points and boxes in data units keep their proportions at any figure size).
_FONT = 8.0                      # points
_CHAR = 0.62 * _FONT / 72        # an average character's width
_ROW = 0.17                      # a port's row
_TITLE = 0.26                    # a box's title row
_PAD = 0.08
_BOX_GAP = 0.32                  # between boxes stacked in one band and column
_TRACK = 0.06                    # between two wires side by side in a gap
_GUTTER_TRACK = 0.05             # between two wires side by side in a gutter
_BAND_LABEL = 0.24
_STACK = 0.05                    # offset of each shadow of a replicated box
_CIRCLE = 0.11                   # radius of a suppressor or inhibitor
_EDGE = 1.6                      # width of the sensor and motor columns
_MARGIN = 0.35
_LAYER_COLOURS = ("#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#b07aa1",
                  "#9c755f", "#edc948", "#ff9da7", "#bab0ac")
_GREY = "#9a9a9a"
_LEGEND_ROW = 0.16
_LEGEND = ("Boxes: behaviors, inputs on the left, outputs on the right; a stacked box xN: "
           "N replicated instances; a thick wire xN: N replicated wires bundled.  Numbers "
           "at an input: the priorities of the wires into it (the highest wins).  "
           "(S) N: a suppressor (suppress for N slices) on the wire into the suppressed "
           "input; (I) N: an inhibitor (for N slices) on the wire out of the inhibited "
           "output.  Grey wires: sensor readings.")


def require_drawing() -> None:
    """A usage error naming the extra when matplotlib or networkx is missing."""
    require_matplotlib("pcbl graph")
    try:
        import networkx  # noqa: F401
    except ImportError:
        raise UsageError("pcbl graph needs networkx: pip install 'pcbl[plot]'") from None


def default_out(program_path: str) -> str:
    """Where ``pcbl graph FILE`` draws without ``--out``: FILE-network.png here."""
    stem = os.path.splitext(os.path.basename(program_path))[0]
    return f"{stem}-network.png"


def draw(linked, path: str, layer: str | None = None, behavior: str | None = None) -> None:
    """``pcbl graph``: the network of the checked program ``linked`` (or the
    neighbourhood of ``layer`` or ``behavior``) drawn into ``path``; an unknown layer
    or behavior is a usage error with a hint."""
    try:
        net = network.build(linked).around(layer=layer, behavior=behavior)
    except network.UnknownName as exc:
        raise UsageError(str(exc)) from None
    title = f"{os.path.basename(linked.path)}: the behavior network"
    if layer is not None:
        title += f", layer {layer} and its neighbours"
    elif behavior is not None:
        title += f", {behavior} and its neighbours"
    write(net, path, title)


def write(net: Network, path: str, title: str) -> None:
    """Draw ``net`` into ``path`` in the format its suffix names."""
    import matplotlib

    figure = _draw(net, _Layout(net), title)
    try:
        with matplotlib.rc_context({"svg.fonttype": "none"}):     # SVG text stays text
            save_figure(figure, path, layout=False)
    except OSError as exc:
        raise cannot_write(path, exc) from None


# ----------------------------------------------------------------------------
# Layout: columns and bands, then wires routed in the gaps between them
# ----------------------------------------------------------------------------
#
# Boxes sit in a grid: a band per layer (bottom layer at the bottom), a column per
# step of the flow towards the motors.  Between two columns is a gap, between two
# bands a gutter; no box is in either, so a wire that runs out of its output into the
# gap right of its column, along the gutter next to its target's band and down the
# gap left of its target's column crosses other wires only, never a box.  Each wire
# gets its own track (x in a gap, y in a gutter); the wires of one output share
# theirs, as one bus.

@dataclass
class _Box:
    node: Node
    width: float
    height: float
    x: float = 0.0               # left edge
    y: float = 0.0               # bottom edge
    column: int = 0
    band: int = 0

    def port(self, name: str | None, output: bool) -> tuple[float, float]:
        """Where a wire meets the port ``name`` (None: the title row's edge)."""
        ports = self.node.outputs if output else self.node.inputs
        x = self.x + self.width if output else self.x
        if name is None or name not in ports:
            return x, self.y + self.height - _TITLE / 2
        return x, self.y + self.height - _TITLE - _ROW * (ports.index(name) + 0.5) - _PAD / 2


@dataclass
class _Plan:
    """How one wire is routed, before coordinates: the gaps and gutter it uses."""

    wire: Wire
    kind: str
    """``curve`` (a sensor reading), ``straight`` (out of a suppressor, into an
    inhibitor), ``gap`` (through one gap), ``gutter`` (gap, gutter, gap)."""
    exit: tuple | None = None        # (gap, key)
    gutter: tuple | None = None      # (gutter, key)
    enter: tuple | None = None       # (gap, key), or (gap, None): down onto a circle
    points: list = field(default_factory=list)


@dataclass
class _Layout:
    net: Network
    boxes: dict[str, _Box] = field(default_factory=dict)
    circles: dict[str, tuple[float, float]] = field(default_factory=dict)
    bands: list[tuple[str | None, float, float]] = field(default_factory=list)
    """(layer, bottom, top) of each band."""
    plans: list[_Plan] = field(default_factory=list)
    width: float = 0.0
    height: float = 0.0
    legend: list[str] = field(default_factory=list)
    floor: float = 0.0
    """The bottom of the lowest band, above the legend."""

    def __post_init__(self):
        net = self.net
        for n in net.nodes:
            if n.kind in (BEHAVIOR, SENSOR, MOTOR):
                self.boxes[n.id] = _Box(n, *_size(n))
        behaviors = [b for b in self.boxes.values() if b.node.kind == BEHAVIOR]
        columns = _columns(net, [b.node for b in behaviors])
        self.count = max(columns.values(), default=-1) + 1
        layers = [layer for layer in net.layers if any(b.node.layer == layer for b in behaviors)]
        if any(b.node.layer not in net.layers for b in behaviors):
            layers.append(None)
        for b in behaviors:
            b.column, b.band = columns[b.node.id], layers.index(b.node.layer)
        self._chains()
        for b in self.boxes.values():         # a motor beside the lowest layer driving it
            if b.node.kind == MOTOR:
                b.column = self.count
                bands = [self.boxes[w.source].band for w in net.wires
                         if w.source in self.boxes and self.boxes[w.source].node.kind == BEHAVIOR
                         and _along(self.net, w.target, True, self.boxes.__contains__)[0] == b.node.id]
                b.band = min(bands, default=0)
        self.plans = [self._plan(w) for w in _drawn_wires(net)]
        self._place_columns()
        chars = max(40, int((self.width - 2 * _MARGIN) / (_CHAR * 0.9)))
        self.legend = textwrap.wrap(_LEGEND, chars)
        self.floor = _MARGIN + _LEGEND_ROW * len(self.legend) + 0.1
        self._place_bands(layers)
        self._edge_column(SENSOR, output=True)
        self._edge_column(MOTOR, output=False)
        self._place_circles()
        for plan in self.plans:
            plan.points = self._points(plan)

    # -- topology ----------------------------------------------------------------

    def _box_of(self, end: str) -> _Box | None:
        """The box a wire end belongs to: the box itself, or the one a circle sits by."""
        if end in self.boxes:
            return self.boxes[end]
        if end in self.attached:
            return self.boxes[self.attached[end][0]]
        return None

    def _chains(self) -> None:
        """Which box and port each circle sits by: a suppressor (``depth`` circles
        before the input), an inhibitor after the output."""
        self.attached: dict[str, tuple[str, str | None, int]] = {}
        for n in self.net.nodes:
            if n.kind == SUPPRESSOR:
                end, last, depth = _along(self.net, n.id, True, self.boxes.__contains__)
                self.attached[n.id] = (end, last.target_port, depth)
            elif n.kind == INHIBITOR:
                into = next(w for w in self.net.wires if w.target == n.id and not w.side)
                self.attached[n.id] = (into.source, into.source_port, 0)

    def _gap_of(self, end: str, leaving: bool) -> int:
        """The gap a wire leaves ``end`` into (right of its column) or enters ``end``
        from (left of it); a circle is in its box's gap."""
        box = self._box_of(end)
        if end in self.attached:
            return box.column if self.net.node(end).kind == SUPPRESSOR else box.column + 1
        return box.column + 1 if leaving else box.column

    def _plan(self, w: Wire) -> _Plan:
        source, target = self.net.node(w.source), self.net.node(w.target)
        if source.kind == SENSOR:
            return _Plan(w, "curve")
        if source.kind == SUPPRESSOR or (target.kind == INHIBITOR and not w.side):
            return _Plan(w, "straight")
        ga, gb = self._gap_of(w.source, True), self._gap_of(w.target, False)
        exit = (ga, (w.source, w.source_port))
        onto_circle = w.side and w.target in self.attached
        enter = (gb, None if onto_circle else (w.source, w.source_port, w.target, w.target_port))
        if ga == gb:
            return _Plan(w, "gap", exit=exit, enter=enter)
        ka, kb = self._box_of(w.source).band, self._box_of(w.target).band
        gutter = kb + 1 if kb <= ka else kb      # above the target's band unless it is higher
        return _Plan(w, "gutter", exit=exit, gutter=(gutter, (w.source, w.source_port, gutter)),
                     enter=enter)

    # -- coordinates ---------------------------------------------------------------

    def _tracks(self, what: str) -> dict[int, list]:
        """The distinct keys of the tracks in each gap (exits, enters) or gutter."""
        out: dict[int, list] = {}
        for plan in self.plans:
            slot = getattr(plan, what)
            if slot is None or slot[1] is None:
                continue
            keys = out.setdefault(slot[0], [])
            if slot[1] not in keys:
                keys.append(slot[1])
        return out

    def _place_columns(self) -> None:
        """Gaps as wide as their tracks need, columns as wide as their widest box.
        A gap's exits start right of its inhibitors (and, in the first gap, of the
        layers' names), its enters end left of its suppressors."""
        self.exits, self.enters = self._tracks("exit"), self._tracks("enter")
        gaps = range(self.count + 1)
        depth, inhibited = dict.fromkeys(gaps, 0), set()
        for circle, (_, _, d) in self.attached.items():
            gap = self._gap_of(circle, True)
            depth[gap] = max(depth[gap], d)
            if not d:
                inhibited.add(gap)
        names = max((len(f"layer {layer}") for layer in self.net.layers), default=0)
        self.lead = {g: (0.45 if g in inhibited else 0.2) + (g == 0) * names * _CHAR * 1.2
                     for g in gaps}
        self.tail = {g: 0.3 + 0.32 * depth[g] for g in gaps}
        behaviors = [b for b in self.boxes.values() if b.node.kind == BEHAVIOR]
        self.gaps = []                        # (left, right) of each gap
        x = _MARGIN + _EDGE
        for gap in gaps:
            tracks = len(self.exits.get(gap, ())) + len(self.enters.get(gap, ()))
            width = self.lead[gap] + _TRACK * tracks + 0.1 + self.tail[gap]
            self.gaps.append((x, x + max(width, 0.8)))
            x = self.gaps[-1][1]
            column = [b for b in behaviors if b.column == gap]
            if gap < self.count:
                widest = max((b.width for b in column), default=1.0) + 2 * _STACK
                for b in column:
                    b.x = x + (widest - 2 * _STACK - b.width) / 2
                x += widest
        self.width = x + _EDGE + _MARGIN

    def _place_bands(self, layers: list) -> None:
        """Bands bottom up, as tall as their tallest column of boxes; gutters between
        them as tall as their tracks need."""
        self.gutters = {}
        gutter_keys = self._tracks("gutter")
        behaviors = [b for b in self.boxes.values() if b.node.kind == BEHAVIOR]
        y = self.floor
        for band, layer in enumerate(layers + [None]):
            height = max(0.3, 0.12 + _GUTTER_TRACK * len(gutter_keys.get(band, ())))
            self.gutters[band] = (y, y + height)
            y += height
            if band == len(layers):
                break
            cells = {}
            for b in behaviors:
                if b.band == band:
                    cells.setdefault(b.column, []).append(b)
            tallest = max((sum(b.height + 2 * _STACK for b in cell) + _BOX_GAP * (len(cell) - 1)
                           for cell in cells.values()), default=0.5)
            top = y + 0.1 + tallest + _BAND_LABEL
            for cell in cells.values():
                used = sum(b.height + 2 * _STACK for b in cell) + _BOX_GAP * (len(cell) - 1)
                at = top - _BAND_LABEL - (tallest - used) / 2
                for b in cell:
                    at -= b.height + 2 * _STACK
                    b.y = at
                    at -= _BOX_GAP
            self.bands.append((layer, y, top))
            y = top
        self.height = y + _MARGIN

    def _edge_column(self, kind: str, output: bool) -> None:
        """Sensors (or motors) beside what they are wired to, without overlapping:
        each at the mean height of its wires' far ends (a motor at its band)."""
        boxes = [b for b in self.boxes.values() if b.node.kind == kind]
        wanted = {}
        for b in boxes:
            if kind == MOTOR:
                _, bottom, top = self.bands[b.band]
                wanted[b.node.id] = (bottom + top) / 2
                continue
            ys = [self.boxes[w.target].y + self.boxes[w.target].height / 2
                  for w in self.net.wires if w.source == b.node.id]
            wanted[b.node.id] = sum(ys) / len(ys) if ys else self.height / 2
        boxes.sort(key=lambda b: (wanted[b.node.id], b.node.id))
        floor = self.floor
        for b in boxes:                      # bottom up, pushed up past the one below
            b.width = max(b.width, _EDGE - 0.3)
            b.x = _MARGIN if output else self.width - _MARGIN - b.width
            b.y = max(floor, wanted[b.node.id] - b.height / 2)
            floor = b.y + b.height + 0.2
        overflow = floor - 0.2 - (self.height - _MARGIN)
        for b in boxes if overflow > 0 else ():
            b.y -= overflow

    def _place_circles(self) -> None:
        for circle, (box, port, depth) in self.attached.items():
            if depth:
                x, y = self.boxes[box].port(port, output=False)
                self.circles[circle] = (x - 0.32 * depth, y)
            else:
                x, y = self.boxes[box].port(port, output=True)
                self.circles[circle] = (x + 0.3, y)

    def _track_x(self, slot: tuple, leaving: bool) -> float:
        gap, key = slot
        left, right = self.gaps[gap]
        if leaving:
            return left + self.lead[gap] + _TRACK * self.exits[gap].index(key)
        return right - self.tail[gap] - _TRACK * self.enters[gap].index(key)

    def _points(self, plan: _Plan) -> list[tuple[float, float]]:
        w = plan.wire
        start, end = _start(self, w), _end(self, w)
        if plan.kind in ("curve", "straight"):
            return [start, end]
        x_out = self._track_x(plan.exit, leaving=True)
        x_in = end[0] if plan.enter[1] is None else self._track_x(plan.enter, leaving=False)
        last = [] if plan.enter[1] is None else [end]
        if plan.kind == "gap":
            if plan.enter[1] is None:
                return [start, (x_in, start[1]), end]
            return [start, (x_out, start[1]), (x_out, end[1]), end]
        gutter, key = plan.gutter
        bottom, _ = self.gutters[gutter]
        keys = self._tracks("gutter")[gutter]
        y = bottom + 0.06 + _GUTTER_TRACK * keys.index(key)
        return [start, (x_out, start[1]), (x_out, y), (x_in, y), (x_in, end[1])] + last


def _size(n: Node) -> tuple[float, float]:
    title = len(n.label) + (4 if n.kind == BEHAVIOR and n.count > 1 else 0)
    ports = max(len(n.inputs), len(n.outputs))
    widest = max((len(p) for p in n.inputs), default=0) + max((len(p) for p in n.outputs), default=0)
    width = max(title * _CHAR * 1.1, widest * _CHAR + 0.35) + 2 * _PAD
    return width, _TITLE + ports * _ROW + (_PAD if ports else 0)


def _columns(net: Network, behaviors: list[Node]) -> dict[str, int]:
    """Each behavior's column: as far right as its longest path to the motors lets it
    (wires from a lower layer up to a higher one, and cycles, are feedback and do not
    count)."""
    import networkx as nx

    rank = {layer: i for i, layer in enumerate(net.layers)}
    ids = {n.id for n in behaviors}
    layer_of = {n.id: rank.get(n.layer, len(rank)) for n in behaviors}
    graph = nx.DiGraph()
    graph.add_nodes_from(n.id for n in behaviors)
    for a, b in _box_links(net, ids):
        if a != b and layer_of[a] >= layer_of[b]:
            graph.add_edge(a, b)
    while True:                              # wires within a layer may close a cycle
        try:
            cycle = nx.find_cycle(graph)
        except nx.NetworkXNoCycle:
            break
        graph.remove_edge(*cycle[-1][:2])
    depth: dict[str, int] = {}
    for node in reversed(list(nx.topological_sort(graph))):
        depth[node] = 1 + max((depth[s] for s in graph.successors(node)), default=-1)
    top = max(depth.values(), default=0)
    return {n: top - d for n, d in depth.items()}


def _box_links(net: Network, ids: set[str]) -> list[tuple[str, str]]:
    """(sender, receiver) of every wire between two behaviors, through circles; in
    wire order."""
    into: dict[str, list] = {}
    for w in net.wires:
        into.setdefault(w.source, []).append(w)
    links = []
    for w in net.wires:
        if w.source not in ids:
            continue
        stack, seen = [w.target], set()
        while stack:
            end = stack.pop()
            if end in ids:
                links.append((w.source, end))
            elif end not in seen:
                seen.add(end)
                stack += [v.target for v in into.get(end, ())]
    return links


def _drawn_wires(net: Network) -> list[Wire]:
    """The wires as drawn: a sensor's readings by one behavior bundled into one wire
    (its fields are listed in the sensor's box)."""
    sensors = {n.id for n in net.boxes(SENSOR)}
    out, seen = [], set()
    for w in net.wires:
        if w.source in sensors:
            if (w.source, w.target) in seen:
                continue
            seen.add((w.source, w.target))
            w = replace(w, source_port=None)
        out.append(w)
    return out


def _start(layout: _Layout, w: Wire) -> tuple[float, float]:
    if w.source in layout.circles:
        x, y = layout.circles[w.source]
        return x + _CIRCLE, y
    return layout.boxes[w.source].port(w.source_port, output=True)


def _end(layout: _Layout, w: Wire) -> tuple[float, float]:
    if w.target in layout.circles:
        x, y = layout.circles[w.target]
        if w.side:                           # into the circle's top or bottom
            return x, y + (_CIRCLE if _start(layout, w)[1] > y else -_CIRCLE)
        return x - _CIRCLE, y
    return layout.boxes[w.target].port(w.target_port, output=False)


# ----------------------------------------------------------------------------
# Drawing
# ----------------------------------------------------------------------------

def _draw(net: Network, layout: _Layout, title: str):
    from pcbl.core.figures import new_figure

    figure = new_figure(layout.width, layout.height + 0.4)
    axes = figure.add_axes((0, 0, 1, layout.height / (layout.height + 0.4)))
    axes.set_xlim(0, layout.width)
    axes.set_ylim(0, layout.height)
    axes.set_axis_off()
    figure.text(0.5, 1 - 0.22 / (layout.height + 0.4), title, ha="center", va="center",
                fontsize=_FONT + 3, weight="bold")
    colour = {layer: _LAYER_COLOURS[i % len(_LAYER_COLOURS)] for i, layer in enumerate(net.layers)}
    _draw_bands(axes, layout, colour)
    _draw_wires(axes, net, layout, colour)
    for b in layout.boxes.values():
        _draw_box(axes, b, colour)
    _draw_circles(axes, net, layout)
    for i, line in enumerate(layout.legend):
        axes.text(_MARGIN, layout.floor - 0.1 - _LEGEND_ROW * (i + 0.5), line, ha="left",
                  va="center", fontsize=_FONT - 1, color="#444444")
    return figure


def _draw_bands(axes, layout: _Layout, colour: dict) -> None:
    from matplotlib.patches import Rectangle

    left, right = layout.gaps[0][0] + 0.1, layout.gaps[-1][1] - 0.1
    for layer, bottom, top in layout.bands:
        tint = colour.get(layer, _GREY)
        axes.add_patch(Rectangle((left, bottom), right - left, top - bottom, facecolor=tint,
                                 alpha=0.07, edgecolor=tint, linewidth=0.6, zorder=0))
        axes.text(left + 0.08, top - 0.06, f"layer {layer}" if layer else "outside layers",
                  ha="left", va="top", fontsize=_FONT + 1, weight="bold", color=tint, zorder=1)


def _draw_wires(axes, net: Network, layout: _Layout, colour: dict) -> None:
    """The wires, then their marks: a bundle's count once on the output's bus where
    all its wires have it (else at each wire's end), the instances a wire reaches
    (``[yaw]``) and, at a contested input, each wire's priority, at its end."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    several = contested(net)
    nodes = {n.id: n for n in net.nodes}
    fanned = _fanned(layout, several)
    counts: dict[tuple, set[int]] = {}
    for plan in layout.plans:
        if plan.kind != "curve":
            counts.setdefault((plan.wire.source, plan.wire.source_port), set()).add(plan.wire.count)
    marked = set()
    for plan in layout.plans:
        w = plan.wire
        points = list(plan.points)
        dy, rank = fanned.get(id(plan), (0.0, 0))
        points[-1] = (points[-1][0], points[-1][1] + dy)     # wires into one port side by side
        if len(points) > 2:
            points[-2] = (points[-2][0], points[-2][1] + dy)
        sensor = nodes[w.source].kind == SENSOR
        tint = _GREY if sensor else colour.get(_layer_of(net, w), _GREY)
        if plan.kind == "curve":
            (x0, y0), (x1, y1) = points
            reach = max(0.4, 0.35 * abs(x1 - x0))
            path = Path([(x0, y0), (x0 + reach, y0), (x1 - reach, y1), (x1, y1)],
                        [Path.MOVETO, Path.CURVE4, Path.CURVE4, Path.CURVE4])
            axes.add_patch(PathPatch(path, facecolor="none", edgecolor=tint, linewidth=0.5,
                                     alpha=0.4, zorder=1))
            continue
        axes.add_patch(PathPatch(_rounded(points), facecolor="none", edgecolor=tint,
                                 linewidth=2.0 if w.count > 1 else 0.9, zorder=2,
                                 capstyle="round", joinstyle="round"))
        _arrow_head(axes, points, tint)
        mark = dict(fontsize=_FONT - 2, color=tint, zorder=5, va="bottom",
                    bbox=dict(boxstyle="square,pad=0.02", facecolor="white", edgecolor="none",
                              alpha=0.75))
        xb, yb = points[-1]
        if (w.target, w.target_port) in several:
            axes.text(xb - 0.12 - 0.11 * (rank % 2), yb, str(w.priority), ha="center",
                      va="center", fontsize=_FONT - 2, color="black", zorder=6, weight="bold",
                      bbox=dict(boxstyle="circle,pad=0.12", facecolor="white", edgecolor=tint,
                                linewidth=0.6))
        shared = counts[(w.source, w.source_port)] == {w.count}
        if shared and w.count > 1 and plan.kind != "straight" and (w.source, w.source_port) not in marked:
            marked.add((w.source, w.source_port))
            (x0, y0), (x1, _) = points[0], points[1]
            axes.text(x0 + min(0.2, (x1 - x0) / 2), y0 + 0.015, f"x{w.count}", ha="center", **mark)
        at_end = ([f"x{w.count}"] if not shared and w.count > 1 else []) + \
            ([f"[{', '.join(w.only)}]"] if w.only else [])
        if at_end:
            axes.text(points[-2][0] + 0.04, yb + 0.015, " ".join(at_end), ha="left", **mark)


def _fanned(layout: _Layout, several: set) -> dict[int, tuple[float, int]]:
    """A vertical offset and a rank for each wire into a port that other wires reach
    too, so that their arrows and priorities do not cover each other."""
    groups: dict[tuple, list[_Plan]] = {}
    for plan in layout.plans:
        w = plan.wire
        if plan.kind != "curve" and not w.side and w.target not in layout.circles:
            groups.setdefault((w.target, w.target_port), []).append(plan)
    out = {}
    for port, plans in groups.items():
        if len(plans) < 2:
            continue
        step = 0.09 if port in several else 0.04      # room for the priorities
        plans.sort(key=lambda p: (-p.points[-2][1], -p.wire.priority))
        for k, plan in enumerate(plans):
            out[id(plan)] = ((len(plans) - 1) * step / 2 - k * step, k)
    return out


def _rounded(points: list[tuple[float, float]], radius: float = 0.06):
    """An orthogonal polyline with rounded corners."""
    from matplotlib.path import Path

    vertices, codes = [points[0]], [Path.MOVETO]
    for prev, corner, nxt in zip(points, points[1:], points[2:]):
        r = min(radius, math.dist(prev, corner) / 2, math.dist(corner, nxt) / 2)
        before = _towards(corner, prev, r)
        after = _towards(corner, nxt, r)
        vertices += [before, corner, after]
        codes += [Path.LINETO, Path.CURVE3, Path.CURVE3]
    vertices.append(points[-1])
    codes.append(Path.LINETO)
    return Path(vertices, codes)


def _towards(a, b, distance: float) -> tuple[float, float]:
    length = math.dist(a, b) or 1.0
    return (a[0] + (b[0] - a[0]) * distance / length, a[1] + (b[1] - a[1]) * distance / length)


def _arrow_head(axes, points, tint: str) -> None:
    """A small filled arrowhead at the end, along the last segment."""
    from matplotlib.patches import Polygon

    (xa, ya), (xb, yb) = points[-2], points[-1]
    length = math.hypot(xb - xa, yb - ya) or 1.0
    ux, uy = (xb - xa) / length, (yb - ya) / length
    size = 0.07
    bx, by = xb - ux * size, yb - uy * size
    axes.add_patch(Polygon([(xb, yb), (bx - uy * size * 0.5, by + ux * size * 0.5),
                            (bx + uy * size * 0.5, by - ux * size * 0.5)], closed=True,
                           facecolor=tint, edgecolor="none", zorder=3))


def _draw_box(axes, b: _Box, colour: dict) -> None:
    from matplotlib.patches import FancyBboxPatch

    n = b.node
    tint = _GREY if n.context else colour.get(n.layer, "#555555")
    face = "#f0f0f0" if n.context else "white"
    for s in range(min(n.count - 1, 2) if n.kind == BEHAVIOR else 0, 0, -1):
        axes.add_patch(FancyBboxPatch((b.x + s * _STACK, b.y + s * _STACK), b.width, b.height,
                                      boxstyle="square,pad=0", facecolor=face, edgecolor=tint,
                                      linewidth=0.8, zorder=3))
    style = "square,pad=0" if n.kind == BEHAVIOR else "round,pad=0,rounding_size=0.08"
    axes.add_patch(FancyBboxPatch((b.x, b.y), b.width, b.height, boxstyle=style,
                                  facecolor=face, edgecolor=tint,
                                  linewidth=1.3 if n.kind == BEHAVIOR else 0.8, zorder=4))
    label = n.label + (f"  x{n.count}" if n.kind == BEHAVIOR and n.count > 1 else "")
    axes.text(b.x + b.width / 2, b.y + b.height - _TITLE / 2, label, ha="center",
              va="center", fontsize=_FONT + (0.5 if n.kind == BEHAVIOR else 0),
              weight="bold" if n.kind == BEHAVIOR else "normal",
              color="#555555" if n.context else "black", zorder=5)
    if n.inputs or n.outputs:
        line = b.y + b.height - _TITLE
        axes.plot([b.x, b.x + b.width], [line, line], color=tint, linewidth=0.5, zorder=5)
    for ports, output in ((n.inputs, False), (n.outputs, True)):
        for p in ports:
            x, y = b.port(p, output)
            axes.text(x - 0.05 if output else x + 0.05, y, p, ha="right" if output else "left",
                      va="center", fontsize=_FONT - 1, color="#333333", zorder=5)


def _draw_circles(axes, net: Network, layout: _Layout) -> None:
    from matplotlib.patches import Circle

    for n in net.nodes:
        if n.id not in layout.circles:
            continue
        x, y = layout.circles[n.id]
        axes.add_patch(Circle((x, y), _CIRCLE, facecolor="white", edgecolor="black",
                              linewidth=1.0, zorder=6))
        axes.text(x, y, n.label, ha="center", va="center", fontsize=_FONT, weight="bold",
                  zorder=7)
        axes.text(x + _CIRCLE * 0.8, y + _CIRCLE * 0.8, str(n.duration), ha="left",
                  va="bottom", fontsize=_FONT - 1.5, zorder=7)


def _layer_of(net: Network, w: Wire) -> str | None:
    """The layer whose colour a wire takes: its sending behavior's (through circles)."""
    end, _, _ = _along(net, w.source, False, lambda e: net.node(e).kind == BEHAVIOR)
    node = net.node(end)
    return node.layer if node.kind == BEHAVIOR else None


def _along(net: Network, end: str, forward: bool, stop) -> tuple[str, Wire | None, int]:
    """Follow the wires through circles (not the side ones, which enter a circle
    from a suppressing or inhibiting output) from ``end``, out of it (``forward``) or
    into it, until ``stop(end)`` or no wire goes on: the end reached, the last wire
    taken and how many were taken."""
    last, taken, seen = None, 0, set()
    while not stop(end) and end not in seen:
        seen.add(end)
        on = next((v for v in net.wires if (v.source if forward else v.target) == end and not v.side), None)
        if on is None:
            break
        last, end, taken = on, (on.target if forward else on.source), taken + 1
    return end, last, taken
