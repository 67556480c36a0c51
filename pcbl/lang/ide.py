"""What an editor asks of a program, without an editor protocol: the checker's
diagnostics, the name at a position, its definition, its hover text, the names that
may be written there, and the outline of a file.  ``pcbl lsp`` (:mod:`pcbl.cli.lsp`)
serves these over the Language Server Protocol; here everything is plain data, so it
is tested without a server.

Positions are 0-based lines and characters (code points, as the parser counts
columns); the server converts them to the editor's units.  A file that does not parse
still has names: its syntax errors are the diagnostics, and the names come from the
text with the lines of those errors blanked (so ``connect `` typed on a line of a
program that parsed before completes), or there are none.  Included files are read
with ``read`` (an editor gives the text of the files it has open).
"""
from __future__ import annotations

import functools
import os
import re
from dataclasses import dataclass, field
from typing import Iterator

from pcbl.core.builtins import BUILTINS
from pcbl.core.source import Diagnostic, PCBLError, Source, Span
from pcbl.core.values import format_value
from pcbl.lang import ast
from pcbl.lang.loader import Read, included_path, load
from pcbl.lang.model import Instance, LinkedProgram
from sim2d.robot import RobotSpec


@dataclass(frozen=True, order=True)
class Position:
    line: int
    character: int


@dataclass(frozen=True)
class Range:
    start: Position
    end: Position


@dataclass(frozen=True)
class Location:
    path: str
    range: Range


@dataclass(frozen=True)
class Candidate:
    """A completion: the name, what it is (``behavior``, ``input``, ``const``,
    ``builtin``, ``sensor`` ...) and a short detail (a type, a signature)."""

    label: str
    kind: str
    detail: str = ""


@dataclass(frozen=True)
class Symbol:
    """An outline entry: a layer (its behaviors as children) or a behavior."""

    name: str
    kind: str
    range: Range
    selection: Range
    children: tuple["Symbol", ...] = ()


@dataclass
class Analysis:
    """One file checked as a program, with what the queries need."""

    path: str
    text: str
    diagnostics: list[Diagnostic]
    """The checker's diagnostics, in every file of the program."""
    program: ast.Program | None = None
    """The file's AST (of the text with its syntax errors' lines blanked when it does
    not parse; None when even that fails)."""
    decls: list = field(default_factory=list)
    """The top-level declarations of the file and of everything it includes."""
    sources: dict[str, Source] = field(default_factory=dict)
    linked: LinkedProgram | None = None
    """The checked program, when it has no errors (resolved types and values)."""

    @functools.cached_property
    def lines(self) -> list[str]:
        """The text's lines, split as the parser counts them (on newlines only)."""
        return [line.rstrip("\r") for line in self.text.split("\n")]

    @property
    def files(self) -> set[str]:
        """The paths of the files the program read (for re-checking when one changes)."""
        return set(self.sources) | {self.path}


def analyse(text: str, path: str, read: Read = Source.from_path) -> Analysis:
    """Check ``text`` as the file ``path`` and index its names."""
    from pcbl.lang.checker import check_program
    from pcbl.lang.parser import memoized
    from pcbl.lang.parser import parse as parse_text

    parse = memoized()

    source = Source(path, text)
    try:
        program = parse(text, path)
    except PCBLError as exc:
        analysis = Analysis(path, text, list(exc.diagnostics), sources={path: source})
        lines = {d.span.line for d in exc.diagnostics if d.span.path == path}
        analysis.program = _parse_without(text, path, lines, parse_text)
        if analysis.program is not None:
            _index(analysis, analysis.program, parse, read)
        return analysis
    analysis = Analysis(path, text, [], sources={path: source})
    _index(analysis, program, parse, read)
    try:
        linked = check_program(program, source, parse=parse, read=read)
        analysis.diagnostics = sorted(linked.diagnostics)
        analysis.linked = linked
    except PCBLError as exc:
        analysis.diagnostics = list(exc.diagnostics)
    return analysis


def _parse_without(text: str, path: str, lines: set[int], parse) -> ast.Program | None:
    kept = ["" if number in lines else line
            for number, line in enumerate(text.split("\n"), start=1)]
    try:
        return parse("\n".join(kept), path)
    except PCBLError:
        return None


def _index(analysis: Analysis, program: ast.Program, parse, read: Read) -> None:
    loaded = load(program, analysis.sources[analysis.path], parse, read)
    analysis.program = program
    analysis.decls = loaded.decls
    analysis.sources.update(loaded.sources)


def span_range(span: Span) -> Range:
    """A span (1-based, ends inclusive) as a range (0-based, end exclusive); a span
    without an end covers one character, as the caret of ``pcbl check``."""
    start = Position(max(span.line - 1, 0), max(span.column - 1, 0))
    if span.end_line is not None and span.end_column is not None:
        return Range(start, Position(span.end_line - 1, span.end_column))
    return Range(start, Position(start.line, start.character + 1))


def diagnostic_text(d: Diagnostic) -> str:
    """The message as ``pcbl check`` prints it, less the source line: the message, then
    the hint and the notes on lines of their own."""
    lines = [d.message] + ([f"hint: {d.hint}"] if d.hint else [])
    return "\n".join(lines + [f"note: {note}" for note in d.notes])


def by_file(analysis: Analysis) -> dict[str, list[Diagnostic]]:
    """The diagnostics by the file they point into (the file itself always present)."""
    out: dict[str, list[Diagnostic]] = {analysis.path: []}
    for d in analysis.diagnostics:
        path = d.span.path if d.span.line > 0 else analysis.path
        out.setdefault(path, []).append(d)
    return out


# ----------------------------------------------------------------------------
# What is at a position
# ----------------------------------------------------------------------------

_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_INDEX = r"(?:\[[^\]\n]*\])?"
_QUALIFIED = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)\s*" + _INDEX + r"\s*\.\s*\Z")
_SIGNAL = re.compile(r"\b(sensor|motor)\s*\.\s*\Z")
_SIGNAL_FIELD = re.compile(r"\b(sensor|motor)\s*\.\s*([A-Za-z_][A-Za-z0-9_]*)\s*" + _INDEX
                           + r"\s*\.\s*\Z")
#: Words that open a declaration before its name (skipped when finding the name).
_OPENERS = frozenset({"behavior", "learner", "layer", "const", "def", "shared", "input",
                      "output", "register", "timer", "monostable", "let", "for", "feature",
                      "motor", "action"})
_MEMBERS = (ast.InputDecl, ast.OutputDecl, ast.RegisterDecl, ast.TimerDecl,
            ast.MonostableDecl, ast.Feature)
_MEMBER_KIND = {ast.InputDecl: "input", ast.OutputDecl: "output",
                ast.RegisterDecl: "register", ast.TimerDecl: "timer",
                ast.MonostableDecl: "monostable", ast.Feature: "feature"}


@dataclass(frozen=True)
class Target:
    """What a name at a position refers to: ``kind`` (``behavior``, ``input``,
    ``const``, ``include``, ``sensor`` ...) and the declaring node (a robot signal's
    name for ``sensor``/``motor``), ``owner`` the behavior of a member."""

    kind: str
    name: str
    node: object = None
    owner: object = None


def _contains(span: Span, pos: Position) -> bool:
    if span.line <= 0 or span.end_line is None or span.end_column is None:
        return False
    here = (pos.line + 1, pos.character + 1)
    return (span.line, span.column) <= here <= (span.end_line, span.end_column + 1)


def _line(analysis: Analysis, number: int) -> str:
    """0-based line ``number`` of the analysed text."""
    return analysis.lines[number] if 0 <= number < len(analysis.lines) else ""


def _in_comment_or_string(line: str, character: int) -> bool:
    quoted = False
    for i, ch in enumerate(line[:character]):
        if ch == '"' and (i == 0 or line[i - 1] != "\\"):
            quoted = not quoted
        elif ch == "#" and not quoted:
            return True
    return quoted


def _word_at(line: str, character: int) -> tuple[int, str] | None:
    for match in _WORD.finditer(line):
        if match.start() <= character <= match.end():
            return match.start(), match.group()
    return None


def _behaviors(analysis: Analysis) -> dict[str, ast.Behavior | ast.Learner]:
    out: dict = {}
    for decl in _flat(analysis.decls):
        if isinstance(decl, (ast.Behavior, ast.Learner)):
            out.setdefault(decl.name, decl)
    return out


def _flat(decls) -> Iterator:
    """Declarations with the items of layers in their place."""
    for decl in decls:
        if isinstance(decl, ast.Layer):
            yield decl
            yield from decl.items
        else:
            yield decl


def _globals(analysis: Analysis) -> dict[str, tuple[str, object]]:
    out: dict[str, tuple[str, object]] = {}
    kinds = {ast.ConstDecl: "const", ast.DefDecl: "def", ast.SharedDecl: "shared"}
    for decl in _flat(analysis.decls):
        kind = kinds.get(type(decl))
        if kind is not None:
            out.setdefault(decl.name, (kind, decl))
    return out


def _members(behavior) -> list:
    items = behavior.members if isinstance(behavior, ast.Behavior) else behavior.items
    return [m for m in items if isinstance(m, _MEMBERS)]


def _enclosing(analysis: Analysis, pos: Position):
    """The behavior, learner or def of the file that holds ``pos``, or None."""
    if analysis.program is None:
        return None
    for decl in _flat(analysis.program.decls):
        if isinstance(decl, (ast.Behavior, ast.Learner, ast.DefDecl)) and _contains(decl.span, pos):
            return decl
    return None


def _locals(node, pos: Position) -> dict[str, object]:
    """The local names at ``pos`` in ``node`` (a behavior, learner or wire): the
    replication variable, the lets before ``pos`` and the ``for`` variables around it
    in the rule that holds ``pos``, a wire's ``for`` variables: name -> the declaring
    Let, For or ForClause."""
    out: dict[str, object] = {}
    if isinstance(node, ast.Behavior) and node.replicate is not None:
        out[node.replicate.var] = node.replicate
    if isinstance(node, (ast.Behavior, ast.Learner)):
        items = node.members if isinstance(node, ast.Behavior) else node.items
        here = (pos.line + 1, pos.character + 1)
        for item in (i for i in items if _contains(i.span, pos)):
            if isinstance(item, (ast.Feature, ast.LearnerMotor)) and item.replicate is not None:
                out[item.replicate.var] = item.replicate
            for stmt in _statements(getattr(item, "body", ())):
                if isinstance(stmt, ast.Let) and (stmt.span.line, stmt.span.column) <= here:
                    out[stmt.name] = stmt
                elif isinstance(stmt, ast.For) and _contains(stmt.span, pos):
                    out[stmt.var] = stmt
    for clause in getattr(node, "clauses", ()):
        out[clause.var] = clause
    return out


def _statements(block) -> Iterator:
    """Every statement of ``block``, nested ones included, in source order."""
    stack = list(reversed(block))
    while stack:
        stmt = stack.pop()
        yield stmt
        if isinstance(stmt, ast.If):
            inner = [s for _, body in stmt.branches for s in body] + list(stmt.otherwise or ())
        elif isinstance(stmt, ast.For):
            inner = list(stmt.body)
        else:
            inner = []
        stack.extend(reversed(inner))


def target_at(analysis: Analysis, pos: Position) -> Target | None:
    """What the name at ``pos`` refers to, or None (no name there, or an unknown one)."""
    if analysis.program is None:
        return None
    for decl in analysis.program.decls:
        if isinstance(decl, ast.Include) and _contains(decl.span, pos):
            return Target("include", decl.path, decl)
    line = _line(analysis, pos.line)
    found = _word_at(line, pos.character)
    if found is None or _in_comment_or_string(line, found[0]):
        return None
    start, word = found
    before = line[:start]
    if re.fullmatch(r"\s*robot\s+", before):
        return Target("robot", word)
    signal = _SIGNAL.search(before)
    if signal:
        return Target(signal.group(1), word)
    signal_field = _SIGNAL_FIELD.search(before)
    if signal_field:
        return Target(signal_field.group(1), signal_field.group(2), word)
    behaviors = _behaviors(analysis)
    qualified = _QUALIFIED.search(before)
    if qualified:
        behavior = behaviors.get(qualified.group(1))
        member = _member(behavior, word) if behavior is not None else None
        return Target(_MEMBER_KIND[type(member)], word, member, behavior) if member else None
    call = line[start + len(word):].lstrip().startswith("(")
    return _plain(analysis, pos, word, behaviors, call)


def _member(behavior, name: str):
    return next((m for m in _members(behavior) if m.name == name), None)


def _plain(analysis: Analysis, pos: Position, word: str, behaviors, call: bool) -> Target | None:
    scope = _enclosing(analysis, pos)
    wire = _wire_at(analysis, pos)
    local = _locals(wire if wire is not None else scope, pos) if (wire or scope) else {}
    if word in local:
        return Target("variable", word, local[word], scope)
    if isinstance(scope, ast.DefDecl) and word in scope.params:
        return Target("parameter", word, scope, scope)
    if isinstance(scope, (ast.Behavior, ast.Learner)):
        member = _member(scope, word)
        if member is not None:
            return Target(_MEMBER_KIND[type(member)], word, member, scope)
    glob = _globals(analysis).get(word)
    if glob is not None:
        return Target(glob[0], word, glob[1])
    if word in behaviors:
        return Target("behavior", word, behaviors[word])
    layer = next((d for d in analysis.decls if isinstance(d, ast.Layer) and d.name == word), None)
    if layer is not None:
        return Target("layer", word, layer)
    if call and word in BUILTINS:          # `log x` is a statement, `log(x)` the built-in
        return Target("builtin", word, BUILTINS[word])
    return None


def _wire_at(analysis: Analysis, pos: Position):
    for decl in _flat(analysis.program.decls):
        if isinstance(decl, (ast.Connect, ast.Inhibit)) and _contains(decl.span, pos):
            return decl
    return None


# ----------------------------------------------------------------------------
# Definitions
# ----------------------------------------------------------------------------

def definition(analysis: Analysis, pos: Position) -> Location | None:
    """Where the name at ``pos`` is declared (an ``include`` line: the included file)."""
    target = target_at(analysis, pos)
    if target is None or target.kind in ("sensor", "motor", "builtin", "robot"):
        return None
    if target.kind == "include":
        path = included_path(analysis.path, target.name)
        start = Position(0, 0)
        return Location(path, Range(start, start)) if os.path.isfile(path) else None
    if target.kind == "parameter":
        return Location(target.node.span.path, _param_range(analysis, target.node, target.name))
    return Location(target.node.span.path, name_range(analysis, target.node.span, target.name))


def name_range(analysis: Analysis, span: Span, name: str) -> Range:
    """The range of ``name`` in the declaration at ``span`` (its opening word skipped);
    the declaration's start when the name is not on its first line."""
    source = analysis.sources.get(span.path)
    line = source.line(span.line) if source is not None else ""
    at = span.column - 1
    opener = _WORD.match(line, at)
    if opener and opener.group() in _OPENERS:
        at = opener.end()
    match = re.compile(r"\b" + re.escape(name) + r"\b").search(line, at)
    if match is None:
        start = Position(max(span.line - 1, 0), max(at, 0))
        return Range(start, start)
    return Range(Position(span.line - 1, match.start()), Position(span.line - 1, match.end()))


def _param_range(analysis: Analysis, decl: ast.DefDecl, name: str) -> Range:
    source = analysis.sources.get(decl.span.path)
    line = source.line(decl.span.line) if source is not None else ""
    paren = line.find("(", decl.span.column - 1)
    match = re.compile(r"\b" + re.escape(name) + r"\b").search(line, max(paren, 0))
    if paren < 0 or match is None:
        return span_range(decl.span)
    return Range(Position(decl.span.line - 1, match.start()),
                 Position(decl.span.line - 1, match.end()))


# ----------------------------------------------------------------------------
# Hover
# ----------------------------------------------------------------------------

#: Longest declaration text a hover shows (a line of a hostile file may be megabytes).
HOVER_WIDTH = 200


def hover(analysis: Analysis, pos: Position) -> str | None:
    """Markdown about the name at ``pos``: its declaration, type, value, ports."""
    target = target_at(analysis, pos)
    if target is None:
        return None
    if target.kind in ("sensor", "motor"):
        return _signal_hover(analysis, target)
    if target.kind == "robot":
        return _robot_hover(analysis)
    if target.kind == "builtin":
        return f"```pcbl\n{target.name}(...)\n```\nbuilt-in function: {target.node.doc}"
    if target.kind == "include":
        return f"includes `{included_path(analysis.path, target.name)}`"
    code = _declaration_text(analysis, target.node.span)
    facts = _facts(analysis, target)
    return f"```pcbl\n{code}\n```" + ("\n\n" + "\n\n".join(facts) if facts else "")


def _declaration_text(analysis: Analysis, span: Span) -> str:
    source = analysis.sources.get(span.path)
    line = source.line(span.line) if source is not None else ""
    end = span.end_column if span.end_line == span.line and span.end_column else len(line)
    text = line[span.column - 1:end].strip()
    if span.end_line != span.line:
        text = text.rstrip("{").rstrip()
    return _short(text)


def _facts(analysis: Analysis, target: Target) -> list[str]:
    kind, node = target.kind, target.node
    if kind == "behavior":
        return _behavior_facts(analysis, node)
    if kind == "layer":
        names = [d.name for layer in analysis.decls if isinstance(layer, ast.Layer)
                 and layer.name == node.name for d in layer.items
                 if isinstance(d, (ast.Behavior, ast.Learner))]
        return [f"layer; behaviors: {', '.join(f'`{n}`' for n in names) or 'none'}"]
    if kind == "const":
        value = analysis.linked.constants.get(node.name) if analysis.linked else None
        shown = f"; value `{_short(format_value(value))}`" if value is not None else ""
        return [f"constant{shown}"]
    if kind == "def":
        params = ", ".join(f"`{p}`" for p in node.params) or "none"
        return [f"def; parameters: {params}"]
    if kind == "parameter":
        return [f"parameter of def `{node.name}`"]
    if kind == "shared":
        shown = analysis.linked.shared_types.get(node.name) if analysis.linked else None
        return ["shared register" + (f"; type `{shown}`" if shown else "")]
    if kind == "variable":
        return ["local name"]
    owner = target.owner
    facts = [f"{kind} of `{owner.name}`"]
    instance = _instance(analysis, owner.name)
    if instance is not None and target.name in instance.types:
        facts[0] += f"; type `{instance.types[target.name]}`"
        initial = instance.initial.get(target.name)
        if kind in ("register", "input") and initial is not None:
            what = "initial value" if kind == "register" else "default"
            facts[0] += f"; {what} `{_short(format_value(initial))}`"
    return facts


def _behavior_facts(analysis: Analysis, behavior) -> list[str]:
    instance = _instance(analysis, behavior.name)
    types = instance.types if instance is not None else {}
    out = []
    for kind, cls in (("inputs", ast.InputDecl), ("outputs", ast.OutputDecl)):
        ports = [m for m in _members(behavior) if isinstance(m, cls)]
        shown = [f"`{m.name}: {types.get(m.name) or (m.type.name if m.type else 'any')}`"
                 for m in ports]
        out.append(f"{kind}: {', '.join(shown) if shown else 'none'}")
    layer = next((d.name for d in analysis.decls if isinstance(d, ast.Layer)
                  and behavior in d.items), None)
    if layer is not None:
        out.append(f"layer `{layer}`")
    return out


def _instance(analysis: Analysis, behavior: str) -> Instance | None:
    if analysis.linked is None:
        return None
    return next((i for i in analysis.linked.instances if i.behavior.name == behavior), None)


def _short(text: str) -> str:
    return text if len(text) <= HOVER_WIDTH else text[:HOVER_WIDTH] + " ..."


def robot_of(analysis: Analysis) -> RobotSpec | None:
    """The spec of the program's ``robot``, if it names a known one."""
    if analysis.linked is not None:
        return analysis.linked.robot
    decl = next((d for d in analysis.decls if isinstance(d, ast.RobotDecl)), None)
    if decl is None:
        return None
    from sim2d import registry

    try:
        return registry.robot_spec(decl.name)
    except Exception:             # a broken simulator module: the checker reports it
        return None


def _robot_hover(analysis: Analysis) -> str | None:
    robot = robot_of(analysis)
    if robot is None:
        return None
    lines = [f"robot `{robot.name}`" + (f": {robot.doc}" if robot.doc else "")]
    for kind, signals in (("sensors", robot.sensors), ("motors", robot.motors)):
        names = dict.fromkeys(kind[:-1] + "." + s.name for s in signals)
        lines.append(f"{kind}: {', '.join(f'`{n}`' for n in names) or 'none'}")
    return "\n\n".join(lines)


def _signal_hover(analysis: Analysis, target: Target) -> str | None:
    robot = robot_of(analysis)
    if robot is None:
        return None
    signals = [s for s in (robot.sensors if target.kind == "sensor" else robot.motors)
               if s.name == target.name and (target.node is None or s.field == target.node)]
    if not signals:
        return None
    lines = []
    for s in signals:
        index = "[i]" if s.indices is not None else ""
        fieldname = f".{s.field}" if s.field else ""
        lines.append(f"`{target.kind}.{s.name}{index}{fieldname}: {s.type}` {s.doc}".rstrip())
        if s.indices is not None:
            lines.append(f"indices: {', '.join(map(str, s.indices))}")
    return f"robot `{robot.name}`\n\n" + "\n\n".join(lines)


# ----------------------------------------------------------------------------
# Completion
# ----------------------------------------------------------------------------

_WIRE_START = re.compile(r"^\s*(connect|inhibit)\s+[A-Za-z0-9_]*\Z")
_AFTER_ARROW = re.compile(r"->\s*[A-Za-z0-9_]*\Z")
_AFTER_BY = re.compile(r"^\s*inhibit\b.*\bby\s+[A-Za-z0-9_]*\Z")
_PARTIAL = re.compile(r"[A-Za-z0-9_]*\Z")


def completions(analysis: Analysis, pos: Position) -> list[Candidate]:
    """The names that may be written at ``pos``; the editor filters them by what is
    typed.  After ``connect``/``inhibit``/``->``/``by``: behaviors; after
    ``Behavior.``: its ports; after ``sensor.``/``motor.``: the robot's; elsewhere
    the names in scope (members, locals, constants, defs, shared registers, built-ins)."""
    line = _line(analysis, pos.line)[:pos.character]
    if _in_comment_or_string(line, len(line)):
        return []
    before = line[:_PARTIAL.search(line).start()]
    behaviors = _behaviors(analysis)
    signal_field = _SIGNAL_FIELD.search(before)
    if signal_field:
        return _signal_fields(analysis, signal_field.group(1), signal_field.group(2))
    signal = _SIGNAL.search(before)
    if signal:
        return _signal_names(analysis, signal.group(1))
    qualified = _QUALIFIED.search(before)
    if qualified:
        behavior = behaviors.get(qualified.group(1))
        return _ports(behavior, line) if behavior is not None else []
    if _WIRE_START.search(line) or _AFTER_BY.search(line):
        return [Candidate(name, "behavior") for name in behaviors]
    if _AFTER_ARROW.search(line):
        robot = [Candidate("motor", "keyword")] if robot_of(analysis) is not None else []
        return [Candidate(name, "behavior") for name in behaviors] + robot
    return _in_scope(analysis, pos)


def _ports(behavior, line: str) -> list[Candidate]:
    wire = re.match(r"\s*(connect|inhibit)\b", line)
    if wire and wire.group(1) == "connect" and "->" in line:
        wanted = (ast.InputDecl,)
    elif wire:
        wanted = (ast.OutputDecl,)
    else:
        wanted = (ast.InputDecl, ast.OutputDecl)
    return [Candidate(m.name, _MEMBER_KIND[type(m)], m.type.name if m.type else "")
            for m in _members(behavior) if isinstance(m, wanted)]


def _signal_names(analysis: Analysis, kind: str) -> list[Candidate]:
    robot = robot_of(analysis)
    if robot is None:
        return []
    out: dict[str, Candidate] = {}
    for s in robot.sensors if kind == "sensor" else robot.motors:
        detail = s.type if s.field is None else "fields"
        out.setdefault(s.name, Candidate(s.name, kind, detail + ("[i]" if s.indices else "")))
    return list(out.values())


def _signal_fields(analysis: Analysis, kind: str, name: str) -> list[Candidate]:
    robot = robot_of(analysis)
    if robot is None:
        return []
    return [Candidate(s.field, "field", s.type)
            for s in (robot.sensors if kind == "sensor" else robot.motors)
            if s.name == name and s.field is not None]


def _in_scope(analysis: Analysis, pos: Position) -> list[Candidate]:
    out: dict[str, Candidate] = {}
    if analysis.program is None:
        return []
    scope = _enclosing(analysis, pos)
    wire = _wire_at(analysis, pos)
    for name in _locals(wire if wire is not None else scope, pos) if (wire or scope) else ():
        out.setdefault(name, Candidate(name, "variable"))
    if isinstance(scope, ast.DefDecl):
        for name in scope.params:
            out.setdefault(name, Candidate(name, "parameter"))
    if isinstance(scope, (ast.Behavior, ast.Learner)):
        for m in _members(scope):
            detail = m.type.name if getattr(m, "type", None) is not None else ""
            out.setdefault(m.name, Candidate(m.name, _MEMBER_KIND[type(m)], detail))
    for name, (kind, decl) in _globals(analysis).items():
        detail = f"({', '.join(decl.params)})" if kind == "def" else ""
        out.setdefault(name, Candidate(name, kind, detail))
    for name, builtin in BUILTINS.items():
        out.setdefault(name, Candidate(name, "builtin", builtin.doc))
    return list(out.values())


# ----------------------------------------------------------------------------
# Outline
# ----------------------------------------------------------------------------

def outline(analysis: Analysis) -> list[Symbol]:
    """The file's layers (with their behaviors) and top-level behaviors, in order."""
    if analysis.program is None:
        return []
    out = []
    for decl in analysis.program.decls:
        if isinstance(decl, ast.Layer):
            children = tuple(_symbol(analysis, d, "behavior") for d in decl.items
                             if isinstance(d, (ast.Behavior, ast.Learner)))
            out.append(_symbol(analysis, decl, "layer", children))
        elif isinstance(decl, (ast.Behavior, ast.Learner)):
            out.append(_symbol(analysis, decl, "behavior"))
    return out


def _symbol(analysis: Analysis, decl, kind: str, children=()) -> Symbol:
    whole = span_range(decl.span)
    return Symbol(decl.name, kind, whole, name_range(analysis, decl.span, decl.name), children)
