"""Action evaluation: winner-takes-all over the active rules (sections 5.3.3, 6.2.1, 6.5.1).

Both evaluators take the active rules already sorted by decreasing relevance
(``order``: slots; ties broken by slot number, so the order is deterministic) with their
values ``q`` and per-rule guesses ``ga`` (one draw per active rule, in ``order``), and
return an :class:`Evaluation`:

* :func:`brute_force` -- the winner of every valid combination a' is the first rule of
  ``order`` in accordance with a' (= argmax relevance over AC(a')); vectorised with
  numpy over a (rules x combinations) boolean accordance matrix (or, for a space of
  one motor, over the rules' motor values: :func:`first_by_value`);
* :func:`tree` -- Algorithms 6.6-6.7: rules are inserted from the most to the least
  relevant into a tree that splits the combinations by motor value, until every node
  is closed.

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

import numpy as np

from .actions import ActionSpace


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
    if acc.shape[0] == 0 or not acc.any(axis=0).all():
        raise ValueError("some combination has no active rule in accordance (is w∅ present?)")
    winners = acc.argmax(axis=0)
    return from_winners(winners, q[winners], ga[winners])


def first_accordant(acc: np.ndarray) -> np.ndarray:
    """For every combination, the first row of ``acc`` in accordance with it, or -1."""
    winners = acc.argmax(axis=0)
    if len(acc):
        winners[~acc[winners, np.arange(acc.shape[1])]] = -1
    else:
        winners[:] = -1
    return winners


def first_by_value(values: np.ndarray, combination_values: np.ndarray) -> np.ndarray:
    """:func:`first_accordant` for a space of one motor, without the accordance matrix:
    ``values`` is the value each sorted rule gives the motor (-1: none, as w∅), and
    ``combination_values`` the motor value of each valid combination."""
    uniq, first = np.unique(values, return_index=True)
    by_value = np.full(int(combination_values.max()) + 2, -1, dtype=np.int64)
    keep = (uniq >= 0) & (uniq < len(by_value) - 1)
    by_value[uniq[keep]] = first[keep]
    winners = by_value[combination_values]
    if len(uniq) and uniq[0] == -1:          # a rule with an empty command wins where it is first
        any_value = first[0]
        winners = np.where((winners < 0) | (winners > any_value), any_value, winners)
    return winners


def from_winners(winners: np.ndarray, values: np.ndarray, guesses: np.ndarray) -> Evaluation:
    """The evaluation given the winner (position in the sorted rules) of every
    combination and that winner's q (``values``) and guess (``guesses``), per combination."""
    top = guesses.max()
    best = int(winners[guesses == top].min())
    return Evaluation(float(values.max()), float(top), best, np.flatnonzero(winners == best), winners,
                      values, guesses)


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
    partial command fixed on the path from the root (motor -> value), ``mask`` the
    bitmask of valid combinations classified under the node and ``open`` the part of it
    still under open nodes (so that subtrees with nothing left to decide are skipped).
    """

    __slots__ = ("command", "guess", "mask", "motor", "open", "rule", "subtrees", "value")

    def __init__(self, command: dict[int, int], mask: int):
        self.command, self.mask, self.open = command, mask, mask
        self.motor: int | None = None
        self.subtrees: list[Node] = []
        self.rule: int | None = None
        self.value = self.guess = 0.0


class Tree:
    """Algorithms 6.6 and 6.7 over the valid combinations of ``space``."""

    def __init__(self, space: ActionSpace):
        self.space = space
        combos = space.combinations
        # value_masks[m][v]: bitmask of valid combinations giving motor m value v
        self.value_masks = [[sum(1 << int(k) for k in np.flatnonzero(combos[:, m] == v))
                             for v in range(len(mo.values))] for m, mo in enumerate(space.motors)]
        self.all_mask = (1 << space.n_combinations) - 1

    def evaluate(self, commands: np.ndarray, q: np.ndarray, ga: np.ndarray,
                 prefix: bool = False) -> Evaluation | None:
        """``commands``: the (sorted) active rules' command rows (-1 = motor free).

        ``prefix``: the rules are only the first ones of the ranking; None when some
        node is still open after them (the caller takes a longer prefix)."""
        self.root = root = Node({}, self.all_mask)
        self.value, self.guess, self.best = -np.inf, -np.inf, -1
        self.leaves: list[Node] = []
        self.rules_used = 0
        for pos in range(len(commands)):          # Algorithm 6.6
            self.rules_used = pos + 1
            cow = {m: int(v) for m, v in enumerate(commands[pos]) if v >= 0}
            accord = self.all_mask
            for m, v in cow.items():
                accord &= self.value_masks[m][v]
            self._include(root, cow, accord, pos, float(q[pos]), float(ga[pos]))
            if root.open == 0:                    # every node closed: stop early
                break
        if root.open and prefix:
            return None
        if root.open:
            raise ValueError("some combination has no active rule in accordance (is w∅ present?)")
        winners = np.empty(self.space.n_combinations, dtype=np.int64)
        cand = 0
        for leaf in self.leaves:
            winners[_bits(leaf.mask)] = leaf.rule
            if leaf.rule == self.best:
                cand |= leaf.mask
        return Evaluation(float(self.value), float(self.guess), int(self.best),
                          np.array(_bits(cand), dtype=np.int64), winners, q[winners], ga[winners])

    def _include(self, n: Node, cow: dict[int, int], accord: int, pos: int, qw: float, gw: float) -> int:
        """Algorithm 6.7 (Include Rule); returns the combinations it turned into leaves.

        ``accord`` is the bitmask of the combinations in accordance with the rule: a
        subtree whose open combinations are all outside it holds no compatible open node."""
        if not n.open & accord:
            return 0
        if n.motor is not None:                   # closed node: compatible subtrees
            v = cow.get(n.motor)
            if v is not None:
                closed = self._include(n.subtrees[v], cow, accord, pos, qw, gw)
            else:
                closed = 0
                for sub in n.subtrees:
                    closed |= self._include(sub, cow, accord, pos, qw, gw)
            n.open &= ~closed
            return closed
        rest = [m for m in cow if m not in n.command]
        if rest:                                  # open node: extend it
            m = min(rest)
            n.motor = m
            n.subtrees = [Node({**n.command, m: v}, n.mask & vmask)
                          for v, vmask in enumerate(self.value_masks[m])]
            return self._include(n, cow, accord, pos, qw, gw)
        n.rule, n.value, n.guess = pos, qw, gw    # transform into a leaf
        n.open = 0
        self.leaves.append(n)
        if gw > self.guess:
            self.guess, self.best = gw, pos
        self.value = max(self.value, qw)
        return n.mask


def _bits(mask: int) -> np.ndarray:
    """Indices of the set bits of ``mask``, ascending.  Unpacked by numpy: a Python loop
    over the bits costs O(n_c^2 / 64) per leaf and made the tree slower than brute force."""
    raw = np.frombuffer(mask.to_bytes((mask.bit_length() + 7) // 8, "little"), dtype=np.uint8)
    return np.flatnonzero(np.unpackbits(raw, bitorder="little"))
