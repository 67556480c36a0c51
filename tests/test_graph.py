"""The behavior network: the model (pcbl.lang.network), its DOT text (pcbl compile
--emit dot) and its picture (pcbl graph)."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys

import pytest
from conftest import ROOT

import pcbl
from pcbl.cli import commands as cli
from pcbl.lang import dot, network
from pcbl.lang.network import BEHAVIOR, INHIBITOR, MOTOR, SENSOR, SUPPRESSOR

BUMPER = ROOT / "controllers" / "examples" / "cart_bumper.pcbl"
GENGHIS = ROOT / "controllers" / "genghis" / "genghis.pcbl"
ARGOS = ROOT / "controllers" / "argos" / "argos.pcbl"


@pytest.fixture
def net(compiled):
    """``net(path)``: the network of a shipped controller."""
    return lambda path: network.build(compiled(path).linked)


def kinds(n, kind):
    return {node.id: node for node in n.nodes if node.kind == kind}


def wire(n, source, target, **fields):
    found = [w for w in n.wires if w.source == source and w.target == target
             and all(getattr(w, k) == v for k, v in fields.items())]
    assert len(found) == 1, (source, target, fields, found)
    return found[0]


def channels(n) -> int:
    """The concrete channels the wires stand for: those out of behaviors and
    inhibitors, not the stubs into inhibitors nor the ones out of suppressors
    (which carry the suppressing wire on)."""
    ids = {node.id: node.kind for node in n.nodes}
    return sum(w.count for w in n.wires
               if ids[w.source] in (BEHAVIOR, INHIBITOR) and ids[w.target] != INHIBITOR)


# ------------------------------------------------------------------ the model

def test_the_bumper_cart_has_two_layers_and_a_suppressor_on_the_wheels(net, compiled):
    n = net(BUMPER)
    boxes = kinds(n, BEHAVIOR)
    assert {(b.id, b.layer, b.count) for b in boxes.values()} == {("Cruise", "cruise", 1),
                                                                  ("Avoid", "avoid", 1)}
    assert n.layers == ("cruise", "avoid")
    (s,) = kinds(n, SUPPRESSOR).values()
    assert (s.label, s.duration) == ("S", 5)
    # Cruise's two wheel wires enter the circle, Avoid's its side, and the circle the motor
    assert wire(n, "Cruise", s.id, side=False).count == 2
    assert wire(n, "Avoid", s.id, side=True).priority == 1
    out = wire(n, s.id, "motor.wheel")
    assert (out.target_port, out.count) == ("target", 2)
    assert kinds(n, MOTOR)["motor.wheel"].label == "motor.wheel[1..2]"
    assert {w.source for w in n.wires if w.target == "Avoid"} == {"sensor.bumper",
                                                                  "sensor.position"}
    assert channels(n) == len(compiled(BUMPER).linked.channels) == 4


def test_genghis_groups_its_53_instances_into_19_boxes(net, compiled):
    n = net(GENGHIS)
    boxes = kinds(n, BEHAVIOR)
    assert len(boxes) == 19
    assert sum(b.count for b in boxes.values()) == len(compiled(GENGHIS).instances) == 53
    replicated = {b.id: b.count for b in boxes.values() if b.count > 1}
    assert replicated == {"LegPosition": 6, "Balance": 5, "Step": 6, "LegDescent": 6,
                          "Retract": 6, "FootholdSearch": 6, "TokenManager": 6}
    assert {b.layer for b in boxes.values()} == set(n.layers) == {
        "legs", "posture2dof", "posture", "terrain", "gait", "heading", "path"}
    assert boxes["Step"].inputs == ("trigger", "again", "search", "aep", "height", "reference")
    # one bundled wire per replicated connect, with its priority
    assert wire(n, "Retract", "LegPosition", target_port="position").priority == 4
    assert wire(n, "TokenManager", "Step", source_port="go").count == 6
    assert wire(n, "TokenManager", "TokenManager", source_port="to_next").count == 6
    assert wire(n, "Retract", "PathPlanner", target_port="left_blocked").count == 3
    assert wire(n, "HeadingControl", "Balance", target_port="force").only == ("yaw",)
    assert channels(n) == len(compiled(GENGHIS).linked.channels)


def test_genghis_inhibits_leg_descent_while_retracting(net):
    n = net(GENGHIS)
    assert not kinds(n, SUPPRESSOR)            # priorities only, no `suppress for`
    (i,) = kinds(n, INHIBITOR).values()
    assert (i.label, i.duration) == ("I", 2)
    assert wire(n, "LegDescent", i.id).source_port == "position"
    assert wire(n, "Retract", i.id).side
    # the inhibited output's wires leave the circle
    assert {(w.target, w.target_port, w.priority) for w in n.wires if w.source == i.id} == {
        ("LegPosition", "position", 2), ("motor.leg", "target", 2)}
    assert not [w for w in n.wires if w.source == "LegDescent" and w.source_port == "position"
                and w.target != i.id]
    assert {("LegPosition", "position"), ("motor.leg", "target"),
            ("GestureExecution", "gyaw")} <= network.contested(n)


def test_genghis_sensors_are_families_with_the_fields_read(net):
    n = net(GENGHIS)
    sensors = kinds(n, SENSOR)
    leg = sensors["sensor.leg"]
    assert (leg.label, leg.count) == ("sensor.leg[1..6]", 6)
    assert leg.outputs == ("x", "z", "contact", "load", "collision")
    assert sensors["sensor.pitch"].outputs == ()       # no field, no index
    readers = {w.target for w in n.wires if w.source == "sensor.pitch"}
    assert readers == {"SlopeAdaptation"}


def test_argos_builds_with_its_inhibited_balances(net, compiled):
    n = net(ARGOS)
    assert sum(b.count for b in kinds(n, BEHAVIOR).values()) == len(compiled(ARGOS).instances)
    (i,) = kinds(n, INHIBITOR).values()
    assert wire(n, "Balance", i.id).count == 3
    assert channels(n) == len(compiled(ARGOS).linked.channels)


CHAIN = """\
behavior Low { output v: int; whenever true { v <- 1 } }
behavior Mid { output v: int; whenever true { v <- 2 } }
behavior High { output v: int; whenever true { v <- 3 } }
behavior Top { output v: int; whenever true { v <- 4 } }
behavior Sink {
  input v: int = 0
  whenever true { log v }
}
connect Low.v -> Sink.v
connect Mid.v -> Sink.v priority 1 suppress for 3
connect High.v -> Sink.v priority 2 suppress for 7
connect Top.v -> Sink.v priority 3
"""


def test_suppressors_of_one_input_are_chained_lowest_priority_first():
    n = network.build(pcbl.loads(CHAIN).linked)
    s = sorted(kinds(n, SUPPRESSOR).values(), key=lambda c: c.duration)
    assert [c.duration for c in s] == [3, 7]
    assert wire(n, "Low", s[0].id).side is False
    assert wire(n, "Mid", s[0].id).side is True
    assert wire(n, s[0].id, s[1].id).side is False
    assert wire(n, "High", s[1].id).side is True
    assert wire(n, s[1].id, "Sink").target_port == "v"
    assert wire(n, "Top", "Sink").priority == 3        # above every suppressor: straight in


def test_sensors_read_through_a_def_are_wired():
    n = network.build(pcbl.loads("""\
robot cart
def near() = sensor.position > 9.0
behavior Brake {
  output speed: float
  whenever near() { speed <- 0.0 }
}
connect Brake.speed -> motor.wheel[1].target
""").linked)
    assert [w.target for w in n.wires if w.source == "sensor.position"] == ["Brake"]
    assert kinds(n, MOTOR)["motor.wheel"].label == "motor.wheel[1]"


# ------------------------------------------------------------------ neighbourhoods

def test_a_layer_with_its_neighbours_as_context(net):
    n = net(GENGHIS).around(layer="gait")
    boxes = kinds(n, BEHAVIOR)
    focus = {b.id for b in boxes.values() if not b.context}
    assert focus == {"TokenManager", "TokenAssignment", "CCNAdjustment"}
    assert {b.id for b in boxes.values() if b.context} == {"Step", "HeadingControl"}
    assert set(kinds(n, SENSOR)) == {"sensor.leg", "sensor.fallen"}
    assert not kinds(n, MOTOR) and not kinds(n, INHIBITOR)
    # only wires that touch the layer
    assert all({w.source, w.target} & focus for w in n.wires)


def test_a_behavior_with_its_neighbours(net):
    n = net(GENGHIS).around(behavior="Step")
    context = {b.id for b in kinds(n, BEHAVIOR).values() if b.context}
    assert context == {"TokenManager", "Retract", "FootholdSearch", "LegDescent",
                       "ReferenceModification", "LegPosition", "Balance"}   # it forces the x balance
    assert set(kinds(n, MOTOR)) == {"motor.leg"}
    assert not kinds(n, INHIBITOR)               # it sits on LegDescent's wires, not Step's


def test_a_suppressor_brings_the_wire_it_suppresses(net):
    n = net(BUMPER).around(behavior="Avoid")
    assert set(kinds(n, SUPPRESSOR)) and set(kinds(n, MOTOR)) == {"motor.wheel"}
    assert {b.id for b in kinds(n, BEHAVIOR).values() if b.context} == {"Cruise"}


@pytest.mark.parametrize("option, name, hint", [
    ("layer", "terain", "did you mean `terrain`?"),
    ("behavior", "Stpe", "did you mean `Step`?"),
])
def test_an_unknown_neighbourhood_names_the_nearest(net, option, name, hint):
    with pytest.raises(network.UnknownName, match=re.escape(hint)):
        net(GENGHIS).around(**{option: name})


# ------------------------------------------------------------------ DOT

def parse_dot(text: str) -> dict:
    """A small reading of the DOT text the writer makes (one statement a line):
    clusters and their nodes, nodes and their ports, edges; braces balanced."""
    depth, clusters, nodes, edges, current = 0, {}, {}, [], None
    lines = text.splitlines()
    assert lines[0].startswith("digraph \"") and lines[0].endswith("{")
    for line in lines:
        outside = re.sub(r'"(\\.|[^"\\])*"', '""', line)       # braces in strings don't count
        if m := re.match(r'\s*subgraph "cluster_(\w+)" \{', line):
            current = clusters.setdefault(m.group(1), [])
        elif m := re.match(r'\s*"([^"]+)"(?::(\w+))? -> "([^"]+)"(?::(\w+))?( \[.*\])?;$', line):
            edges.append(m.groups()[:4])
        elif m := re.match(r'\s*"([^"]+)" \[(.*)\];$', line):
            nodes[m.group(1)] = set(re.findall(r'PORT="(\w+)"', m.group(2)))
            if current is not None and depth == 2:
                current.append(m.group(1))
        depth += outside.count("{") - outside.count("}")
        assert depth >= 0
        if depth == 1:
            current = None
    assert depth == 0 and lines[-1] == "}"
    return {"clusters": clusters, "nodes": nodes, "edges": edges}


@pytest.mark.parametrize("path", [BUMPER, GENGHIS, ARGOS], ids=lambda p: p.stem)
def test_the_dot_text_is_the_network(net, path):
    n = net(path)
    parsed = parse_dot(dot.dot(n, path.name))
    assert set(parsed["nodes"]) == {node.id for node in n.nodes}
    assert parsed["clusters"] == {layer: [b.id for b in n.boxes() if b.layer == layer]
                                  for layer in n.layers}
    assert len(parsed["edges"]) == len(n.wires)
    for source, out, target, into in parsed["edges"]:          # every port exists
        assert out is None or out in parsed["nodes"][source]
        assert into is None or into in parsed["nodes"][target]
    behaviors = {b.id for b in n.boxes()}
    assert all(out is not None for source, out, _, _ in parsed["edges"] if source in behaviors)


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz is not installed")
@pytest.mark.parametrize("path", [BUMPER, GENGHIS, ARGOS], ids=lambda p: p.stem)
def test_graphviz_reads_the_dot_text(net, path, tmp_path):
    """Where Graphviz is installed, its ``dot`` lays the text out (its warnings about
    record shapes are its own layout's)."""
    source = tmp_path / "net.dot"
    source.write_text(dot.dot(net(path), path.name))
    done = subprocess.run(["dot", "-Tsvg", str(source)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.lstrip().startswith("<?xml") and "</svg>" in done.stdout


def test_compile_emit_dot_needs_neither_networkx_nor_matplotlib(monkeypatch, capsys, net):
    monkeypatch.setitem(sys.modules, "networkx", None)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert cli.main(["compile", str(BUMPER), "--emit", "dot"]) == 0
    out = capsys.readouterr().out
    assert out == dot.dot(net(BUMPER), "cart_bumper.pcbl")
    assert '"S:motor.wheel.target#2" [shape=circle' in out and 'label="S\\n5"' in out


# ------------------------------------------------------------------ the picture

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "svg": b"<?xml", "pdf": b"%PDF-"}


@pytest.mark.parametrize("fmt", sorted(MAGIC))
def test_graph_writes_the_format_its_name_says(tmp_path, capsys, fmt):
    pytest.importorskip("matplotlib")
    out = tmp_path / f"net.{fmt}"
    assert cli.main(["graph", str(BUMPER), "--out", str(out)]) == 0
    assert capsys.readouterr().err == f"wrote {out}\n"
    data = out.read_bytes()
    assert data.startswith(MAGIC[fmt])
    again = tmp_path / f"again.{fmt}"
    assert cli.main(["graph", str(BUMPER), "--out", str(again)]) == 0
    assert again.read_bytes() == data                   # same network, same bytes


def test_graph_draws_next_to_the_program_name_by_default(tmp_path, monkeypatch, capsys):
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    assert cli.main(["graph", str(BUMPER)]) == 0
    assert capsys.readouterr().err == "wrote cart_bumper-network.png\n"
    assert (tmp_path / "cart_bumper-network.png").read_bytes().startswith(MAGIC["png"])


def test_the_genghis_picture_shows_the_layers_boxes_and_priorities(tmp_path, saved_figures):
    out = tmp_path / "genghis.png"
    assert cli.main(["graph", str(GENGHIS), "--out", str(out)]) == 0
    (figure,) = saved_figures.values()
    texts = [t.get_text() for axes in figure.axes for t in axes.texts]
    for layer in ("legs", "posture2dof", "posture", "terrain", "gait", "heading", "path"):
        assert f"layer {layer}" in texts
    assert "Step  x6" in texts and "Balance  x5" in texts and "PathPlanner" in texts
    assert texts.count("Step  x6") == 1                 # one box for six instances
    assert "I" in texts and "sensor.leg[1..6]" in texts and "motor.leg[1..6]" in texts
    assert {"4", "3", "2", "0"} <= set(texts)             # the priorities into the legs


@pytest.mark.parametrize("path", [BUMPER, GENGHIS, ARGOS], ids=lambda p: p.stem)
def test_no_two_boxes_overlap_and_the_figure_grows_with_the_network(net, path):
    pytest.importorskip("networkx")
    from pcbl.cli import graph

    layout = graph._Layout(net(path))
    boxes = [(b.x, b.y, b.x + b.width + 2 * graph._STACK, b.y + b.height + 2 * graph._STACK)
             for b in layout.boxes.values()]
    for i, a in enumerate(boxes):
        assert 0 <= a[0] and a[2] <= layout.width and 0 <= a[1] and a[3] <= layout.height
        for b in boxes[i + 1:]:
            assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1], (a, b)
    small = graph._Layout(net(BUMPER))
    if path != BUMPER:
        assert layout.width > 2 * small.width and layout.height > small.height


def test_every_routed_wire_runs_along_the_grid(net):
    """Wires between behaviors are orthogonal: each segment horizontal or vertical."""
    pytest.importorskip("networkx")
    from pcbl.cli import graph

    layout = graph._Layout(net(GENGHIS))
    for plan in layout.plans:
        if plan.kind in ("gap", "gutter"):
            for (x0, y0), (x1, y1) in zip(plan.points, plan.points[1:]):
                assert x0 == pytest.approx(x1) or y0 == pytest.approx(y1), plan.wire


@pytest.mark.parametrize("args, message", [
    (["--out", "net.gif"], "--out: unknown figure format '.gif' in net.gif; use .png, .svg or .pdf"),
    (["--layer", "terain", "--out", "x.png"], "did you mean `terrain`?"),
    (["--behavior", "Stpe", "--out", "x.png"], "did you mean `Step`?"),
    (["--layer", "gait", "--behavior", "Step", "--out", "x.png"], "not allowed with argument"),
])
def test_graph_usage_errors(tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["graph", str(GENGHIS), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())


def test_graph_without_matplotlib_names_the_extra(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert cli.main(["graph", str(BUMPER), "--out", str(tmp_path / "x.png")]) == 2
    assert "pip install 'pcbl[plot]'" in capsys.readouterr().err


def test_graph_of_a_missing_file_is_usage(tmp_path, capsys):
    assert cli.main(["graph", str(tmp_path / "none.pcbl"), "--out", str(tmp_path / "x.png")]) == 2
    assert "no such file" in capsys.readouterr().err
