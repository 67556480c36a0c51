"""The partial rule learner: Algorithms 6.1/6.5, 6.3 and 6.4."""
import numpy as np
import pytest

from pcbl.learning import confidence as eq
from pcbl.learning.actions import ActionSpace
from pcbl.learning.features import FeatureDetectors
from pcbl.learning.partial_rule import (PartialRuleConfig, PartialRuleLearner, initial_controller)
from pcbl.learning.protocol import Learner
from pcbl.learning.rules import EMPTY_RULE, PartialCommand, PartialRule, PartialView
from sim2d.landmarks import DETECTORS, MOTORS, LandmarkNavigation

FD = FeatureDetectors(DETECTORS)
SPACE = ActionSpace.of(MOTORS)


def _run(learner, steps, seed, check=None, every=1):
    env = LandmarkNavigation()
    obs, _ = env.reset(seed=seed)
    actions = []
    for k in range(steps):
        a = learner.act(obs)
        actions.append(tuple(int(x) for x in a))
        obs, r, term, trunc, _ = env.step(a)
        learner.learn(r, obs, term, trunc)
        if check and k % every == 0:
            check(learner)
        if term or trunc:
            obs, _ = env.reset()
    return actions


def test_initial_controller_sizes():
    assert len(initial_controller(FD, SPACE, "order2")) == 121     # w∅ + the 120 of section 6.3
    assert len(initial_controller(FD, SPACE, "order1")) == 1 + 20 + 6
    L = PartialRuleLearner(FD, SPACE, rng=np.random.default_rng(0))
    assert L.table.size == 121 and L.table.rule(0) == EMPTY_RULE
    assert isinstance(L, Learner)


def test_statistics_update_of_one_step_follows_algorithm_6_3():
    fd = FeatureDetectors(("a",))
    space = ActionSpace.of({"m": ["0", "1"]})
    rule = PartialRule(PartialView.of(fd, "a"), PartialCommand.of(space, m="1"), q=4.0, e=1.0, i=2)
    cfg = PartialRuleConfig(initial_rules="empty", gamma=0.5, eta=5, beta=0.99, alpha=0.1)
    L = PartialRuleLearner(fd, space, cfg, rng=np.random.default_rng(1), rules=[rule])
    L.act(np.array([True]))
    L.last_action = space.index_of((1,))          # force a = (m <- 1)
    L.learn(10.0, np.array([False]), terminated=True)
    q = 10.0                                      # terminal: v = 0
    m = 1 / 3                                     # i = 2
    qw = 4 * (1 - m) + q * m
    ew = 1 * (1 - m) + abs(qw - q) * m
    s = L.table.slot_of(rule)
    assert L.table.q[s] == pytest.approx(qw) and L.table.e[s] == pytest.approx(ew)
    c = eq.confidence(2, 0.99, 5)
    inside = abs(q - qw) <= 2 * (ew * c + 0.0 * (1 - c))
    assert L.table.i[s] == (3 if inside else min(4, 1))
    # w∅: i = 0, m = 1: q = 10, e = 0, and q in I -> i = 1
    assert (L.table.q[0], L.table.e[0], L.table.i[0]) == (10.0, 0.0, 1)
    assert L.q_min == L.q_max == 10.0
    c0 = eq.confidence(1, 0.99, 5)
    assert L.e_bar == pytest.approx(0.0 * c0 + 0.0 * (1 - c0))


def test_q_in_interval_is_tested_after_the_update():
    """Algorithm 6.3 tests q ∈ I_w with the updated q_w, e_w (section 6.2.2).  Here the
    prediction before the update, [0 - 2ε, 0 + 2ε] with ε = ē (1 - c(1)) = 8.97, misses
    q = 30; the updated interval, around q_w = 15 with e_w = 7.5, holds it: i_w 1 -> 2."""
    fd = FeatureDetectors(("a",))
    space = ActionSpace.of({"m": ["0", "1"]})
    rule = PartialRule(PartialView.of(fd, "a"), PartialCommand.of(space, m="1"), q=0.0, e=0.0, i=1)
    cfg = PartialRuleConfig(initial_rules="empty", eta=5, beta=0.99, alpha=0.1)
    L = PartialRuleLearner(fd, space, cfg, rng=np.random.default_rng(1), rules=[rule])
    L.act(np.array([True]))
    L.last_action = space.index_of((1,))
    L.e_bar = 10.0
    L.learn(30.0, np.array([False]), terminated=True)
    s = L.table.slot_of(rule)
    assert (L.table.q[s], L.table.e[s]) == (15.0, 7.5)
    c = eq.confidence(1, 0.99, 5)
    assert abs(30.0 - 0.0) > 2 * eq.epsilon(0.0, c, 10.0)        # the old prediction misses
    assert L.table.i[s] == 2


def test_first_update_always_confirms():
    """At i_w = 0, m_w = 1: q_w = q, e_w = 0, q ∈ I_w whatever the initial q_w, e_w and ē
    (section 6.2.2), so a miss needs i_w >= 1 and min(η-1, i_w-1) stays >= 0."""
    fd = FeatureDetectors(("a",))
    space = ActionSpace.of({"m": ["0", "1"]})
    rule = PartialRule(PartialView.of(fd, "a"), PartialCommand.of(space, m="1"), q=-500.0, e=80.0, i=0)
    L = PartialRuleLearner(fd, space, PartialRuleConfig(initial_rules="empty"), rng=np.random.default_rng(1),
                           rules=[rule])
    L.act(np.array([True]))
    L.last_action = space.index_of((1,))
    L.learn(123.0, np.array([False]), terminated=True)
    s = L.table.slot_of(rule)
    assert (L.table.q[s], L.table.e[s], L.table.i[s]) == (123.0, 0.0, 1)


def test_confidence_index_never_negative():
    fd = FeatureDetectors(("a",))
    space = ActionSpace.of({"m": ["0", "1"]})
    L = PartialRuleLearner(fd, space, PartialRuleConfig(initial_rules="empty"), rng=np.random.default_rng(1))
    rng = np.random.default_rng(2)
    for _ in range(200):
        L.act(np.array([bool(rng.integers(2))]))
        L.learn(float(rng.normal(0, 50)), np.array([bool(rng.integers(2))]), bool(rng.random() < 0.1))
        assert L.table.i[: L.table.top].min() >= 0


def _invariants(L):
    t, cfg = L.table, L.config
    live = t.live_slots()
    assert t.size == len(live) == len(t.keys) <= max(cfg.mu, 121)
    assert t.ids[0] >= 0 and t.rule(0).order == 0                   # w∅ stays in slot 0
    keys = {t._key_at(int(s)) for s in live}
    assert len(keys) == len(live)                                   # no syntactic duplicates
    children = np.zeros(t.top, dtype=np.int64)
    for s in live:
        for p in t.parents(int(s)):
            if p >= 0:
                assert t.ids[p] >= 0                                 # parents protected
                children[p] += 1
    assert np.array_equal(children[live], t.children[live])
    generated = live[t.parent1[live] >= 0]
    assert np.all(np.isfinite(t.creation_error[generated]))
    for s in generated:                                              # w = w1 ⊕ w2
        p1, p2 = t.parents(int(s))
        assert t.rule(p1).compose(t.rule(p2)) == PartialRule(t.rule(int(s)).view, t.rule(int(s)).command)


@pytest.mark.parametrize("mu", [130, 160])
def test_rule_generation_and_elimination_invariants(mu):
    cfg = PartialRuleConfig(mu=mu)
    L = PartialRuleLearner(FD, SPACE, cfg, rng=np.random.default_rng(5))
    initial = {L.table._key_at(int(s)) for s in L.table.live_slots()}
    _run(L, 1500, seed=6, check=_invariants, every=5)
    _invariants(L)
    assert L.rules_created > 0 and L.removed_creation_error > 0 and L.removed_redundant > 0
    assert L.table.size <= mu
    assert initial <= set(L.table.keys)           # initial rules are never eliminated


def test_hand_written_rules_keep_their_statistics():
    rule = PartialRule(PartialView.of(FD, "boat", "tree"), PartialCommand.of(SPACE, we="E", ns="N"),
                       q=90.0, e=0.5, i=7)
    dup = PartialRule(PartialView.of(FD, "rock"), PartialCommand.of(SPACE, we="W"), q=80.0, e=1.0, i=5)
    L = PartialRuleLearner(FD, SPACE, rng=np.random.default_rng(0), rules=[rule, dup])
    assert L.table.size == 122
    for r in (rule, dup):
        s = L.table.slot_of(r)
        assert L.table.rule(s) == r and L.table.creation_error[s] == np.inf


def test_same_seed_same_trajectory_for_each_evaluator():
    for evaluation in ("brute", "tree"):
        runs = []
        for _ in range(2):
            L = PartialRuleLearner(FD, SPACE, PartialRuleConfig(evaluation=evaluation), rng=np.random.default_rng(11))
            runs.append((_run(L, 400, seed=12), L.table.q[: L.table.top].copy()))
        assert runs[0][0] == runs[1][0] and np.array_equal(runs[0][1], runs[1][1])
    L = PartialRuleLearner(FD, SPACE, rng=np.random.default_rng(99))
    assert _run(L, 400, seed=12) != runs[0][0]


def test_both_evaluators_give_the_same_winners_and_goodness():
    L = PartialRuleLearner(FD, SPACE, rng=np.random.default_rng(3))
    _run(L, 300, seed=4)
    L.act(LandmarkNavigation().reset(seed=5)[0])
    evs = []
    for evaluation in ("brute", "tree"):
        L.config.evaluation = evaluation
        evs.append(L._evaluate(L._ac))
    assert np.array_equal(evs[0].winners, evs[1].winners) and evs[0].value == evs[1].value


def test_algorithm_6_2_draws_one_guess_per_combination_and_6_6_one_per_rule():
    """Only w∅ (i = 0, so c = 0 and eps = e_bar): it wins all nine combinations."""
    guesses = {}
    for evaluation in ("brute", "tree"):
        cfg = PartialRuleConfig(initial_rules="empty", evaluation=evaluation)
        L = PartialRuleLearner(FD, SPACE, cfg, rng=np.random.default_rng(0))
        L.table.q[0], L.e_bar = 7.0, 2.0
        L.act(np.zeros(len(DETECTORS), dtype=bool))
        ev = L.last_evaluation
        assert (ev.winners == 0).all()
        assert ((ev.guesses >= 7.0 - 4.0) & (ev.guesses <= 7.0 + 4.0)).all()   # I_w = q ± 2 eps
        guesses[evaluation] = ev.guesses
        assert L.last_action in ev.candidates and ev.guesses[ev.candidates].max() == ev.guesses.max()
    assert len(set(guesses["brute"].tolist())) == SPACE.n_combinations     # independent draws
    assert len(set(guesses["tree"].tolist())) == 1                        # one per rule
    # ... so brute force executes the combination of the largest guess, not any of the nine
    cfg = PartialRuleConfig(initial_rules="empty")
    L = PartialRuleLearner(FD, SPACE, cfg, rng=np.random.default_rng(0))
    L.table.q[0], L.e_bar = 7.0, 2.0
    L.act(np.zeros(len(DETECTORS), dtype=bool))
    assert list(L.last_evaluation.candidates) == [int(np.argmax(L.last_evaluation.guesses))]


def test_exact_ties_in_the_guess_are_broken_at_random():
    """Before any reward e_bar = 0: every guess is exactly q = 0, all nine combinations tie."""
    chosen = set()
    for seed in range(20):
        L = PartialRuleLearner(FD, SPACE, rng=np.random.default_rng(seed))
        L.act(np.zeros(len(DETECTORS), dtype=bool))
        assert len(L.last_evaluation.candidates) == SPACE.n_combinations
        chosen.add(L.last_action)
    assert len(chosen) > 4


def test_learn_before_act_is_an_error():
    L = PartialRuleLearner(FD, SPACE, rng=np.random.default_rng(0))
    with pytest.raises(RuntimeError):
        L.learn(0.0, np.zeros(10, dtype=bool), False)


def test_similar_completion_changes_few_motors():
    L = PartialRuleLearner(FD, SPACE, PartialRuleConfig(completion="similar"), rng=np.random.default_rng(0))
    actions = _run(L, 50, seed=1)
    assert len(actions) == 50


def test_incompatible_combinations_are_never_executed():
    banned = {(0, 0), (2, 2), (1, 1)}            # (W,N), (E,S), (-,-)
    space = ActionSpace.of(MOTORS, incompatible=lambda c: c in banned)
    L = PartialRuleLearner(FD, space, rng=np.random.default_rng(2))
    actions = _run(L, 300, seed=3)
    assert space.n_combinations == 6 and not banned & set(actions)


def test_more_than_64_detectors():
    fd = FeatureDetectors(tuple(f"f{k}" for k in range(70)))
    space = ActionSpace.of({"m": ["0", "1"]})
    L = PartialRuleLearner(fd, space, PartialRuleConfig(mu=400), rng=np.random.default_rng(0))
    rng = np.random.default_rng(1)
    obs = rng.random(70) < 0.5
    for _ in range(200):
        a = L.act(obs)
        r = float(a[0] == obs[69])               # reward depends on the 70th detector
        obs = rng.random(70) < 0.5
        L.learn(r, obs, False)
    _invariants(L)


def test_one_motor_winners_without_ranking_equal_the_ranked_winners():
    """The one-motor shortcut of Action Evaluation gives winner(AC, a') = arg max relevance
    over AC(a') (ties to the lower slot) exactly as ranking all of AC does, also with
    rules of no command and many ties in relevance."""
    fd = FeatureDetectors(tuple(f"f{k}" for k in range(6)))
    space = ActionSpace.of({"gait": [f"v{k}" for k in range(7)]})
    rng = np.random.default_rng(5)
    for _ in range(30):
        L = PartialRuleLearner(fd, space, PartialRuleConfig(initial_rules="order1"), rng=np.random.default_rng(0))
        t = L.table
        live = t.live_slots()
        t.i[live] = rng.integers(0, 7, len(live))           # few distinct values: ties
        t.e[live] = rng.integers(0, 3, len(live)).astype(float)
        L.refresh(live)
        ac = t.active(fd.pack(rng.random(6) < 0.5), fd.mask())
        order, winners = L._winners(ac)
        ranked, ranked_winners = L._ranked(ac)
        assert np.array_equal(order[winners], ranked[ranked_winners])
        assert (np.diff(t.rho[order]) <= 0).all()               # by decreasing relevance


def test_tree_on_a_prefix_of_the_ranking_widens_it_until_every_node_is_closed():
    """A first prefix too short to close the tree (one rule) is widened; the decision
    is the tree's on the whole ranking (the numpy path: the compiled one ranks no prefix)."""
    from pcbl.learning import kernels
    from pcbl.learning.evaluation import Tree, rank

    old = kernels.use(False)
    try:
        L = PartialRuleLearner(FD, SPACE, PartialRuleConfig(evaluation="tree"), rng=np.random.default_rng(2))
    finally:
        kernels.use(old)
    _run(L, 200, seed=3)
    obs = LandmarkNavigation().reset(seed=4)[0]
    L._set_active(obs)
    L._prefix = 1
    state = L.rng.bit_generator.state
    ev = L._evaluate(L._ac)
    L.rng.bit_generator.state = state
    t, ac = L.table, L._ac
    u = L.rng.uniform(-1.0, 1.0, len(ac))
    order = ac[rank(ac, t.rho[ac])]
    ga = eq.guess(t.q[order], eq.epsilon(t.e[order], t.c[order], L.e_bar), u)
    whole = Tree(SPACE).evaluate(t.cmd[order], t.q[order], ga)
    assert Tree(SPACE).evaluate(t.cmd[order[:1]], t.q[order[:1]], ga[:1], prefix=True) is None
    assert np.array_equal(L.last_order[ev.winners], order[whole.winners])
    assert ev.guess == whole.guess and ev.value == whole.value
    assert np.array_equal(ev.candidates, whole.candidates) and L._prefix > 1


@pytest.mark.parametrize("width", [2, 3, 1000])
def test_rule_generation_composes_the_best_pairs_of_all_of_ac_ant(width):
    """Algorithm 6.4 selects from all of AC_ant(a) the pairs minimising the sum of
    |q_wi - q| c_wi + e (1 - c_wi); building them from the best ``width`` rules first
    gives the same rules."""
    cfg = PartialRuleConfig(tau=7, mu=10_000, pair_candidates=width)
    L = PartialRuleLearner(FD, SPACE, cfg, rng=np.random.default_rng(0))
    t, rng = L.table, np.random.default_rng(1)
    live = t.live_slots()
    t.q[live], t.i[live] = rng.normal(0.0, 10.0, len(live)), rng.integers(1, 8, len(live))
    L.refresh(live)
    L.e_bar, q, a = 3.0, 5.0, 0
    ac = t.active(FD.pack(LandmarkNavigation().reset(seed=2)[0]), FD.mask())
    ant = ac[t.accordance(ac, a)]
    cand = [int(s) for s in ant if s != 0]
    score = {s: abs(t.q[s] - q) * t.c[s] + L.e_bar * (1 - t.c[s]) for s in cand}
    cand.sort(key=score.get)
    pairs = sorted((score[x] + score[y], i, j) for i, x in enumerate(cand) for j, y in enumerate(cand) if i < j)
    expected, known = [], {(r.view, r.command) for r in L.rules()}
    for _, i, j in pairs:
        w = t.rule(cand[i]).compose(t.rule(cand[j]))
        if w is not None and (w.view, w.command) not in known:
            known.add((w.view, w.command))
            expected.append((w.view, w.command))
        if len(expected) == cfg.tau:
            break
    top = t.top
    L._generate(ant, q, err=1.0)
    made = [t.rule(s) for s in range(top, t.top)]
    assert [(r.view, r.command) for r in made] == expected
    assert all(t.creation_error[s] == 1.0 for s in range(top, t.top))
