"""Save and load learners as JSON, with an exact round trip (never pickle).

Floats are written by :mod:`json` with ``repr``, which round-trips every finite double
exactly; infinities and NaN (``creation_error`` of initial rules, q_min/q_max before the
first update) are written as the strings ``"inf"``, ``"-inf"``, ``"nan"`` so the files
stay strict JSON.  The generator's bit-generator state is saved too, so a loaded learner
continues the very trajectory the saved one would have followed.

The ``incompatible(a)`` predicate of an :class:`ActionSpace` is saved by its extension:
the list of valid combinations.
"""
from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np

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


def _unf(x: float | str) -> float:
    return float(x)          # float("inf"), float("-inf"), float("nan") parse too


def _floats(arr: np.ndarray) -> list:
    return [_f(x) for x in arr.tolist()]


def _space_doc(space: ActionSpace) -> dict:
    return {"motors": [{"name": m.name, "values": list(m.values)} for m in space.motors],
            "valid": [list(c) for c in space.valid]}


def _space(doc: dict) -> ActionSpace:
    motors = tuple(Motor(m["name"], tuple(m["values"])) for m in doc["motors"])
    return ActionSpace(motors, valid=tuple(tuple(c) for c in doc["valid"]))


def _rng_doc(rng: np.random.Generator) -> dict:
    return rng.bit_generator.state


def _rng(doc: dict) -> np.random.Generator:
    bitgen = getattr(np.random, doc["bit_generator"])()
    bitgen.state = doc
    return np.random.Generator(bitgen)


def dumps(learner: PartialRuleLearner | QLearner) -> str:
    """JSON text of a learner (partial rule or Q-learning)."""
    doc = partial_rule_doc(learner) if isinstance(learner, PartialRuleLearner) else qlearning_doc(learner)
    return json.dumps(doc, allow_nan=False, separators=(",", ":"))


def loads(text: str) -> PartialRuleLearner | QLearner:
    doc = json.loads(text)
    fmt = doc.get("format")
    if fmt == FORMAT_PARTIAL_RULE:
        return partial_rule_from_doc(doc)
    if fmt == FORMAT_QLEARNING:
        return qlearning_from_doc(doc)
    raise ValueError(f"not a saved learner (format {fmt!r})")


def save(learner, path: str) -> None:
    with open(path, "w", encoding="utf-8") as f:
        f.write(dumps(learner))


def load(path: str):
    with open(path, encoding="utf-8") as f:
        return loads(f.read())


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
        "ac": L._ac.tolist(), "ac_ids": L._ac_ids.tolist(), "ac_version": L._ac_version,
        "pending": pending, "last_action": L.last_action,
        "ac_obs": None if L._ac_obs is None else L._ac_obs.astype(int).tolist(),
        "steps": L.steps, "rules_created": L.rules_created, "rules_removed": L.rules_removed,
        "removed_redundant": L.removed_redundant, "removed_creation_error": L.removed_creation_error,
        "rng": _rng_doc(L.rng),
    }


def partial_rule_from_doc(doc: dict[str, Any]) -> PartialRuleLearner:
    features = FeatureDetectors(tuple(doc["features"]))
    space = _space(doc["space"])
    config = PartialRuleConfig(**doc["config"])
    L = PartialRuleLearner(features, space, dataclasses.replace(config, initial_rules="empty"),
                           rng=_rng(doc["rng"]))
    L.config = config
    td = doc["table"]
    t = RuleTable(features, space, int(td["capacity"]))
    n = len(td["q"])
    t.top = n
    t.pos[:n] = np.array(td["pos"], dtype=np.uint64).reshape(n, t.words)
    t.neg[:n] = np.array(td["neg"], dtype=np.uint64).reshape(n, t.words)
    for name in _INT_FIELDS:
        getattr(t, name)[:n] = np.array(td[name], dtype=np.int64).reshape(getattr(t, name)[:n].shape)
    for name in _FLOAT_FIELDS:
        getattr(t, name)[:n] = [_unf(x) for x in td[name]]
    t.next_id, t.free = int(td["next_id"]), [int(s) for s in td["free"]]
    t.removals = int(td["removals"])
    for slot in np.flatnonzero(t.ids[:n] >= 0):
        c = t.cmd[slot]
        t.acc[slot] = np.all((c < 0) | (space.combinations == c), axis=1)
        t.keys[t._key_at(int(slot))] = int(slot)
    t.size = len(t.keys)
    L.table = t
    L.refresh(t.live_slots())
    L.e_bar, L.q_min, L.q_max = _unf(doc["e_bar"]), _unf(doc["q_min"]), _unf(doc["q_max"])
    L._ac = np.array(doc["ac"], dtype=np.int64)
    L._ac_ids = np.array(doc["ac_ids"], dtype=np.int64)
    p = doc["pending"]
    L._pending = None if p is None else (np.array(p["observation"], dtype=bool), int(p["action"]))
    L.last_action = doc["last_action"]
    L._ac_obs = None if doc["ac_obs"] is None else np.array(doc["ac_obs"], dtype=bool)
    L._ac_version = int(doc["ac_version"])
    L.steps, L.rules_created, L.rules_removed = doc["steps"], doc["rules_created"], doc["rules_removed"]
    L.removed_redundant, L.removed_creation_error = doc["removed_redundant"], doc["removed_creation_error"]
    return L


# -- Q-learning ---------------------------------------------------------------------------
def qlearning_doc(L: QLearner) -> dict[str, Any]:
    n = len(L.states)
    return {
        "format": FORMAT_QLEARNING,
        "config": {k: _f(v) for k, v in dataclasses.asdict(L.config).items()},
        "features": list(L.features.names),
        "space": _space_doc(L.space),
        "states": [np.frombuffer(k, dtype=bool).astype(int).tolist() for k in L.states],
        "q": [_floats(row) for row in L.q[:n]],
        "coins": _floats(L._coins[L._k:]), "picks": L._picks[L._k:].tolist(),
        "s": L._s, "a": L._a, "steps": L.steps,
        "rng": _rng_doc(L.rng),
    }


def qlearning_from_doc(doc: dict[str, Any]) -> QLearner:
    features = FeatureDetectors(tuple(doc["features"]))
    space = _space(doc["space"])
    config = QLearningConfig(**{k: _unf(v) for k, v in doc["config"].items()})
    L = QLearner(features, space, config, rng=_rng(doc["rng"]))
    for obs in doc["states"]:
        L.state(np.array(obs, dtype=bool))
    n = len(doc["q"])
    if n:
        L.q[:n] = [[_unf(x) for x in row] for row in doc["q"]]
    L._coins = np.array([_unf(x) for x in doc["coins"]], dtype=np.float64)
    L._picks = np.array(doc["picks"], dtype=np.int64)
    L._k = 0
    L._s, L._a, L.steps = doc["s"], doc["a"], doc["steps"]
    return L
