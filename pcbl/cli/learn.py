"""``pcbl learn FILE --sim NAME --slices N --seed S --out LEARNED.pcbl`` (docs/language.md
section 6): run a program with its learner blocks learning, then write the learned
controller as PCBL (:mod:`pcbl.learning.export`): the learner's file with the learned
rules, marked ``frozen``, so that ``pcbl run LEARNED.pcbl`` follows the learned policy
(the same Action Evaluation, guesses included; :mod:`pcbl.runtime.arbiter`).

:func:`learn` raises :class:`~pcbl.cli.usage.UsageError` for a mistake in how it was
called, before it learns; a learned program that would not fit a PCBL file is one too
(a smaller ``mu`` keeps fewer rules)."""
from __future__ import annotations

import argparse
import time

from pcbl.cli.output import writable, write_text
from pcbl.cli.progress import Progress
from pcbl.cli.usage import UsageError
from pcbl.core.limits import MAX_SOURCE_BYTES
from pcbl.core.source import PCBLError
from sim2d.options import SEED, Range

FINAL_SLICES = 500
"""The summary's ``final`` figures are those of the last this-many slices of learning:
how the learner walked at the end, to compare with a frozen run of that length."""


def add_parser(sub, typed, slices: Range) -> None:
    """``pcbl learn``'s options; ``typed(range)`` is the argparse type of a range, the
    ``slices`` one of ``--slices``."""
    learn = sub.add_parser("learn", help="run a program with its learners learning and "
                           "write the learned rules as a frozen .pcbl")
    learn.add_argument("file", metavar="FILE")
    learn.add_argument("--out", required=True, metavar="LEARNED.pcbl",
                       help="where to write the learned program")
    learn.add_argument("--sim", metavar="NAME",
                       help="simulator (default: the program's `robot`, else none)")
    learn.add_argument("--slices", type=typed(slices), default=1000, metavar="N",
                       help=f"slices to learn for, {slices.describe()} (default 1000)")
    learn.add_argument("--seed", type=typed(SEED), default=0, metavar="S",
                       help=f"seed, {SEED.describe()} (default 0)")
    learn.add_argument("--option", "-o", action="append", default=[], metavar="KEY=VALUE",
                       help="simulator option (repeatable)")
    learn.add_argument("--json", action="store_true",
                       help="print one JSON summary on stdout (log lines go to stderr)")
    learn.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS,
                       help="no progress line on stderr (as `pcbl --quiet learn`)")


def learn(program, sim: str, options: dict, slices: int, seed: int, out_path: str, log,
          on_fault=None, progress: Progress | None = None):
    """Learn for ``slices`` slices (``log`` and ``on_fault`` those of the session, the
    run in the chunks of ``progress``), write ``out_path``; returns (session, summary)."""
    from pcbl import api

    progress = progress or Progress(quiet=True)
    specs = program.linked.learners
    if not specs:
        raise UsageError(f"{program.path} has no learner block to learn with")
    frozen = [s.name for s in specs if s.frozen]
    if frozen:
        raise UsageError(f"learner {', '.join(frozen)} is frozen; remove `frozen` to learn again")
    writable(out_path)
    robot = api.make_robot(program, sim, options)
    session = api.Session(program, robot, seed=seed, log=log, on_fault=on_fault)
    start = time.perf_counter()
    final = min(FINAL_SLICES, slices)
    for chunk in progress.chunks(slices - final):
        session.run(chunk)
    before = session.summary()
    for chunk in progress.chunks(final):
        session.run(chunk)
    wall = time.perf_counter() - start
    text = session.learned_program(out_path)
    size = len(text.encode("utf-8"))
    if size > MAX_SOURCE_BYTES:
        rules = sum(arb.learner.table.size for arb in session.learners.values())
        raise UsageError(f"the learned program would be {size} bytes ({rules} rules), over the "
                         f"{MAX_SOURCE_BYTES}-byte limit of a PCBL file; a smaller `mu` keeps "
                         "fewer rules")
    write_text(out_path, text)
    try:
        api.load(out_path)
    except PCBLError as exc:                  # what PCBL wrote must check
        raise RuntimeError(f"the learned program {out_path} does not check:\n"
                           f"{exc.render()}") from exc
    learners = {name: {"rules": arb.learner.table.size, "decisions": arb.decided,
                       "rules_created": arb.learner.rules_created,
                       "rules_removed": arb.learner.rules_removed}
                for name, arb in session.learners.items()}
    after = session.summary()
    figures = {k: after[k] for k in ("distance", "falls")}
    summary = {"sim": sim, "slices": session.slice, "seed": seed, "out": out_path,
               "wall_s": round(wall, 6), "learners": learners, **figures,
               "final": {"slices": final, **{k: after[k] - before[k] for k in figures}}}
    return session, summary
