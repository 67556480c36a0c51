"""A learned controller written back as PCBL (docs/language.md section 11).

Every live rule w = (v, c) of a learner's table becomes one line
``rule when <v> do <c> q Q e E i I`` (``true`` for TRUE_v and TRUE_c; floats written
with ``repr``, which reads back bit for bit), in slot order, so relevance ties break
as they did while learning.  :func:`export` copies the file that holds the learner,
replaces the block's hand-written rules by the learned ones, writes the learner's
e-bar as the parameter ``e_bar`` (the rest of epsilon_w), marks the block ``frozen``
and rewrites ``include`` paths for the output's directory: running the new file
reproduces the learned policy, the Action Evaluation of the final rules with its
guesses (:mod:`pcbl.runtime.arbiter`).
"""
from __future__ import annotations

import os

from pcbl.core.source import PCBLError, Span, error
from pcbl.core.values import string_literal
from pcbl.lang import ast
from pcbl.learning.blocks import rule_line
from pcbl.learning.partial_rule import PartialRuleLearner


def rule_lines(features, motors, learner: PartialRuleLearner) -> list[str]:
    """The learner's live rules, in slot order."""
    return [rule_line(features, motors, learner.table.rule(int(s)))
            for s in learner.table.live_slots()]


def export(spec, learner: PartialRuleLearner, source_text: str, out_path: str) -> str:
    """The text of the learner's file with its rules replaced by ``learner``'s, frozen."""
    from pcbl.lang.parser import parse

    path = spec.span.path
    program = parse(source_text, path)
    block = _find(program.decls, spec.name)
    if block is None:
        raise PCBLError([error(Span(path, 1, 1), f"learner `{spec.name}` is not in {path}")])
    starts = _line_starts(source_text)
    edits: list[tuple[int, int, str]] = []
    for item in block.items:
        if isinstance(item, (ast.PartialRuleDecl, ast.Frozen)):
            edits.append(_whole_lines(source_text, starts, item.span))
    indent = " " * (block.span.column + 1)
    lines = [f"{indent}frozen                               # written by `pcbl learn`"]
    lines += [indent + line for line in rule_lines(spec.features, spec.motors, learner)]
    e_bar = f"e_bar = {learner.e_bar!r}"
    params = next((i for i in block.items if isinstance(i, ast.Parameters)), None)
    if params is None:
        lines.insert(1, f"{indent}parameters {{ {e_bar} }}")
    else:
        edits.append(_set_e_bar(source_text, starts, params, learner.e_bar))
    edits.append(_before_close(source_text, starts, block.span, lines))
    for decl in program.decls:
        if isinstance(decl, ast.Include):
            target = os.path.join(os.path.dirname(os.path.abspath(path)), decl.path)
            new = os.path.relpath(target, os.path.dirname(os.path.abspath(out_path)))
            start = _offset(starts, decl.span.line, decl.span.column)
            end = _offset(starts, decl.span.end_line, decl.span.end_column) + 1
            edits.append((start, end, f"include {string_literal(new)}"))
    text = source_text
    for start, end, new in sorted(edits, reverse=True):
        text = text[:start] + new + text[end:]
    return text


def _before_close(text: str, starts: list[int], span: Span, lines: list[str]):
    """Insert ``lines`` before the ``}`` that ends ``span``."""
    close = _offset(starts, span.end_line, span.end_column)
    line_start = starts[span.end_line - 1]
    if text[line_start:close].strip():                   # `... }` on one line
        return close, close, "\n" + "\n".join(lines) + "\n" + " " * (span.column - 1)
    return line_start, line_start, "\n".join(lines) + "\n"   # `}` on a line of its own


def _set_e_bar(text: str, starts: list[int], params: ast.Parameters, value: float):
    """The edit that gives ``e_bar`` its new value in a ``parameters`` block."""
    old = next((p for p in params.items if p.name == "e_bar"), None)
    if old is not None:
        s = old.value.span
        return (_offset(starts, s.line, s.column), _offset(starts, s.end_line, s.end_column) + 1,
                repr(value))
    close = _offset(starts, params.span.end_line, params.span.end_column)
    before = text[starts[params.span.end_line - 1]:close]
    if not before.strip():                               # `}` on a line of its own
        return close, close, f"  e_bar = {value!r}\n{before}"
    end = len(text[:close].rstrip())                     # after the last item (or `{`)
    return end, end, f"{' ' if text[end - 1] == '{' else '; '}e_bar = {value!r}"


def _find(decls, name: str) -> ast.Learner | None:
    for decl in decls:
        if isinstance(decl, ast.Learner) and decl.name == name:
            return decl
        if isinstance(decl, ast.Layer):
            found = _find(decl.items, name)
            if found is not None:
                return found
    return None


def _line_starts(text: str) -> list[int]:
    starts = [0]
    for k, ch in enumerate(text):
        if ch == "\n":
            starts.append(k + 1)
    return starts


def _offset(starts: list[int], line: int, column: int) -> int:
    return starts[line - 1] + column - 1


def _whole_lines(text: str, starts: list[int], span: Span) -> tuple[int, int, str]:
    """The item's text, with its whole lines when nothing but blanks and a comment
    share them."""
    start = _offset(starts, span.line, span.column)
    end = _offset(starts, span.end_line, span.end_column) + 1
    line_start = starts[span.line - 1]
    line_end = text.find("\n", end)
    line_end = len(text) if line_end < 0 else line_end
    rest = text[end:line_end].strip()
    if not text[line_start:start].strip() and (not rest or rest.startswith("#")):
        return line_start, min(line_end + 1, len(text)), ""
    return start, end, ""
