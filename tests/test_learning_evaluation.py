"""Action evaluation: the tree of Algorithms 6.6-6.7 and brute force (Table 6.2)."""
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pcbl.learning import kernels
from pcbl.learning.actions import ActionSpace
from pcbl.learning.evaluation import Tree, brute_force, first_accordant, rank, rank_prefix
from pcbl.learning.features import FeatureDetectors
from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
from pcbl.learning.rules import PartialCommand, PartialRule, PartialView

SPACE3 = ActionSpace.of({"m1": ["v0", "v1"], "m2": ["v0", "v1"], "m3": ["v0", "v1"]})

# Table 6.2: partial command, q, e, rho, guess (all views TRUE_v), most relevant first
TABLE_6_2 = [
    ({"m1": "v1", "m2": "v1"}, 5, 0.1, 0.83, 5.1),
    ({"m1": "v1"}, 7, 0.9, 0.52, 6.5),
    ({"m2": "v1", "m3": "v1"}, 8, 2.0, 0.33, 6.0),
    ({"m2": "v1"}, 3, 3.1, 0.24, 6.2),
    ({"m1": "v0"}, 2, 3.5, 0.22, 5.3),
    ({"m2": "v0"}, 10, 3.6, 0.21, 4.1),
    ({"m3": "v1"}, 1, 4.0, 0.20, 5.2),
    ({"m3": "v0"}, 6, 4.5, 0.18, 12.7),
]


def _rows(space, commands):
    rows = np.full((len(commands), space.n_motors), -1, dtype=np.int64)
    for k, cmd in enumerate(commands):
        for m, v in cmd.items():
            a = space.action(m, v)
            rows[k, a.motor] = a.value
    return rows


def _acc(space, rows):
    return np.array([np.all((r < 0) | (space.combinations == r), axis=1) for r in rows])


def _table_6_2():
    rows = _rows(SPACE3, [r[0] for r in TABLE_6_2])
    q = np.array([r[1] for r in TABLE_6_2], dtype=float)
    ga = np.array([r[4] for r in TABLE_6_2], dtype=float)
    return rows, q, ga


NEEDS_NUMBA = pytest.mark.skipif(not kernels.available(), reason="no numba")
TREES = pytest.mark.parametrize("compiled", [pytest.param(False, id="python"),
                                             pytest.param(True, id="compiled", marks=NEEDS_NUMBA)])
"""The tree of the Python code (the reference, which keeps its nodes) and the compiled one."""


def _described(space, combos):
    return sorted(space.describe(space.combinations[k]) for k in combos)


@pytest.mark.parametrize("compiled", [False, pytest.param(True, marks=NEEDS_NUMBA)])
def test_table_6_2_tree(compiled):
    rows, q, ga = _table_6_2()
    tree = Tree(SPACE3, compiled=compiled)
    ev = tree.evaluate(rows, q, ga)
    assert ev.value == 8                         # goodness of the situation
    assert ev.guess == 6.5 and ev.best == 1      # rule (m1 <- v1) wins ...
    assert _described(SPACE3, ev.candidates) == ["(v1, v0, v0)", "(v1, v0, v1)"]   # ... as m1<-v1, m2<-v0, m3<-*
    assert tree.rules_used == 5                  # "only the five more relevant rules are used"
    assert tree.leaf_count == 5
    if compiled:
        return                                   # the nodes are kept by the Python code only
    sizes = sorted(bin(leaf.mask).count("1") for leaf in tree.leaves)
    assert sizes == [1, 1, 2, 2, 2]              # five leaves: three of two combinations, two of one
    best_leaf = [leaf for leaf in tree.leaves if leaf.rule == 1][0]
    assert dict(best_leaf.command) == {0: 1, 1: 0}


def test_table_6_2_brute_force_agrees():
    rows, q, ga = _table_6_2()
    ev = brute_force(_acc(SPACE3, rows), q, ga)
    assert ev.value == 8 and ev.guess == 6.5 and ev.best == 1
    assert _described(SPACE3, ev.candidates) == ["(v1, v0, v0)", "(v1, v0, v1)"]
    tree_ev = Tree(SPACE3).evaluate(rows, q, ga)
    assert np.array_equal(ev.winners, tree_ev.winners)


def test_table_6_2_relevances_from_the_learner():
    """With i_w >= eta (c = beta = 0.99) the learner ranks the rules of Table 6.2 in the
    table's order, and both evaluators find the goodness 8."""
    fd = FeatureDetectors(("x",))
    rules = [PartialRule(PartialView(), PartialCommand.of(SPACE3, **cmd), q=qv, e=e, i=5)
             for cmd, qv, e, _, _ in TABLE_6_2]
    for evaluation in ("tree", "brute"):
        L = PartialRuleLearner(fd, SPACE3, PartialRuleConfig(initial_rules="empty", evaluation=evaluation),
                               rng=np.random.default_rng(0), rules=rules)
        L.act(np.array([True]))
        order = [L.table.rule(int(s)).command for s in L.last_order[:8]]
        assert order == [r.command for r in rules]
        assert L.last_evaluation.value == 8
        rho = [row["relevance"] for row in L.explain(np.array([True]))]
        assert max(rho) == pytest.approx(0.99 / 1.1)


def _random_case(rng):
    n_motors = int(rng.integers(1, 5))
    motors = {f"m{k}": [f"v{v}" for v in range(int(rng.integers(2, 4)))] for k in range(n_motors)}
    banned = set()
    if rng.random() < 0.3:
        allc = list(itertools.product(*(range(len(v)) for v in motors.values())))
        banned = {allc[int(k)] for k in rng.choice(len(allc), size=len(allc) // 3, replace=False)}
    space = ActionSpace.of(motors, incompatible=(lambda c: c in banned) if banned else None)
    n = int(rng.integers(1, 40))
    rows = np.full((n + 1, n_motors), -1, dtype=np.int64)
    for k in range(n):
        for m, vals in enumerate(motors.values()):
            if rng.random() < 0.4:
                rows[k, m] = rng.integers(len(vals))
    rows = np.unique(rows[:n], axis=0)
    rows = np.vstack([rows[rng.permutation(len(rows))], np.full((1, n_motors), -1)])   # w∅ last
    # few distinct values so that ties in q and in guesses happen
    q = rng.integers(0, 4, len(rows)).astype(float)
    ga = q + rng.integers(-2, 3, len(rows))
    return space, rows, q, ga


def _same(a, b):
    assert a.value == b.value and a.guess == b.guess and a.best == b.best
    assert np.array_equal(a.candidates, b.candidates)
    assert np.array_equal(a.winners, b.winners)


@TREES
def test_tree_and_brute_force_identical_on_random_rule_sets(compiled):
    rng = np.random.default_rng(12345)
    for _ in range(300):
        space, rows, q, ga = _random_case(rng)
        _same(Tree(space, compiled).evaluate(rows, q, ga), brute_force(_acc(space, rows), q, ga))


@TREES
@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_tree_and_brute_force_identical_hypothesis(compiled, seed):
    space, rows, q, ga = _random_case(np.random.default_rng(seed))
    _same(Tree(space, compiled).evaluate(rows, q, ga), brute_force(_acc(space, rows), q, ga))


@NEEDS_NUMBA
def test_the_compiled_tree_builds_the_python_one():
    """Same rules used and leaves, and on a prefix of the ranking the same answer
    (None while a node stays open), rows read from a command table."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        space, rows, q, ga = _random_case(rng)
        order = np.arange(len(rows))
        for k in (1, len(rows) // 2, len(rows)):
            py, nb = Tree(space, compiled=False), Tree(space, compiled=True)
            a = py.evaluate(rows, q, ga, prefix=True, rows=order[:k])
            b = nb.evaluate(rows, q, ga, prefix=True, rows=order[:k])
            assert (a is None) == (b is None)
            assert (py.rules_used, py.leaf_count) == (nb.rules_used, nb.leaf_count)
            if a is not None:
                _same(a, b)


def test_first_accordant_is_the_first_row_in_accordance():
    """Brute force gives, per column, the first True row or -1, with few combinations
    (argmax) and many (multiply-and-max, also past 255 rows: wider keys), and with no
    row at all."""
    rng = np.random.default_rng(3)
    for n, nc, density in ((0, 97, 0.5), (1, 97, 0.5), (7, 5, 0.2), (7, 300, 0.2), (255, 300, 0.01),
                           (256, 300, 0.01), (700, 300, 0.002), (40, 20, 0.01)):
        acc = rng.random((n, nc)) < density
        want = np.array([np.flatnonzero(col)[0] if col.any() else -1 for col in acc.T], dtype=np.int64)
        assert np.array_equal(first_accordant(acc), want)


@TREES
def test_one_tree_reused_agrees_with_brute_force(compiled):
    """A Tree keeps the masks of the commands it has seen; reused over many rule sets
    (as the learner does) it still agrees with brute force, and its lazily unpacked
    per-combination arrays equal brute force's."""
    rng = np.random.default_rng(99)
    space = ActionSpace.of({"m0": ["a", "b", "c"], "m1": ["a", "b"], "m2": ["a", "b"]})
    tree = Tree(space, compiled)
    for _ in range(200):
        n = int(rng.integers(1, 30))
        rows = np.where(rng.random((n, 3)) < 0.5, -1, rng.integers(0, 2, (n, 3)))
        rows = np.vstack([rows, np.full((1, 3), -1)])
        q = rng.integers(0, 4, len(rows)).astype(float)
        ga = q + rng.integers(-2, 3, len(rows))
        by_tree, by_brute = tree.evaluate(rows, q, ga), brute_force(_acc(space, rows), q, ga)
        _same(by_tree, by_brute)
        assert np.array_equal(by_tree.values, by_brute.values)
        assert np.array_equal(by_tree.guesses, by_brute.guesses)


def test_brute_force_with_the_trees_guesses_makes_the_same_decisions():
    """Figure 6.18's paired runs: the learner with brute force given the tree's guesses
    (one per active rule) takes the tree learner's steps and ends with its statistics."""
    from pcbl.experiments import tree_vs_brute as tvb
    from sim2d.landmarks import MOTORS

    space = ActionSpace.of(dict(MOTORS) | {"void0": ("0", "1"), "void1": ("0", "1")})
    params = tvb.TreeVsBruteParameters(trials=3)
    _, tree_steps, by_tree = tvb.learning_run("tree", params, 4, space)
    _, brute_steps, by_brute = tvb.learning_run("same-draws", params, 4, space)
    assert tree_steps == brute_steps and tvb._same_run(by_tree, by_brute)
    _, _, compared = tvb.learning_run("compare", params, 4, space)
    assert compared.tally["decisions"] == sum(tree_steps) and compared.tally["mismatches"] == 0


def test_rank_prefix_is_a_prefix_of_rank():
    rng = np.random.default_rng(7)
    for _ in range(100):
        n = int(rng.integers(1, 300))
        slots = np.sort(rng.choice(1000, size=n, replace=False))
        rho = rng.integers(0, 5, n) / 4.0                 # many ties
        full = rank(slots, rho)
        for k in (1, 5, 64):
            pre = rank_prefix(slots, rho, k)
            assert len(pre) >= min(k, n) and np.array_equal(pre, full[: len(pre)])


def test_missing_empty_rule_is_reported():
    rows = _rows(SPACE3, [{"m1": "v1"}])
    with pytest.raises(ValueError, match="w∅"):
        Tree(SPACE3).evaluate(rows, np.zeros(1), np.zeros(1))
    with pytest.raises(ValueError, match="w∅"):
        brute_force(_acc(SPACE3, rows), np.zeros(1), np.zeros(1))
