"""Hostile inputs of every class of issue 10, and a runner that holds the ``pcbl``
command to its contract: whatever the input, it ends within seconds with exit 0, 1 or
2, never an internal error or a traceback, under a capped address space.

Each :class:`Case` is a command line and the files it reads.  The cases are grouped by
the class of the issue they attack (1 values that nest, 2 unbounded work, 3 files that
are not sources, 4 programs the checker passes and the compiler cannot compile, 5
faults that escape their instance, 6 Python semantics, 7 injection and spoofing, 8
arguments, 9 timers and limits).  Run them all, each in a fresh process under the
caps, as a measurement::

    python tests/hostile_inputs.py            # every case, a table by class
    python tests/hostile_inputs.py --class 4  # one class
    python tests/hostile_inputs.py --list     # the case names

``tests/test_hostile_inputs.py`` runs every case in CI, one process per class (cases
run one after another in it, ``pcbl.cli.main`` called in-process, under the same
caps), which is many times quicker than a process per case.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import re
import resource
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

MEMORY_CAP = 3 << 30
"""The address space a case may use (``resource.RLIMIT_AS``), 3 GiB as in the issue."""
TIME_LIMIT = 15.0
"""Seconds a case may take."""
CLEAN_EXITS = frozenset({0, 1, 2})
FORBIDDEN = re.compile(r"Traceback \(most recent call last\)|internal error")

FIFO = object()
"""A file content: make a named pipe there (nothing ever writes to it)."""


@dataclass(frozen=True)
class Case:
    """One hostile command line: ``argv`` after ``pcbl``, run in a fresh folder that
    holds ``files`` (name -> text, bytes or :data:`FIFO`)."""
    klass: int
    name: str
    argv: tuple[str, ...]
    files: dict = field(default_factory=dict, hash=False)
    exits: frozenset = CLEAN_EXITS
    absent: str | None = None
    """A regular expression that must not match the output (a forged line)."""
    present: str | None = None
    """A regular expression that must match the output (the fault or error expected)."""

    def check(self, code: int | None, output: str, seconds: float) -> list[str]:
        """What is wrong with a finished run (nothing: an empty list)."""
        problems = []
        if code is None:
            problems.append(f"no exit code (killed, or over {TIME_LIMIT:g} s)")
        elif code not in self.exits:
            problems.append(f"exit {code}, expected one of {sorted(self.exits)}")
        if FORBIDDEN.search(output):
            problems.append("internal error or traceback: "
                            + FORBIDDEN.search(output).group(0))
        lines = "\n".join(output.splitlines())   # every line break a reader may split at
        if self.absent and re.search(self.absent, lines, re.M):
            problems.append(f"forged output: /{self.absent}/ matched")
        if self.present and not re.search(self.present, lines, re.M):
            problems.append(f"expected output: /{self.present}/ did not match")
        if seconds > TIME_LIMIT:
            problems.append(f"took {seconds:.1f} s")
        return problems


def _program(body: str, *, robot: str = "") -> dict:
    return {"p.pcbl": (f"robot {robot}\n" if robot else "") + body}


def _rule(statements: str, members: str = "", *, name: str = "B") -> str:
    return f"behavior {name} {{\n{members}\n  whenever true {{\n{statements}\n  }}\n}}\n"


SIBLING = 'behavior Sibling {\n  register n: int = 0\n  whenever true { n = n + 1; log "alive", n }\n}\n'
"""A behavior that must keep running while another faults (its last line is checked
by the cases of class 5)."""


def _case(klass: int, name: str, body: str, *, slices: int = 5, extra: tuple = (),
          robot: str = "", command: str = "run", **kw) -> Case:
    if command == "run":
        argv = ("run", "p.pcbl", "--slices", str(slices), *extra)
    else:
        argv = (command, "p.pcbl", *extra)
    return Case(klass, name, argv, _program(body, robot=robot), **kw)


def _both(klass: int, name: str, body: str, **kw) -> list[Case]:
    """The same program checked and run."""
    return [_case(klass, f"{name} (check)", body, command="check", **kw),
            _case(klass, f"{name} (run)", body, **kw)]


# -- 1. values that nest --------------------------------------------------------------

def nesting() -> list[Case]:
    cases = []
    for shape in ("[r]", "[r, r]", "[r, [r]]", "{1: r}", "{r: 1}", "[{\"k\": r}]"):
        for use in ("", "; s = {r}", "; m = {r: 1}", '; log r'):
            members = "  register r: any = 0\n  register s: any = 0\n  register m: any = 0"
            cases.append(_case(1, f"r = {shape}{use}", _rule(f"    r = {shape}{use}", members)
                               + SIBLING, slices=300))
    cases.append(_case(1, "deep list sent on a channel",
                       _rule("    r = [r]; o <- r", "  register r: any = 0\n  output o: any")
                       + "behavior R {\n  input i: any\n  whenever received(i) { log i }\n}\n"
                         "connect B.o -> R.i\n", slices=150))
    cases.append(_case(1, "deep list in a shared register",
                       "shared g: any = 0\n" + _rule("    g = [g]"), slices=150))
    cases.append(_case(1, "deep list traced", _rule("    r = [r]", "  register r: any = 0"),
                       slices=150, extra=("--trace", "t.jsonl")))
    return cases


# -- 2. work not bounded before it is done ----------------------------------------------

def work() -> list[Case]:
    cases = []
    for n in (20, 40, 64):
        consts = "const a0 = 10 ** 18\n" + "".join(f"const a{i + 1} = a{i} * a{i}\n"
                                                  for i in range(n))
        cases += _both(2, f"constant squaring x{n}", consts + _rule("    log a1"))
    for expr in ('"ab" * 100000000', "[0] * 100000000", '"x" * (10 ** 9)',
                 "1..100000000", '"%99999999d" % 1'):
        cases += _both(2, f"constant {expr}", f"const c = {expr}\n" + _rule("    log 1"))
    for expr in ('s * n', '[s] * n', 'l * n', '"%0*d" % (n, 1)', "1..n", "[i for i in 1..n]"):
        members = ('  register s: any = "ab"\n  register l: any = [1, 2]\n'
                   '  register n: any = 100000000\n  register r: any = 0')
        cases.append(_case(2, f"run time {expr}", _rule(f"    r = {expr}", members) + SIBLING))
    members = "  register r: int = 1"
    cases.append(_case(2, "int doubling in a loop",
                       _rule("    for i in 1..100000 { r = r + r }", members) + SIBLING))
    cases.append(_case(2, "any doubling in a loop",
                       _rule("    for i in 1..100000 { r = r + r }", "  register r: any = 1")
                       + SIBLING))
    cases.append(_case(2, "string doubling", _rule("    r = r + r", '  register r: any = "ab"')
                       + SIBLING, slices=40))
    loops = "\n".join(f"    for i{k} in 1..100000 {{ r = r + 1 }}" for k in range(200))
    cases += _both(2, "200 loops of 100,000 in one rule", _rule(loops, "  register r: int = 0"),
                   slices=2)
    rules = "".join("  whenever true { for i in 1..100000 { r = r + 1 } }\n"
                    for _ in range(100))
    cases += _both(2, "100 rules of 100,000 iterations",
                   "behavior B {\n  register r: int = 0\n" + rules + "}\n", slices=2)
    long_body = "\n".join(f"    r = r + {k}" for k in range(200))
    for n in (1000, 10000):
        cases += _both(2, f"{n} instances of a 200-line behavior",
                       f"behavior B[k in 1..{n}] {{\n  register r: int = 0\n"
                       f"  whenever true {{\n{long_body}\n  }}\n}}\n", slices=2)
    # defs that call the next with their arguments permuted: each argument-type tuple
    # would be a specialization of its own (the compiler types a def's body per
    # argument types, and specializes at most MAX_SPECIALIZATIONS of them)
    params = "a, b, c, d, e, f, g, h"
    chain = [f"def f13({params}) = [" + ", ".join(["a == b and c == d"] * 300) + "]"]
    chain += [f"def f{k}({params}) = [f{k + 1}(b, c, d, e, f, g, h, a), "
              f"f{k + 1}(b, a, c, d, e, f, g, h)]" for k in range(12, 0, -1)]
    cases += _both(2, "defs calling defs with permuted argument types",
                   "\n".join(chain) + "\n" + _rule(
                       "    r = len(f1(1, 2.0, true, vec(1.0, 2.0), vec(1.0, 2.0, 3.0), [1], "
                       "[1, 2], [1.0, 2.0, 3.0]))", "  register r: int = 0"), slices=2)
    consts = "".join(f"const unused_{i} = {i}\n" for i in range(40000))
    cases += _both(2, "40,000 unused constants", consts + _rule("    log 1"))
    big = "# " + "x" * 990_000 + "\nconst pad = 1\n"
    files = {f"f{i}.pcbl": big for i in range(60)}
    files["p.pcbl"] = "".join(f'include "f{i}.pcbl"\n' for i in range(60)) + _rule("    log 1")
    cases.append(Case(2, "60 includes of 1 MB each", ("check", "p.pcbl"), files))
    return cases


# -- 3. reading what is not a source file ------------------------------------------------

def files() -> list[Case]:
    cases = []
    for path in ("/dev/zero", "/dev/stdin", "/dev/null", "/dev/urandom", "/", "fifo.pcbl",
                 "missing.pcbl", "p\x00.pcbl", "dir.pcbl", "empty.pcbl", "latin1.pcbl",
                 "x" * 5000 + ".pcbl"):
        extra = {"fifo.pcbl": FIFO, "empty.pcbl": "", "latin1.pcbl": b"const x = \xe9\xff\n",
                 "dir.pcbl/keep.pcbl": "const a = 1\n"}
        for command in ("check", "run", "compile"):
            cases.append(Case(3, f"{command} {path[:40]!r}", (command, path), extra))
    for target in ("/etc/passwd", "/dev/zero", "fifo.pcbl", "fifo", "dir.pcbl", "p.pcbl",
                   "/proc/self/mem", "../" * 20 + "etc/hostname", "missing.pcbl",
                   "latin1.pcbl", "a\\nb.pcbl", "big.pcbl"):
        body = f'include "{target}"\n' + _rule("    log 1")
        cases.append(Case(3, f"include {target[:40]!r}", ("check", "p.pcbl"),
                          {"p.pcbl": body, "fifo.pcbl": FIFO, "fifo": FIFO,
                           "dir.pcbl/keep.pcbl": "const a = 1\n",
                           "latin1.pcbl": b"const x = \xe9\n",
                           "big.pcbl": "#" * 1_000_001},
                          absent=r"root:x:0:0"))
    return cases


# -- 4. the checker passes what the compiler cannot compile ------------------------------

def _nested_for(depth: int) -> str:
    opens = "".join(f"for i{k} in 1..1 {{ " for k in range(depth))
    return f"    {opens}r = r + 1 {'}' * depth}"


def _nested_if(depth: int) -> str:
    return "    " + "if true { " * depth + "r = 1" + " }" * depth


def compiler_limits() -> list[Case]:
    cases = []
    members = "  register r: int = 0"
    for digits in (19, 20, 400, 4000, 5000, 100000):
        cases += _both(4, f"an int literal of {digits} digits",
                       _rule(f"    r = {'9' * digits}", members))
    cases += _both(4, "a float literal 1e999", _rule("    log 1e999"))
    for depth in (19, 20, 21, 25, 40, 64, 70):
        cases += _both(4, f"{depth} nested fors", _rule(_nested_for(depth), members))
        cases += _both(4, f"{depth} nested ifs", _rule(_nested_if(depth), members))
    for n in (100, 1000, 3000, 10000):
        chain = "    if r == 0 { r = 1 }" + "".join(f" elif r == {k} {{ r = {k + 1} }}"
                                                   for k in range(1, n))
        cases += _both(4, f"an elif chain of {n}", _rule(chain, members))
    for n in (100, 1000, 5000):
        waits = "\n".join(f"    wait 1; r = {k}" for k in range(n))
        cases += _both(4, f"{n} waits in one rule", _rule(waits, members))
    for n in (300, 3000):
        cond = " and ".join(["r == 0"] * n)
        cases += _both(4, f"an `and` chain of {n}", _rule(f"    if {cond} {{ r = 1 }}", members))
    cases += _both(4, "replicated over a list of maps",
                   'behavior B[k in [{"a": 1}, {"b": 2}]] {\n  whenever true { log k }\n}\n')
    cases += _both(4, "replicated over a list of lists",
                   "behavior B[k in [[1], [2]]] {\n  whenever true { log k }\n}\n")
    many = "\n".join(f"  register r{k}: int = {k}" for k in range(5000))
    cases += _both(4, "5,000 registers", "behavior B {\n" + many + "\n  whenever true { r1 = r2 }\n}\n")
    many = "".join(f"  whenever r == {k} {{ r = {k + 1} }}\n" for k in range(5000))
    cases += _both(4, "5,000 rules", "behavior B {\n  register r: int = 0\n" + many + "}\n")
    cases += _both(4, "a 900,000-character string", _rule(f'    log "{"x" * 900_000}"'))
    defs = "def f0(x) = x + 1\n" + "".join(f"def f{k}(x) = f{k - 1}(x) + 1\n" for k in range(1, 40))
    cases += _both(4, "a chain of 40 defs", defs + _rule("    log f39(1)"))
    return cases


# -- 5. faults that escape their instance -------------------------------------------------

ALIVE = r"\A(?![\s\S]*t=4 Sibling: alive 5)"
"""Output without the sibling's last log line: the run stopped early."""


def isolation() -> list[Case]:
    cases = []
    for mode in ("sum", "min", "max"):
        for a, b in (('"a"', "1"), ("[1]", "2"), ("{1: 2}", "{3: 4}"), ("true", '"x"'),
                     ("[1]", "[2]"), ("vec(1, 2)", "3")):
            body = (f"behavior A {{\n  output o: any\n  whenever true {{ o <- {a} }}\n}}\n"
                    f"behavior C {{\n  output o: any\n  whenever true {{ o <- {b} }}\n}}\n"
                    f"behavior R {{\n  input i: any combine {mode}\n"
                    "  whenever received(i) { log i }\n}\n"
                    "connect A.o -> R.i\nconnect C.o -> R.i\n" + SIBLING)
            cases.append(_case(5, f"combine {mode} of {a} and {b}", body, absent=ALIVE))
    for value in ("2 ** 62 + 2 ** 62", "n + n", '"fast"', "[1.0]", "true", "1 / 0.0"):
        body = ("behavior B {\n  output o: any\n  register n: int = 9223372036854775807\n"
                f"  whenever true {{ o <- {value} }}\n}}\n"
                "connect B.o -> motor.wheel[1].target\n" + SIBLING)
        cases.append(_case(5, f"{value} sent to a motor", body, robot="cart", absent=ALIVE))
    two = ("behavior B[k in 1..2] {\n  output o: float\n"
           "  whenever true { o <- 1.0e308 }\n}\n"
           "connect B[k].o -> motor.wheel[1].target for k in 1..2\n" + SIBLING)
    cases.append(_case(5, "a motor sum overflowing to inf", two, robot="cart"))
    for value in ("9 ** 20", "[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]", "0.0 / 0.0",
                  "1.0e308 * 10.0", '"\\u0000"', "{[1]: 2}"):
        body = _rule(f"    r = {value}", "  register r: any = 0") + SIBLING
        cases.append(_case(5, f"trace of {value[:30]}", body, extra=("--trace", "t.jsonl")))
    for out in ("/dev/full", "/", "missing/dir/t.jsonl", "/proc/version"):
        cases.append(_case(5, f"--trace {out}", _rule("    log 1"), extra=("--trace", out)))
    cases.append(_case(5, "--plot /dev/full", _rule("    log 1"), extra=("--plot", "/dev/full")))
    return cases


# -- 6. Python semantics -----------------------------------------------------------------

FAULT_OR_ERROR = r"^p\.pcbl:\d+:\d+: (?:runtime )?error"
"""Where Python would compute something, PCBL faults (or the checker refuses)."""


def semantics() -> list[Case]:
    cases = []
    members = ('  register l: any = [1, 2, 3]\n  register a: any = 3\n  register b: any = 4\n'
               '  register s: any = "%d"\n  register x: any = 0\n  register f: any = -8.0\n'
               '  register u: any = "\u0661\u0662"')
    for stmt in ("x = l[-1]", "x = l[0 - 1]", "if a { x = 1 }", "x = not a", "x = a and b",
                 "x = a or b", "x = f ** 0.5", "x = s % a", "x = int(u)", 'x = int("1_000")',
                 'x = int(" 12 ")', "x = a if l else b", "whenever_ok = 0", "x = l < a",
                 "x = -s", "x = l + a", "x = l * 1.5", "x = a / 0", "x = a % 0",
                 "x = 0.0 ** -1.0", 'x = float("nan")', "x = s[5]",
                 "x = l[a]"):
        body = _rule(f"    {stmt}", members) + SIBLING
        cases.append(_case(6, stmt, body, present=FAULT_OR_ERROR))
    for stmt in ("x = a ** -1", "x = {l: 1}", 'x = int("-12")', 'x = float("-1.5e3")'):
        body = _rule(f"    {stmt}", members) + SIBLING
        cases.append(_case(6, stmt, body, absent=FAULT_OR_ERROR))
    for value in ('"fast"', "[1.0]", "none_yet", "[]", "{}", "true"):
        body = ("robot cart\nbehavior B {\n  input none_yet: any\n  output o: any\n"
                f"  whenever true {{ o <- {value} }}\n}}\n"
                "connect B.o -> motor.wheel[1].target\n" + SIBLING)
        cases.append(Case(6, f"{value} to a float motor", ("run", "p.pcbl", "--slices", "5"),
                          {"p.pcbl": body}, present=FAULT_OR_ERROR))
    return cases


# -- 7. injection and spoofing --------------------------------------------------------------

FORGED = r"^t=\d+ \S+: runtime error at (?!p\.pcbl)"
"""A fault line that the runtime did not write (every real one points into p.pcbl)."""


def injection() -> list[Case]:
    cases = []
    for text in ("\\nt=3 B: runtime error at evil.pcbl:1:1: boom; behavior stopped",
                 "\u202e", "\x1b[2J", "\\rt=9 X: runtime error at x:1:1: y",
                 "\u2028t=1 Y: runtime error at z:1:1: w", "\x85t=2 Z: runtime error at q:1:1: v"):
        cases.append(_case(7, f"log {text[:20]!r}", _rule(f'    log "{text}"'), absent=FORGED))
    for name in ('"a\\nt=1 X: runtime error at q:1:1: z"', '"\u202e"', '"a b"', '"\x1b[31m"',
                 '"\u2028t=1 X: runtime error at q:1:1: z"'):
        body = (f"behavior B[k in [{name}, \"ok\"]] {{\n  register r: int = 0\n"
                "  whenever true { r = r + 1; log r }\n}\n")
        cases += _both(7, f"instance named by {name[:20]}", body, absent=FORGED)
    for line in ('const s = "\x1b[2J\x1b[31mred" +', 'const s = "\u202e" + * 1',
                 "const x = 1 + # \x07\x08\x08\x08 bell",
                 'const s = "\x1b]0;title\x07" $'):
        cases.append(Case(7, f"source line {line[:16]!r} echoed", ("check", "p.pcbl"),
                          {"p.pcbl": line + "\n"}, absent=r"[\x1b\x07\u202e]"))
    return cases


# -- 8. arguments ---------------------------------------------------------------------------

def arguments() -> list[Case]:
    cases = []
    ok = {"p.pcbl": _rule("    log 1")}
    bad_numbers = ("-1", "nan", "inf", "-inf", "1e400", "9" * 4000, "0x10", "", "1.5.2",
                   "1000000000000000000000")
    for option in ("--slices", "--seed"):
        for value in bad_numbers:
            cases.append(Case(8, f"run {option} {value[:20]}", ("run", "p.pcbl", option, value), ok))
    for sim, key in (("genghis", "height"), ("genghis", "seed"), ("genghis", "terrain"),
                     ("genghis", "descent_speed"), ("genghis", "compliance"),
                     ("genghis", "touchdown_stop"), ("genghis", "nosuch"), ("cart", "length"),
                     ("cart", "wheel_rate")):
        for value in ("nan", "-1", "9" * 4000, "inf", "1e400", '"', "", "0"):
            cases.append(Case(8, f"{sim} --option {key}={value[:20]}",
                              ("run", "p.pcbl", "--sim", sim, "--slices", "2",
                               "--option", f"{key}={value}"), ok))
    cases.append(Case(8, "--option without =", ("run", "p.pcbl", "--option", "x"), ok))
    cases.append(Case(8, "--sim missing", ("run", "p.pcbl", "--sim", "nosuch"), ok))
    cases.append(Case(8, "--upto missing", ("run", "p.pcbl", "--upto", "nosuch"), ok))
    cases.append(Case(8, "--scenario missing", ("run", "p.pcbl", "--scenario", "nosuch"), ok))
    cases.append(Case(8, "--terrain missing", ("run", "p.pcbl", "--sim", "genghis",
                                               "--terrain", "nosuch"), ok))
    hostile = ("nan", "-1", "9" * 4000, "inf", "1e400", "1000000000", "")
    options = {"landmarks": ("--runs", "--trials", "--seed", "--trace-rows"),
               "free-gait": ("--runs", "--slices", "--gamma", "--beta", "--mu", "--tau",
                             "--irrelevant", "--heading-every", "--q-epsilon", "--smooth"),
               "tree-vs-brute": ("--void-motors", "--runs", "--repeat"),
               "gait-speed": ("--postures", "--slices", "--holes", "--seed")}
    for experiment, names in options.items():
        for option in names:
            for value in hostile:
                if option == "--seed" and value == "1000000000":
                    continue                     # a valid seed: the whole experiment
                cases.append(Case(8, f"experiment {experiment} {option} {value[:20]}",
                                  ("experiment", experiment, option, value, "--quiet")))
    for what in ("scheduler", "sim", "genghis", "compile"):
        for option in ("--slices", "--repeat", "--rules"):
            for value in ("-1", "nan", "9" * 4000, "1000000000000"):
                cases.append(Case(8, f"bench {what} {option} {value[:20]}",
                                  ("bench", what, option, value)))
    return cases


# -- 9. timers and limits ---------------------------------------------------------------------

def timers() -> list[Case]:
    cases = []
    for n in ("10 ** 30", "2 ** 63", "9223372036854775807", "0", "-1"):
        cases += _both(9, f"every {n}", f"behavior B {{\n  every {n} {{ log 1 }}\n}}\n")
        cases += _both(9, f"monostable for {n}",
                       f"behavior B {{\n  monostable m for {n}\n  whenever true {{ trigger m }}\n}}\n")
        cases += _both(9, f"wait {n}", _rule(f"    wait {n}; log 1"))
        cases += _both(9, f"start t {n}", _rule(f"    start t {n}", "  timer t"))
    members = "  timer t\n  register n: any = 0\n  register x: any = 0"
    BELOW_ONE = ("0", "-5", "0.0 / 0.0", '"3"', "true")
    for value in ("0", "-5", "0.0 / 0.0", "10 ** 18", "1.0e300", '"3"', "true"):
        body = _rule(f"    n = {value}; start t n", members) + SIBLING
        cases.append(_case(9, f"start t (run time {value})", body,
                           present=FAULT_OR_ERROR if value in BELOW_ONE else None))
        body = _rule(f"    n = {value}; wait n; log 1", members) + SIBLING
        cases.append(_case(9, f"wait (run time {value})", body,
                           present=FAULT_OR_ERROR if value in BELOW_ONE else None))
    for expr in ("2 ** 33", "2 ** 63", "(0 - 2) ** 63", "3 ** 40", "n ** n"):
        cases.append(_case(9, f"x = {expr}", _rule(f"    n = 7; x = {expr}", members) + SIBLING))
    return cases


CLASSES = {1: nesting, 2: work, 3: files, 4: compiler_limits, 5: isolation, 6: semantics,
           7: injection, 8: arguments, 9: timers}


def all_cases(klass: int | None = None) -> list[Case]:
    chosen = [klass] if klass is not None else sorted(CLASSES)
    return [case for k in chosen for case in CLASSES[k]()]


# -- running them ---------------------------------------------------------------------------

def _write(case: Case, folder: Path) -> None:
    for name, content in case.files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if content is FIFO:
            os.mkfifo(path)
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")


def _cap() -> tuple[int, int]:
    """The (soft, hard) RLIMIT_AS of a capped process: MEMORY_CAP, or less where the
    hard limit is lower."""
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    return (MEMORY_CAP if hard == resource.RLIM_INFINITY else min(MEMORY_CAP, hard)), hard


def cap_memory() -> None:
    """Limit this process's address space to MEMORY_CAP (a ``preexec_fn``)."""
    resource.setrlimit(resource.RLIMIT_AS, _cap())


class OverTime(BaseException):
    """Raised by :func:`capped`'s alarm: a BaseException, so ``except Exception`` in
    the code under test does not swallow it."""


def _on_alarm(signum, frame):
    raise OverTime()


@contextlib.contextmanager
def capped(seconds: float = TIME_LIMIT):
    """Run the body under the memory cap and a time limit (OverTime past it); both are
    lifted afterwards."""
    before = resource.getrlimit(resource.RLIMIT_AS)
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    resource.setrlimit(resource.RLIMIT_AS, _cap())
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        resource.setrlimit(resource.RLIMIT_AS, before)
        signal.signal(signal.SIGALRM, previous)


def run_in_process(case: Case) -> dict:
    """One process per case: the installed ``pcbl`` (``python -m pcbl``) under the caps.
    A command line with a NUL character cannot be passed to a process at all (the
    batch runs it through ``main``): it is skipped here."""
    if any("\x00" in arg for arg in case.argv):
        return {"name": case.name, "class": case.klass, "code": None, "seconds": 0.0,
                "problems": [], "output": "", "skipped": True}
    with tempfile.TemporaryDirectory() as tmp:
        _write(case, Path(tmp))
        start = time.perf_counter()
        try:
            done = subprocess.run([sys.executable, "-m", "pcbl", *case.argv], cwd=tmp,
                                  stdin=subprocess.DEVNULL, capture_output=True,
                                  timeout=TIME_LIMIT + 5, preexec_fn=cap_memory)
            code, output = done.returncode, (done.stdout + done.stderr).decode("utf-8", "replace")
        except subprocess.TimeoutExpired as exc:
            code, output = None, ((exc.stdout or b"") + (exc.stderr or b"")).decode("utf-8", "replace")
        seconds = time.perf_counter() - start
    return {"name": case.name, "class": case.klass, "code": code, "seconds": seconds,
            "problems": case.check(code, output, seconds), "output": output[-2000:]}


def run_batch(klass: int) -> None:
    """Run the cases of one class one after another in this process (``--batch``),
    ``pcbl.cli.main`` called directly, under the caps; one JSON line per case on the
    real standard output (``start`` first, so a crash names its case)."""
    from pcbl.cli import main

    out = os.fdopen(os.dup(1), "w", buffering=1)
    home = os.getcwd()
    for index, case in enumerate(all_cases(klass)):
        print(json.dumps({"start": index, "name": case.name}), file=out)
        with tempfile.TemporaryDirectory() as tmp:
            _write(case, Path(tmp))
            os.chdir(tmp)
            captured = io.StringIO()
            start = time.perf_counter()
            try:
                with capped(), contextlib.redirect_stdout(captured), \
                        contextlib.redirect_stderr(captured):
                    code = main(list(case.argv))
            except OverTime:
                code = None
            except BaseException as exc:  # noqa: BLE001 - what escaped main is the finding
                code = None
                captured.write(f"\nTraceback (most recent call last): escaped main: "
                               f"{type(exc).__name__}: {exc}")
            finally:
                os.chdir(home)
            seconds = time.perf_counter() - start
        output = captured.getvalue()
        print(json.dumps({"name": case.name, "class": klass, "code": code, "seconds": seconds,
                          "problems": case.check(code, output, seconds),
                          "output": output[-2000:]}), file=out)


def batch_results(klass: int) -> list[dict]:
    """The results of ``--batch klass`` run in a child process; a child that dies (a
    crash) or stops answering gives a result with the problem for its current case."""
    try:
        child = subprocess.run([sys.executable, __file__, "--batch", str(klass)],
                               stdin=subprocess.DEVNULL, capture_output=True,
                               timeout=TIME_LIMIT * len(all_cases(klass)) + 60)
        stdout, stderr, code = child.stdout, child.stderr, child.returncode
    except subprocess.TimeoutExpired as exc:      # a hang the alarm could not break
        stdout, stderr, code = exc.stdout or b"", exc.stderr or b"", "killed"
    results, current = [], None
    for line in stdout.decode("utf-8", "replace").splitlines():
        record = json.loads(line)
        if "start" in record:
            current = record["name"]
        else:
            results.append(record)
            current = None
    if current is not None or code != 0:
        results.append({"name": current or "<after the last case>", "class": klass,
                        "code": code, "seconds": 0.0,
                        "problems": [f"the batch process ended with {code}"],
                        "output": stderr.decode("utf-8", "replace")[-2000:]})
    return results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--class", dest="klass", type=int, choices=sorted(CLASSES))
    parser.add_argument("--list", action="store_true", help="print the case names")
    parser.add_argument("--batch", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--verbose", action="store_true", help="print each failure's output")
    args = parser.parse_args(argv)
    if args.batch is not None:
        run_batch(args.batch)
        return 0
    cases = all_cases(args.klass)
    if args.list:
        for case in cases:
            print(f"{case.klass}  {case.name}")
        return 0
    failed, by_class = [], {}
    worst = 0.0
    for n, case in enumerate(cases, 1):
        result = run_in_process(case)
        worst = max(worst, result["seconds"])
        stats = by_class.setdefault(case.klass, [0, 0, 0.0])
        stats[0] += not result.get("skipped")
        stats[1] += bool(result["problems"])
        stats[2] = max(stats[2], result["seconds"])
        if result["problems"]:
            failed.append(result)
        print(f"\r{n}/{len(cases)} cases, {len(failed)} failed", end="", file=sys.stderr)
    print(file=sys.stderr)
    print(f"{'class':>5} {'cases':>6} {'failed':>7} {'slowest s':>10}")
    for klass, (count, bad, slowest) in sorted(by_class.items()):
        print(f"{klass:>5} {count:>6} {bad:>7} {slowest:>10.2f}")
    ran = sum(count for count, _, _ in by_class.values())
    print(f"{'all':>5} {ran:>6} {len(failed):>7} {worst:>10.2f}  "
          f"(caps: {MEMORY_CAP >> 30} GiB address space, {TIME_LIMIT:g} s; "
          f"{len(cases) - ran} with a NUL in an argument skipped)")
    for result in failed:
        print(f"FAILED class {result['class']}: {result['name']!r}: "
              + "; ".join(result["problems"]))
        if args.verbose:
            print("    " + result["output"][-600:].replace("\n", "\n    "))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
