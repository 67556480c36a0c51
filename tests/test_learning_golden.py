"""The learners give, step by step, the choices, rules, q/e/i and eliminations recorded
in ``tests/golden/learning_steps.json`` from the learner before its speed-up (issue 13,
deliverable 5), with the compiled kernels (numba) and with the numpy code: neither
path may change a result."""
from __future__ import annotations

import json

import numpy as np
import pytest

import golden_learning as golden
from pcbl.learning import kernels

GOLD = json.loads(golden.GOLDEN.read_text())
PATHS = [pytest.param(True, id="compiled", marks=pytest.mark.skipif(not kernels.available(), reason="no numba")),
         pytest.param(False, id="numpy")]


@pytest.fixture(params=PATHS)
def compiled(request):
    old = kernels.use(request.param)
    yield request.param
    kernels.use(old)


@pytest.mark.parametrize("name", sorted(golden.CASES))
def test_partial_rule_learner_matches_the_golden_steps(name, compiled):
    got, want = golden.partial_rule_case(name), GOLD["partial_rule"][name]
    assert got["actions"] == want["actions"]
    first = next((k for k, (a, b) in enumerate(zip(got["digests"], want["digests"])) if a != b), None)
    assert first is None, f"the rule table first differs after step {first}"
    assert got == want


def test_qlearning_matches_the_golden_steps(compiled):
    assert golden.qlearning_case() == GOLD["qlearning"]


def _landmark_run(compiled: bool, evaluation: str):
    from pcbl.learning import ActionSpace, FeatureDetectors, PartialRuleConfig, PartialRuleLearner
    from sim2d.landmarks import DETECTORS, MOTORS, LandmarkNavigation, run_trials

    old = kernels.use(compiled)
    try:
        L = PartialRuleLearner(FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS),
                               PartialRuleConfig(evaluation=evaluation), rng=np.random.default_rng(3))
    finally:
        kernels.use(old)
    assert (L._kernels is not None) == compiled
    steps = run_trials(LandmarkNavigation(), L, 8, seed=1003)
    t = L.table
    live = t.live_slots()
    return steps, [t.rule(int(s)).describe(L.features, L.space) for s in live], t.q[live], t.e[live], t.i[live]


@pytest.mark.skipif(not kernels.available(), reason="no numba")
@pytest.mark.parametrize("evaluation", ["brute", "tree"])
def test_compiled_and_numpy_paths_agree_on_the_landmark_task(evaluation):
    """One motor (the numpy path has its own winner search there) and whole trials."""
    by_kernels, by_numpy = _landmark_run(True, evaluation), _landmark_run(False, evaluation)
    assert by_kernels[:2] == by_numpy[:2]
    for a, b in zip(by_kernels[2:], by_numpy[2:]):
        assert np.array_equal(a, b)


@pytest.mark.skipif(not kernels.available(), reason="no numba")
@pytest.mark.parametrize("evaluation", ["brute", "tree"])
def test_the_ranking_is_made_when_read(evaluation):
    """The compiled path ranks AC only for ``last_order`` (and brute force counts its
    winners' positions only when read); its evaluation's positions are positions in
    that ranking, as on the numpy path."""
    from pcbl.experiments.learning_bench import reference_task
    from pcbl.learning import PartialRuleConfig, PartialRuleLearner

    features, space = reference_task()
    runs = []
    for compiled in (True, False):
        old = kernels.use(compiled)
        try:
            L = PartialRuleLearner(features, space, PartialRuleConfig(evaluation=evaluation), rng=np.random.default_rng(0))
        finally:
            kernels.use(old)
        obs = np.random.default_rng(1).random((60, len(features))) < 0.5
        a = L.act(obs[0])
        for k in range(59):
            L.learn(float(a[0] == obs[k, 0]), obs[k + 1], False)
            a = L.act(obs[k + 1])
        ev = L.last_evaluation
        runs.append((ev.winners, ev.best, L.last_order[ev.winners], ev.values, ev.guesses, ev.value, ev.guess,
                     ev.candidates, L.last_order[ev.best]))
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


def test_a_learner_with_compiled_kernels_pickles_and_goes_on_alike():
    """The kernels' module is not kept on a learner: it copies and pickles."""
    import pickle

    from pcbl.experiments.learning_bench import reference_task
    from pcbl.learning import PartialRuleConfig, PartialRuleLearner, QLearner

    features, space = reference_task()
    obs = np.random.default_rng(1).random((80, len(features))) < 0.5

    def run(learner, a, start):
        actions = []
        for k in range(start, start + 39):
            learner.learn(float(a[0] == obs[k, 0]), obs[k + 1], False)
            a = learner.act(obs[k + 1])
            actions.append(int(space.index_of(a)))
        return actions, a

    for L in (PartialRuleLearner(features, space, PartialRuleConfig(), rng=np.random.default_rng(0)),
              QLearner(features, space, rng=np.random.default_rng(0))):
        _, a = run(L, L.act(obs[0]), 0)
        twin = pickle.loads(pickle.dumps(L))
        assert run(L, a, 39)[0] == run(twin, a, 39)[0]
        values = (L.table.q, twin.table.q) if hasattr(L, "table") else (L.q, twin.q)
        assert np.array_equal(*values)


@pytest.mark.skipif(not kernels.available(), reason="no numba")
def test_a_pickled_learner_goes_on_alike_where_numba_is_missing(monkeypatch):
    """Unpickled where the kernels cannot be loaded, a learner (and its tree) made with
    them falls back to the numpy and Python code, with the same choices."""
    import pickle

    from pcbl.experiments.learning_bench import reference_task
    from pcbl.learning import PartialRuleConfig, PartialRuleLearner

    features, space = reference_task(n_motors=8)       # 256 combinations: the tree is used
    obs = np.random.default_rng(2).random((60, len(features))) < 0.5
    L = PartialRuleLearner(features, space, PartialRuleConfig(evaluation="tree", mu=300),
                           rng=np.random.default_rng(0))
    a = L.act(obs[0])
    text = pickle.dumps((L, a))
    actions = {}
    for missing in (False, True):
        if missing:
            monkeypatch.setattr(kernels, "_module", None)
            monkeypatch.setattr(kernels, "_tried", True)
        M, b = pickle.loads(text)
        assert (M._kernels is None) == missing and (M._tree._kernels is None) == missing
        actions[missing] = []
        for k in range(59):
            M.learn(float(b[0] == obs[k, 0]), obs[k + 1], False)
            b = M.act(obs[k + 1])
            actions[missing].append(int(space.index_of(b)))
    assert actions[False] == actions[True]
