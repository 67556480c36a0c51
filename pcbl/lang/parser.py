"""Text to AST: with :mod:`~pcbl.lang.grammar_tables` (how the lark parser is made)
and :mod:`~pcbl.lang.rule_lines` (learner rule lines a line at a time), the only
modules of PCBL that import lark.

``parse(text, path)`` lexes and parses with the LALR grammar in ``grammar/pcbl.lark``
and builds the :mod:`pcbl.lang.ast` nodes, each with its :class:`~pcbl.core.source.Span`.

The parser is driven token by token (lark's interactive parser) rather than with
``Lark.parse`` because three things need the parser's state:

- newlines: a newline inside ``()``, ``[]`` or a ``{..}`` collection literal, or right
  before ``elif``/``else``, is not a separator, so a block ``{`` and a literal ``{``
  must be told apart (the parser knows: only a block accepts a newline after ``{``);
- error recovery: after a syntax error the parser pops states until it can go on from
  the next newline, ``;`` or ``}``, so one run reports several errors (panic mode);
- messages: the tokens that the parser really accepts at the error (not LALR's merged
  look-ahead sets) are turned into words ("expected an expression").

It also lets a learner rule line that :mod:`~pcbl.lang.rule_lines` has seen the shape
of go in one step (the thousands of rules ``pcbl learn`` writes).

All lark exceptions are converted here into :class:`PCBLError` diagnostics.
"""
from __future__ import annotations

import gc
import re
import sys
from contextlib import contextmanager
from functools import lru_cache
from typing import Callable


# lark's lexer imports interegular (15 ms of every start), which only a strict build
# of the grammar uses (grammar_tables.build_lark hands it to lark then); loading the
# stored tables does not.  Imported first here, lark finds it missing.
_BLOCKED = "interegular" not in sys.modules
if _BLOCKED:
    sys.modules["interegular"] = None     # `import interegular` raises ImportError
try:
    from lark import Lark, Token, Tree
finally:
    if _BLOCKED:
        del sys.modules["interegular"]
from lark.exceptions import UnexpectedCharacters, UnexpectedToken  # noqa: E402
from lark.parsers.lalr_parser_state import ParserState  # noqa: E402

from pcbl.core import limits  # noqa: E402
from pcbl.core.resources import grammar_text  # noqa: E402
from pcbl.core.source import PCBLError, Source, Span, error  # noqa: E402
from pcbl.lang import ast  # noqa: E402
from pcbl.lang.grammar_tables import build_lark  # noqa: E402
from pcbl.lang.parse_messages import describe_syntax_error, lexical_error  # noqa: E402
from pcbl.lang.parse_tree import EXPRESSION_RULES, ToAst  # noqa: E402
from pcbl.lang.rule_lines import RuleLines  # noqa: E402

__all__ = ["parse", "grammar_text", "keywords"]

#: At most this many syntax errors are reported per file (the rest are noise).
MAX_SYNTAX_ERRORS = 25

#: Words that are both keywords and ordinary names: the words of learner blocks are
#: keywords only where a learner item can stand (lark's contextual lexer), so no
#: existing program breaks.
SOFT_KEYWORDS = frozenset({"learner", "feature", "action", "reward", "decide",
                           "parameters", "rule", "when", "do", "frozen"})

#: Statement keywords that are also names (docs/language.md section 1): lark's
#: contextual lexer makes them keywords only in a parser state that accepts the keyword
#: (where their statement can begin, and `on start`), and there the driver makes one a
#: name again when ``<-`` or ``=`` follows it.  So ``log x`` logs, ``log = x`` writes a
#: register ``log``, ``1.0 + log(2.0)`` calls the built-in.
NAME_KEYWORDS = frozenset({"start", "stop", "wait", "log", "trigger"})

_OPEN = {"LPAR": "(", "LSQB": "[", "LBRACE": "{"}
_CLOSE = {"RPAR", "RSQB", "RBRACE"}
_SYNC = {"_NL", "SEMICOLON", "RBRACE", "$END"}
#: A parser stack this deep can only come from a program beyond the nesting limits
#: (each block or operator level takes a few entries); stopping here keeps the
#: per-token work bounded.
_MAX_STACK = 8 * (limits.MAX_NESTING + limits.MAX_EXPR_DEPTH)
#: Blank space, comments and line continuations (one character or comment at a time,
#: so the match is linear).
_SPACE = re.compile(r"(?:[ \t\f\r\n]|#[^\n]*|\\[ \t\f]*\r?\n)*")
_ELSE = re.compile(r"(?:elif|else)\b")
#: What makes a statement word at the start of a statement a name: a send or a write.
_WRITE = re.compile(r"(?:[ \t\f]|\\[ \t\f]*\r?\n)*(?:<-|=(?!=))")


@lru_cache(maxsize=1)
def _lark() -> Lark:
    """The parser, made once per process."""
    parser = build_lark()
    _pass_unit_rules_through(parser)
    return parser


def _pass_unit_rules_through(parser: Lark) -> None:
    """Let the reduction of a unit rule such as ``?sum: product`` return its child.

    Most reductions are of these (an operand climbs the whole precedence ladder).
    lark builds the tree through a chain of callbacks per rule; for these the chain
    (inline the single child, then propagate its positions onto itself) returns the
    child unchanged, yet it took a fifth of the time of parsing the Genghis
    controller.
    """
    for rule in parser.rules:
        symbol = rule.expansion[0] if len(rule.expansion) == 1 else None
        if (symbol is not None and not symbol.is_term and not symbol.name.startswith("_")
                and rule.options.expand1 and not rule.alias and not rule.options.empty_indices):
            parser._callbacks[rule] = _only_child


def _only_child(children: list):
    return children[0]


@lru_cache(maxsize=1)
def _keyword_types() -> dict[str, str]:
    """Keyword text -> terminal name, for the words of the grammar spelled like names."""
    name = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
    return {t.pattern.value: t.name for t in _lark().terminals
            if t.pattern.type == "str" and name.match(t.pattern.value)}


@lru_cache(maxsize=1)
def _rule_terminals() -> dict[str, str]:
    """The grammar's patterns of the names and numbers of rule lines."""
    return {t.name: t.pattern.to_regexp() for t in _lark().terminals
            if t.name in ("NAME", "INT", "FLOAT")}


def _tree_of(text: str) -> Tree | None:
    """lark's tree of a whole program, token by token; None if it has an error."""
    driver = _Driver(text, "<rule line>", rule_lines=False)
    tree = driver.run()
    return None if driver.diagnostics else tree


@lru_cache(maxsize=1)
def _name_keyword_types() -> frozenset[str]:
    """The terminals of NAME_KEYWORDS (``START`` ...)."""
    return frozenset(_keyword_types()[word] for word in NAME_KEYWORDS)


def keywords() -> list[str]:
    """The reserved words of PCBL: every keyword of the grammar but SOFT_KEYWORDS and
    NAME_KEYWORDS."""
    return sorted(set(_keyword_types()) - SOFT_KEYWORDS - NAME_KEYWORDS)


def memoized() -> Callable[[str, str], ast.Program]:
    """A :func:`parse` that parses each (path, text) once: a check of several programs
    (or an editor's check after each change) reads an included file again and again."""
    parsed: dict[tuple[str, str], ast.Program] = {}

    def parse_once(text: str, path: str) -> ast.Program:
        key = (path, text)
        if key not in parsed:
            parsed[key] = parse(text, path)
        return parsed[key]

    return parse_once


def parse(text: str, path: str = "<string>") -> ast.Program:
    """Parse one PCBL file into an :class:`pcbl.lang.ast.Program`.

    Raises :class:`PCBLError` with every syntax error found (at least the first),
    with ``sources={path: Source(path, text)}`` so the errors render with carets.
    """
    source = Source(path, text)
    size = len(text.encode("utf-8", errors="surrogatepass"))
    if size > limits.MAX_SOURCE_BYTES:
        raise PCBLError([error(Span(path, 1, 1), f"file is too large: {size} bytes "
                               f"(the limit is {limits.MAX_SOURCE_BYTES})")],
                        {path: source})
    with collector_paused():
        driver = _Driver(text, path)
        tree = driver.run()
        if driver.diagnostics or tree is None:
            diagnostics = driver.diagnostics or [error(Span(path, 1, 1), "cannot parse this file")]
            raise PCBLError(diagnostics, {path: source})
        return _build(tree, text, path, source)


@contextmanager
def collector_paused():
    """The cyclic garbage collector off inside the block, as it was after it.  Parsing
    makes millions of small objects and no reference cycles, which the collector would
    scan again and again as they pile up: paused, the parse of a 5,000-rule learner
    takes half the time (``pcbl check``/``compile`` pause it for the whole command)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _build(tree: Tree, text: str, path: str, source: Source):
    """Check the tree's depth, then turn it into AST nodes (iteratively: no recursion)."""
    too_deep = _expression_too_deep(tree, path)
    if too_deep:
        raise PCBLError([too_deep], {path: source})
    builder = ToAst(path, text)
    program = _transform(tree, builder)
    if builder.diagnostics:
        raise PCBLError(builder.diagnostics, {path: source})
    return program


def _transform(tree: Tree, builder: ToAst):
    """Post-order walk with an explicit stack, so no tree depth can overflow Python's.

    (lark's own Transformer would wrap builder errors in VisitError; this walk calls
    the builder directly, so there is nothing to unwrap.)
    """
    out: list = []
    stack: list = [(tree, False)]
    while stack:
        node, built = stack.pop()
        if not isinstance(node, Tree):
            out.append(node)
        elif built:
            count = len(node.children)
            children = out[len(out) - count:]
            del out[len(out) - count:]
            out.append(builder.build(str(node.data), node.meta, children))
        else:
            stack.append((node, True))
            stack.extend((child, False) for child in reversed(node.children))
    return out[0]


def _expression_too_deep(tree: Tree, path: str):
    """A diagnostic if an expression nests deeper than limits.MAX_EXPR_DEPTH, else None.

    Later phases walk expressions recursively, so a bound here keeps them safe.
    """
    stack = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if node.data in EXPRESSION_RULES:
            depth += 1
            if depth > limits.MAX_EXPR_DEPTH:
                meta = node.meta
                span = Span(path, getattr(meta, "line", 1), getattr(meta, "column", 1))
                return error(span, f"expression is too deeply nested (more than "
                                   f"{limits.MAX_EXPR_DEPTH} operators inside each other)",
                             "split it with `let` bindings or a `def`")
        stack.extend((child, depth) for child in node.children if isinstance(child, Tree))
    return None


class _Driver:
    """Feeds tokens to lark's interactive LALR parser, deciding which newlines matter,
    enforcing reserved words and nesting limits, and recovering from syntax errors."""

    def __init__(self, text: str, path: str, rule_lines: bool = True):
        self.text = text
        self.path = path
        self.ip = _lark().parse_interactive(text)
        self.rule_lines = RuleLines(_rule_terminals(), _keyword_types(), _tree_of,
                                    ToAst(path, text)) if rule_lines else None
        self.states = self.ip.parser_state.parse_conf.states
        self.diagnostics: list = []
        self.brackets: list[str] = []       # "(", "[", "{" (literal) or "block"
        self.literal_braces: set[int] = set()
        self.last: Token | None = None      # the last token fed successfully
        self.skipping = False               # after an error, until a newline, ; or }
        self.skip_braces = 0                # braces opened while skipping
        self.else_scan = (-1, False)        # (end of the blank run after a newline, else?)
        self.swallowed_closer = False       # an unterminated string hid a ) ] or }
        self.errors = 0
        self.stop = False
        self.result: Tree | None = None

    # -- main loop ---------------------------------------------------------------

    def run(self) -> Tree | None:
        for tok in self._tokens():
            self._handle(tok)
            if self.stop:
                return None
        self._handle(self._eof_token())
        return self.result

    def _tokens(self):
        """Tokens from the contextual lexer; lexer errors become diagnostics."""
        thread = self.ip.lexer_thread
        while not self.stop:
            try:
                yield from thread.lex(self.ip.parser_state)
                return
            except UnexpectedToken as exc:   # a real token, not expected here
                yield exc.token
            except UnexpectedCharacters as exc:
                self._bad_character(exc, thread.state.line_ctr)

    def _eof_token(self) -> Token:
        line, column = _end_position(self.text)
        return Token("$END", "", len(self.text), line, column, line, column, len(self.text))

    def _handle(self, tok: Token) -> None:
        if tok.type == "NAME":
            tok = self._keyword_or_name(tok)
        elif tok.type in _name_keyword_types() and self._write_follows(tok):
            tok = Token.new_borrow_pos("NAME", tok.value, tok)
        if self.skipping:
            self._skip(tok)
        elif tok.type == "_NL" and self._newline_is_space(tok):
            return
        elif tok.type == "RULE" and self._rule_line(tok):
            return
        else:
            self._feed(tok)

    def _rule_line(self, tok: Token) -> bool:
        """Take a learner rule line at once, with the AST node :mod:`pcbl.lang.rule_lines`
        makes of it: shift ``rule`` (after the reductions it causes), replace it on the
        stack by the node, as the reduction of the whole rule would (``_transform``
        passes it through), and move the lexer to the end of the rule.  The newline
        after it is fed next, as always (a rule stands at declaration level, far from
        any nesting limit).  False when the line must go token by token."""
        line = self.rule_lines and self.rule_lines.line(self.text, tok)
        if not line or _ELSE.match(self.text, _SPACE.match(self.text, line.end).end()):
            return False
        built = self.rule_lines.node(line)
        if built is None:
            return False
        node, rule = built
        self._feed(tok)
        stack = self.ip.parser_state.state_stack
        if self.last is tok and rule in self.states[stack[-2]]:
            stack.pop()
            self.ip.parser_state.value_stack[-1] = node
            stack.append(self.states[stack[-1]][rule][1])
            self.ip.lexer_thread.state.line_ctr.feed(self.text[tok.end_pos:line.end])
        return True

    # -- newlines, names, brackets -------------------------------------------------

    def _newline_is_space(self, tok: Token) -> bool:
        if self.brackets and self.brackets[-1] != "block":
            return True
        return self._else_follows(tok)

    def _else_follows(self, tok: Token) -> bool:
        """Whether the next real token after this newline is `elif` or `else`.

        The answer is kept for the newlines up to that token, so a run of comment
        lines is scanned once, not once per line.
        """
        if tok.end_pos > self.else_scan[0]:
            end = _SPACE.match(self.text, tok.end_pos).end()
            self.else_scan = (end, bool(_ELSE.match(self.text, end)))
        return self.else_scan[1]

    def _keyword_or_name(self, tok: Token) -> Token:
        """A name spelled like a keyword is that keyword (keywords are reserved), except
        after ``.`` and for soft keywords and NAME_KEYWORDS; names starting with ``__``
        are reserved."""
        if self.last is not None and self.last.type == "DOT":
            return tok
        kind = _keyword_types().get(tok.value)
        if kind and tok.value not in SOFT_KEYWORDS and tok.value not in NAME_KEYWORDS:
            return Token.new_borrow_pos(kind, tok.value, tok)
        if tok.value.startswith("__"):
            self._report(error(_span(self.path, tok), f"`{tok.value}`: names starting "
                                                     "with `__` are reserved",
                               "rename it without the leading underscores"))
        return tok

    def _write_follows(self, tok: Token) -> bool:
        """Whether a statement word (lexed as its keyword: its statement may begin here)
        is a name, the target of ``<-`` or ``=``, by the token that follows it."""
        return "NAME" in self.states[self.ip.parser_state.position] and \
            _WRITE.match(self.text, tok.end_pos) is not None

    def _track_brackets(self, tok: Token) -> None:
        if tok.type in _OPEN:
            kind = _OPEN[tok.type]
            if kind == "{":
                if "_NL" in self.states[self.ip.parser_state.position]:
                    kind = "block"
                else:
                    self.literal_braces.add(tok.start_pos)
            self.brackets.append(kind)
            if len(self.brackets) > limits.MAX_NESTING:
                self._too_deep(tok, f"more than {limits.MAX_NESTING} levels of brackets "
                                    "and blocks")
        elif tok.type in _CLOSE and self.brackets:
            self.brackets.pop()

    def _too_deep(self, tok: Token, what: str) -> None:
        self._report(error(_span(self.path, tok), f"too deeply nested: {what}",
                           "move the inner part into a `def` or a `let` binding"),
                     force=True)
        self.stop = True

    def _rebuild_brackets(self) -> None:
        """After states were popped, the open brackets are those still on the stack."""
        self.brackets = []
        for value in self.ip.parser_state.value_stack:
            if isinstance(value, Token) and value.type in _OPEN:
                kind = _OPEN[value.type]
                if kind == "{" and value.start_pos not in self.literal_braces:
                    kind = "block"
                self.brackets.append(kind)

    # -- feeding and recovery ------------------------------------------------------

    def _feed(self, tok: Token) -> None:
        state = self.ip.parser_state
        if len(state.state_stack) > _MAX_STACK:
            self._too_deep(tok, f"more than {limits.MAX_EXPR_DEPTH} operators or "
                                f"{limits.MAX_NESTING} blocks inside each other")
            return
        saved = (list(state.state_stack), list(state.value_stack))
        try:
            result = self.ip.feed_token(tok)
        except UnexpectedToken:
            # Undo the reductions LALR made on its merged look-ahead before noticing.
            state.state_stack[:], state.value_stack[:] = saved
            self._syntax_error(tok)
            return
        if tok.type == "$END":
            self.result = result
            return
        self.last = tok
        self._track_brackets(tok)

    def _syntax_error(self, tok: Token) -> None:
        state = self.ip.parser_state
        if tok.type == "$END" and self.swallowed_closer:
            self.stop = True        # the unterminated string ate the closing bracket
            return
        expected = self._accepted(state)
        reported = self._report(describe_syntax_error(self.path, tok, expected,
                                                      state.value_stack, self.last))
        if tok.type == "$END" or self.errors >= MAX_SYNTAX_ERRORS:
            self.stop = True
            return
        if reported and tok.type == "_NL" and "LBRACE" in expected and \
                "INT" not in expected and not (self.last and self.last.type == "RBRACE"):
            # A forgotten `{` before a body: go on as if it were there.
            self._feed(Token.new_borrow_pos("LBRACE", "{", tok))
            self._feed(tok)
            return
        self.skipping = True
        self.skip_braces = 0
        self._skip(tok)

    def _skip(self, tok: Token) -> None:
        """Panic mode: drop tokens up to a newline, ``;`` or ``}`` from which the parser
        can go on after popping some states (braces opened meanwhile are matched)."""
        if tok.type == "LBRACE":
            self.skip_braces += 1
            return
        if tok.type == "RBRACE" and self.skip_braces:
            self.skip_braces -= 1
            return
        if tok.type not in _SYNC or self.skip_braces and tok.type != "$END":
            return
        if tok.type == "_NL" and self._else_follows(tok):
            return
        state = self.ip.parser_state
        for pops in range(len(state.state_stack)):
            if not self._in_block(state.value_stack, pops, tok):
                continue
            if _accepts(state, tok, pops):
                del state.state_stack[len(state.state_stack) - pops:]
                del state.value_stack[len(state.value_stack) - pops:]
                self.skipping = False
                self._rebuild_brackets()
                self._feed(tok)
                return
        if tok.type == "$END":
            self.stop = True

    def _in_block(self, value_stack, pops: int, tok: Token) -> bool:
        """Whether, after ``pops`` pops, the innermost open bracket is a block's brace
        (or nothing is open): separators and `}` resynchronise only at block level,
        never inside parentheses or a collection literal."""
        if tok.type == "$END":
            return True
        for value in reversed(value_stack[:len(value_stack) - pops]):
            if isinstance(value, Token) and value.type in _OPEN:
                return value.type == "LBRACE" and value.start_pos not in self.literal_braces
        return True

    def _accepted(self, state: ParserState) -> set[str]:
        """The terminals the parser really accepts now (LALR tables over-approximate)."""
        candidates = [name for name in self.states[state.position] if name.isupper()]
        return {name for name in candidates if _accepts(state, Token(name, ""), 0)}

    def _report(self, diagnostic, force: bool = False) -> bool:
        """Keep the first error of each line (later ones on it are mostly echoes);
        True when ``diagnostic`` was kept."""
        if self.diagnostics and self.diagnostics[-1].span.line == diagnostic.span.line \
                and not force:
            return False
        self.errors += 1
        self.diagnostics.append(diagnostic)
        return True

    def _bad_character(self, exc: UnexpectedCharacters, line_ctr) -> None:
        """Report an impossible character and step over it (a whole unterminated string)."""
        pos = exc.pos_in_stream
        skip = 1
        if self.text[pos] == '"':
            end = self.text.find("\n", pos)
            skip = (len(self.text) if end < 0 else end) - pos
            self.swallowed_closer |= bool(set(self.text[pos:pos + skip]) & set(")]}"))
        if not self.skipping:
            self._report(lexical_error(self.path, self.text, pos, exc.line, exc.column))
        line_ctr.feed(self.text[pos:pos + skip])


def _accepts(state: ParserState, tok: Token, pops: int) -> bool:
    """Whether ``state`` minus its ``pops`` top entries can shift ``tok`` (on a copy)."""
    states = state.state_stack[:len(state.state_stack) - pops]
    values = state.value_stack[:len(state.value_stack) - pops]
    trial = ParserState(state.parse_conf, state.lexer, states, values)
    try:
        trial.feed_token(tok, tok.type == "$END")
    except UnexpectedToken:
        return False
    return True


def _span(path: str, tok: Token) -> Span:
    end_column = tok.end_column - 1 if tok.end_column and tok.end_column > tok.column else None
    end_line = tok.end_line if end_column else None
    return Span(path, tok.line, tok.column, end_line, end_column)


def _end_position(text: str) -> tuple[int, int]:
    """Line and column just after the last non-blank character (where EOF errors point)."""
    stripped = text.rstrip()
    line = stripped.count("\n") + 1
    column = len(stripped) - (stripped.rfind("\n") + 1) + 1
    return line, column
