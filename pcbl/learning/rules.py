"""Partial views, partial commands, partial rules, their composition, and the
controller's rule table with the statistics q, e, i (sections 5.3.1, 6.2, 6.2.3).

The value types (:class:`PartialView`, :class:`PartialCommand`, :class:`PartialRule`) are
small frozen dataclasses for building and reading rules.  The learner keeps its
controller C in a :class:`RuleTable`: one row ("slot") per rule, struct-of-arrays numpy
storage, so that the set of active rules is one vectorised expression over all rows:

* ``pos[s]`` / ``neg[s]``: uint64 bit masks of the detectors that must be on / off;
  rule ``s`` is active for packed observation ``o`` iff ``pos & ~o == 0`` and
  ``neg & o == 0`` (in every word);
* ``cmd[s, m]``: the value the partial command gives motor ``m``, or -1;
* :meth:`RuleTable.accordance`: whether a rule's partial command is in accordance with
  each valid combination ``k``, read from its command's row (below);
* ``cmd_id[s]``: the number of the rule's distinct command (commands are numbered as
  they first appear and never forgotten); ``command_acc[c, k]``: whether command ``c`` is
  in accordance with combination ``k`` (computed when the command first appears), and
  ``command_mask[c]`` holds the same as bits (bit k of word k // 64: combination k; the
  compiled evaluation finds the winners per command, :mod:`pcbl.learning.kernels`);
* ``q``, ``e``, ``i``: the statistics, with ``c`` (confidence) and ``rho`` (relevance)
  cached from them by the learner; ``creation_error`` (inf for initial rules);
  ``parent1``/``parent2`` (slots, -1 for initial rules); ``children`` (how many live
  rules were composed from this one: such a rule is protected from elimination);
* ``ids``: a stable id per occupant, -1 for a free slot.  Freed slots are reused, so
  a stored slot list (AC, AC_ant) is validated against the removals since it was
  taken: ``removed_at[s]`` is the count of removals (``removals``) at the last
  removal of slot ``s``, and :meth:`RuleTable.still_in` keeps the slots not removed since.

Slot 0 always holds the empty rule w∅ = (TRUE_v, TRUE_c).
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from pcbl.learning.actions import ActionSpace, ElementaryAction
from pcbl.learning.features import FeatureDetectors, Literal


@dataclass(frozen=True)
class PartialView:
    """v(fd_i1, ..., fd_ik): a conjunction of detector literals; empty = TRUE_v."""

    literals: frozenset[Literal] = frozenset()

    @classmethod
    def of(cls, features: FeatureDetectors, *texts: str) -> PartialView:
        return cls(frozenset(features.literal(t) for t in texts))

    @property
    def order(self) -> int:
        return len(self.literals)

    def contradictory(self) -> bool:
        """True when it holds a detector and its negation (it can never be observed)."""
        return any(lit.negated() in self.literals for lit in self.literals)

    def observed(self, observation: np.ndarray) -> bool:
        return all(bool(observation[lit.index]) == lit.positive for lit in self.literals)

    def __or__(self, other: PartialView) -> PartialView:
        return PartialView(self.literals | other.literals)

    def describe(self, features: FeatureDetectors) -> str:
        if not self.literals:
            return "TRUEv"
        lits = sorted(self.literals, key=lambda l: (l.index, not l.positive))
        return "v(" + ", ".join(features.literal_name(l) for l in lits) + ")"


@dataclass(frozen=True)
class PartialCommand:
    """c(ea_i1, ..., ea_ik): elementary actions on distinct motors; empty = TRUE_c."""

    actions: frozenset[ElementaryAction] = frozenset()

    @classmethod
    def of(cls, space: ActionSpace, **values: str) -> PartialCommand:
        return cls(frozenset(space.action(m, v) for m, v in values.items()))

    @property
    def order(self) -> int:
        return len(self.actions)

    def incompatible(self) -> bool:
        """True when two of its actions drive the same motor (never executable)."""
        motors = [a.motor for a in self.actions]
        return len(set(motors)) != len(motors)

    def in_accordance(self, combination) -> bool:
        """c ⊆ a: executing combination ``a`` implies executing c (section 5.3.1)."""
        return all(int(combination[a.motor]) == a.value for a in self.actions)

    def __or__(self, other: PartialCommand) -> PartialCommand:
        return PartialCommand(self.actions | other.actions)

    def describe(self, space: ActionSpace) -> str:
        if not self.actions:
            return "TRUEc"
        acts = sorted(self.actions, key=lambda a: a.motor)
        return "c(" + ", ".join(space.action_name(a) for a in acts) + ")"


@dataclass(frozen=True)
class PartialRule:
    """w = (v, c) with statistics q_w, e_w, i_w (section 6.2).

    Hand-written rules carry the statistics the user gives them.
    """

    view: PartialView = PartialView()
    command: PartialCommand = PartialCommand()
    q: float = 0.0
    e: float = 0.0
    i: int = 0

    @property
    def order(self) -> int:
        return self.view.order + self.command.order

    def compose(self, other: PartialRule) -> PartialRule | None:
        """w1 ⊕ w2: union of the views and of the commands (section 6.2.3), or None
        when the result could never be used (contradictory view or incompatible command)."""
        view, command = self.view | other.view, self.command | other.command
        if view.contradictory() or command.incompatible():
            return None
        return PartialRule(view, command)

    def used(self, observation: np.ndarray, combination) -> bool:
        return self.view.observed(observation) and self.command.in_accordance(combination)

    def describe(self, features: FeatureDetectors, space: ActionSpace) -> str:
        return f"({self.view.describe(features)}, {self.command.describe(space)})"


EMPTY_RULE = PartialRule()


class RuleTable:
    """The controller C as numpy arrays (see the module docstring)."""

    def __init__(self, features: FeatureDetectors, space: ActionSpace, capacity: int):
        self.features, self.space = features, space
        self.words = features.words
        n, nm, nc = capacity, space.n_motors, space.n_combinations
        self.pos = np.zeros((n, self.words), dtype=np.uint64)
        self.neg = np.zeros((n, self.words), dtype=np.uint64)
        self.cmd = np.full((n, nm), -1, dtype=np.int64)
        self.q = np.zeros(n)
        self.e = np.zeros(n)
        self.i = np.zeros(n, dtype=np.int64)
        self.c = np.zeros(n)              # cache: confidence_function(i), kept by the learner
        self.rho = np.zeros(n)            # cache: relevance c / (1 + e), kept by the learner
        self.creation_error = np.full(n, np.inf)
        self.parent1 = np.full(n, -1, dtype=np.int64)
        self.parent2 = np.full(n, -1, dtype=np.int64)
        self.children = np.zeros(n, dtype=np.int64)
        self.ids = np.full(n, -1, dtype=np.int64)
        self.cmd_id = np.full(n, -1, dtype=np.int64)
        self._commands: dict[bytes, int] = {}
        self.command_acc = np.zeros((16, nc), dtype=bool)   # rows: acc of each command number
        self.command_mask = np.zeros((16, (nc + 63) // 64), dtype=np.uint64)
        self.next_id = 0
        self.size = 0                     # number of live rules, ‖C‖
        self.top = 0                      # slots [0, top) have been used
        self.free: list[int] = []         # freed slots, reused last-freed first
        self.keys: dict[bytes, int] = {}  # syntactic key -> slot
        self.removals = 0                 # bumped by remove(): stored slot lists may be stale
        self.removed_at = np.zeros(n, dtype=np.int64)
        # detector k and its negation both required: a view no observation satisfies
        self._never = features.mask() if len(features) else np.full(self.words, 0, dtype=np.uint64)

    @property
    def capacity(self) -> int:
        return len(self.q)

    # -- encoding -------------------------------------------------------------------
    def encode(self, rule: PartialRule) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pos words, neg words, command row) of a rule value."""
        pos = np.zeros(self.words, dtype=np.uint64)
        neg = np.zeros(self.words, dtype=np.uint64)
        for lit in rule.view.literals:
            target = pos if lit.positive else neg
            target[lit.index // 64] |= np.uint64(1 << (lit.index % 64))
        cmd = np.full(self.space.n_motors, -1, dtype=np.int64)
        for a in rule.command.actions:
            cmd[a.motor] = a.value
        return pos, neg, cmd

    @staticmethod
    def key(pos: np.ndarray, neg: np.ndarray, cmd: np.ndarray) -> bytes:
        """Syntactic identity of a rule: same detectors, negations and actions."""
        return pos.tobytes() + neg.tobytes() + cmd.astype(np.int16).tobytes()

    def key_of(self, rule: PartialRule) -> bytes:
        return self.key(*self.encode(rule))

    def _key_at(self, slot: int) -> bytes:
        return self.key(self.pos[slot], self.neg[slot], self.cmd[slot])

    def rule(self, slot: int) -> PartialRule:
        """The rule in ``slot`` as a value (with its statistics)."""
        lits = set()
        for k in range(len(self.features)):
            w, b = divmod(k, 64)
            if int(self.pos[slot, w]) >> b & 1:
                lits.add(Literal(k, True))
            if int(self.neg[slot, w]) >> b & 1:
                lits.add(Literal(k, False))
        acts = {ElementaryAction(m, int(v)) for m, v in enumerate(self.cmd[slot]) if v >= 0}
        return PartialRule(PartialView(frozenset(lits)), PartialCommand(frozenset(acts)),
                           float(self.q[slot]), float(self.e[slot]), int(self.i[slot]))

    def slot_of(self, rule: PartialRule) -> int | None:
        return self.keys.get(self.key_of(rule))

    def live_slots(self) -> np.ndarray:
        return np.flatnonzero(self.ids >= 0)

    def parents(self, slot: int) -> tuple[int, int]:
        return int(self.parent1[slot]), int(self.parent2[slot])

    # -- insertion and removal ---------------------------------------------------------
    def insert(self, rule: PartialRule, creation_error: float = np.inf,
               parents: tuple[int, int] = (-1, -1)) -> int:
        """Add ``rule`` (must not be a syntactic duplicate) and return its slot."""
        if rule.view.contradictory() or rule.command.incompatible():
            raise ValueError("a partial rule needs a consistent view and compatible command")
        pos, neg, cmd = self.encode(rule)
        return self.insert_encoded(pos, neg, cmd, rule.q, rule.e, rule.i, creation_error, parents)

    def insert_encoded(self, pos, neg, cmd, q: float = 0.0, e: float = 0.0, i: int = 0,
                       creation_error: float = np.inf, parents: tuple[int, int] = (-1, -1),
                       key: bytes | None = None) -> int:
        key = self.key(pos, neg, cmd) if key is None else key
        if key in self.keys:
            raise ValueError("syntactic duplicate of an existing rule")
        if self.free:
            slot = self.free.pop()
        else:
            if self.top == self.capacity:
                self._grow()
            slot = self.top
            self.top += 1
        self.pos[slot], self.neg[slot], self.cmd[slot] = pos, neg, cmd
        self.index_command(slot)
        self.q[slot], self.e[slot], self.i[slot] = q, e, i
        self.c[slot] = self.rho[slot] = 0.0
        self.creation_error[slot] = creation_error
        self.parent1[slot], self.parent2[slot] = parents
        self.children[slot] = 0
        for p in parents:
            if p >= 0:
                self.children[p] += 1
        self.ids[slot] = self.next_id
        self.next_id += 1
        self.keys[key] = slot
        self.size += 1
        return slot

    def index_command(self, slot: int) -> None:
        """Set ``cmd_id`` of ``slot`` from its command row, numbering a new command and
        computing its accordance with every combination."""
        c = self.cmd[slot]
        key = c.tobytes()
        number = self._commands.get(key)
        if number is None:
            number = self._commands[key] = len(self._commands)
            acc = np.all((c < 0) | (self.space.combinations == c), axis=1)
            if number == len(self.command_acc):
                self.command_acc = np.concatenate([self.command_acc, np.zeros_like(self.command_acc)])
                self.command_mask = np.concatenate([self.command_mask, np.zeros_like(self.command_mask)])
            self.command_acc[number] = acc
            raw = np.zeros(8 * self.command_mask.shape[1], dtype=np.uint8)
            raw[:(len(acc) + 7) // 8] = np.packbits(acc, bitorder="little")
            self.command_mask[number] = raw.view("<u8")
        self.cmd_id[slot] = number

    def accordance(self, slots: np.ndarray, combination: int | None = None) -> np.ndarray:
        """(slots x combinations): whether each live rule's command is in accordance with
        each valid combination (its command's row of ``command_acc``); with
        ``combination``, with that one only (a vector over ``slots``)."""
        if combination is None:
            return self.command_acc[self.cmd_id[slots]]
        return self.command_acc[self.cmd_id[slots], combination]

    def still_in(self, slots: np.ndarray, version: int) -> np.ndarray:
        """``slots`` (taken when ``removals`` was ``version``) less those removed since."""
        return slots if version == self.removals else slots[self.removed_at[slots] <= version]

    def command_masks(self) -> np.ndarray:
        """``command_mask`` of the commands numbered so far."""
        return self.command_mask[:len(self._commands)]

    def remove(self, slots: Iterable[int]) -> None:
        """Remove rules; w∅ (slot 0) and parents of live rules are protected."""
        for slot in slots:
            slot = int(slot)
            if slot == 0 or self.ids[slot] < 0 or self.children[slot] > 0:
                raise ValueError(f"slot {slot} cannot be removed")
            del self.keys[self._key_at(slot)]
            for p in (self.parent1[slot], self.parent2[slot]):
                if p >= 0:
                    self.children[p] -= 1
            self.ids[slot] = -1
            self.parent1[slot] = self.parent2[slot] = -1
            self.pos[slot] = self.neg[slot] = self._never    # a free slot is never active
            self.free.append(slot)
            self.size -= 1
            self.removals += 1
            self.removed_at[slot] = self.removals

    def _grow(self) -> None:
        extra = max(16, self.capacity)
        for name in ("pos", "neg", "cmd", "q", "e", "i", "c", "rho", "creation_error",
                     "parent1", "parent2", "children", "ids", "cmd_id", "removed_at"):
            arr = getattr(self, name)
            fill = {"cmd": -1, "parent1": -1, "parent2": -1, "ids": -1, "cmd_id": -1,
                    "creation_error": np.inf}.get(name, 0)
            pad = np.full((extra,) + arr.shape[1:], fill, dtype=arr.dtype)
            setattr(self, name, np.concatenate([arr, pad]))

    # -- activation ---------------------------------------------------------------------
    def active(self, packed: np.ndarray, full: np.ndarray) -> np.ndarray:
        """Slots of all live rules whose partial view is observed: one numpy expression."""
        top = self.top
        if self.words == 1:
            o, notobs = packed[0], full[0] & ~packed[0]
            hit = ((self.pos[:top, 0] & notobs) | (self.neg[:top, 0] & o)) == 0
        else:
            notobs = full & ~packed
            hit = (((self.pos[:top] & notobs) | (self.neg[:top] & packed)) == 0).all(axis=1)
        if not len(self.features):                # no detectors: free slots need the ids
            hit &= self.ids[:top] >= 0
        return np.flatnonzero(hit)
