"""Learner rule lines parsed once per shape instead of token by token.

``pcbl learn`` writes every learned rule as one line, ``rule when VIEW do COMMAND q Q
e E i I``, and a learned controller holds thousands of them (``mu = 5000`` in
``controllers/genghis/learned_gait.pcbl``).  Through lark each line is some twenty
tokens of lexing, LALR steps and tree building, which made such a file slow to check;
yet the lines differ mostly in their names and numbers.  So the parser's driver
(:mod:`pcbl.lang.parser`) hands each line that starts with ``rule`` to
:class:`RuleLines`, which reduces it to its *skeleton*: the line with each name and
number replaced by a mark of its kind (keywords and reserved names are kept as
written), found by one regular expression.  Lines with one skeleton have the same
tokens but for the names and numbers, so lark lexes and parses them alike.  The first
line of a skeleton is parsed by the real parser, alone inside a learner block, and
the tree lark builds for it becomes the template of every line of that skeleton:
each line's tree is the template with the line's own tokens and positions, and its
AST node is what :class:`pcbl.lang.parse_tree.ToAst` makes of that tree (the builder
is called here, node by node, as the parser's ``_transform`` would).

Nothing of the grammar is repeated here: the token patterns are the grammar's, and a
line whose skeleton has other tokens than names, numbers, ``[ ] , = -``, that the
parser rejects, whose tree does not map onto the line's tokens or nests deeper than
the limit, or whose AST comes with a diagnostic, goes through lark token by token,
errors and all.
"""
from __future__ import annotations

import re
from typing import Callable, Iterable, NamedTuple

from lark import Token, Tree

from pcbl.core.limits import MAX_EXPR_DEPTH
from pcbl.lang.parse_tree import EXPRESSION_RULES, ToAst

#: Where a rule can stand, to parse a line alone.
_HEAD, _TAIL = "learner L {\n", "\n}\n"
#: What a rule line has between its names and numbers: blanks and these marks.
_PUNCTUATION = re.compile(r"[ \t]*([\[\],=-])")
_BLANK = re.compile(r"[ \t]*")
#: Longer lines go through lark: they may nest beyond the depth limit, and a
#: template is made recursively.
_MAX_TOKENS = 4 * MAX_EXPR_DEPTH


class _Template(NamedTuple):
    """A tree lark built, as a program that rebuilds it from a line's tokens: the tree's
    tokens become the first values, then each step, children before parents, makes the
    AST node of one tree node from the values its ``children`` point at (None: an
    absent optional part) and the position of its tokens ``first`` to ``last``
    (``first`` < 0: none); the last value is the whole tree's node."""

    leaves: tuple[tuple[int, str], ...]      # (which token of the line, its terminal)
    steps: tuple[tuple[str, tuple, int, int], ...]   # (rule, children, first, last)
    rule: str                                # the grammar rule of the whole tree


class _Shape(NamedTuple):
    """The tokens of a skeleton's lines and their template.  A token is a word (a name
    or number) of the line, ``(word, -1, 0)``, or a mark ``size`` long at ``offset``
    after the end of a word (-1: after the start of the line), ``(word, offset, size)``."""

    tokens: tuple[tuple[int, int, int], ...]
    template: _Template


class Line(NamedTuple):
    """One rule line of the text: where it is, its tokens and template."""

    start: int                       # where `rule` starts in the text
    end: int                         # where its last token ends
    number: int                      # the line number
    column: int                      # the column of `rule`
    text: str                        # from `rule` to its last token
    tokens: tuple[tuple[int, int], ...]   # (start, end) in `text`
    template: _Template


class _Meta(NamedTuple):
    """The positions of a node, as ToAst reads lark's ``Meta``."""

    empty: bool
    line: int = 0
    column: int = 0
    end_line: int = 0
    end_column: int = 0


_NO_META = _Meta(True)

#: A lark token from all its positions: what ``Token(...)`` calls after sorting out
#: deprecated keywords (a third of the time; the tokens of 5,000 rules are 100,000).
_token = getattr(Token, "_future_new", Token)


class RuleLines:
    """The skeletons of one text's rule lines and their templates.

    ``terminals`` are the grammar's NAME, INT and FLOAT patterns; ``keywords`` the
    names the driver reads by their spelling (with those starting with ``__``);
    ``parse(text)`` is lark's tree of a whole program, or None when it has errors;
    ``builder`` makes the AST nodes.
    """

    def __init__(self, terminals: dict[str, str], keywords: Iterable[str],
                 parse: Callable[[str], Tree | None], builder: ToAst):
        # lark's lexer tries FLOAT before INT; a name is never next to another.
        self._word = re.compile(f"(?P<FLOAT>{terminals['FLOAT']})|(?P<INT>{terminals['INT']})"
                                f"|(?P<NAME>{terminals['NAME']})")
        self._kept = frozenset(keywords)
        self._parse = parse
        self._builder = builder
        self._shapes: dict[str, _Shape | None] = {}
        self._spans: list[tuple[int, int]] = []

    def line(self, text: str, tok: Token) -> Line | None:
        """The rule line starting at the ``rule`` token ``tok``, or None when no
        newline ends it or it must go through lark."""
        newline = text.find("\n", tok.start_pos)
        if newline < 0:
            return None
        code = text[tok.start_pos:newline].partition("#")[0].rstrip(" \t\r")
        self._spans = []
        skeleton = self._word.sub(self._mark, code)
        if skeleton not in self._shapes:
            self._shapes[skeleton] = self._shape(code, self._spans)
        shape = self._shapes[skeleton]
        if shape is None:
            return None
        spans = self._spans
        tokens = tuple(spans[word] if size == 0 else
                       _after(spans, word, offset, size) for word, offset, size in shape.tokens)
        return Line(tok.start_pos, tok.start_pos + len(code), tok.line, tok.column, code,
                    tokens, shape.template)

    def _mark(self, word: re.Match) -> str:
        """A word of the line in its skeleton (and its span kept)."""
        self._spans.append(word.span())
        if word.lastgroup == "NAME" and (word[0] in self._kept or word[0].startswith("__")):
            return word[0]
        return "\0" + word.lastgroup

    def node(self, line: Line):
        """The AST node of ``line`` (a :class:`pcbl.lang.ast.PartialRuleDecl`) and the
        grammar rule it reduces, or None when the line must go through lark."""
        diagnostics = self._builder.diagnostics
        known = len(diagnostics)
        node = self._build(line.template, line)
        if len(diagnostics) > known:        # reported in source order by lark's way
            del diagnostics[known:]
            return None
        return node, line.template.rule

    def _shape(self, code: str, spans: list[tuple[int, int]]) -> _Shape | None:
        """The tokens and template of the line ``code`` whose words are at ``spans``,
        or None when it is not a rule line to take whole."""
        layout, tokens = [], []
        anchor, previous = -1, 0               # the last word so far, where it ends
        for word in range(len(spans) + 1):
            gap_end = spans[word][0] if word < len(spans) else len(code)
            pos = previous
            while mark := _PUNCTUATION.match(code, pos, gap_end):
                layout.append((anchor, mark.start(1) - previous, 1))
                tokens.append(mark.span(1))
                pos = mark.end()
            if _BLANK.match(code, pos, gap_end).end() != gap_end:
                return None                    # something else between the words
            if word < len(spans):
                layout.append((word, -1, 0))
                tokens.append(spans[word])
                anchor, previous = word, spans[word][1]
        if not tokens or len(tokens) > _MAX_TOKENS:
            return None
        template = self._template(code, tokens)
        return None if template is None else _Shape(tuple(layout), template)

    def _template(self, code: str, tokens: list[tuple[int, int]]) -> _Template | None:
        tree = self._parse(_HEAD + code + _TAIL)
        if tree is None:
            return None
        offset = len(_HEAD)
        starts = {start + offset: k for k, (start, _) in enumerate(tokens)}
        ends = {end + offset: k for k, (_, end) in enumerate(tokens)}
        whole = (offset, offset + len(code))
        root = next((t for t in tree.iter_subtrees_topdown() if not t.meta.empty
                     and (t.meta.start_pos, t.meta.end_pos) == whole), None)
        if root is None or _depth(root) > MAX_EXPR_DEPTH:
            return None
        leaves, steps = [], []
        try:
            _compile(root, starts, ends, leaves, steps)
        except KeyError:             # a token or a span that is not one of the line's
            return None
        return _Template(tuple(leaves), tuple(
            (rule, tuple(None if c is None else c if c >= 0 else len(leaves) + ~c
                         for c in children), first, last)
            for rule, children, first, last in steps), root.data)

    def _build(self, template: _Template, line: Line):
        number, column, tokens, start, text = line.number, line.column, line.tokens, line.start, line.text
        values = []
        for k, kind in template.leaves:
            a, b = tokens[k]
            values.append(_token(kind, text[a:b], start + a, number, column + a, number, column + b,
                                 start + b))
        build = self._builder.build
        for rule, children, first, last in template.steps:
            meta = _NO_META if first < 0 else \
                _Meta(False, number, column + tokens[first][0], number, column + tokens[last][1])
            values.append(build(rule, meta, [None if c is None else values[c] for c in children]))
        return values[-1]


def _after(spans: list[tuple[int, int]], word: int, offset: int, size: int) -> tuple[int, int]:
    """The span of a mark ``offset`` after the end of the ``word``-th word (-1: after
    the start of the line)."""
    start = (spans[word][1] if word >= 0 else 0) + offset
    return start, start + size


def _depth(tree: Tree) -> int:
    """How many expressions nest in ``tree`` (what the parser's depth limit counts)."""
    inner = max((_depth(c) for c in tree.children if isinstance(c, Tree)), default=0)
    return inner + (tree.data in EXPRESSION_RULES)


def _compile(tree: Tree, starts: dict[int, int], ends: dict[int, int],
             leaves: list, steps: list) -> int:
    """Append ``tree``'s tokens (as their indices among the line's tokens: KeyError when
    one is not) to ``leaves`` and its nodes, children first, to ``steps``; the children
    of a step are leaves (>= 0) or earlier steps (~step); returns ``~`` its own step."""
    children = []
    for child in tree.children:
        if isinstance(child, Tree):
            children.append(_compile(child, starts, ends, leaves, steps))
        elif child is None:
            children.append(None)
        else:
            index = starts[child.start_pos]
            if ends[child.end_pos] != index:
                raise KeyError(child)
            leaves.append((index, child.type))
            children.append(len(leaves) - 1)
    meta = tree.meta
    first, last = (-1, -1) if meta.empty else (starts[meta.start_pos], ends[meta.end_pos])
    steps.append((tree.data, children, first, last))
    return ~(len(steps) - 1)
