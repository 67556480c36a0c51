"""Save and load learners as JSON, with an exact round trip (never pickle).

Floats are written by :mod:`json` with ``repr``, which round-trips every finite double
exactly; infinities and NaN (``creation_error`` of initial rules, q_min/q_max before the
first update) are written as the strings ``"inf"``, ``"-inf"``, ``"nan"`` so the files
stay strict JSON.  The generator's bit-generator state is saved too, so a loaded learner
continues the very trajectory the saved one would have followed.

The ``incompatible(a)`` predicate of an :class:`ActionSpace` is saved by its extension:
the list of valid combinations.

Loading trusts nothing in the document: every value is checked for its type, range and
length, and the tables for their shapes, against what :func:`dumps` writes, before
anything is built (:class:`_At`); the size of the text and of the tables is bounded
(limits.MAX_LEARNER_FILE_BYTES, MAX_LEARNER_CELLS), and the generator is one of
numpy's bit generators by name (:data:`BIT_GENERATORS`), never any attribute the
document names.  A document that fails raises :class:`LearnerFileError` (a ValueError)
naming the JSON path: ``$.table.q[3]: a number expected, got a str``.
"""
from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np

from pcbl.core.limits import MAX_LEARNER_CELLS, MAX_LEARNER_FILE_BYTES
from pcbl.learning.actions import ActionSpace, Motor
from pcbl.learning.features import FeatureDetectors
from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
from pcbl.learning.qlearning import QLearner, QLearningConfig
from pcbl.learning.rules import RuleTable

FORMAT_PARTIAL_RULE = "pcbl.learning.partial_rule/1"
FORMAT_QLEARNING = "pcbl.learning.qlearning/1"


def _f(x: float) -> float | str:
    x = float(x)
    if math.isfinite(x):
        return x
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def _floats(arr: np.ndarray) -> list:
    return [_f(x) for x in arr.tolist()]


def _space_doc(space: ActionSpace) -> dict:
    return {"motors": [{"name": m.name, "values": list(m.values)} for m in space.motors],
            "valid": [list(c) for c in space.valid]}


def _rng_doc(rng: np.random.Generator) -> dict:
    return rng.bit_generator.state


def dumps(learner: PartialRuleLearner | QLearner) -> str:
    """JSON text of a learner (partial rule or Q-learning)."""
    doc = partial_rule_doc(learner) if isinstance(learner, PartialRuleLearner) else qlearning_doc(learner)
    return json.dumps(doc, allow_nan=False, separators=(",", ":"))


def loads(text: str) -> PartialRuleLearner | QLearner:
    """The learner saved in ``text``; :class:`LearnerFileError` for anything
    :func:`dumps` could not have written."""
    if len(text) > MAX_LEARNER_FILE_BYTES:
        raise LearnerFileError(f"$: a saved learner of {len(text)} characters is larger than "
                               f"{MAX_LEARNER_FILE_BYTES}")
    try:
        doc = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise LearnerFileError(f"$: not JSON ({str(exc)[:200]})") from None
    fmt = _At(doc).key("format").value
    if fmt == FORMAT_PARTIAL_RULE:
        return partial_rule_from_doc(doc)
    if fmt == FORMAT_QLEARNING:
        return qlearning_from_doc(doc)
    raise LearnerFileError(f"$.format: not a saved learner (format {str(fmt)[:100]!r})")


def save(learner, path: str) -> None:
    with open(path, "w", encoding="utf-8") as f:
        f.write(dumps(learner))


def load(path: str):
    """The learner saved in file ``path`` (OSError if it cannot be read, LearnerFileError
    if it is not a saved learner)."""
    with open(path, encoding="utf-8") as f:
        text = f.read(MAX_LEARNER_FILE_BYTES + 1)
    return loads(text)


# -- reading a document that may be hostile -------------------------------------------
class LearnerFileError(ValueError):
    """A saved learner document that :func:`dumps` could not have written; the message
    begins with the JSON path of the problem (``$.table.q[3]``)."""


BIT_GENERATORS = ("PCG64", "PCG64DXSM", "Philox", "SFC64", "MT19937")
"""The numpy bit generators a saved generator state may name."""

_I64 = (-(1 << 63), (1 << 63) - 1)
_NON_FINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


class _At:
    """A value of the document with its JSON path: reads check and fail there."""

    def __init__(self, value: Any, path: str = "$"):
        self.value, self.path = value, path

    def fail(self, problem: str):
        raise LearnerFileError(f"{self.path}: {problem}")

    def _got(self, expected: str):
        self.fail(f"{expected} expected, got {_json_type(self.value)}")

    def key(self, name: str) -> "_At":
        if not isinstance(self.value, dict):
            self._got("an object")
        if name not in self.value:
            self.fail(f"missing key {name!r}")
        return _At(self.value[name], f"{self.path}.{name}")

    def null(self) -> bool:
        return self.value is None

    def int(self, lo: int = _I64[0], hi: int = _I64[1]) -> int:
        v = self.value
        if v.__class__ is not int:
            self._got("an integer")
        if not lo <= v <= hi:
            self.fail(f"{v} is outside {lo} .. {hi}")
        return v

    def number(self, finite: bool = False) -> float:
        v = self.value
        if v.__class__ in (int, float):
            return float(v)
        if not finite and v.__class__ is str and v in _NON_FINITE:
            return _NON_FINITE[v]
        self._got("a finite number" if finite else 'a number (or "nan", "inf", "-inf")')

    def bool(self) -> bool:
        if self.value.__class__ is not bool:
            self._got("true or false")
        return self.value

    def str(self, longest: int = 1000) -> str:
        if self.value.__class__ is not str:
            self._got("a string")
        if len(self.value) > longest:
            self.fail(f"a string of {len(self.value)} characters is longer than {longest}")
        return self.value

    def items(self, longest: int, length: int | None = None) -> list["_At"]:
        v = self.value
        if v.__class__ is not list:
            self._got("a list")
        if length is not None and len(v) != length:
            self.fail(f"{length} elements expected, got {len(v)}")
        if len(v) > longest:
            self.fail(f"a list of {len(v)} elements is longer than {longest}")
        return [_At(x, f"{self.path}[{k}]") for k, x in enumerate(v)]

    def ints(self, longest: int, length: int | None = None, lo: int = _I64[0],
             hi: int = _I64[1]) -> list[int]:
        return [x.int(lo, hi) for x in self.items(longest, length)]

    def numbers(self, longest: int, length: int | None = None, finite: bool = False) -> list:
        return [x.number(finite) for x in self.items(longest, length)]


def _json_type(value) -> str:
    if value is None:
        return "null"
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "a list", dict: "an object"}.get(value.__class__, "a value")


def _built(at: _At, make, *args, **kwargs):
    """``make(...)`` with a ValueError or TypeError of the learning classes (their own
    consistency checks) reported at ``at``."""
    try:
        return make(*args, **kwargs)
    except (ValueError, TypeError) as exc:
        at.fail(str(exc)[:300])


def _features(at: _At) -> FeatureDetectors:
    names = tuple(x.str(200) for x in at.items(MAX_LEARNER_CELLS))
    return _built(at, FeatureDetectors, names)


def _space(at: _At) -> ActionSpace:
    motors = []
    for m in at.key("motors").items(64):
        values = tuple(_motor_value(v) for v in m.key("values").items(1024))
        motors.append(_built(m, Motor, m.key("name").str(200), values))
    n = len(motors)
    valid = tuple(tuple(c.ints(n, n, 0, 1023)) for c in at.key("valid").items(MAX_LEARNER_CELLS))
    return _built(at, ActionSpace, tuple(motors), valid=valid)


def _motor_value(at: _At):
    """An elementary action's value: a name, a number or a list of numbers (a vector)."""
    v = at.value
    if v.__class__ in (str, bool):
        return at.str(200) if v.__class__ is str else v
    if v.__class__ is list:
        return tuple(x.number(True) for x in at.items(3))
    return at.value if v.__class__ is int else at.number(True)


def _config(at: _At, cls):
    """A config dataclass from its fields, each of the type of its default."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    if not isinstance(at.value, dict):
        at._got("an object")
    unknown = sorted(set(at.value) - set(fields))
    if unknown:
        at.fail(f"unknown setting {unknown[0][:100]!r}")
    values = {}
    for name in at.value:
        x, default = at.key(name), fields[name].default
        if isinstance(default, bool):
            values[name] = x.bool()
        elif isinstance(default, int):
            values[name] = x.int(0, 1 << 31)
        elif isinstance(default, float):
            values[name] = x.number(finite=True)
        else:
            values[name] = x.str(100)
    return _built(at, cls, **values)


def _rng(at: _At) -> np.random.Generator:
    name = at.key("bit_generator").str(100)
    if name not in BIT_GENERATORS:
        at.key("bit_generator").fail(f"unknown bit generator {name!r}; one of "
                                     + ", ".join(BIT_GENERATORS))
    bitgen = getattr(np.random, name)()
    try:
        bitgen.state = at.value
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        at.fail(f"not a {name} state ({str(exc)[:200]})")
    return np.random.Generator(bitgen)


def _optional_bits(at: _At, length: int):
    """None, or an observation: ``length`` zeros and ones as a bool array."""
    return None if at.null() else np.array(at.ints(length, length, 0, 1), dtype=bool)


def _optional_int(at: _At, lo: int, hi: int):
    return None if at.null() else at.int(lo, hi)


def _cells(at: _At, cells: int) -> None:
    if cells > MAX_LEARNER_CELLS:
        at.fail(f"tables of {cells} cells are larger than {MAX_LEARNER_CELLS}")


# -- partial rule learner -------------------------------------------------------------
_INT_FIELDS = ("i", "parent1", "parent2", "children", "ids", "cmd")
_FLOAT_FIELDS = ("q", "e", "creation_error")


def partial_rule_doc(L: PartialRuleLearner) -> dict[str, Any]:
    t = L.table
    n = t.top
    table = {name: getattr(t, name)[:n].tolist() for name in _INT_FIELDS}
    table.update({name: _floats(getattr(t, name)[:n]) for name in _FLOAT_FIELDS})
    table.update(pos=t.pos[:n].tolist(), neg=t.neg[:n].tolist(),
                 next_id=t.next_id, free=list(t.free), capacity=t.capacity, removals=t.removals)
    pending = None if L._pending is None else {"observation": L._pending[0].astype(int).tolist(),
                                               "action": L._pending[1]}
    return {
        "format": FORMAT_PARTIAL_RULE,
        "config": dataclasses.asdict(L.config),
        "features": list(L.features.names),
        "space": _space_doc(L.space),
        "table": table,
        "e_bar": _f(L.e_bar), "q_min": _f(L.q_min), "q_max": _f(L.q_max),
        **_active_doc(L),
        "pending": pending, "last_action": L.last_action,
        "ac_obs": None if L._ac_obs is None else L._ac_obs.astype(int).tolist(),
        "steps": L.steps, "rules_created": L.rules_created, "rules_removed": L.rules_removed,
        "removed_redundant": L.removed_redundant, "removed_creation_error": L.removed_creation_error,
        "rng": _rng_doc(L.rng),
    }


def _active_doc(L: PartialRuleLearner) -> dict[str, Any]:
    """AC without the rules eliminated since it was taken, with the ids of the rules in
    it (the document's way of telling stale slots: a slot may be reused)."""
    ac = L.table.still_in(L._ac, L._ac_version)
    return {"ac": ac.tolist(), "ac_ids": L.table.ids[ac].tolist(), "ac_version": L.table.removals}


def partial_rule_from_doc(doc: dict[str, Any]) -> PartialRuleLearner:
    d = _At(doc)
    features = _features(d.key("features"))
    space = _space(d.key("space"))
    config = _config(d.key("config"), PartialRuleConfig)
    rng = _rng(d.key("rng"))
    td = d.key("table")
    nm, nc, nf = space.n_motors, space.n_combinations, len(features)
    per_rule = nc + nm + features.words + 16
    capacity = td.key("capacity").int(1, MAX_LEARNER_CELLS)
    _cells(td.key("capacity"), capacity * per_rule)
    n = len(td.key("q").items(capacity))
    next_id = td.key("next_id").int(0)
    columns = {name: td.key(name).ints(n, n, -1, next_id) for name in ("parent1", "parent2", "ids")}
    columns["i"] = td.key("i").ints(n, n, 0)
    columns["children"] = td.key("children").ints(n, n, 0)
    columns["cmd"] = [c.ints(nm, nm, -1, max((len(m.values) for m in space.motors), default=0) - 1)
                      for c in td.key("cmd").items(n, n)]
    bits = {name: [w.ints(features.words, features.words, 0, (1 << 64) - 1)
                   for w in td.key(name).items(n, n)] for name in ("pos", "neg")}
    floats = {name: td.key(name).numbers(n, n) for name in _FLOAT_FIELDS}
    free = td.key("free").ints(capacity, None, 0, capacity - 1)
    removals = td.key("removals").int(0)
    top_slot = max(n - 1, 0)
    ac = d.key("ac").ints(capacity, None, 0, top_slot)
    ac_ids = d.key("ac_ids").ints(capacity, len(ac), -1, next_id)
    pending_at = d.key("pending")
    pending = None if pending_at.null() else (
        _optional_bits(pending_at.key("observation"), nf),
        pending_at.key("action").int(0, nc - 1))
    if pending is not None and pending[0] is None:
        pending_at.key("observation")._got("a list")
    last_action = _optional_int(d.key("last_action"), 0, nc - 1)
    ac_obs = _optional_bits(d.key("ac_obs"), nf)
    d.key("ac_version").int(0)                         # AC is checked by its ids
    e_bar, q_min, q_max = (d.key(k).number() for k in ("e_bar", "q_min", "q_max"))
    counts = {k: d.key(k).int(0) for k in ("steps", "rules_created", "rules_removed",
                                             "removed_redundant", "removed_creation_error")}

    L = _built(d.key("config"), PartialRuleLearner, features, space,
               dataclasses.replace(config, initial_rules="empty"), rng=rng)
    L.config = config
    t = RuleTable(features, space, capacity)
    t.top = n
    if n:
        t.pos[:n] = np.array(bits["pos"], dtype=np.uint64)
        t.neg[:n] = np.array(bits["neg"], dtype=np.uint64)
        for name in _INT_FIELDS:
            getattr(t, name)[:n] = np.array(columns[name], dtype=np.int64)
        for name in _FLOAT_FIELDS:
            getattr(t, name)[:n] = floats[name]
    t.next_id, t.free, t.removals = next_id, free, removals
    for slot in np.flatnonzero(t.ids[:n] >= 0):
        t.index_command(int(slot))
        t.keys[t._key_at(int(slot))] = int(slot)
    t.size = len(t.keys)
    L.table = t
    L.refresh(t.live_slots())
    L.e_bar, L.q_min, L.q_max = e_bar, q_min, q_max
    L._ac = np.array(ac, dtype=np.int64)
    L._ac = L._ac[t.ids[L._ac] == np.array(ac_ids, dtype=np.int64)]   # the rules still there
    L._pending = pending
    L.last_action = last_action
    L._ac_obs = ac_obs
    L._ac_version = t.removals
    L.steps, L.rules_created, L.rules_removed = (counts[k] for k in ("steps", "rules_created",
                                                                      "rules_removed"))
    L.removed_redundant = counts["removed_redundant"]
    L.removed_creation_error = counts["removed_creation_error"]
    return L


# -- Q-learning ---------------------------------------------------------------------------
def qlearning_doc(L: QLearner) -> dict[str, Any]:
    n = len(L.states)
    coins, picks = L.undrawn()
    return {
        "format": FORMAT_QLEARNING,
        "config": {k: _f(v) for k, v in dataclasses.asdict(L.config).items()},
        "features": list(L.features.names),
        "space": _space_doc(L.space),
        "states": [np.frombuffer(k, dtype=bool).astype(int).tolist() for k in L.states],
        "q": [_floats(row) for row in L.q[:n]],
        "coins": _floats(coins), "picks": picks.tolist(),
        "s": L._s, "a": L._a, "steps": L.steps,
        "rng": _rng_doc(L.rng),
    }


def qlearning_from_doc(doc: dict[str, Any]) -> QLearner:
    d = _At(doc)
    features = _features(d.key("features"))
    space = _space(d.key("space"))
    config = _config(d.key("config"), QLearningConfig)
    rng = _rng(d.key("rng"))
    nf, nc = len(features), space.n_combinations
    states_at = d.key("states")
    states = [np.array(x.ints(nf, nf, 0, 1), dtype=bool)
              for x in states_at.items(MAX_LEARNER_CELLS // max(nc, 1))]
    _cells(states_at, len(states) * nc)
    if len({obs.tobytes() for obs in states}) != len(states):
        states_at.fail("a state is listed twice")
    q = [row.numbers(nc, nc) for row in d.key("q").items(len(states), len(states))]
    coins = d.key("coins").numbers(MAX_LEARNER_CELLS)
    if not all(0.0 <= c < 1.0 for c in coins):
        d.key("coins").fail("a draw outside [0, 1)")
    picks = d.key("picks").ints(MAX_LEARNER_CELLS, len(coins), 0, nc - 1)
    s = _optional_int(d.key("s"), 0, max(len(states) - 1, 0))
    a = _optional_int(d.key("a"), 0, nc - 1)
    steps = d.key("steps").int(0)

    L = _built(d.key("config"), QLearner, features, space, config, rng=rng)
    for obs in states:
        L.state(obs)
    if q:
        L.q[:len(q)] = q
    L._coins, L._picks = [float(c) for c in coins], [int(p) for p in picks]
    L._k = 0
    L._s, L._a, L.steps = s, a, steps
    return L
