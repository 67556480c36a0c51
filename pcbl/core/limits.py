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
"""At run time an integer result of ``*`` or ``**`` wider than this is a fault
("integer overflow"): without it ``r = r * r`` would double a register's size every
slice until memory runs out (``+`` and ``-`` add at most a bit per operation)."""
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
