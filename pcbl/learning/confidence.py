"""The per-rule equations of section 6.2: confidence, MAM learning rate, epsilon_w,
relevance and the guess.  All functions accept scalars or numpy arrays."""
from __future__ import annotations

import numpy as np


def confidence(i, beta: float, eta: float):
    """c_w = confidence_function(i_w) (section 6.2, Figure 6.3).

    The text asks for a non-decreasing, sigmoid-like function on [0, beta] that
    "increases slowly for low values of i_w" and reaches beta at i_w = eta (section 6.2); the figure itself is lost, so we use the smoothstep
    beta * (3x^2 - 2x^3), x = clip(i/eta, 0, 1): 0 at i = 0, zero slope at both ends,
    exactly beta from i = eta on.  It is the simplest polynomial that is S-shaped on
    [0, eta]: a straight line does not start slowly, and beta x^2 starts slowly but
    reaches beta at its steepest, not "sigmoid-like" (section 6.2).
    """
    x = np.clip(np.asarray(i, dtype=np.float64) / float(eta), 0.0, 1.0)
    c = beta * x * x * (3.0 - 2.0 * x)
    return float(c) if np.ndim(c) == 0 else c


def learning_rate(i, alpha: float):
    """MAM learning rate m_w = max{alpha, 1/(i_w + 1)} (section 6.2)."""
    m = np.maximum(alpha, 1.0 / (np.asarray(i, dtype=np.float64) + 1.0))
    return float(m) if np.ndim(m) == 0 else m


def epsilon(e, c, e_bar: float):
    """epsilon_w = e_w c_w + e_bar (1 - c_w) (section 6.2)."""
    return e * c + e_bar * (1.0 - c)


def relevance(e, c):
    """rho(e_w, c_w) = c_w / (1 + e_w) (section 6.2.1)."""
    return c / (1.0 + e)


def guess(q, eps, u):
    """guess = q_w + 2 random(-eps_w, eps_w) (Algorithm 6.2); ``u`` is uniform on [-1, 1].

    So the guess is uniform on I_w = [q_w - 2 eps_w, q_w + 2 eps_w] (section 6.2.1).
    """
    return q + 2.0 * eps * u


def interval(q, eps):
    """I_w = [q_w - 2 eps_w, q_w + 2 eps_w] (section 6.2.1)."""
    return q - 2.0 * eps, q + 2.0 * eps


def similarity_of_intervals(q1, eps1, q2, eps2):
    """|I_w ∩ I_w'| / max{|I_w|, |I_w'|} (section 6.2.3).

    When both intervals have zero width the ratio is 0/0; we take 1 if they are the
    same point and 0 otherwise.
    """
    lo1, hi1 = interval(q1, eps1)
    lo2, hi2 = interval(q2, eps2)
    inter = np.maximum(0.0, np.minimum(hi1, hi2) - np.maximum(lo1, lo2))
    width = np.maximum(hi1 - lo1, hi2 - lo2)
    with np.errstate(divide="ignore", invalid="ignore"):
        sim = np.where(width > 0, inter / np.where(width > 0, width, 1.0), np.where(q1 == q2, 1.0, 0.0))
    return float(sim) if np.ndim(sim) == 0 else sim
