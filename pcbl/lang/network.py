"""The behavior network of a checked program, as a diagram sees it.

The picture of ``pcbl graph`` and the Graphviz text of ``pcbl compile --emit dot``
draw the same :class:`Network`, in the style of the dissertation's figures of the
complete controller (section 3.7.1, Figures 3.9-3.16) and of Brooks' subsumption
diagrams (section 2.x):

* one box per behavior, its replicated instances stacked (``Step`` x6, not six
  boxes), grouped by layer; its inputs and outputs are its ports;
* one wire per ``connect`` between two boxes: the concrete channels of a
  ``for w in 1..6`` replication are bundled (``count``), with their priority;
* a suppressor node (``S``, the ``suppress for N`` of a wire: its duration) on the
  wire into the input or motor it suppresses, the suppressing wire entering it from
  the side; an inhibitor node (``I``, ``inhibit X.o by Y.p for N``) on the wires out
  of the inhibited output, the inhibiting wire entering it from the side;
* the robot's sensors that the behaviors read (``sensor.leg[i].contact``; through the
  defs they call too) and the motors they command, one node per sensor or motor
  family (``leg[1..6]``).

:meth:`Network.around` cuts a neighbourhood: a layer's behaviors, or one behavior,
with their direct neighbours kept as context (drawn grey, as the dissertation draws
"the modules ... of lower levels ... only shown to indicate the relations").

Plain Python: no networkx, no matplotlib (the DOT text needs neither).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from pcbl.core.source import nearest_name
from pcbl.lang import ast
from pcbl.lang.behaviors import sub_nodes
from pcbl.lang.model import InputEnd, LinkedProgram

BEHAVIOR, SENSOR, MOTOR, SUPPRESSOR, INHIBITOR = "behavior", "sensor", "motor", "S", "I"


@dataclass(frozen=True)
class Node:
    """A box (a behavior, a sensor or motor family) or a suppressor/inhibitor circle."""

    id: str
    kind: str
    """BEHAVIOR, SENSOR, MOTOR, SUPPRESSOR or INHIBITOR."""
    label: str
    layer: str | None = None
    count: int = 1
    """Instances of a behavior, members of a sensor or motor family."""
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    """Ports: a behavior's inputs and outputs; a sensor family's fields (outputs);
    a motor family's field (its input)."""
    duration: int = 0
    """Slices a suppressor or an inhibitor lasts."""
    context: bool = False
    """A neighbour outside the chosen neighbourhood (:meth:`Network.around`)."""


@dataclass(frozen=True)
class Wire:
    """Bundled channels from a node's port to a node's port (None: a circle's only port)."""

    source: str
    source_port: str | None
    target: str
    target_port: str | None
    priority: int = 0
    count: int = 1
    """Concrete channels (or sensor reads) bundled into it."""
    side: bool = False
    """The suppressing or inhibiting wire into a circle's side."""
    only: tuple[str, ...] = ()
    """The target's instances when the wire reaches only some of a replicated box
    (``Balance[yaw]``); empty when it reaches all, or the box is not replicated."""
    where: str = ""
    """``file:line`` of the declaration (the first, when bundled)."""


@dataclass(frozen=True)
class Network:
    path: str
    layers: tuple[str, ...]
    """Layer names, bottom first."""
    nodes: tuple[Node, ...]
    wires: tuple[Wire, ...]

    def node(self, id: str) -> Node:
        return next(n for n in self.nodes if n.id == id)

    def boxes(self, kind: str = BEHAVIOR) -> tuple[Node, ...]:
        return tuple(n for n in self.nodes if n.kind == kind)

    def around(self, layer: str | None = None, behavior: str | None = None) -> Network:
        """The behaviors of ``layer``, or ``behavior``, with their direct neighbours as
        context; an unknown name is an :class:`UnknownName` with a hint."""
        if layer is not None:
            _known("layer", layer, self.layers)
            focus = {n.id for n in self.boxes() if n.layer == layer}
        elif behavior is not None:
            _known("behavior", behavior, [n.id for n in self.boxes()])
            focus = {behavior}
        else:
            return self
        circles = {n.id for n in self.nodes if n.kind in (SUPPRESSOR, INHIBITOR)}
        # a circle belongs to the neighbourhood when it sits on a wire of a focus box
        reach: dict[str, set[str]] = {c: set() for c in circles}
        for c in circles:
            stack, seen = [c], {c}
            while stack:
                here = stack.pop()
                for w in self.wires:
                    for a, b in ((w.source, w.target), (w.target, w.source)):
                        if a != here or b in seen:
                            continue
                        seen.add(b)
                        if b in circles:       # a chain of suppressors
                            stack.append(b)
                        else:
                            reach[c].add(b)
        kept_circles = {c for c in circles if reach[c] & focus}
        neighbours = set().union(*(reach[c] for c in kept_circles)) if kept_circles else set()
        for w in self.wires:
            if w.source in focus:
                neighbours.add(w.target)
            if w.target in focus:
                neighbours.add(w.source)
        kept = focus | kept_circles | neighbours
        wires = tuple(w for w in self.wires if w.source in kept and w.target in kept
                      and ({w.source, w.target} & (focus | kept_circles)))
        wired = {end for w in wires for end in (w.source, w.target)}
        nodes = tuple(replace(n, context=n.id not in focus and n.kind == BEHAVIOR)
                      for n in self.nodes
                      if n.id in focus or (n.id in kept and n.id in wired))
        return replace(self, nodes=nodes, wires=wires)


def contested(net: Network) -> set[tuple[str, str | None]]:
    """The inputs (target, port) reached by wires of more than one priority: where a
    diagram writes each wire's priority beside it."""
    priorities: dict[tuple, set[int]] = {}
    for w in net.wires:
        priorities.setdefault((w.target, w.target_port), set()).add(w.priority)
    return {end for end, found in priorities.items() if len(found) > 1}


class UnknownName(ValueError):
    """``--layer`` or ``--behavior`` names nothing in the network."""


def _known(what: str, name: str, names) -> None:
    if name in names:
        return
    near = nearest_name(name, names)
    hint = f"did you mean `{near}`? " if near else ""
    raise UnknownName(f"unknown {what} `{name}`; {hint}{what}s: "
                      + ", ".join(f"`{n}`" for n in names))


# ----------------------------------------------------------------------------
# Building
# ----------------------------------------------------------------------------

def build(linked: LinkedProgram) -> Network:
    """The network of ``linked``: boxes in layer order (bottom first), then
    sensors, motors and circles; the same program gives the same network."""
    behaviors: dict[str, list] = {}
    for inst in linked.instances:
        behaviors.setdefault(inst.behavior.name, []).append(inst)
    of = {inst.name: inst.behavior.name for inst in linked.instances}
    nodes = [_behavior_node(name, insts) for name, insts in behaviors.items()]
    order = {layer: i for i, layer in enumerate(linked.layers)}
    nodes.sort(key=lambda n: order.get(n.layer, len(order)))   # stable: declaration order

    motors = _motor_families(linked)
    wires = _channel_wires(linked, of, motors, {n.id: n for n in nodes})
    wires, suppressors = _with_suppressors(wires)
    wires, inhibitors = _with_inhibitors(wires, linked, of)
    sensors, reads = _sensor_reads(linked, behaviors)
    nodes += sensors
    used = {key for b in wires for key in (b.wire.source, b.wire.target)}
    nodes += [n for n in _motor_nodes(motors) if n.id in used]
    nodes += suppressors + inhibitors
    return Network(linked.path, tuple(linked.layers), tuple(nodes),
                   tuple(reads) + tuple(w.wire for w in wires))


def _behavior_node(name: str, insts: list) -> Node:
    members = insts[0].behavior.members
    return Node(name, BEHAVIOR, name, insts[0].layer, len(insts),
                tuple(m.name for m in members if isinstance(m, ast.InputDecl)),
                tuple(m.name for m in members if isinstance(m, ast.OutputDecl)))


def _where(span) -> str:
    return f"{span.path}:{span.line}" if span is not None else ""


@dataclass
class _Bundle:
    """A wire being built, with the concrete channels and targets it gathers."""

    wire: Wire
    numbers: list[int]
    targets: set[str]
    suppress: int = 0

    def key(self):
        return (self.wire.target, self.wire.target_port)


def _channel_wires(linked, of, motors, boxes) -> list[_Bundle]:
    bundles: dict[tuple, _Bundle] = {}
    for ch in linked.channels:
        if isinstance(ch.target, InputEnd):
            target, port, instance = of[ch.target.instance], ch.target.port, ch.target.instance
        else:
            target, port = motors[ch.target.key]
            instance = ch.target.key
        key = (of[ch.source], ch.output, target, port, ch.priority, ch.suppress,
               ch.span.line if ch.span else 0, ch.span.path if ch.span else "")
        bundle = bundles.get(key)
        if bundle is None:
            wire = Wire(of[ch.source], ch.output, target, port, ch.priority, 0,
                        where=_where(ch.span))
            bundle = bundles[key] = _Bundle(wire, [], set(), ch.suppress)
        bundle.numbers.append(ch.number)
        bundle.targets.add(instance)
    out = []
    for b in bundles.values():
        only = ()
        box = boxes.get(b.wire.target)
        if box is not None and box.count > 1 and len(b.targets) < box.count:
            only = tuple(sorted(_index(t) for t in b.targets))
        b.wire = replace(b.wire, count=len(b.numbers), only=only)
        out.append(b)
    return out


def _index(instance: str) -> str:
    """``Balance[yaw]`` -> ``yaw``."""
    return instance[instance.index("[") + 1:-1] if "[" in instance else instance


def _with_suppressors(bundles: list[_Bundle]) -> tuple[list[_Bundle], list[Node]]:
    """Each ``suppress for N`` wire gets a circle on the wire into its target: the
    wires of lower priority enter the circle, the suppressing one its side; several
    suppressors of one input are chained, lowest priority first."""
    out, circles = [], []
    by_target: dict[tuple, list[_Bundle]] = {}
    for b in bundles:
        by_target.setdefault(b.key(), []).append(b)
    for (target, port), group in by_target.items():
        suppressors = sorted((b for b in group if b.suppress),
                             key=lambda b: (b.wire.priority, b.numbers[0]))
        if not suppressors:
            out += group
            continue
        ids = [f"S:{target}.{port}#{s.numbers[0]}" for s in suppressors]
        for b in group:
            if b in suppressors:
                into = (ids[suppressors.index(b)], True)
            else:
                into = next(((i, False) for i, s in zip(ids, suppressors)
                             if s.wire.priority > b.wire.priority), None)
            if into is None:               # not below any suppressor: straight in
                out.append(b)
            else:
                out.append(replace(b, wire=replace(b.wire, target=into[0], target_port=None,
                                                   side=into[1])))
        for i, s in enumerate(suppressors):
            after = (ids[i + 1], None) if i + 1 < len(ids) else (target, port)
            circles.append(Node(ids[i], SUPPRESSOR, "S", duration=s.suppress))
            out.append(replace(s, wire=Wire(ids[i], None, *after, s.wire.priority, s.wire.count,
                                            only=s.wire.only, where=s.wire.where)))
    return out, circles


def _with_inhibitors(bundles: list[_Bundle], linked, of) -> tuple[list[_Bundle], list[Node]]:
    """Each ``inhibit`` gets a circle on the wires out of the inhibited output, the
    inhibiting output's wire entering its side."""
    groups: dict[tuple, list] = {}
    for inh in linked.inhibitions:
        key = (of[inh.instance], inh.output, of[inh.by_instance], inh.by_output, inh.duration,
               _where(inh.span))
        groups.setdefault(key, []).append(inh)
    out, circles = list(bundles), []
    for (box, output, by_box, by_output, duration, where), inhs in groups.items():
        circle = f"I:{box}.{output}#{by_box}.{by_output}"
        circles.append(Node(circle, INHIBITOR, "I", duration=duration))
        out = [replace(b, wire=replace(b.wire, source=circle, source_port=None))
               if (b.wire.source, b.wire.source_port) == (box, output) else b for b in out]
        out.append(_Bundle(Wire(box, output, circle, None, count=len(inhs), where=where),
                           [], set()))
        out.append(_Bundle(Wire(by_box, by_output, circle, None, count=len(inhs), side=True,
                                where=where), [], set()))
    return out, circles


# ----------------------------------------------------------------------------
# Sensors and motors
# ----------------------------------------------------------------------------

def _motor_families(linked) -> dict[str, tuple[str, str]]:
    """Each motor key wired to -> (motor node id, its port): ``leg[3].target`` ->
    (``motor.leg``, ``target``)."""
    out = {}
    for ch in linked.channels:
        if isinstance(ch.target, InputEnd):
            continue
        key = ch.target.key
        name, _, field = key.partition(".")
        family = name.partition("[")[0]
        out[key] = (f"motor.{family}", field or family)
    return out


def _motor_nodes(motors: dict[str, tuple[str, str]]) -> list[Node]:
    families: dict[str, dict] = {}
    for key, (node, port) in sorted(motors.items()):
        entry = families.setdefault(node, {"ports": [], "members": set()})
        if port not in entry["ports"]:
            entry["ports"].append(port)
        entry["members"].add(key.partition(".")[0])
    return [Node(node, MOTOR, _family_label(node, e["members"]), count=len(e["members"]),
                 inputs=tuple(e["ports"])) for node, e in families.items()]


def _family_label(node: str, members: set[str]) -> str:
    """``motor.leg`` with members leg[1]..leg[6] -> ``motor.leg[1..6]``."""
    indices = sorted((m[m.index("[") + 1:-1] for m in members if "[" in m),
                     key=lambda i: (not i.isdigit(), int(i) if i.isdigit() else 0, i))
    if not indices:
        return node
    numbers = [int(i) for i in indices if i.isdigit()]
    if len(numbers) == len(indices) and numbers == list(range(numbers[0], numbers[-1] + 1)):
        return f"{node}[{numbers[0]}..{numbers[-1]}]" if len(numbers) > 1 else f"{node}[{numbers[0]}]"
    return f"{node}[{', '.join(indices)}]"


def _sensor_reads(linked, behaviors: dict[str, list]) -> tuple[list[Node], list[Wire]]:
    """The sensor families read by each behavior (in its rules and in the defs they
    call), one wire per family and behavior, the fields read named by its port."""
    def_reads: dict[str, set] = {}

    def reads_in(roots, seen: frozenset) -> set[tuple[str, str | None]]:
        found, stack = set(), list(roots)
        while stack:
            node = stack.pop()
            if isinstance(node, ast.SensorRef):
                found.add((node.name, node.field))
            elif isinstance(node, ast.Call) and node.func in linked.functions \
                    and node.func not in seen:
                if node.func not in def_reads:
                    def_reads[node.func] = reads_in([linked.functions[node.func].body],
                                                    seen | {node.func})
                found |= def_reads[node.func]
            stack.extend(sub_nodes(node))
        return found

    spec = linked.robot
    families: dict[str, list[str]] = {}
    wires = []
    for name, insts in behaviors.items():
        read = sorted(reads_in(insts[0].behavior.members, frozenset()),
                      key=lambda r: (r[0], r[1] or ""))
        fields: dict[str, list[str]] = {}
        for family, field in read:
            fields.setdefault(family, []).append(field)
        for family, ports in fields.items():
            known = families.setdefault(family, [])
            known += [p for p in ports if p is not None and p not in known]
            wires += [Wire(f"sensor.{family}", port, name, None, count=len(insts))
                      for port in ports]
    nodes = []
    for family in sorted(families):
        signal = next((s for s in (spec.sensors if spec else ()) if s.name == family), None)
        indices = signal.indices if signal is not None else None
        label = f"sensor.{family}"
        if indices:
            label = _family_label(label, {f"{family}[{i}]" for i in indices})
        order = [s.field for s in spec.sensors if s.name == family] if spec else []
        ports = sorted(families[family], key=lambda p: order.index(p) if p in order else len(order))
        nodes.append(Node(f"sensor.{family}", SENSOR, label, count=len(indices or ()) or 1,
                          outputs=tuple(ports)))
    return nodes, wires
