"""Action evaluation: winner-takes-all over the active rules (sections 5.3.3, 6.2.1, 6.5.1).

Both evaluators take the active rules already sorted by decreasing relevance
(``order``: slots; ties broken by slot number, so the order is deterministic) with their
values ``q`` and per-rule guesses ``ga`` (one draw per active rule, in ``order``), and
return an :class:`Evaluation`:

* :func:`brute_force` -- the winner of every valid combination a' is the first rule of
  ``order`` in accordance with a' (= argmax relevance over AC(a')); vectorised with
  numpy over a (rules x combinations) boolean accordance matrix (a space of one
  motor needs no ranking: ``PartialRuleLearner._winners``);
* :class:`Tree` -- Algorithms 6.6-6.7: rules are inserted from the most to the least
  relevant into a tree that splits the combinations by motor value, until every node
  is closed.  It yields v, the best guess and the best leaf's combinations; the
  per-combination arrays of its :class:`Evaluation` are unpacked from the leaves only
  when read.

Given the same per-rule guesses they agree exactly, because a combination lands in the
leaf of the first rule of ``order`` in accordance with it in both.  The guess of a
combination is the guess of its winner; the goodness v of the situation is the largest
q over the winners (Algorithm 6.3, computed "in parallel" by Algorithm 6.7); the best
rule is the winner with the largest guess (first in ``order`` on ties, as the strict
``>`` of Algorithm 6.7), and the candidates are all valid combinations won by that
rule.  The learner's brute-force path draws one guess per *combination* instead, as
Algorithm 6.2 does (:func:`per_combination`); the tree keeps Algorithm 6.6's one guess
per *rule*.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from pcbl.learning import kernels
from pcbl.learning.actions import ActionSpace


@dataclass
class Evaluation:
    """The outcome of one action evaluation."""

    value: float
    """v: the goodness of the situation, max over combinations of q_winner."""
    guess: float
    """The largest guess."""
    best: int
    """Position in ``order`` of the winner rule with the largest guess."""
    candidates: np.ndarray
    """Indices of the valid combinations won by the best rule (one is executed)."""
    winners: np.ndarray
    """Position in ``order`` of the winner of every valid combination."""
    values: np.ndarray
    """q of the winner of every valid combination."""
    guesses: np.ndarray
    """Guess of the winner of every valid combination."""


class RuleEvaluation(Evaluation):
    """An :class:`Evaluation` with one guess per rule (Algorithm 6.6; brute force given
    the same guesses): the per-combination ``values`` and ``guesses`` are the winners'
    q and guess, gathered only when read.  The learner reads v, the guess and the
    candidates, which are found among the winner rules without them."""

    def __init__(self, value: float, guess: float, best: int, candidates: np.ndarray,
                 q: np.ndarray, ga: np.ndarray, winners: np.ndarray | None = None):
        self.value, self.guess, self.best, self.candidates = value, guess, best, candidates
        self._q, self._ga = q, ga
        if winners is not None:
            self.winners = winners

    @cached_property
    def values(self) -> np.ndarray:
        return self._q[self.winners]

    @cached_property
    def guesses(self) -> np.ndarray:
        return self._ga[self.winners]


class SlotEvaluation(Evaluation):
    """An :class:`Evaluation` of Algorithm 6.2 (one guess per combination) whose
    winners are known by slot (``won``, one per combination): their positions in the
    ranking of the active rules ``ac`` (``winners``, ``best``) are counted only when
    read, from the relevances ``rho`` the active rules had at the evaluation (the
    learner reads v, the guess and the candidates)."""

    def __init__(self, value: float, guess: float, candidates: np.ndarray, values: np.ndarray,
                 guesses: np.ndarray, won: np.ndarray, ac: np.ndarray, rho: np.ndarray):
        self.value, self.guess, self.candidates = value, guess, candidates
        self.values, self.guesses = values, guesses
        self._won, self._ac, self._rho = won, ac, rho

    @cached_property
    def winners(self) -> np.ndarray:
        slots, which = np.unique(self._won, return_inverse=True)
        r = self._rho[np.searchsorted(self._ac, slots)]          # ac is by slot
        before = ((self._rho[None, :] > r[:, None])
                  | ((self._rho[None, :] == r[:, None]) & (self._ac[None, :] < slots[:, None]))).sum(axis=1)
        return before[which]

    @cached_property
    def best(self) -> int:
        return int(self.winners[self.candidates[0]])


class TreeEvaluation(RuleEvaluation):
    """The tree's evaluation; the winners are unpacked from its leaves only when read:
    Algorithm 6.6 itself yields v, the guess and a (the best leaf), section 6.5.1."""

    def __init__(self, value: float, guess: float, best: int, candidates: np.ndarray,
                 q: np.ndarray, ga: np.ndarray, leaves: list[Node], n_combinations: int):
        super().__init__(value, guess, best, candidates, q, ga)
        self._leaves, self._n = leaves, n_combinations

    @cached_property
    def winners(self) -> np.ndarray:
        nbytes = (self._n + 7) // 8
        raw = np.frombuffer(b"".join(leaf.mask.to_bytes(nbytes, "little") for leaf in self._leaves),
                            dtype=np.uint8).reshape(len(self._leaves), nbytes)
        bits = np.unpackbits(raw, axis=1, count=self._n, bitorder="little")
        return np.array([leaf.rule for leaf in self._leaves], dtype=np.int64)[bits.argmax(axis=0)]


def rank(slots: np.ndarray, relevance: np.ndarray) -> np.ndarray:
    """Positions that sort ``slots`` by decreasing relevance, ties by slot."""
    return np.lexsort((slots, -relevance))


def rank_prefix(slots: np.ndarray, relevance: np.ndarray, k: int) -> np.ndarray:
    """The first (at least ``k``, all on ties) positions of :func:`rank`, in order.

    ``np.argpartition`` finds the k-th largest relevance in linear time; every rule at
    least that relevant is then sorted exactly, so the prefix equals ``rank(...)[:len]``."""
    n = len(slots)
    if k >= n:
        return rank(slots, relevance)
    kth = np.partition(relevance, n - k)[n - k]
    sel = np.flatnonzero(relevance >= kth)
    return sel[np.lexsort((slots[sel], -relevance[sel]))]


def brute_force(acc: np.ndarray, q: np.ndarray, ga: np.ndarray) -> Evaluation:
    """Winner-takes-all for every combination at once.

    ``acc`` is the accordance matrix of the sorted active rules (rules x combinations),
    ``q``/``ga`` their values and guesses in the same order.
    """
    winners = first_accordant(acc)
    if (winners < 0).any():
        raise ValueError("some combination has no active rule in accordance (is w∅ present?)")
    return from_winners(winners, q, ga)


def first_accordant(acc: np.ndarray) -> np.ndarray:
    """For every combination, the first row of ``acc`` in accordance with it, or -1.

    Brute force (section 6.5.1: every combination against every rule, O(n_r n_c)).
    From a few hundred combinations on, the first row of a column is found as n minus
    the largest of (n - row) over the rows in accordance, a row-by-row multiply and
    maximum that numpy runs in SIMD; ``acc.argmax(axis=0)`` copies the matrix
    transposed first (6x as long at 4608 combinations) but has less overhead for a
    few columns.  Both give the same rows."""
    n, nc = acc.shape
    if n == 0:
        return np.full(nc, -1, dtype=np.int64)
    if nc < _FEW_COMBINATIONS:
        winners = acc.argmax(axis=0)
        winners[~acc[winners, np.arange(nc)]] = -1
        return winners
    dtype = np.uint8 if n < 1 << 8 else np.uint16 if n < 1 << 16 else np.uint32
    top = (acc.view(np.uint8) * np.arange(n, 0, -1, dtype=dtype)[:, None]).max(axis=0)
    winners = n - top.astype(np.int64)
    winners[top == 0] = -1
    return winners


_FEW_COMBINATIONS = 256
"""Below this many combinations :func:`first_accordant` uses ``argmax`` (measured
crossover: 144-576 combinations for 16-240 rules)."""


def from_winners(winners: np.ndarray, q: np.ndarray, ga: np.ndarray) -> Evaluation:
    """The evaluation given the winner (position in the sorted rules) of every
    combination and the sorted rules' values ``q`` and guesses ``ga`` (one per rule)."""
    won = np.zeros(len(q), dtype=bool)
    won[winners] = True
    g = np.where(won, ga, -np.inf)
    best = int(np.argmax(g))                  # the first on ties: the strict > of Algorithm 6.7
    return RuleEvaluation(float(q[won].max()), float(g[best]), best, np.flatnonzero(winners == best),
                          q, ga, winners)


def per_combination(winners: np.ndarray, values: np.ndarray, guesses: np.ndarray) -> Evaluation:
    """The evaluation of Algorithm 6.2: ``guesses`` holds one guess per combination
    (each drawn from its winner's interval); the candidates are the combinations with
    the largest guess (arg max; more than one only on exact ties)."""
    top = guesses.max()
    cand = np.flatnonzero(guesses == top)
    return Evaluation(float(values.max()), float(top), int(winners[cand[0]]), cand, winners, values, guesses)


class Node:
    """A node of the evaluation tree (section 6.5.1).

    Internal nodes have a ``motor`` and one subtree per value; open nodes have
    ``motor is None`` and no subtrees; leaves have ``rule`` set.  ``command`` is the
    partial command fixed on the path from the root ((motor, value) pairs, root first),
    ``fixed`` the bitmask of its motors, ``mask`` the bitmask of valid combinations
    classified under the node and ``open`` the part of it still under open nodes (so
    that subtrees with nothing left to decide are skipped).  Masks are Python integers:
    one AND tests a whole subtree, where a per-node numpy call would cost more than the
    node's work (section 6.5.1 counts the cost in nodes visited).
    """

    __slots__ = ("command", "fixed", "guess", "mask", "motor", "open", "rule", "subtrees", "value")

    def __init__(self, command: tuple[tuple[int, int], ...], fixed: int, mask: int):
        self.command, self.fixed, self.mask, self.open = command, fixed, mask, mask
        self.motor: int | None = None
        self.subtrees: list[Node] = []
        self.rule: int | None = None
        self.value = self.guess = 0.0


class Tree(kernels.UsesKernels):
    """Algorithms 6.6 and 6.7 over the valid combinations of ``space``.

    With the compiled kernels (``compiled``: None = when :mod:`pcbl.learning.kernels`
    has them) the tree is built by ``numba_kernels.tree_evaluate`` on arrays and gives
    the same evaluation; the nodes (``root``, ``leaves``) are kept only by this Python
    code, the reference."""

    def __init__(self, space: ActionSpace, compiled: bool | None = None):
        self.space = space
        combos = space.combinations
        # value_masks[m][v]: bitmask of valid combinations giving motor m value v
        self.value_masks = [[_mask(combos[:, m] == v) for v in range(len(mo.values))]
                            for m, mo in enumerate(space.motors)]
        self.all_mask = (1 << space.n_combinations) - 1
        self._rules: dict[bytes, tuple[list[int], int, int]] = {}
        module = kernels.compiled() if compiled is None else kernels.loaded() if compiled else None
        self._bind_kernels(module is not None)
        if self._compiled:                        # the same masks as words, for the kernel
            nw, nv = (space.n_combinations + 63) // 64, max(len(mo.values) for mo in space.motors)
            self._value_words = np.zeros((space.n_motors, nv, nw), dtype=np.uint64)
            for m, masks in enumerate(self.value_masks):
                for v, mask in enumerate(masks):
                    self._value_words[m, v] = _words(mask, nw)
            self._n_values = np.array([len(mo.values) for mo in space.motors], dtype=np.int64)
            self._all_words = _words(self.all_mask, nw)
        self.leaf_count = 0

    def _rule(self, key: bytes, row: np.ndarray) -> tuple[list[int], int, int]:
        """A command's values per motor, the bitmask of its motors and the bitmask of the
        combinations in accordance with it (cached by the command row's bytes: rules
        share commands)."""
        values = row.tolist()
        accord, motors = self.all_mask, 0
        for m, v in enumerate(values):
            if v >= 0:
                accord &= self.value_masks[m][v]
                motors |= 1 << m
        if len(self._rules) >= _CACHE:
            self._rules.clear()
        self._rules[key] = hit = (values, motors, accord)
        return hit

    def evaluate(self, commands: np.ndarray, q: np.ndarray, ga: np.ndarray,
                 prefix: bool = False, rows: np.ndarray | None = None) -> Evaluation | None:
        """``commands``: the (sorted) active rules' command rows (-1 = motor free) or,
        with ``rows``, a table of command rows and the (sorted) active rules' rows in
        it: only the rows of the rules the tree reaches are read (Algorithm 6.6 stops
        once every node is closed, usually within the first few dozen rules).

        ``prefix``: the rules are only the first ones of the ranking; None when some
        node is still open after them (the caller takes a longer prefix)."""
        if self._kernels is not None:
            return self._compiled_evaluate(commands, q, ga, prefix, rows)
        self.root = root = Node((), 0, self.all_mask)
        self.value, self.guess, self.best, self.cand = -np.inf, -np.inf, -1, 0
        self.leaves: list[Node] = []
        self.rules_used = 0
        rules, width = self._rules, commands.shape[1] * commands.itemsize
        n = len(commands) if rows is None else len(rows)
        for start in range(0, n, _CHUNK):                # Algorithm 6.6
            chunk = commands[start:start + _CHUNK] if rows is None else commands[rows[start:start + _CHUNK]]
            raw = chunk.tobytes()
            for pos in range(start, start + len(raw) // width):
                key = raw[(pos - start) * width:(pos - start + 1) * width]
                row, motors, accord = rules.get(key) or self._rule(key, chunk[pos - start])
                if root.open & accord:
                    self._include(root, row, motors, accord, pos, float(q[pos]), float(ga[pos]))
                    if not root.open:             # every node closed: stop early
                        self.rules_used, self.leaf_count = pos + 1, len(self.leaves)
                        return TreeEvaluation(float(self.value), float(self.guess), self.best, _bits(self.cand),
                                              q, ga, self.leaves, self.space.n_combinations)
        self.rules_used, self.leaf_count = n, len(self.leaves)
        if prefix:
            return None
        raise ValueError("some combination has no active rule in accordance (is w∅ present?)")

    def _compiled_evaluate(self, commands: np.ndarray, q: np.ndarray, ga: np.ndarray, prefix: bool,
                           rows: np.ndarray | None) -> Evaluation | None:
        rows = np.arange(len(commands)) if rows is None else rows
        closed, value, guess, best, cand, winners, self.rules_used, self.leaf_count = self._kernels.tree_evaluate(
            commands, rows, np.asarray(q, dtype=np.float64), np.asarray(ga, dtype=np.float64),
            self._value_words, self._n_values, self._all_words, self.space.n_combinations)
        if closed:
            return RuleEvaluation(float(value), float(guess), int(best), cand, q, ga, winners)
        if prefix:
            return None
        raise ValueError("some combination has no active rule in accordance (is w∅ present?)")

    def _include(self, n: Node, row: list[int], motors: int, accord: int, pos: int,
                 qw: float, gw: float) -> int:
        """Algorithm 6.7 (Include Rule) for a node with open combinations in accordance
        with the rule; returns the combinations it turned into leaves.

        ``row`` is the rule's command (value per motor, -1 = free), ``motors`` the
        bitmask of its motors and ``accord`` the bitmask of the combinations in accordance
        with it: a subtree whose open combinations are all outside it holds no compatible
        open node, so it is not entered.  Below a node on a motor of the rule the one
        compatible subtree holds all of the node's open combinations in accordance, so
        the descent there is a loop (``path``) rather than a call."""
        path = []
        while True:
            if n.motor is None:
                rest = motors & ~n.fixed
                if not rest:                      # transform into a leaf
                    n.rule, n.value, n.guess = pos, qw, gw
                    n.open = 0
                    self.leaves.append(n)
                    if gw > self.guess:           # the strict > of Algorithm 6.7
                        self.guess, self.best, self.cand = gw, pos, n.mask
                    elif pos == self.best:        # another leaf of the best rule
                        self.cand |= n.mask
                    self.value = max(self.value, qw)
                    closed = n.mask
                    break
                m = (rest & -rest).bit_length() - 1   # open node: extend it by its first motor
                n.motor = m
                fixed = n.fixed | 1 << m
                n.subtrees = [Node(n.command + ((m, v),), fixed, n.mask & vmask)
                              for v, vmask in enumerate(self.value_masks[m])]
            v = row[n.motor]                      # closed node: compatible subtrees
            if v >= 0:
                path.append(n)
                n = n.subtrees[v]
                continue
            closed = 0
            for sub in n.subtrees:
                if sub.open & accord:
                    closed |= self._include(sub, row, motors, accord, pos, qw, gw)
            n.open ^= closed                      # closed is a part of n.open
            break
        for p in path:
            p.open ^= closed
        return closed


_CHUNK = 32
"""Rules whose command rows are read at once (the tree usually closes within them)."""

_CACHE = 4096
"""Commands whose masks a tree keeps at most (a mask takes 576 bytes at 4608
combinations); when full it starts again from none."""


def _words(mask: int, n: int) -> np.ndarray:
    """The bitmask ``mask`` as ``n`` 64-bit words, bit k in word k // 64."""
    return np.frombuffer(mask.to_bytes(8 * n, "little"), dtype="<u8").astype(np.uint64)


def _mask(flags: np.ndarray) -> int:
    """The bitmask (bit k = ``flags[k]``) of a boolean array."""
    return int.from_bytes(np.packbits(flags, bitorder="little").tobytes(), "little")


def _bits(mask: int) -> np.ndarray:
    """Indices of the set bits of ``mask``, ascending.  Unpacked by numpy: a Python loop
    over the bits costs O(n_c^2 / 64) per leaf and made the tree slower than brute force."""
    raw = np.frombuffer(mask.to_bytes((mask.bit_length() + 7) // 8, "little"), dtype=np.uint8)
    return np.unpackbits(raw, bitorder="little").view(bool).nonzero()[0]
