"""The ``pcbl`` command: check, compile, run and benchmark PCBL programs, and run the
dissertation's experiments (``pcbl experiment --list``, :mod:`pcbl.experiments`).

Exit codes (docs/language.md section 10): 0 success (warnings allowed), 1 errors in the
program (diagnostics, or a run-time fault with ``--strict``), 2 bad usage (an unknown
option or one out of its range, a missing file, an unknown simulator or simulator
option, an output file that cannot be written), 3 an internal error of PCBL itself
(with ``--debug`` for the traceback).  A user's mistake is never shown as a Python
traceback unless ``--debug`` is given.

One error model: every option is checked against its declared range
(:mod:`sim2d.options`) before any work starts, and a mistake is a
:class:`~pcbl.cli.usage.UsageError` or an :class:`~sim2d.options.OptionError` (from
the simulators, the scenarios and the experiments); no command turns other exceptions
into usage errors, so any other exception is a bug of PCBL (exit 3) whatever the
command.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import time
import traceback
from typing import Any, Sequence

from pcbl.cli import learn as learn_command
from pcbl.cli import plots
from pcbl.cli.faults import FaultReport
from pcbl.cli.output import (OutputFile, StandardOutput, StandardOutputError, cannot_write,
                             writable, wrote)
from pcbl.cli.progress import Progress
from pcbl.cli.usage import ERRORS, INTERNAL, OK, USAGE, UsageError
from pcbl.core.limits import MAX_RECORDED_SLICES, MAX_REPEAT, MAX_SLICES
from pcbl.core.source import PCBLError, RuntimeFault, render_diagnostics
from pcbl.core.values import printable
from sim2d.options import SEED, OptionError, Range, shown

SLICES = Range(int, 0, MAX_SLICES)
REPEAT = Range(int, 1, MAX_REPEAT)
RULES = Range(int, 1, 7_000)
"""``bench compile --rules``: the largest generated learner that fits a PCBL file
(MAX_SOURCE_BYTES; tests/test_cli_arguments.py checks it)."""

# ----------------------------------------------------------------------------
# Arguments
# ----------------------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse would sys.exit(2); we return instead
        raise UsageError(f"{message}\n{self.format_usage().strip()}")


def build_parser(with_experiments: bool = True) -> argparse.ArgumentParser:
    """The command line's parser; ``with_experiments`` adds each experiment's options
    (``pcbl experiment NAME --help``), which import every experiment module, numpy and
    the learners, and read their sources: more than the rest of a short ``pcbl check``."""
    parser = _Parser(prog="pcbl", description="PCBL: a behavior language for robot "
                     "controllers. Exit codes: 0 ok, 1 program errors, 2 bad usage, "
                     "3 internal error.")
    parser.add_argument("--debug", action="store_true",
                        help="show Python tracebacks (for reporting bugs in PCBL)")
    parser.add_argument("--version", action="store_true", help="print the version")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress line on stderr (run, learn, experiment; also "
                             "accepted after the command)")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    check = sub.add_parser("check", help="parse and check programs; print diagnostics")
    check.add_argument("files", nargs="+", metavar="FILE")

    comp = sub.add_parser("compile", help="print a program's AST, machines or Python")
    comp.add_argument("file", metavar="FILE")
    comp.add_argument("--emit", choices=("ast", "afsm", "python", "dot"), default="afsm",
                      help="what to print (default: afsm; dot: the behavior network as "
                           "Graphviz text)")

    graph = sub.add_parser("graph", help="draw the behavior network: layers, behaviors, "
                           "wires, suppressors and inhibitors (needs matplotlib and networkx)")
    graph.add_argument("file", metavar="FILE")
    graph.add_argument("--out", metavar="OUT.png",
                       help="the picture, its format from its suffix: .png, .svg or .pdf "
                            "(default: FILE-network.png here)")
    around = graph.add_mutually_exclusive_group()
    around.add_argument("--layer", metavar="NAME",
                        help="draw only this layer's behaviors and their neighbours")
    around.add_argument("--behavior", metavar="NAME",
                        help="draw only this behavior and its neighbours")

    run = sub.add_parser("run", help="run a program on a simulator")
    run.add_argument("file", metavar="FILE")
    run.add_argument("--sim", metavar="NAME",
                     help="simulator (default: the program's `robot`, else none)")
    run.add_argument("--slices", type=_typed(SLICES), default=None, metavar="N",
                     help=f"slices to run, {SLICES.describe()} (default 100, or the "
                          "scenario's)")
    run.add_argument("--seed", type=_typed(SEED), default=None, metavar="S",
                     help=f"seed, {SEED.describe()} (default 0, or the scenario's seeds)")
    run.add_argument("--json", action="store_true",
                     help="print one JSON summary on stdout (log lines go to stderr)")
    run.add_argument("--trace", metavar="OUT.jsonl", help="write one JSON object per slice")
    run.add_argument("--strict", action="store_true",
                     help="stop at the first run-time fault, exit code 1")
    run.add_argument("--option", "-o", action="append", default=[], metavar="KEY=VALUE",
                     help="simulator option (repeatable), e.g. --option length=5")
    run.add_argument("--upto", metavar="LAYER",
                     help="run only the layers up to LAYER (in the order the program "
                          "declares them) and the behaviors outside any layer")
    run.add_argument("--plot", metavar="OUT.png",
                     help="draw the run (needs matplotlib; .png, .svg or .pdf): the gait "
                          "diagram of a six-legged robot such as genghis, else its numeric "
                          "sensors over time in panels by unit")
    run.add_argument("--window", type=_window, metavar="A:B",
                     help="with --plot: draw slices A to B-1 in detail (0 <= A < B <= the "
                          "slices run; default: the whole run up to 500 slices, else the "
                          "first 250 with an overview of the whole run below)")
    run.add_argument("--plot-position", metavar="OUT.png",
                     help="draw the position (odometry) against slice with the average "
                          "speed dashed (Figures 3.28-3.30; needs matplotlib; .png, .svg "
                          "or .pdf)")
    run.add_argument("--terrain", metavar="NAME",
                     help="the simulator's terrain (the same as --option terrain=NAME)")
    run.add_argument("--scenario", metavar="NAME",
                     help="run a scenario and check it (`pcbl scenarios`); exit code 1 "
                          "when its check fails; the program's robot or --sim picks "
                          "whose scenario it is")
    run.add_argument("--animate", metavar="OUT.gif",
                     help="with --scenario on argos: the top view of the first run as an "
                          "animated GIF (needs matplotlib)")
    run.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS,
                     help="no progress line on stderr")

    bench = sub.add_parser("bench", help="measure the scheduler against py_trees, the "
                           "Genghis simulator alone, the Genghis controller on it, the "
                           "Argos controller on its simulator, how long checking and "
                           "compiling take, or the learners' steps per second")
    bench.add_argument("what", choices=("scheduler", "sim", "genghis", "argos", "compile", "learning"),
                       help="scheduler: 51 instances vs py_trees; sim: the Genghis "
                            "simulator alone; genghis: the full controller on it; "
                            "argos: the Argos controller on the Argos simulator; "
                            "compile: pcbl check of it and of a generated learner; "
                            "learning: the partial rule learner at mu = 10,000, "
                            "Q-learning and XCS on the reference task")
    bench.add_argument("--slices", type=_typed(SLICES), default=None, metavar="N",
                       help=f"slices per run, {SLICES.describe()} (default: scheduler "
                            "2000, sim 20000, genghis 2000, argos 1000; learning 3000 "
                            "steps of the partial rule learner and XCS, 50 times as many "
                            "of Q-learning up to 1000000, at least 1)")
    bench.add_argument("--repeat", type=_typed(REPEAT), default=None, metavar="R",
                       help=f"runs, {REPEAT.describe()}, the best one reported, for "
                            "compile the median (default: scheduler and compile 5, "
                            "learning 1, others 3)")
    bench.add_argument("--terrain", default="flat", metavar="NAME",
                       help="sim, genghis, argos: the terrain (default flat)")
    bench.add_argument("--controller", metavar="FILE",
                       help="genghis, argos, compile: the controller (default "
                            "controllers/genghis/genghis.pcbl, for argos "
                            "controllers/argos/argos.pcbl)")
    bench.add_argument("--rules", type=_typed(RULES), default=None, metavar="N",
                       help=f"compile: the rules of the generated learner, "
                            f"{RULES.describe()} (default 5000)")
    bench.add_argument("--json", action="store_true")

    learn_command.add_parser(sub, _typed, SLICES)
    _add_experiment_parser(sub, with_experiments)
    _add_sweep_parsers(sub)

    sub.add_parser("sims", help="list the simulators and their sensors and motors")
    sub.add_parser("scenarios", help="list the scenarios of `pcbl run --scenario`")

    explain = sub.add_parser("explain", help="say in words, for a slice of a trace, what "
                             "each input and motor got and why the other messages lost")
    explain.add_argument("trace", metavar="TRACE", help="a trace file written by "
                         "`pcbl run --trace`")
    explain.add_argument("--slice", required=True, type=_slices, metavar="T|A..B",
                         help=f"the slice, or slices A to B, {SLICES.describe()}")
    explain.add_argument("--port", action="append", default=[], metavar="PORT",
                         help="only what reached PORT (repeatable): an input such as "
                              "Sink.x, a motor such as motor.wheel[1].target, an instance "
                              "(all its inputs, registers and logs), `*` matching any text")

    sub.add_parser("lsp", help="run the language server on stdin/stdout, for editors",
                   description="Run the PCBL language server on stdin/stdout (the "
                   "Language Server Protocol), for editors: diagnostics while typing, "
                   "hover, go to definition, completion, document symbols. Needs pygls: "
                   "pip install 'pcbl[lsp]'.")
    return parser


def _slices(text: str) -> tuple[int, int]:
    """``T`` or ``A..B`` (inclusive, A <= B), each in SLICES."""
    first, _, last = text.partition("..")
    read = _typed(SLICES)
    try:
        bounds = read(first), read(last if last else first)
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{exc} (T or A..B)") from None
    if bounds[0] > bounds[1]:
        raise argparse.ArgumentTypeError(f"{text!r}: A..B needs A <= B")
    return bounds


def _add_experiment_parser(sub, with_experiments: bool) -> None:
    """``pcbl experiment NAME [options]``: one sub-command per registered experiment,
    its options made from the experiment's parameter dataclass."""
    parser = sub.add_parser("experiment", help="run an experiment of the dissertation "
                            "(`pcbl experiment --list`)")
    parser.add_argument("--list", action="store_true", help="list the experiments")
    names = parser.add_subparsers(dest="experiment", parser_class=_Parser, metavar="NAME")
    if not with_experiments:
        return
    import dataclasses

    from pcbl import experiments
    from sim2d import options

    for name, experiment in experiments.experiments().items():
        summary = _plain(experiment.summary)
        one = names.add_parser(name, help=summary, description=summary)
        docs = {k: _plain(v) for k, v in experiments.field_docs(experiment.parameters).items()}
        ranges = options.ranges(experiment.parameters)
        for field in dataclasses.fields(experiment.parameters):
            valid = ranges[field.name]
            one.add_argument(experiments.option_name(field.name), dest=f"param_{field.name}",
                             type=_typed(valid), default=field.default,
                             metavar=field.name.upper(),
                             help=f"{docs.get(field.name, '')} ({valid.describe()}, "
                                  f"default {field.default})")
        one.add_argument("--json", action="store_true",
                         help="print the report as one JSON object on stdout")
        if experiment.plot is not None:
            one.add_argument("--plot", metavar="OUT.png",
                             help="draw the report (matplotlib; .png, .svg or .pdf)")
        one.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS,
                         help="no progress line on stderr")
        if experiment.parallel:
            _add_runner_options(one)


def _add_runner_options(parser) -> None:
    """``--workers N`` and ``--ray [ADDRESS]`` (:mod:`pcbl.experiments.parallel`)."""
    from pcbl.experiments import parallel

    parser.add_argument("--workers", type=_typed(parallel.WORKERS), default=None, metavar="N",
                        help=f"run the independent jobs (runs, postures, seeds) in N processes, "
                             f"{parallel.WORKERS.describe()} (default: this machine's cores, "
                             f"{parallel.cores()}; 1: one after the other in this process)")
    parser.add_argument("--ray", nargs="?", const="auto", default=None, metavar="ADDRESS",
                        help="run the jobs on a Ray cluster: ADDRESS (ray://HOST:10001 or "
                             "HOST:6379), or none or auto for the one ray.init() finds (RAY_ADDRESS, "
                             "`ray start`), else a new local one (needs pip install 'pcbl[ray]')")


def _add_sweep_parsers(sub) -> None:
    """``pcbl sweep NAME ...`` and ``pcbl report PATH...`` (:mod:`pcbl.experiments.sweep`,
    :mod:`pcbl.experiments.report`)."""
    sweep = sub.add_parser("sweep", help="run an experiment over a grid of parameter values "
                           "and seeds; one JSON result per point, a table and a plot")
    sweep.add_argument("experiment", metavar="NAME", help="the experiment (`pcbl experiment --list`)")
    sweep.add_argument("--param", action="append", default=[], metavar="NAME=V1,V2",
                       help="a parameter of the grid and its values (repeatable; every "
                            "combination is a point); NAME is the experiment's option name")
    sweep.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                       help="a parameter fixed for every point, the value whole "
                            "(algorithms=partial_rule,qlearning; repeatable)")
    sweep.add_argument("--seeds", required=True, metavar="A..B,C",
                       help="the seeds of every point: A..B and single seeds, by commas")
    sweep.add_argument("--out", required=True, metavar="DIR",
                       help="the directory of the results; a rerun skips the points it holds")
    sweep.add_argument("--no-plot", action="store_true", help="no plot.png")
    sweep.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS,
                       help="no progress line on stderr")
    _add_runner_options(sweep)
    report = sub.add_parser("report", help="Markdown tables of stored results: sweep "
                            "directories, `pcbl experiment NAME --json` outputs, `pcbl run "
                            "--json` outputs (scenarios, runs)")
    report.add_argument("paths", nargs="+", metavar="PATH",
                        help="a sweep directory, an experiment's --json output (gait learning, "
                             "gait-speed), a scenario's (`pcbl run FILE --scenario NAME "
                             "--json`: the scenarios given make one table, a row each) or a "
                             "file of runs' (`pcbl run FILE --json`, one a line: the files "
                             "given make one table, a row each, named after the file; "
                             "gait-speed reports given with them add their falls as columns)")
    report.add_argument("--out", metavar="FILE", help="write the Markdown to FILE, not stdout")
    report.add_argument("--compare", action="store_true",
                        help="one table of several reports of one gait-learning experiment, "
                             "led by the parameters in which they differ")


def _plain(text: str) -> str:
    """A docstring's reStructuredText as the plain text of ``--help``: ``code`` in
    single backticks, a :role:`a.b.c` as its last name in them, *emphasis* bare."""
    text = re.sub(r":[a-z]+:`~?(?:[\w.]*\.)?([^`]+)`", r"`\1`", text)
    text = re.sub(r"``([^`]+)``", r"`\1`", text)
    return re.sub(r"(?<![\w*])\*([^*\s][^*]*?)\*(?![\w*])", r"\1", text)


def _window(text: str) -> tuple[int, int]:
    """``--window A:B``: two integers, ``0 <= A < B`` (``B`` is checked against the
    slices once they are known)."""
    a, colon, b = text.partition(":")
    try:
        first, last = int(a), int(b)
    except ValueError:
        first = last = -1
    if not colon or not 0 <= first < last:
        raise argparse.ArgumentTypeError(f"must be A:B, two integers with 0 <= A < B, got {text!r}")
    return first, last


def _typed(valid: Range):
    """An argparse ``type`` taking the values of ``valid`` (a bool takes true/false,
    yes/no, on/off, 1/0: argparse's ``type=bool`` would take "false" for True);
    argparse's message names the option: ``argument --gamma: must be a number in
    0..1, got 'nan'``."""
    def convert(text: str):
        try:
            return valid.convert(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return convert


def parse_option(text: str) -> tuple[str, Any]:
    """``key=value`` -> (key, value) with numbers and true/false converted; the
    simulator checks each value against its option's range (:mod:`sim2d.options`),
    so a value that is no finite number, or not one Python converts (an int of
    thousands of digits), stays text and is reported as given."""
    key, sep, raw = text.partition("=")
    if not sep or not key:
        raise UsageError(f"--option needs KEY=VALUE, got {shown(text)}")
    lowered = raw.strip().lower()
    if lowered in ("true", "false"):
        return key, lowered == "true"
    for kind in (int, float):
        try:
            value = kind(raw)
        except ValueError:             # not a number, or too many digits for int()
            continue
        return key, value if kind is int or math.isfinite(value) else raw
    return key, raw


# ----------------------------------------------------------------------------
# Entry point
# ----------------------------------------------------------------------------

def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``pcbl`` command with ``argv`` (default: ``sys.argv[1:]``); returns the
    exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv                # global: accepted anywhere on the line
    argv = [a for a in argv if a != "--debug"]
    stdout = sys.stdout
    sys.stdout = StandardOutput(stdout)
    try:
        return _main(argv, debug)
    finally:
        if isinstance(sys.stdout, StandardOutput):   # else dropped (_drop_stdout)
            sys.stdout = stdout


def _main(argv: list[str], debug: bool) -> int:
    try:
        try:
            args = build_parser(with_experiments="experiment" in argv).parse_args(argv)
        except SystemExit as exit_:          # --help
            return int(exit_.code or 0)
        if args.version:
            from pcbl import __version__
            print(f"pcbl {__version__}")
            return OK
        if args.command is None:
            raise UsageError("missing command; try `pcbl --help`")
        code = _run(COMMANDS[args.command], args)
        sys.stdout.flush()                   # a full disk shows here, not at exit
        return code
    except (UsageError, OptionError) as exc:
        _debug_traceback(debug)
        print(f"pcbl: error: {exc}", file=sys.stderr)
        return USAGE
    except PCBLError as exc:
        _debug_traceback(debug)
        print(exc.render(), file=sys.stderr)
        return ERRORS
    except RuntimeFault as exc:              # --strict, a fault while setting up
        _debug_traceback(debug)
        print(str(exc), file=sys.stderr)
        return ERRORS
    except KeyboardInterrupt:
        print("pcbl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:                  # `pcbl ... | head`: the reader has gone
        _drop_stdout()
        return OK
    except StandardOutputError as exc:      # `pcbl ... > /dev/full`
        _drop_stdout()
        print(f"pcbl: error: cannot write the standard output: {exc}", file=sys.stderr)
        return USAGE
    except Exception as exc:  # a bug in PCBL itself
        return _internal_error(exc, debug)


def _internal_error(exc: Exception, debug: bool) -> int:
    if debug:
        traceback.print_exception(exc)
    # the text may carry a program's strings (a KeyError's key): escaped, one line
    print(f"pcbl: internal error: {type(exc).__name__}: {printable(str(exc))} — this is a "
          "bug in PCBL, "
          "please report it (run with --debug for the traceback)", file=sys.stderr)
    return INTERNAL


def _drop_stdout() -> None:
    """Send what is left for the standard output nowhere, so that the interpreter's
    flush at exit fails no more."""
    try:
        sys.stdout = open(os.devnull, "w")
    except OSError:
        pass


def _debug_traceback(debug: bool) -> None:
    if debug:
        traceback.print_exc()


def _unreadable(path: str) -> str | None:
    """Why ``path`` cannot be a program file, or None."""
    if not os.path.exists(path):
        return f"cannot read {path!r}: no such file"
    if os.path.isdir(path):
        return f"cannot read {path!r}: it is a directory"
    return None


def _readable(path: str) -> str:
    problem = _unreadable(path)
    if problem:
        raise UsageError(problem)
    return path


# ----------------------------------------------------------------------------
# Commands
# ----------------------------------------------------------------------------

def cmd_check(args) -> int:
    """Each program's diagnostics, once each: a file another file on the line includes
    is checked as part of it, and a diagnostic already shown (in a file two programs
    include) is not shown again (pcbl.lang.checker.check_files)."""
    from pcbl.lang import checker

    code = OK
    problems = {path: _unreadable(path) for path in args.files}
    results = iter(checker.check_files([p for p in args.files if not problems[p]]))
    for path in args.files:
        if problems[path]:
            print(f"pcbl: error: {problems[path]}", file=sys.stderr)
            code = USAGE
            continue
        result = next(results)
        if result.part_of is not None:
            print(f"{printable(path)}: checked as part of {printable(result.part_of)}")
            continue
        if result.fresh:             # at most SHOWN_DIAGNOSTICS of them, errors first
            print(render_diagnostics(result.fresh, result.sources), file=sys.stderr)
        if result.errors:
            repeated = sum(d.is_error for d in result.diagnostics) - sum(d.is_error for d in result.fresh)
            print(f"{printable(path)}: {_count_of(result.errors, 'error', repeated)}",
                  file=sys.stderr)
            code = max(code, ERRORS)
            continue
        warnings = len(result.diagnostics)
        tail = f" ({_count_of(warnings, 'warning', warnings - len(result.fresh))})" if warnings else ""
        print(f"{printable(path)}: ok{tail}")  # a newline in a name forges no line
    return code


def _count_of(n: int, what: str, repeated: int) -> str:
    """'2 warnings', '1 error (shown above)', '3 warnings, 1 shown above'."""
    text = f"{n} {what}{'s' * (n != 1)}"
    if repeated and "warning" in what:
        return text + (", shown above" if repeated == n else f", {repeated} shown above")
    if repeated:
        return text + (" (shown above)" if repeated == n else f" ({repeated} shown above)")
    return text


def cmd_compile(args) -> int:
    path = _readable(args.file)
    if args.emit == "ast":
        from pcbl.core.source import Source, Span, error
        from pcbl.lang import astdump, parser

        try:
            source = Source.from_path(path)
        except (OSError, UnicodeDecodeError) as exc:
            reason = "not UTF-8 text" if isinstance(exc, UnicodeDecodeError) else exc.strerror
            raise PCBLError([error(Span(path, 1, 1), f"cannot read {path}: {reason}")]) from None
        print(astdump.dump(parser.parse(source.text, path)))
        return OK
    from pcbl import api

    program = api.load(path)
    _print_warnings(program)
    if args.emit == "afsm":
        from pcbl.compile import afsm
        print(afsm.dump(program.afsm))
    elif args.emit == "dot":
        from pcbl.lang import dot, network
        print(dot.dot(network.build(program.linked), os.path.basename(path)), end="")
    else:
        print(program.compiled.python_source)
    return OK


def cmd_graph(args) -> int:
    """``pcbl graph``: see :mod:`pcbl.cli.graph`."""
    from pcbl import api
    from pcbl.cli import graph

    path = _readable(args.file)
    out = args.out if args.out is not None else graph.default_out(path)
    plots.figure_path("--out", out)
    graph.require_drawing()
    writable(out)
    program = api.load(path)
    _print_warnings(program)
    graph.draw(program.linked, out, layer=args.layer, behavior=args.behavior)
    wrote(out)
    return OK


def _print_warnings(program) -> None:
    text = program.render_warnings()
    if text:
        print(text, file=sys.stderr)


def cmd_run(args) -> int:
    from pcbl import api

    path = _readable(args.file)
    options = dict(parse_option(o) for o in args.option)
    if args.terrain is not None:
        options["terrain"] = args.terrain
    if args.scenario is not None:
        return _run_scenario(args, path, options)
    if args.animate is not None:
        raise UsageError("--animate draws an Argos scenario: use it with --scenario")
    program = api.load(path)
    _print_warnings(program)
    args.slices = _given(args.slices, 100)
    args.seed = _given(args.seed, 0)
    if args.upto is not None:
        try:
            program = program.upto(args.upto)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    sim = _simulator(args.sim or program.robot_name or "none")
    if program.robot_name and sim != program.robot_name:
        print(f"pcbl: warning: {printable(path)} is written for robot '{program.robot_name}' but runs "
              f"on '{sim}'; the sensors and motors that robot lacks will fault", file=sys.stderr)
    plotting = bool(args.plot or args.plot_position)
    _check_window(args.window, args.plot, args.slices)
    if plotting:
        plots.require_matplotlib()
        _recorded(args.slices, 1, "--plot")
        for flag, plot_path in (("--plot", args.plot), ("--plot-position", args.plot_position)):
            if plot_path:
                writable(plot_path)
                plots.figure_path(flag, plot_path)
    robot = api.make_robot(program, sim, options)     # OptionError for a bad option
    trace_file = OutputFile(args.trace) if args.trace else None
    try:
        with Progress(args.slices, quiet=args.quiet) as progress:
            faults = FaultReport(program.linked.sources, progress.clear)
            session = api.Session(program, robot, seed=args.seed, strict=args.strict,
                                  log=_logger(args.json, progress), on_fault=faults,
                                  tracer=api.JsonlTracer(trace_file) if trace_file else None)
            result = _run_session(session, args.slices, progress, record=plotting)
    finally:
        if trace_file:
            trace_file.close()
    if trace_file:
        wrote(args.trace)
    if result["fault"] is not None:          # --strict: the run ended at it
        faults(result["fault"], session.slice)
    faults.finish()
    title = f"{os.path.basename(path)} on {sim}"
    if args.plot:
        plots.plot_run(result["sensors"], args.plot, title, result["gait_state"], sim=sim,
                       window=args.window)
        wrote(args.plot)
    if args.plot_position:
        plots.plot_position(result["sensors"], args.plot_position, title, sim)
        wrote(args.plot_position)
    if args.json:
        print(json.dumps(_summary(session, sim, args, result), sort_keys=True))
    failed = result["fault"] is not None or (args.strict and session.faults)
    return ERRORS if failed else OK


def _check_window(window: tuple[int, int] | None, plot: str | None, slices: int) -> None:
    """``--window A:B`` needs ``--plot``, ``B`` within the ``slices`` to run and at
    most MAX_WINDOW slices (two pixels each, :mod:`pcbl.genghis.gaitplot`)."""
    from pcbl.genghis.gaitplot import MAX_WINDOW

    if window is None:
        return
    a, b = window
    if not plot:
        raise UsageError("--window chooses the slices --plot draws: use it with --plot")
    if b > slices:
        raise UsageError(f"--window {a}:{b} is outside the run: 0 <= A < B <= {slices} "
                         "(the slices run)")
    if b - a > MAX_WINDOW:
        raise UsageError(f"--window {a}:{b} is {b - a} slices; it shows at most {MAX_WINDOW} "
                         "(the overview below it summarizes the whole run)")


def _logger(json_: bool, progress: Progress):
    """The ``log`` of a session: each line on stdout, or on stderr with --json (stdout
    then holds the one JSON object), the progress line erased first."""
    out = sys.stderr if json_ else sys.stdout

    def log(line: str) -> None:
        progress.clear()
        print(line, file=out)

    return log


def _simulator(name: str) -> str:
    """``name`` if it is a simulator (``pcbl sims``), else a usage error."""
    from sim2d import registry

    if name not in registry.names():
        raise UsageError(f"unknown simulator {name!r}; simulators: " + ", ".join(registry.names()))
    return name


def _recorded(slices: int, runs: int, what: str) -> None:
    """A usage error unless the ``slices`` of ``runs`` runs kept in memory (for
    ``what``) are within MAX_RECORDED_SLICES."""
    if slices * runs > MAX_RECORDED_SLICES:
        runs_text = f" of {runs} runs" if runs > 1 else ""
        raise UsageError(f"{what} keeps every slice in memory: {slices} slices{runs_text} are "
                         f"more than the {MAX_RECORDED_SLICES} it allows")


def _scenario_tables() -> dict[str, dict]:
    """Each robot's scenarios, by the simulator they run on."""
    from pcbl.argos import scenarios as argos
    from pcbl.genghis import scenarios as genghis

    return {"genghis": genghis.SCENARIOS, "argos": argos.SCENARIOS}


def _find_scenario(name: str, sim: str | None, robot: str | None, path: str):
    """The scenario ``name`` of the robot ``--sim`` names, else of the program's
    ``robot``, else the only robot that has one of that name (two robots may each
    have a step-climb); a usage error naming the choices when there is none."""
    from pcbl import scenarios

    tables = _scenario_tables()
    mine = next((tables[r] for r in (sim, robot) if r in tables), None)
    if mine is None:
        owners = [owner for owner, table in tables.items() if name in table]
        if owners and robot is not None:       # a program for a robot with no scenarios
            raise UsageError(f"scenario {name} runs on {' and '.join(owners)}, but "
                             f"{printable(path)} is a program for {robot} (`robot {robot}`)")
        if len(owners) > 1:
            raise UsageError(f"scenario {name} exists for {' and '.join(owners)}: choose "
                             "one with --sim")
        mine = tables[owners[0]] if owners else {n: s for t in tables.values() for n, s in t.items()}
    try:
        return scenarios.get(mine, name)
    except OptionError as exc:
        elsewhere = [owner for owner, table in tables.items() if name in table]
        if not elsewhere:
            raise UsageError(f"{exc} (`pcbl scenarios` describes them)") from None
        why = (f"--sim {sim} asks for one of {sim}'s:" if sim in tables else
               f"{printable(path)} is a program for {robot} (`robot {robot}`), whose "
               "scenarios are")
        raise UsageError(f"{name} is a scenario of {' and '.join(elsewhere)}, but {why} "
                         f"{', '.join(mine)}") from None


def _run_scenario(args, path: str, options: dict) -> int:
    """``pcbl run FILE --scenario NAME``: the scenario's runs and their check
    (:mod:`pcbl.scenarios`; the tables of :mod:`pcbl.genghis.scenarios` and
    :mod:`pcbl.argos.scenarios`); ``--slices``, ``--seed``, ``--option`` and ``--upto``
    override the scenario's; of the first run, ``--plot`` draws the gait diagram
    (Genghis) or the trajectory plot and snapshots (Argos), ``--animate`` the Argos
    top view as a GIF."""
    from pcbl import api, scenarios

    unsupported = [flag for flag, given in (("--trace", args.trace),
                                            ("--plot-position", args.plot_position))
                   if given]
    if unsupported:
        raise UsageError(f"{unsupported[0]} cannot be used with --scenario")
    program = api.load(path)
    scenario = _find_scenario(args.scenario, args.sim, program.robot_name, path)
    if args.sim is not None and args.sim != scenario.sim:
        raise UsageError(f"scenario {scenario.name} runs on {scenario.sim}, not {args.sim}")
    if program.robot_name not in (None, scenario.sim):     # its sensors are another robot's
        raise UsageError(f"scenario {scenario.name} runs on {scenario.sim}, but "
                         f"{printable(path)} is a program for {program.robot_name} "
                         f"(`robot {program.robot_name}`)")
    argos = scenario.sim == "argos"
    if args.animate is not None and not argos:
        raise UsageError(f"--animate draws an Argos scenario; {scenario.name} runs on "
                         f"{scenario.sim}")
    if args.animate is not None and not args.animate.lower().endswith(".gif"):
        raise UsageError(f"--animate writes a GIF: {printable(args.animate)} does not end in .gif")
    if args.window is not None and argos:
        raise UsageError("--window chooses the slices of a gait diagram; the Argos "
                         "scenario pictures show the whole run")
    _check_window(args.window, args.plot, _given(args.slices, scenario.slices))
    pictures = [p for p in (args.plot, args.animate) if p]
    if args.plot and argos:
        pictures.append(plots.snapshots_path(args.plot))
    if pictures:
        plots.require_matplotlib("--plot" if args.plot else "--animate")
        for picture in pictures:
            writable(picture)
    if args.plot:
        plots.figure_path("--plot", args.plot)
    seeds = scenario.seeds if args.seed is None else (args.seed,)
    slices = _given(args.slices, scenario.slices)
    _recorded(slices, len(seeds), "--scenario")
    _print_warnings(program)
    with Progress(slices * len(seeds), quiet=args.quiet) as progress:
        faults = FaultReport(program.linked.sources, progress.clear)
        report = scenarios.run(program, scenario, slices=args.slices, options=options,
                               seeds=seeds, upto=args.upto, strict=args.strict,
                               log=_logger(True, progress), on_fault=faults,
                               on_slice=progress.advance if progress.enabled else None)
    faults.finish()
    first = report.runs[0]
    title = f"{os.path.basename(args.file)}, scenario {scenario.name}, seed {first.seed}"
    if args.plot and argos:
        for picture in plots.plot_argos(first, args.plot, title):
            wrote(picture)
    elif args.plot:
        plots.plot_gait([f.sensors for f in first.frames], args.plot, title,
                        window=args.window)
        wrote(args.plot)
    if args.animate:
        plots.animate_argos(first, args.animate, title)
        wrote(args.animate)
    print(json.dumps(report.to_json(), sort_keys=True) if args.json
          else scenarios.format_report(report))
    return OK if report.passed else ERRORS


def cmd_scenarios(args) -> int:
    """``pcbl scenarios``: each robot's scenarios, under its simulator's name."""
    for sim, table in _scenario_tables().items():
        print(f"{sim}:")
        for name, scenario in table.items():
            figure = f" ({scenario.figure})" if scenario.figure else ""
            print(f"  {name}: {scenario.summary}{figure}")
    return OK


def cmd_learn(args) -> int:
    """``pcbl learn``: see :mod:`pcbl.cli.learn`."""
    from pcbl import api

    path = _readable(args.file)
    program = api.load(path)
    _print_warnings(program)
    sim = _simulator(args.sim or program.robot_name or "none")
    options = dict(parse_option(o) for o in args.option)
    with Progress(args.slices, quiet=args.quiet) as progress:
        faults = FaultReport(program.linked.sources, progress.clear)
        session, summary = learn_command.learn(program, sim, options, args.slices, args.seed,
                                               args.out, _logger(args.json, progress),
                                               faults, progress)
    faults.finish()
    wrote(args.out)
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    else:
        rules = ", ".join(f"{n}: {v['rules']} rules" for n, v in summary["learners"].items())
        print(f"learned for {summary['slices']} slices ({rules})")
    return ERRORS if session.faults else OK


def _run_session(session, slices: int, progress: Progress, record: bool = False) -> dict:
    """Run and time, in the chunks of ``progress``; with --strict the runtime raises
    the first fault.  With ``record`` the sensor values of every slice are kept (for
    --plot), and the initial gait state of a token-gait controller (for the gait types
    of its diagram)."""
    from pcbl.genghis.phases import ASSIGNED_BY, token_state

    fault, sensors = None, [session.sensors] if record else []
    gait_state = None
    start = time.perf_counter()
    try:
        for chunk in progress.chunks(slices):
            if not record:
                session.run(chunk)
                continue
            for _ in range(chunk):
                session.step()
                sensors.append(session.sensors)
                if session.slice == ASSIGNED_BY:
                    gait_state = token_state(session)
    except RuntimeFault as exc:
        fault = exc
    wall = time.perf_counter() - start
    return {"wall_s": wall, "fault": fault, "sensors": sensors, "gait_state": gait_state}


def _summary(session, sim: str, args, result: dict) -> dict:
    from pcbl.core.values import to_json

    ran = session.slice
    wall = result["wall_s"]
    summary = {"sim": sim, "slices": ran, "seed": args.seed, "wall_s": round(wall, 6),
               "slices_per_s": round(ran / wall, 1) if wall > 0 else None,
               "faults": [f"{f.span}: {f.message}" + (f" in {f.instance}" if f.instance
                                                       else "") for f in session.faults],
               "stopped": sorted(session.stopped)}
    if result["fault"] is not None and not session.faults:
        f = result["fault"]
        summary["faults"].append(f"{f.span}: {f.message}")
    for key, value in session.summary().items():
        summary.setdefault(key, to_json(value))
    if ran and isinstance(summary.get("distance"), (int, float)):
        summary.setdefault("speed", round(summary["distance"] / ran, 6))  # units per slice
    return summary


def cmd_bench(args) -> int:
    from pcbl.experiments import benchmarks as bench
    from sim2d import heightmap
    from sim2d.terrain import TERRAINS

    terrains = heightmap.TERRAINS if args.what == "argos" else TERRAINS
    if args.terrain not in terrains:
        raise UsageError(f"--terrain must be one of {', '.join(terrains)}, got {shown(args.terrain)}")
    if args.what == "scheduler":
        report = bench.scheduler(slices=_given(args.slices, 2000), repeat=_given(args.repeat, 5))
        text = bench.format_report
    elif args.what == "sim":
        report = _bench_genghis(bench.simulator, args, slices=_given(args.slices, 20000))
        text = bench.format_genghis_report
    elif args.what == "compile":
        from pcbl.experiments import compile_bench

        controller = _readable(args.controller) if args.controller else None
        report = compile_bench.compile_speed(repeat=_given(args.repeat, 5),
                                             rules=_given(args.rules, compile_bench.RULES),
                                             controller=controller)
        text = compile_bench.format_report
    elif args.what == "learning":
        from pcbl.experiments import learning_bench

        if args.slices == 0:
            raise UsageError("--slices must be at least 1 for learning")
        report = learning_bench.learning_speed(steps=_given(args.slices, 3000), repeat=_given(args.repeat, 1))
        text = learning_bench.format_report
    elif args.what == "argos":
        controller = _readable(args.controller) if args.controller else None
        report = _bench_genghis(bench.argos, args, slices=_given(args.slices, 1000),
                                controller=controller)
        text = bench.format_argos_report
    else:
        controller = _readable(args.controller) if args.controller else None
        report = _bench_genghis(bench.genghis, args, slices=_given(args.slices, 2000),
                                controller=controller)
        text = bench.format_genghis_report
    print(json.dumps(report, sort_keys=True) if args.json else text(report))
    return OK


def _given(value: int | None, default: int) -> int:
    return default if value is None else value


def _bench_genghis(measure, args, **options) -> dict:
    return measure(repeat=_given(args.repeat, 3), terrain=args.terrain, **options)


def cmd_experiment(args) -> int:
    import dataclasses

    from pcbl import experiments

    if args.list or args.experiment is None:
        if not args.list:
            raise UsageError("missing experiment; try `pcbl experiment --list`")
        for name, experiment in experiments.experiments().items():
            print(f"{name}: {experiment.summary}")
        return OK
    experiment = experiments.get(args.experiment)
    values = {f.name: getattr(args, f"param_{f.name}")
              for f in dataclasses.fields(experiment.parameters)}
    plot_path = getattr(args, "plot", None)
    if plot_path:
        plots.require_matplotlib()
        writable(plot_path)
        plots.figure_path("--plot", plot_path)
    parameters = experiment.parameters(**values)
    experiment.check(parameters)                   # OptionError: parameters that do not fit
    options = {}
    if experiment.parallel:
        from pcbl.experiments import parallel

        options["runner"] = parallel.runner(args.workers, args.ray)
    with Progress(quiet=args.quiet) as progress:
        report = experiment.run(parameters, progress=progress.text if progress.enabled else None,
                                **options)
    if plot_path:
        plots.save(experiment.plot, report, plot_path)
        wrote(plot_path)
    print(json.dumps(report, sort_keys=True) if args.json else experiment.format(report))
    return OK


def cmd_sweep(args) -> int:
    """``pcbl sweep NAME --param ... --seeds ... --out DIR``."""
    from pathlib import Path

    from pcbl.experiments import parallel, report, sweep

    grid = sweep.make(args.experiment, args.param, args.set, args.seeds)
    runner = parallel.runner(args.workers, args.ray)
    if not args.no_plot:
        plots.require_matplotlib("a sweep's plot (or --no-plot)")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cannot_write(args.out, exc) from None
    if not os.access(out, os.W_OK):
        raise UsageError(f"cannot write into {printable(args.out)}: permission denied")
    with Progress(quiet=args.quiet) as progress:
        done = sweep.run(grid, out, runner, progress.text if progress.enabled else None)
    print(f"{grid.experiment}: {done['points']} points x {len(grid.seeds)} seeds, "
          f"{done['skipped']} points already in {printable(args.out)}, {done['jobs']} jobs run",
          file=sys.stderr)
    written = report.write_sweep(out, plot=not args.no_plot)
    for path in written:
        wrote(str(path))
    print(written[0].read_text(encoding="utf-8"), end="")     # table.md, as just written
    return OK


def cmd_report(args) -> int:
    """``pcbl report PATH... [--out FILE]``."""
    from pcbl.experiments import report

    if args.out:
        writable(args.out)
    text = report.markdown(args.paths, compare=args.compare)
    if args.out:
        with OutputFile(args.out) as f:
            f.write(text)
        wrote(args.out)
    else:
        sys.stdout.write(text)
    return OK


def cmd_sims(args) -> int:
    from sim2d import registry

    for name in registry.names():
        spec = registry.robot_spec(name)
        print(f"{name}: {spec.doc}")
        for kind, signals in (("sensor", spec.sensors), ("motor", spec.motors)):
            for s in signals:
                index = f"[{_indices(s.indices)}]" if s.indices is not None else ""
                fieldname = f".{s.field}" if s.field else ""
                print(f"  {kind}.{s.name}{index}{fieldname}: {s.type}  {s.doc}")
    return OK


def cmd_explain(args) -> int:
    """``pcbl explain TRACE --slice T``: :mod:`pcbl.runtime.explain`."""
    from pcbl.runtime import explain

    first, last = args.slice
    query = explain.Query(first, last, tuple(args.port))
    try:
        lines = explain.explain(explain.read(_readable(args.trace)), query)
    except explain.TraceError as exc:
        raise UsageError(str(exc)) from None
    print("\n".join(lines))
    return OK


def _indices(values: tuple) -> str:
    """``1..6`` for consecutive ints, else the values separated by commas."""
    ints = all(isinstance(v, int) and not isinstance(v, bool) for v in values)
    if ints and values and list(values) == list(range(values[0], values[0] + len(values))):
        return f"{values[0]}..{values[-1]}"
    return ", ".join(map(str, values))


def cmd_lsp(args) -> int:
    """Serve an editor until it says exit; pygls (the ``lsp`` extra) is imported only here."""
    try:
        import pygls  # noqa: F401
    except ImportError:
        raise UsageError("pcbl lsp needs pygls: pip install 'pcbl[lsp]'") from None
    from pcbl.cli import lsp

    lsp.serve()
    return OK


#: Commands that build a program and stop: they make hundreds of thousands of objects
#: (the AST, the checked program, the machines) and no cycles worth collecting, which
#: the cyclic collector would scan again and again as they pile up (a fifth of the
#: time of checking a 5,000-rule learner; docs/performance.md, "Compile speed").
_NO_COLLECTOR = frozenset({"check", "compile"})


def _run(command, args) -> int:
    """``command(args)``, with the cyclic garbage collector paused for the commands of
    _NO_COLLECTOR (as ``pcbl.lang.parser`` pauses it while parsing); it is back on
    when the command returns, its objects freed by then."""
    if args.command not in _NO_COLLECTOR:
        return command(args)
    from pcbl.lang.parser import collector_paused

    with collector_paused():
        return command(args)


COMMANDS = {"check": cmd_check, "compile": cmd_compile, "run": cmd_run,
            "learn": cmd_learn, "graph": cmd_graph,
            "bench": cmd_bench, "experiment": cmd_experiment, "sweep": cmd_sweep,
            "report": cmd_report, "sims": cmd_sims,
            "scenarios": cmd_scenarios, "explain": cmd_explain, "lsp": cmd_lsp}


if __name__ == "__main__":
    sys.exit(main())
