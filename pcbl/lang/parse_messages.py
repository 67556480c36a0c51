"""Syntax errors in words: what the parser expected, what it found, and a hint.

:mod:`pcbl.lang.parser` calls :func:`describe_syntax_error` with the terminals the LALR
parser really accepts at the error (computed by trial, not LALR's merged look-ahead
sets) and the parser's value stack, whose unreduced tokens say where we are (inside a
``whenever``, after an unclosed ``{``).  The common mistakes of :data:`EXAMPLES` get
their own message or hint; ``tests/test_parser_errors.py`` checks each example.
This module does not import lark: tokens are ``str`` values with ``type``/``line``.
"""
from __future__ import annotations

from pcbl.core.source import Span, error

#: The statement keywords that are also names (parser.NAME_KEYWORDS).
NAME_TOKENS = frozenset({"START", "STOP", "WAIT", "LOG", "TRIGGER"})
#: Terminals an expression may start with.
EXPRESSION_START = frozenset({"NAME", "INT", "FLOAT", "STRING", "TRUE", "FALSE", "SLICE",
                              "SENSOR", "LPAR", "LSQB", "LBRACE", "MINUS", "NOT"})
#: Terminals that may continue a complete expression.
CONTINUATION = frozenset({"PLUS", "MINUS", "STAR", "SLASH", "PERCENT", "POW", "EQEQ",
                          "NOTEQ", "LESSTHAN", "LESSEQ", "MORETHAN", "MOREEQ", "IN",
                          "DOTDOT", "AND", "OR", "IF", "LPAR", "LSQB", "DOT"})
COMPARISONS = frozenset({"EQEQ", "NOTEQ", "LESSTHAN", "LESSEQ", "MORETHAN", "MOREEQ"})

_PUNCTUATION = {
    "SEMICOLON": ";", "EQUAL": "=", "LPAR": "(", "RPAR": ")", "COMMA": ",", "COLON": ":",
    "LBRACE": "{", "RBRACE": "}", "LSQB": "[", "RSQB": "]", "DOT": ".", "ARROW": "->",
    "SEND": "<-", "EQEQ": "==", "NOTEQ": "!=", "LESSTHAN": "<", "LESSEQ": "<=",
    "MORETHAN": ">", "MOREEQ": ">=", "DOTDOT": "..", "PLUS": "+", "MINUS": "-",
    "STAR": "*", "SLASH": "/", "PERCENT": "%", "POW": "**",
}
_CLOSER = {"LPAR": "RPAR", "LSQB": "RSQB", "LBRACE": "RBRACE"}
_OPENER = {close: open_ for open_, close in _CLOSER.items()}

#: Groups of terminals named in one phrase: (phrase, members that must all be expected).
_GROUPS = (
    ("a declaration (`robot`, `include`, `const`, `def`, `shared`, `layer`, `behavior`, "
     "`connect` or `inhibit`)", {"ROBOT", "BEHAVIOR", "CONNECT", "LAYER"}),
    ("a layer item (`behavior`, `connect`, `inhibit`, `const`, `def` or `shared`)",
     {"BEHAVIOR", "CONNECT", "INHIBIT"}),
    ("a behavior member (`input`, `output`, `register`, `timer`, `monostable`, "
     "`on start`, `whenever` or `every`)", {"INPUT", "OUTPUT", "WHENEVER", "EVERY"}),
    ("a statement", {"LET", "IF", "WAIT", "LOG", "TRIGGER"}),
)
#: Keywords after which a `{` opens a body, and how a message names that body.
_BODIES = {"WHENEVER": "`whenever`", "EVERY": "`every`", "IF": "`if`", "ELIF": "`elif`",
           "ELSE": "`else`", "FOR": "`for`", "START": "`on start`",
           "BEHAVIOR": "the behavior", "LAYER": "the layer"}

#: Common mistakes, each with the message or hint it gets (checked by the tests).
EXAMPLES = {
    "missing `{` after a condition": "behavior B {\n  whenever true\n    x = 1\n  }\n}\n",
    "`=` instead of `==`": "behavior B {\n  whenever x = 1 { }\n}\n",
    "`<-` instead of `=`": "behavior B {\n  on start { let x <- 1 }\n}\n",
    "missing `in`": "behavior B {\n  on start { for i [1, 2] { } }\n}\n",
    "unclosed `{`": "behavior B {\n  on start {\n",
    "unmatched `}`": "behavior B { }\n}\n",
    "chained comparison": "const X = 1 < 2 < 3\n",
    "keyword as a name": "behavior B {\n  register if: int = 0\n}\n",
    "statement outside a rule": "behavior B {\n  x = 1\n}\n",
    "`else if`": "behavior B {\n  on start { if a { } else if b { } }\n}\n",
}


def describe_syntax_error(path: str, tok, expected: set[str], value_stack, last):
    """The diagnostic for token ``tok`` that the parser cannot accept."""
    span = _token_span(path, tok)
    special = _bracket_problem(tok, expected, value_stack)
    if special:
        message, hint = special
        if tok.type not in _OPENER:
            message += f", found {found(tok)}"
        return error(span, message, hint)
    words = expected_words(expected)
    context = _context(value_stack)
    message = "expected " + _join(words)
    if words == ["`{`"] and context in _BODIES:
        message += f" to open the body of {_BODIES[context]}"
    hint = _name_keyword_hint(tok, expected, value_stack) or \
        _hint(tok, expected, context, _in_wire(value_stack))
    if words == ["`{`"] and last is not None and last.type == "RBRACE":
        hint = "the `{ ... }` before this was read as a collection: the condition or " \
               "count before the body is missing"
    if last is not None and last.type == "NAME" and str(last) == "while":
        hint = _WHILE_HINT
    return error(span, f"{message}, found {found(tok)}", hint)


#: What each statement keyword that is also a name begins (parser.NAME_KEYWORDS).
_NAME_KEYWORD_FORMS = {"START": "`start TIMER N`", "STOP": "`stop TIMER`",
                       "TRIGGER": "`trigger MONOSTABLE`", "LOG": "`log VALUE, ...`",
                       "WAIT": "`wait N` or `wait until CONDITION`"}


def _name_keyword_hint(tok, expected: set[str], value_stack) -> str | None:
    """``start 10``, ``trigger 3``, ``log[0] = 1``: a word of NAME_TOKENS began a statement
    (it was not followed by ``<-`` or ``=``) that then went wrong right after it, or at
    a ``=`` or ``<-`` (an element update of a register with that name)."""
    def kind(value):            # a token's type, or an unreduced rule's name (`_sep`)
        return getattr(value, "type", None) or getattr(value, "data", None)

    statement_start = ("LBRACE", "_sep")
    for k in range(len(value_stack) - 1, 0, -1):
        if kind(value_stack[k]) in statement_start:
            return None
        if kind(value_stack[k]) in NAME_TOKENS:
            if kind(value_stack[k - 1]) not in statement_start:
                return None
            if k != len(value_stack) - 1 and tok.type not in ("EQUAL", "SEND"):
                return None
            word, form = str(value_stack[k]), _NAME_KEYWORD_FORMS[kind(value_stack[k])]
            return (f"at the start of a statement `{word}` begins {form}; it is a name "
                    f"only right before `<-` or `=` (`{word} <- value`, `{word} = value`)")
    return None


def lexical_error(path: str, text: str, pos: int, line: int, column: int):
    """The diagnostic for a character that starts no token."""
    char = text[pos]
    span = Span(path, line, column)
    if char == '"':
        return error(span, "unterminated string",
                     'close it with `"` on the same line; write `\\n` for a line break')
    hints = {"'": 'strings are written with double quotes: "text"',
             "&": "write `and`", "|": "write `or`", "!": "write `not` (or `!=` to compare)",
             "\t": None, "\r": "a carriage return must be followed by a newline"}
    shown = repr(char)[1:-1] if not char.isprintable() else char
    return error(span, f"unexpected character `{shown}`", hints.get(char))


def found(tok) -> str:
    """How a message names the token found."""
    if tok.type == "$END":
        return "the end of the file"
    if tok.type == "_NL":
        return "the end of the line"
    if tok.type == "NAME":
        return f"name `{tok}`"
    if tok.type in ("INT", "FLOAT"):
        return f"number `{tok}`"
    if tok.type == "STRING":
        return "string " + (tok if len(tok) <= 20 else tok[:17] + '..."')
    if tok.type in _PUNCTUATION:
        return f"`{_PUNCTUATION[tok.type]}`"
    return f"`{tok}`"


def expected_words(expected: set[str]) -> list[str]:
    """The expected terminals as phrases, most useful first."""
    rest = set(expected)
    words = []
    if {"INT", "LPAR", "NAME"} <= rest:
        words.append("an expression")
        rest -= EXPRESSION_START
    if (rest & CONTINUATION) - {"IN", "LSQB", "DOT", "LPAR", "IF"}:
        if not rest - CONTINUATION:
            words.append("an operator")
        rest -= CONTINUATION
    for phrase, members in _GROUPS:
        if members <= rest:
            words.append(phrase)
            keep = ("INT", "FLOAT", "STRING") if "LET" in members else \
                ("NAME", "INT", "FLOAT", "STRING")      # a statement may start with a name
            rest = {t for t in rest if not (t.isalpha() and t.isupper()) or t in keep}
            break
    if {"COMMA", "RSQB"} <= rest:       # `[a b`: a list literal, not `[e for x in C]`
        rest.discard("FOR")
    if {"SEND", "EQUAL"} <= rest:       # `x` began a statement: a send or an assignment
        rest -= {"LSQB", "DOT"}         # (an element update `x[i] = v`, `x.f = v`, too)
    words.extend(sorted(_word(t) for t in rest if t not in ("_NL", "SEMICOLON", "$END")))
    if "_NL" in rest:
        words.append("a new line")
    if "SEMICOLON" in rest:
        words.append("`;`")
    if "$END" in rest:
        words.append("the end of the file")
    return words or ["something else"]


def _word(terminal: str) -> str:
    if terminal in _PUNCTUATION:
        return f"`{_PUNCTUATION[terminal]}`"
    return {"NAME": "a name", "INT": "a number", "FLOAT": "a number",
            "STRING": "a string"}.get(terminal, f"`{terminal.lower()}`")


def _join(words: list[str]) -> str:
    words = list(dict.fromkeys(words))
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]


def _context(value_stack) -> str | None:
    """The innermost unfinished construct: the last keyword token still on the stack
    (`start` only after `on`: elsewhere it is a statement or a name)."""
    for k in range(len(value_stack) - 1, -1, -1):
        kind = getattr(value_stack[k], "type", None)
        if kind == "START" and (k == 0 or getattr(value_stack[k - 1], "type", None) != "ON"):
            continue
        if kind in _BODIES:
            return kind
    return None


def _open_brackets(value_stack) -> list:
    return [v for v in value_stack if getattr(v, "type", None) in _CLOSER]


def _bracket_problem(tok, expected, value_stack):
    """(message, hint) for an unclosed bracket at the end or an unmatched closer."""
    opened = _open_brackets(value_stack)
    if tok.type == "$END" and opened and _CLOSER[opened[-1].type] in expected:
        inner = opened[-1]
        char = _PUNCTUATION[inner.type]
        return (f"`{char}` is never closed: expected `{_PUNCTUATION[_CLOSER[inner.type]]}`",
                f"the `{char}` at line {inner.line}, column {inner.column} is still open")
    if opened and opened[-1].type != "LBRACE" and _CLOSER[opened[-1].type] in expected \
            and tok.line > opened[-1].line and tok.type not in expected:
        inner = opened[-1]
        char = _PUNCTUATION[inner.type]
        return (f"`{char}` is not closed: expected `{_PUNCTUATION[_CLOSER[inner.type]]}`",
                f"the `{char}` at line {inner.line}, column {inner.column} is still open")
    if tok.type in _OPENER and tok.type not in expected:
        if not opened:
            return (f"unmatched `{_PUNCTUATION[tok.type]}`",
                    f"there is no `{_PUNCTUATION[_OPENER[tok.type]]}` open here")
        inner = opened[-1]
        if _CLOSER[inner.type] != tok.type and _CLOSER[inner.type] in expected:
            return (f"`{_PUNCTUATION[tok.type]}` does not close the "
                    f"`{_PUNCTUATION[inner.type]}` at line {inner.line}, column "
                    f"{inner.column}", None)
    return None


def _in_wire(value_stack) -> bool:
    return any(getattr(v, "type", None) in ("CONNECT", "INHIBIT") for v in value_stack)


def _hint(tok, expected: set[str], context: str | None, in_wire: bool) -> str | None:
    kind, value = tok.type, str(tok)
    if kind == "EQUAL" and "EQEQ" in expected:
        return "`=` writes a register; to compare two values write `==`"
    if kind == "SEND" and "EQUAL" in expected:
        return "`<-` sends on an output; here write `=`"
    if expected == {"IN"}:
        return "write `for NAME in COLLECTION`" if context == "FOR" else \
            "write `[NAME in COLLECTION]`"
    if kind in COMPARISONS and kind not in expected and "PLUS" in expected:
        return "comparisons do not chain: write `a < b and b < c`"
    if kind == "DOTDOT" and "PLUS" in expected:
        return "a range is `lo..hi`; ranges do not chain"
    if context == "FOR" and expected == {"NAME"}:
        if in_wire:
            return "here `for` replicates the wire: `for NAME in COLLECTION`; a " \
                   "duration is written `suppress for N`"
        return "write `for NAME in COLLECTION`"
    if expected == {"FOR"}:
        return "write `for N`: the number of slices"
    if kind == "IF" and context == "ELSE":
        return "write `elif` for another condition"
    if kind == "ELSE" and context in ("FOR", "IF") and "RSQB" in expected:
        return "in `[e for x in C if c]` the collection and the condition cannot be " \
               "`a if c else b`: put that in parentheses"
    if kind == "_NL" and "LBRACE" in expected and "INT" not in expected:
        return "put the `{` on the same line"
    if value.isalpha() and kind == value.upper() and "NAME" in expected \
            and "INT" not in expected:
        return f"`{value}` is a reserved word; it cannot be used as a name"
    return _statement_hint(tok, expected)


def _statement_hint(tok, expected: set[str]) -> str | None:
    value = str(tok)
    if tok.type == "NAME" and value == "while":
        return _WHILE_HINT
    if tok.type == "ELSE" and "IF" in expected:
        return "`else` must follow the `}` of an `if`"
    if expected >= {"INPUT", "WHENEVER"} and tok.type in ("NAME", "IF", "LET", "FOR",
                                                          *NAME_TOKENS):
        return "statements go inside a rule: `whenever COND { ... }`, `every N { ... }` " \
               "or `on start { ... }`"
    if expected == {"SEND", "EQUAL"}:
        return "a statement is `port <- value`, `register = value`, or starts with a " \
               "keyword (`let`, `if`, `for`, `wait`, `log`, ...)"
    return None


_WHILE_HINT = ("there is no `while` (every slice does bounded work): use `whenever`, "
               "`wait until` or `for x in COLLECTION`")


def _token_span(path: str, tok) -> Span:
    if tok.type in ("_NL", "$END") or not tok.end_column or tok.end_column <= tok.column:
        return Span(path, tok.line, tok.column)
    return Span(path, tok.line, tok.column, tok.end_line, tok.end_column - 1)
