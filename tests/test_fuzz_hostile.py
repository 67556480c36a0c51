"""Property-based hostile input (issue 10): generated programs with hostile parts,
values of every type and depth through the embedding API, mutated learner documents
and hostile command-line arguments.

Every example runs under the caps of ``tests/hostile_inputs.py`` (a 3 GiB address
space, ``resource.RLIMIT_AS``, and a time limit), and must end cleanly: a
``PCBLError`` for a program with errors, run-time faults of single instances (the
sibling behavior keeps counting), a ``ValueError`` for a bad learner document, exit
code 2 for a bad argument; never another exception, an internal error, a hang or a
crash.

The short profile runs in CI; ``PCBL_FUZZ=long`` runs twenty times the examples (a
long session; with ``HYPOTHESIS_PROFILE=explore`` for new examples each run)::

    PCBL_FUZZ=long HYPOTHESIS_PROFILE=explore python -m pytest -q -n auto tests/test_fuzz_hostile.py
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os

import numpy as np
import pytest
from conftest import programs
from hostile_inputs import OverTime, capped
from hypothesis import event, given, settings
from hypothesis import strategies as st

import pcbl
from pcbl.cli import main
from pcbl.cli.commands import build_parser
from pcbl.core.values import Vec, hashable
from pcbl.runtime.trace import JsonlTracer

SCALE = 20 if os.environ.get("PCBL_FUZZ") == "long" else 1


def examples(n: int):
    return settings(max_examples=n * SCALE)


SIBLING = 'behavior Sibling {\n  register n: int = 0\n  whenever true { n = n + 1 }\n}\n'


def _run_cleanly(text: str, slices: int = 6, inject=None):
    """Load and run ``text`` under the caps: None when it does not check, else the
    session (which never raised), its trace lines all parsed."""
    with capped():
        try:
            program = pcbl.loads(text, path="hostile.pcbl")
        except pcbl.PCBLError as exc:
            assert exc.diagnostics and all(d.span.line >= 1 for d in exc.diagnostics)
            event("does not check")
            return None
        trace = io.StringIO()
        session = program.bind(None, tracer=JsonlTracer(trace), log=None)
        if inject is not None:
            inject(session)
        session.run(slices)
    for line in trace.getvalue().splitlines():
        json.loads(line)             # raises for a line that is not strict JSON
    assert session.slice == slices
    assert session.register("Sibling", "n") == slices, "a fault stopped another instance"
    assert all(f.instance != "Sibling" for f in session.faults)
    event("faults" if session.faults else "no fault")
    return session


# -- generated programs with hostile parts -----------------------------------------------------

HOSTILE_NUMBERS = ["0", "-1", "9223372036854775807", "9223372036854775808", "10 ** 30",
                   "2 ** 63", "1.0e308 * 10.0", "0.0 / 0.0", "-8.0", "1e-320", '"3"',
                   "[]", "{}", '"%d"', "true"]
HOSTILE_STATEMENTS = [
    "x = {v}", "x = [x]", "x = [x, x]", "x = {{x: 1}}", "x = {{x}}", "x = x + x",
    "x = x * {v}", "x = x ** {v}", "x = {v} % x", "x = l[{v}]", "x = int({v})",
    "if x {{ log 1 }}", "x = not x", "x = x and {v}", "x = 1..{v}", "x = x[{v}]",
    "start t {v}", "wait {v}", "o <- x", "o <- {v}", "log x", "x = -x", "x = x < {v}",
    "for k in 1..{v} {{ x = x + 1 }}", "x = [k for k in 1..{v}]", 'x = "ab" * {v}',
    "x = x / {v}", "x = len(x)", "x = x.y", "x = {v} if x else 0",
]


@st.composite
def hostile_programs(draw) -> str:
    """A generated well-typed program (``conftest.programs``), a behavior H doing
    hostile things with ``any`` registers, a receiver of what it sends and the
    sibling that must keep running."""
    body = []
    for _ in range(draw(st.integers(1, 5))):
        template = draw(st.sampled_from(HOSTILE_STATEMENTS))
        body.append(template.format(v=draw(st.sampled_from(HOSTILE_NUMBERS))))
    rule = draw(st.sampled_from(["whenever true", "every 1", "whenever slice > 1"]))
    if rule != "whenever true":
        body = [s for s in body if not s.startswith("wait")] or ["log 1"]
    hostile = ("behavior H {\n  register x: any = 1\n  register l: any = [1, 2]\n"
               "  output o: any\n  timer t\n"
               f"  {rule} {{\n    " + "\n    ".join(body) + "\n  }\n}\n"
               "behavior Sink {\n  input i: any combine "
               + draw(st.sampled_from(["last", "sum", "min", "max"]))
               + "\n  whenever received(i) { log i }\n}\nconnect H.o -> Sink.i\n")
    return draw(programs()) + "\n" + hostile + SIBLING


@examples(60)
@given(hostile_programs())
def test_hostile_programs_check_or_fault_one_instance(text):
    session = _run_cleanly(text)
    if session is not None:
        assert all(f.span.path == "hostile.pcbl" and f.span.line >= 1 for f in session.faults)


# -- values of every type and depth through the embedding API ----------------------------------

HASHABLE = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8)
    | st.builds(Vec, st.floats(), st.floats()),
    lambda inner: st.lists(inner, max_size=3).map(tuple) | st.frozensets(inner, max_size=3),
    max_leaves=8)
VALUES = st.recursive(
    HASHABLE | st.sampled_from([float("nan"), "\n\x1b[2J\u202e"])
    | st.sampled_from([5000, 4400]).map(lambda digits: -(10 ** digits)),   # past str()'s limit
    lambda inner: (st.lists(inner, max_size=3).map(tuple)
                   | st.dictionaries(HASHABLE, inner, max_size=3)
                   | st.frozensets(HASHABLE, max_size=3)),
    max_leaves=12)


@st.composite
def deep_values(draw):
    """A value nested up to 3,000 levels in lists, maps or sets."""
    value = draw(VALUES)
    for _ in range(draw(st.integers(0, 3000))):
        kinds = ["list", "map", "set"] if hashable(value) else ["list", "map"]
        kind = draw(st.sampled_from(kinds))
        value = (value,) if kind == "list" else {0: value} if kind == "map" else \
            frozenset([value])
    return value


USER = ('behavior User {\n  input i: any\n  output o: any\n  register seen: any = 0\n'
        '  register keys: any = 0\n'
        '  whenever received(i) { log i; seen = i; o <- i; keys = {i: 1}; seen = [i, i] }\n'
        '  whenever received(i) { seen = i + i }\n'
        '  whenever received(i) { seen = i < i }\n'
        '  whenever received(i) { if i { log "true" } }\n'
        '}\nbehavior Sink {\n  input s: any combine sum\n  input m: any combine max\n'
        '  whenever received(s) { log s, m }\n}\n'
        'connect User.o -> Sink.s\nconnect User.o -> Sink.m\n') + SIBLING


@examples(60)
@given(st.one_of(VALUES, deep_values()))
def test_any_value_through_inject_faults_only_its_user(value):
    def inject(session):
        try:
            session.inject("User", "i", value)
        except (TypeError, ValueError) as exc:    # not a PCBL value: refused at the call
            assert str(exc)
            event("inject refused")
    _run_cleanly(USER, slices=4, inject=inject)


# -- learner documents ----------------------------------------------------------------------

def _saved_learner() -> dict:
    from pcbl.learning import persistence
    from pcbl.learning.actions import ActionSpace
    from pcbl.learning.features import FeatureDetectors
    from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
    from sim2d.landmarks import DETECTORS, MOTORS

    learner = PartialRuleLearner(FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS),
                                 PartialRuleConfig(), rng=np.random.default_rng(1))
    return json.loads(persistence.dumps(learner))


JUNK = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=6)
                    | st.sampled_from(["seed", "PCG64", "MT19937", "__class__", "nan", 10 ** 30]),
                    lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=6), inner, max_size=4),
                    max_leaves=10)


def _paths(doc, prefix=()):
    yield prefix
    children = doc.items() if isinstance(doc, dict) else \
        enumerate(doc) if isinstance(doc, list) else ()
    for key, child in children:
        yield from _paths(child, (*prefix, key))


@st.composite
def mutated_documents(draw) -> str:
    doc = _saved_learner()
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        if draw(st.booleans()) and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(JUNK)
    return json.dumps(doc)


@examples(60)
@given(mutated_documents())
def test_a_mutated_learner_document_loads_or_is_a_value_error(text):
    from pcbl.learning import persistence

    with capped():
        try:
            persistence.loads(text)
            event("loads")
        except ValueError as exc:
            assert str(exc)
            event("refused")


# -- command-line arguments ---------------------------------------------------------------------

NEVER_VALID = ["nan", "inf", "-inf", "1e400", "9" * 4000, "", "1.5.2", "0x10", "\x00",
               "999999999999999999999999"]
"""Values no numeric option of ``pcbl`` takes."""


def _numeric_options() -> list[tuple[tuple[str, ...], str]]:
    """(command words, option) for every option of every subcommand and experiment
    whose argparse ``type`` converts its value (a number or a checked word)."""
    found = []

    def walk(parser: argparse.ArgumentParser, words: tuple[str, ...]):
        for action in parser._actions:                      # argparse has no public walk
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, (*words, name))
            elif action.option_strings and action.type is not None and action.nargs != 0:
                found.append((words, action.option_strings[-1]))
    walk(build_parser(with_experiments=True), ())
    return found


NUMERIC_OPTIONS = _numeric_options()
FILES = {"run": "p.pcbl", "check": "p.pcbl", "compile": "p.pcbl", "learn": "p.pcbl"}


@examples(80)
@given(st.sampled_from(NUMERIC_OPTIONS), st.sampled_from(NEVER_VALID))
def test_a_value_no_option_takes_is_a_usage_error(tmp_path_factory, option, value):
    words, flag = option
    folder = tmp_path_factory.mktemp("args")
    (folder / "p.pcbl").write_text('behavior B {\n  whenever true { log 1 }\n}\n')
    argv = list(words)
    if words and words[0] in FILES:
        argv.append(str(folder / FILES[words[0]]))
    argv += [flag, value]
    err = io.StringIO()
    try:
        with capped(), contextlib.redirect_stdout(io.StringIO()), \
                contextlib.redirect_stderr(err):
            code = main(argv)
    except OverTime:
        pytest.fail(f"{argv[:3]} {flag} {value[:20]!r} was taken: it ran past the time limit")
    assert code == 2, f"{argv[:3]} {flag} {value[:20]!r}: exit {code}: {err.getvalue()[-300:]}"
    assert "internal error" not in err.getvalue()
    assert flag in err.getvalue() or flag.lstrip("-") in err.getvalue(), err.getvalue()


def test_the_cli_walk_finds_the_options_of_every_command():
    commands = {words[0] for words, _ in NUMERIC_OPTIONS if words}
    assert {"run", "bench", "learn", "experiment"} <= commands
    assert (("run",), "--slices") in NUMERIC_OPTIONS
    assert any(words[:1] == ("experiment",) and flag == "--gamma"
               for words, flag in NUMERIC_OPTIONS)


@pytest.mark.parametrize("seconds", [0.2])
def test_capped_stops_a_loop_that_runs_too_long(seconds):
    with pytest.raises(OverTime):
        with capped(seconds):
            while True:
                pass
