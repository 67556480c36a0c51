"""Explicit resource limits, so hostile or runaway input gets an error, not a hang.

Each limit is checked where the resource is consumed and reported as a normal
diagnostic pointing at the place.  Documented in ``docs/language.md``.
"""
from __future__ import annotations

MAX_SOURCE_BYTES = 1_000_000
"""Largest .pcbl file the parser accepts."""
MAX_NESTING = 64
"""Deepest nesting of blocks and expressions (parentheses, calls, ifs, fors)."""
MAX_INCLUDES = 256
"""Most files one program may include, transitively."""
MAX_INSTANCES = 10_000
"""Most behavior instances after replication."""
MAX_CHANNELS = 100_000
"""Most concrete wires after replication."""
MAX_COLLECTION = 100_000
"""Largest constant collection (range, list, set, map) and most iterations of one
``for`` loop (with nesting: of its body, counted over all enclosing loops)."""
MAX_DEF_DEPTH = 32
"""Deepest chain of ``def`` calls (defs may not recurse; this bounds expansion)."""
MAX_DEF_CALLS = 10_000
"""Most ``def`` calls one call of a def may make, counting the calls its body makes
in turn (``def f(x) = g(x) + g(x)`` doubles the cost of ``g``): without it, thirty
such defs would make one slice take 2**30 calls."""
MAX_LOOP_WORK = 1_000_000
"""Most work one ``for`` loop may do in a slice: its iterations (counting enclosing
loops) times the def calls of one pass through its body, plus one per pass."""
MAX_EXPR_DEPTH = 100
"""Deepest nesting of operators, calls, indexing and literals inside one expression
(later phases walk expressions recursively; parentheses alone do not count)."""
MAX_INT_BITS = 64
"""Ints are signed 64-bit: a literal, a constant, an int kept at run time (register,
send, shared write, ``let``) or made by ``*``, ``**``, ``int``, ``floor``, ``ceil``,
``round`` outside -2**63 .. 2**63 - 1 is an error or a fault ("integer overflow"):
without it ``r = r * r`` would double a register's size every slice until memory runs
out, and ``r = r + r`` in a loop would slow down quadratically."""
MAX_VALUE_LENGTH = MAX_COLLECTION
"""At run time a string, list, map or set longer than this, when stored in a register,
sent, written to a shared register or bound with ``let``, is a fault (``s = s + s``)."""
MAX_VALUE_DEPTH = 100
"""At run time a list, map or set nested deeper than this, when stored as above, is a
fault (``r = [r]`` every slice): hashing, printing and tracing a value walk it
recursively, and a value thousands of levels deep would crash the process."""
MAX_VALUE_ELEMENTS = 10 * MAX_COLLECTION
"""At run time a list, map or set with more elements than this in all its levels,
each shared part counted where it appears, when stored as above, is a fault:
``r = [r, r]`` doubles a value's printed and hashed size every slice while its
memory grows by one pair."""
MAX_SLICES = 1_000_000
"""Most slices one command runs: ``--slices`` of ``pcbl run``, ``learn``, ``bench`` and
of the experiments (at a few thousand slices a second for Genghis, hours of work:
far past any run of the dissertation, 40,000 at most)."""
MAX_RECORDED_SLICES = 100_000
"""Most slices ``pcbl run`` keeps in memory to draw (``--plot``, ``--plot-position``)
or to check (``--scenario``: slices times seeds), a few kilobytes each."""
MAX_REPEAT = 1_000
"""Most repetitions of a measurement (``pcbl bench --repeat``, ``--repeat`` of an
experiment)."""
MAX_LEARNER_FILE_BYTES = 64_000_000
"""Largest saved learner document (``pcbl.learning.persistence.load``/``loads``),
checked before it is parsed."""
MAX_LEARNER_CELLS = 20_000_000
"""Most cells a loaded learner's tables may have: rule slots times (valid combinations
+ motors + feature words + 16) for a partial rule learner, states times valid
combinations for a Q-learner (and most random draws kept): a saved document cannot
make the loader allocate gigabytes."""
MAX_RUNS = 10_000
"""Most runs, postures or trials an experiment repeats (``pcbl experiment NAME
--runs``; the dissertation's experiments: 100 at most)."""
MAX_FOR_NESTING = 16
"""Deepest nesting of ``for`` loops in a rule: each becomes a Python loop, and Python
compiles at most 20 loops inside each other."""
MAX_RULE_DEPTH = 1000
"""Deepest nesting of one rule's compiled code, where each ``elif`` counts one level
deeper than the branch before it and each ``wait`` one state deeper (Python nests an
``elif`` inside the ``else`` before it, and its compiler recurses on that nesting).
The indented blocks of a rule's compiled code, counting the copies of the code after
an ``if`` that waits in each of its branches, nest at most MAX_NESTING deep."""
MAX_PROGRAM_NODES = 100_000
"""Largest compiled program: the statements and expression nodes of every rule and
member of every instance (a behavior's code counts once per instance, the code after
an ``if`` that waits once per branch it is copied into).  Compiling takes about 40
microseconds a node, so the largest program compiles in about four seconds (the
Genghis controller has 6,000 nodes)."""
MAX_PROGRAM_BYTES = 2 * MAX_SOURCE_BYTES
"""Most bytes of source in one program, the file checked and every file it includes
together (parsing takes a few seconds a megabyte)."""
MAX_IRRELEVANT_DETECTORS = 100
"""Most irrelevant random detectors of the gait-learning task (``pcbl experiment
gait-irrelevant --irrelevant``; Figure 6.12: 6): each slows every slice of the
learner (100: about 50 ms a slice)."""
MAX_CONST_WORK = 10 * MAX_COLLECTION
"""Most elements the constant comprehensions of one program compute in all, at check
time (each is evaluated where it stands, in every `for` site and for every instance,
by more than one pass): 200 sites of a 100,000-element comprehension took 40 s to
check.  The controllers in controllers/ compute none."""
MAX_WORKERS = 1_024
"""Most processes ``--workers`` starts for the independent jobs of an experiment or a
sweep (a process each, some tens of megabytes: more than a large machine's cores)."""
