"""A hostile saved-learner document gives a LearnerFileError naming the JSON path,
never a crash, a huge allocation or a call of whatever numpy attribute it names."""
import copy
import json

import numpy as np
import pytest

from pcbl.learning import persistence
from pcbl.learning.actions import ActionSpace
from pcbl.learning.features import FeatureDetectors
from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
from pcbl.learning.persistence import LearnerFileError
from pcbl.learning.qlearning import QLearner
from sim2d.landmarks import DETECTORS, MOTORS, LandmarkNavigation


def _trained(learner, steps=40):
    env = LandmarkNavigation()
    obs, _ = env.reset(seed=1)
    for _ in range(steps):
        x = learner.act(obs)
        obs, r, term, trunc, _ = env.step(x)
        learner.learn(r, obs, term, trunc)
        if term or trunc:
            obs, _ = env.reset()
    return json.loads(persistence.dumps(learner))


@pytest.fixture(scope="module")
def rule_doc():
    return _trained(PartialRuleLearner(FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS),
                                       PartialRuleConfig(mu=20), rng=np.random.default_rng(4)))


@pytest.fixture(scope="module")
def q_doc():
    return _trained(QLearner(FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS),
                             rng=np.random.default_rng(4)), 10)


def _refused(doc, path_start):
    text = doc if isinstance(doc, str) else json.dumps(doc)
    with pytest.raises(LearnerFileError) as info:
        persistence.loads(text)
    assert str(info.value).startswith(path_start), str(info.value)
    return str(info.value)


def _edit(doc, path, value):
    doc = copy.deepcopy(doc)
    *outer, last = path
    node = doc
    for key in outer:
        node = node[key]
    if value is KeyError:
        del node[last]
    else:
        node[last] = value
    return doc


def test_the_documents_load(rule_doc, q_doc):
    for doc in (rule_doc, q_doc):
        assert persistence.dumps(persistence.loads(json.dumps(doc))) == json.dumps(doc, separators=(",", ":"))


def test_a_bit_generator_name_is_one_of_numpys_not_any_attribute(rule_doc):
    before = np.random.get_state()[1][:4].copy()
    message = _refused(_edit(rule_doc, ["rng", "bit_generator"], "seed"), "$.rng.bit_generator:")
    assert "PCG64" in message
    assert np.array_equal(np.random.get_state()[1][:4], before)   # the host's generator untouched
    _refused(_edit(rule_doc, ["rng", "state"], {"state": "x", "inc": 1}), "$.rng:")


@pytest.mark.parametrize("path, value, where", [
    (["table", "q", 3], "many", "$.table.q[3]:"),
    (["table", "q", 3], None, "$.table.q[3]:"),
    (["table", "pos"], [[0]] * 3, "$.table.pos:"),
    (["table", "pos", 0], [2 ** 64], "$.table.pos[0][0]:"),
    (["table", "cmd", 0], [99, 0], "$.table.cmd[0][0]:"),
    (["table", "ids", 1], True, "$.table.ids[1]:"),
    (["table", "capacity"], 10 ** 12, "$.table.capacity:"),
    (["table", "capacity"], 1, "$.table.q:"),
    (["table", "free"], [10 ** 6], "$.table.free[0]:"),
    (["table", "next_id"], KeyError, "$.table: missing key 'next_id'"),
    (["config", "mu"], "200", "$.config.mu:"),
    (["config", "gamma"], "nan", "$.config.gamma:"),
    (["config", "evil"], 1, "$.config: unknown setting 'evil'"),
    (["features"], [[["x"]]], "$.features[0]:"),
    (["features"], ["a", "a"], "$.features:"),
    (["space", "motors"], [{"name": "m", "values": [{}]}], "$.space.motors[0].values[0]:"),
    (["ac"], [10 ** 9], "$.ac[0]:"),
    (["pending"], {"observation": [2], "action": 0}, "$.pending.observation:"),
    (["last_action"], 10 ** 9, "$.last_action:"),
    (["e_bar"], "Infinity", "$.e_bar:"),
    (["steps"], -1, "$.steps:"),
    (["format"], ["x"], "$.format:"),
])
def test_a_wrong_value_names_its_json_path(rule_doc, path, value, where):
    _refused(_edit(rule_doc, path, value), where)


@pytest.mark.parametrize("path, value, where", [
    (["states"], [[0] * 10, [0] * 10], "$.states:"),
    (["q"], [], "$.q:"),
    (["coins", 0], 7.5, "$.coins:"),
    (["picks"], [0], "$.picks:"),
    (["config", "alpha"], "inf", "$.config.alpha:"),
    (["s"], 10 ** 6, "$.s:"),
])
def test_a_wrong_q_learner_value_names_its_json_path(q_doc, path, value, where):
    _refused(_edit(q_doc, path, value), where)


def test_junk_that_is_not_a_document():
    _refused("[" * 100_000 + "]" * 100_000, "$: not JSON")
    _refused("{'a': 1}", "$: not JSON")
    _refused("NaN", "$: an object expected")
    _refused('{"format": "pcbl.learning.qlearning/1"}', "$: missing key")
    _refused(json.dumps([1]), "$: an object expected, got a list")


def test_huge_tables_are_refused_before_they_are_allocated(q_doc, monkeypatch):
    monkeypatch.setattr(persistence, "MAX_LEARNER_CELLS", 9 * 10)     # 10 states of 9 actions
    assert len(q_doc["states"]) > 10
    _refused(q_doc, "$.states:")
