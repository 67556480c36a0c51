"""Which implementation of the learners' hot loops runs.

With numba installed (optional extra ``pcbl[fast]``) the partial rule learner's rule
activation, winner search, Statistics Update (Algorithm 6.3), elimination candidates
and composition of candidate pairs (Algorithm 6.4), the evaluation tree (Algorithms
6.6-6.7, :class:`pcbl.learning.evaluation.Tree`) and Q-learning's choice and update
are compiled loops (:mod:`pcbl.learning.numba_kernels`, cached on disk after the
first compilation); without it the numpy and Python code runs.  Both give
bit-identical results: the loops keep the numpy code's order of floating-point
operations, and the winner of a combination is the same rule however it is found.

Why numba: at mu = 10,000 a learning step is some thirty numpy calls on arrays of
a few thousand rules, each paying microseconds of call overhead, and the ranking
of the active rules (a partition and a sort) that the winners need; a compiled loop
finds each distinct command's best rule in one pass and the combinations' winners
from those, without ranking (docs/performance.md, "Learning speed").

``PCBL_NUMBA=0`` in the environment, or :func:`use` (tests), selects the numpy code.
"""
from __future__ import annotations

import os
from types import ModuleType

_enabled = os.environ.get("PCBL_NUMBA", "1") != "0"
_module: ModuleType | None = None
_tried = False


def compiled() -> ModuleType | None:
    """The compiled kernels, or None when numba is missing or switched off (learners
    ask once, when they are made, and keep the answer)."""
    return loaded() if _enabled else None


def loaded() -> ModuleType | None:
    """The compiled kernels whatever the switch, or None when numba is missing."""
    global _module, _tried
    if not _tried:
        _tried = True
        try:
            from pcbl.learning import numba_kernels
        except ImportError:
            _module = None
        else:
            _module = numba_kernels
    return _module


def use(enabled: bool) -> bool:
    """Switch the compiled kernels on or off for learners created from now on;
    returns the previous setting."""
    global _enabled
    old, _enabled = _enabled, enabled
    return old


class UsesKernels:
    """A learner that calls the compiled kernels: ``_kernels`` is their module or None
    (the numpy code), bound from ``_compiled``.  It is an attribute because the hot
    path reads it several times a step; it is left out of pickles and copies (a module
    does not pickle) and bound again when one is loaded (None where numba is missing)."""

    _compiled: bool

    def _bind_kernels(self, compiled: bool) -> None:
        self._compiled = compiled
        self._kernels = loaded() if compiled else None

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("_kernels", None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_kernels(self._compiled)


def available() -> bool:
    """Whether numba can be imported (whatever the switch)."""
    return loaded() is not None
