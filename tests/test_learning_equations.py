"""One test per equation of section 6.2 (pcbl.learning.confidence)."""
import numpy as np
import pytest

from pcbl.learning import confidence as eq


def test_confidence_starts_at_zero_and_reaches_beta_at_eta():
    assert eq.confidence(0, beta=0.99, eta=5) == 0.0
    assert eq.confidence(5, beta=0.99, eta=5) == pytest.approx(0.99)
    assert eq.confidence(50, beta=0.99, eta=5) == pytest.approx(0.99)


def test_confidence_is_non_decreasing_and_starts_slowly():
    c = eq.confidence(np.arange(0, 11), beta=0.8, eta=7)
    assert np.all(np.diff(c) >= 0) and c.max() == pytest.approx(0.8)
    # "increases slowly for low values of i_w": below the straight line to (eta, beta)
    assert c[1] < 0.8 / 7 and c[2] < 2 * 0.8 / 7


def test_mam_learning_rate_sequence():
    # m_w = max{alpha, 1/(i_w + 1)}: 1, 1/2, ..., 1/10, then alpha
    m = eq.learning_rate(np.arange(0, 15), alpha=0.1)
    assert m[:10] == pytest.approx([1 / (k + 1) for k in range(10)])
    assert np.all(m[9:] == 0.1)
    assert eq.learning_rate(0, 0.1) == 1.0


def test_epsilon_moves_from_average_error_to_rule_error():
    assert eq.epsilon(2.0, 0.0, 10.0) == 10.0
    assert eq.epsilon(2.0, 1.0, 10.0) == 2.0
    assert eq.epsilon(2.0, 0.25, 10.0) == pytest.approx(0.5 + 7.5)


def test_relevance_requirements_of_section_5_3_3():
    assert eq.relevance(0.0, 1.0) == 1.0          # rho(0, 1) = 1
    assert eq.relevance(3.0, 0.0) == 0.0          # rho(e, 0) = 0
    assert eq.relevance(1.0, 0.5) > eq.relevance(2.0, 0.5)
    assert eq.relevance(1.0, 0.4) < eq.relevance(1.0, 0.5)
    assert eq.relevance(0.1, 0.99) == pytest.approx(0.9)


def test_guess_is_uniform_on_the_interval():
    u = np.random.default_rng(0).uniform(-1, 1, 10_000)
    g = eq.guess(5.0, 0.5, u)
    lo, hi = eq.interval(5.0, 0.5)
    assert (lo, hi) == (4.0, 6.0)
    assert g.min() >= lo and g.max() <= hi and abs(g.mean() - 5.0) < 0.05
    assert eq.guess(5.0, 0.5, 1.0) == 6.0 and eq.guess(5.0, 0.5, -1.0) == 4.0


def test_similarity_of_intervals():
    assert eq.similarity_of_intervals(0.0, 1.0, 0.0, 1.0) == 1.0
    assert eq.similarity_of_intervals(0.0, 1.0, 10.0, 1.0) == 0.0
    # I = [-2, 2] and [0, 4]: overlap 2 over width 4
    assert eq.similarity_of_intervals(0.0, 1.0, 2.0, 1.0) == pytest.approx(0.5)
    # degenerate intervals: the same point or not
    assert eq.similarity_of_intervals(3.0, 0.0, 3.0, 0.0) == 1.0
    assert eq.similarity_of_intervals(3.0, 0.0, 4.0, 0.0) == 0.0


def test_confidence_is_s_shaped():
    """"sigmoid-like" (section 6.2): convex then concave on [0, eta], flat where it meets beta."""
    x = np.linspace(0, 10, 201)
    c = eq.confidence(x, beta=0.99, eta=10)
    curvature = np.diff(c, 2)
    assert (curvature[:95] > 0).all() and (curvature[105:] < 0).all()
    assert eq.confidence(9.99, 0.99, 10) == pytest.approx(0.99, abs=1e-5)
