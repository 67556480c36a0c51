"""The partial rule learning algorithm (Categorization System, chapter 6).

:class:`PartialRuleLearner` is Algorithm 6.1 or, with ``restructured=True``, its
re-structured form Algorithm 6.5 (one action evaluation per time slice gives both the
next action and the goodness v of the new situation), with the Statistics Update of
Algorithm 6.3 and the Partial Rule Management of Algorithm 6.4.  Rule activation, ranking,
evaluation and statistics update are numpy operations over the rows of a
:class:`~pcbl.learning.rules.RuleTable` or, with numba, compiled loops that give the same
results bit for bit (:mod:`pcbl.learning.kernels`; up to 128 combinations they find the
winners without ranking AC).

Call pattern (see :mod:`pcbl.learning.protocol`)::

    a = learner.act(obs)                       # Action Evaluation (6.5: first slice only)
    obs, r, terminated, truncated, _ = env.step(a)
    learner.learn(r, obs, terminated, truncated)   # AC_ant <- AC; AC <- active;
                                               # (6.5: Action Evaluation;) Statistics
                                               # Update; Partial Rule Management

Interpretations of the text (each also noted where it is coded):

* the pseudocode of Algorithm 6.3 is executed in the order written (section 6.2.2):
  e_w uses the already updated q_w, and ``q ∈ I_w`` is tested with the updated q_w
  and e_w (and the confidence of the old i_w), the interval "current" at the test
  (section 6.2.2).  It is the one reading under which the text holds together: at i_w = 0
  the MAM rate is 1 (section 6.2), so the update gives q_w = q, e_w = 0 and q ∈ I_w
  whatever the initial values, as section 6.2.2 says ("the initial values of q_w and
  e_w have no influence on the future values").  e_w from the old q_w would keep the
  initial q_w in e_w, and testing the prediction before the update could miss at
  i_w = 0, where min(η-1, i_w-1) = -1 leaves 1/(i_w+1) undefined; as written, a miss
  needs i_w >= 1, so i_w never goes below 0;
* ē uses q_min, q_max over the observed q, as Algorithm 6.3 writes it (section 6.2.2; "the extreme values of q_w effectively observed", section 6.2, are the
  observed samples of q_w), from ē = 0, q_max = -inf, q_min = +inf (Algorithm 6.1);
* a rule whose returns were all equal has e_w = 0 and, from i_w = η on, relevance
  β/(1+0) = β, the most any rule can have: it wins every combination it is in
  accordance with until that combination is executed while its view is observed.  The
  text means it so: ρ(0, 1) = 1 (section 5.3.3), "we discourage the execution of clearly
  non-optimal actions: actions for which we know for sure that they provide a low
  average reward" (section 5.3.3), and Table 6.1's w4 and w6 are such rules (e_w = 0.0
  at confidence β, section 6.3); the exploration left to them is
  ±2ē(1-β) (section 6.2).  Before the first reward every q is 0 and ē = 0, so rules are
  confirmed at q_w = e_w = 0 as well; nothing in the text prevents that;
* Algorithm 6.4 is executed after 6.3, in Algorithm 6.1's order and with "the value
  of q ... calculated in the Statistics Update procedure" (section 6.2.3), so
  winner(AC_ant, a), its q_w and ē are the updated ones;
* the guesses follow the evaluator: brute force is Algorithm 6.2, "For each
  combination ... guess(a') <- q_w + 2 random(-eps_w, eps_w)" (section 6.2), one
  draw per combination, so combinations won by the same rule get independent
  guesses; the tree is Algorithm 6.6, one draw per active rule (section 6.5.1), so
  all the combinations of a leaf share one guess.  The two evaluators give the same
  winners and the same v; their choices agree only in distribution;
* ties in relevance are broken by slot (lower first: the initial rules, then the
  generated ones in the slots they got; a freed slot is reused); a ← arg max guess(a')
  picks at random among exactly tied combinations (brute force; "we can choose it at
  random", section 6.5.1) and, in the tree, among the best leaf's combinations after
  the strict ``>`` of Algorithm 6.7;
* rule generation prefers pairs by the sum of |q_wi - q| c_wi + e (1 - c_wi) of both
  members (ties broken at random, pairs that would duplicate an existing rule or be
  contradictory skipped), over all the pairs of AC_ant(a) (section 6.2.3); "low
  confidence index" for the redundancy rule means i_w < η; parents of live rules and
  w∅ are never eliminated; new rules start with q = e = i = 0 like the initial ones.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pcbl.learning import confidence as eq
from pcbl.learning import kernels
from pcbl.learning.actions import ActionSpace
from pcbl.learning.evaluation import (Evaluation, SlotEvaluation, Tree, first_accordant,
                                      per_combination, rank, rank_prefix)
from pcbl.learning.features import FeatureDetectors, Literal
from pcbl.learning.rules import EMPTY_RULE, PartialCommand, PartialRule, PartialView, RuleTable


@dataclass
class PartialRuleConfig:
    """Parameters of the partial rule learner; defaults are the landmark task's (section 6.3)."""

    gamma: float = 0.9
    """Discount factor γ of q = r_a + γ v (Algorithm 6.3); γ = 0.9 for the landmark task (section 6.3)."""
    beta: float = 0.99
    """Top value β ≤ 1 of the confidence function (section 6.2); 0.99 in section 6.3."""
    eta: int = 5
    """Confidence index η at which the confidence reaches β (section 6.2), also the cap of i_w
    after a surprising reward (Algorithm 6.3); η = 5 in section 6.3."""
    alpha: float = 0.1
    """Floor α of the MAM learning rate m_w = max{α, 1/(i_w+1)} (section 6.2); α = 0.1 in section 6.3."""
    tau: int = 5
    """τ: at most τ new rules per wrong prediction, and the room kept free (Algorithm 6.4); τ = 5."""
    mu: int = 200
    """μ: the maximal number of partial rules in the controller (section 6.2.3); μ = 200."""
    lam: float = 0.95
    """λ: rules with redundancy above λ are eliminated when room is needed (section 6.2.3); λ = 0.95."""
    restructured: bool = False
    """False: Algorithm 6.1, as used for the landmark task of section 6.3 (the action is
    evaluated after the update; v comes from a second, noise-free evaluation).  True: the
    re-structured Algorithm 6.5 of section 6.5.1 (one action evaluation per slice gives
    both v and the next action; the last reward reaches the decisions one slice late)."""
    evaluation: str = "brute"
    """Action evaluation: "brute" (Algorithm 6.2: brute force over the combinations, one
    random guess per combination; vectorised with numpy) or "tree" (Algorithms 6.6-6.7:
    one random guess per active rule).  Same winners and v; the choices differ only in
    how the random guesses are drawn."""
    completion: str = "random"
    """How one combination is chosen among those of the best leaf (section 6.5.1: "at random
    or ... according to its similarity with the previously executed action"): "random" or
    "similar" (fewest motors changed, then lowest index).  Before any reward is seen every
    combination ties and "similar" keeps repeating the last action (no exploration at
    all: on the landmark task no trial ever ends), so use it only with informed rules."""
    initial_rules: str = "order2"
    """Initial controller: "order2" = w∅ and all (v(fd), c(ea)), (v(¬fd), c(ea)) (Algorithm 6.1);
    "order1" = w∅ and all (v(fd), TRUE_c), (v(¬fd), TRUE_c), (TRUE_v, c(ea)) (section 6.1);
    "empty" = w∅ only (plus any hand-written rules)."""
    generation: bool = True
    """False: the controller keeps its initial rules; no partial rule is generated or
    eliminated (Algorithm 6.4 is skipped; "without the partial rule generation
    procedure", Figure 6.14)."""
    pair_candidates: int = 32
    """Rule generation first builds the pairs of the this-many rules of AC_ant(a) that best
    minimise |q_wi - q| c_wi + e (1 - c_wi), and more only when those give too few new
    rules; the rules made are those of all the pairs of AC_ant(a) (Algorithm 6.4), so this
    changes only the cost."""


class PartialRuleLearner(kernels.UsesKernels):
    """Algorithm 6.5 with Algorithms 6.3 and 6.4 (see the module docstring)."""

    def __init__(self, features: FeatureDetectors, space: ActionSpace,
                 config: PartialRuleConfig | None = None, *, rng: np.random.Generator,
                 rules: Sequence[PartialRule] = ()):
        self.features, self.space = features, space
        self.config = config = config or PartialRuleConfig()
        if config.evaluation not in ("tree", "brute") or config.completion not in ("random", "similar"):
            raise ValueError(f"bad evaluation/completion in {config}")
        self.rng = rng
        initial = initial_controller(features, space, config.initial_rules)
        self.table = RuleTable(features, space, max(config.mu, len(initial) + len(rules)) + config.tau + 1)
        for rule in initial:
            self.table.insert(rule)
        for rule in rules:                        # hand-written rules with given statistics
            slot = self.table.slot_of(rule)
            if slot is None:
                self.table.insert(rule)
            else:
                self.table.q[slot], self.table.e[slot], self.table.i[slot] = rule.q, rule.e, rule.i
        self._tree = Tree(space)
        # the compiled loops (pcbl.learning.kernels) or numpy: the same results
        self._bind_kernels(kernels.compiled() is not None and len(features) > 0)
        self._best_rho, self._best_slot = np.zeros(0), np.zeros(0, dtype=np.int64)   # their scratch
        self._prefix = 64                         # ranking prefix length that sufficed last
        # one motor: the motor value of each valid combination (winners without acc)
        self._values = space.combinations[:, 0].copy() if space.n_motors == 1 else None
        # confidence_function on 0..eta (it is constant beta from eta on): a lookup table
        self._conf = np.asarray(eq.confidence(np.arange(config.eta + 1), config.beta, config.eta), dtype=np.float64)
        self.refresh(self.table.live_slots())
        self._full = features.mask()
        self.e_bar = 0.0
        self.q_min, self.q_max = np.inf, -np.inf
        self._ac = np.zeros(0, dtype=np.int64)
        self._ac_version = 0                      # the table's removals when AC was taken
        self._ac_obs: np.ndarray | None = None
        self._pending: tuple[np.ndarray, int] | None = None
        self.last_action: int | None = None
        self._last: tuple[Evaluation | None, np.ndarray | None] = (None, None)
        self._compact: tuple | None = None        # the compiled path's last evaluation, not yet ranked
        self.steps = 0
        self.rules_created = 0
        self.rules_removed = 0
        self.removed_redundant = 0
        self.removed_creation_error = 0

    @property
    def _compiled_winners(self) -> bool:
        """The compiled winner search visits every combination of every active command:
        faster than ranking a prefix only for small spaces."""
        return self.space.n_combinations <= _COMPILED_WINNERS and self._kernels is not None

    # -- the Learner protocol ---------------------------------------------------------
    def act(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=bool)
        if self._pending is not None and _same_observation(self._pending[0], obs):
            k = self._pending[1]                  # Algorithm 6.5: chosen while learning
        else:
            if self._ac_obs is None or not _same_observation(self._ac_obs, obs):
                self._set_active(obs)             # first slice of an episode
            elif self._ac_version != self.table.removals:    # drop eliminated rules
                self._ac = self.table.still_in(self._ac, self._ac_version)
                self._ac_version = self.table.removals
            k = self._choose(self._evaluate(self._ac))    # Algorithm 6.1: Action Evaluation
        self._pending = None
        self._ac_obs = None
        self.last_action = k
        return self.space.combinations[k]

    def learn(self, reward: float, next_observation: np.ndarray,
              terminated: bool, truncated: bool = False) -> None:
        obs = np.asarray(next_observation, dtype=bool)
        if self.config.restructured:              # Algorithm 6.5
            ant, ev = self.observe(obs, evaluate=not terminated)
            v = 0.0 if terminated else ev.value
            if not terminated:
                self._pending = (obs.copy(), self._choose(ev))
        else:                                     # Algorithm 6.1
            ant, _ = self.observe(obs, evaluate=False)
            v = 0.0 if terminated else self.goodness(self._ac)
            if not (terminated or truncated):
                self._ac_obs = obs.copy()
        self.update(ant, reward, v)
        if terminated or truncated:
            self._pending = None

    # -- the steps of one time slice (also used by MultiRewardLearner) -----------------
    def observe(self, obs: np.ndarray, evaluate: bool = True) -> tuple[np.ndarray, Evaluation | None]:
        """AC_ant <- AC; AC <- active rules of ``obs``; Action Evaluation (optional).

        Returns AC_ant(a) for the last executed action ``a`` and the evaluation."""
        a = self.last_action
        if a is None:
            raise RuntimeError("learn() before act()")
        ant, version = self._ac, self._ac_version
        compiled = self._kernels
        if compiled is not None:                  # the same in one compiled call
            t = self.table
            if obs.shape != (len(self.features),):
                self.features.pack(obs)           # raises the error of a bad observation
            self._ac, ant = compiled.observe(obs, self._full, t.pos, t.neg, t.top, ant, version, t.removed_at,
                                             t.cmd_id, t.command_acc, a)
            self._ac_version = t.removals
            return ant, self._evaluate(self._ac) if evaluate else None
        self._set_active(obs)
        ev = self._evaluate(self._ac) if evaluate else None
        ant = self.table.still_in(ant, version)               # drop rules removed since
        return ant[self.table.accordance(ant, a)], ev                # AC_ant(a)

    def update(self, ant: np.ndarray, reward: float, v: float) -> None:
        """Statistics Update (Algorithm 6.3) and Partial Rule Management (Algorithm 6.4)
        with q = r_a + gamma v."""
        q = float(reward) + self.config.gamma * v
        w = self._statistics_update(ant, q)
        self._rule_management(ant, q, w)
        self.last_action = None
        self.steps += 1

    # -- helpers ------------------------------------------------------------------------
    def _set_active(self, obs: np.ndarray) -> None:
        packed = self.features.pack(obs)
        if self._kernels is not None:
            t = self.table
            self._ac = self._kernels.active(t.pos, t.neg, t.top, packed, self._full & ~packed)
        else:
            self._ac = self.table.active(packed, self._full)
        self._ac_version = self.table.removals

    def _c(self, i: np.ndarray) -> np.ndarray:
        """c_w = confidence_function(i_w), by table lookup (i_w is an integer)."""
        return self._conf[np.minimum(i, self.config.eta)]

    def refresh(self, slots: np.ndarray) -> None:
        """Recompute the cached confidence and relevance of ``slots`` from i and e."""
        t = self.table
        t.c[slots] = c = self._c(t.i[slots])
        t.rho[slots] = eq.relevance(t.e[slots], c)

    def _stats(self, slots: np.ndarray):
        t = self.table
        c = t.c[slots]
        return c, t.rho[slots], eq.epsilon(t.e[slots], c, self.e_bar)

    def _ranked(self, ac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The first slots of AC ranked by relevance and the winner of every valid
        combination (its position among them): a prefix long
        enough to hold a rule in accordance with every valid combination (the winners
        of all combinations are among the first rules; Algorithm 6.6 stops as soon as
        every node is closed).  The prefix starts at the length that sufficed last time
        (at least 64) and is widened until it covers every combination; any sufficient
        prefix gives the same winners."""
        t = self.table
        rho = t.rho[ac]
        k = self._prefix
        while True:
            r = rank_prefix(ac, rho, k)
            order = ac[r]
            winners = first_accordant(t.accordance(order))
            if len(r) == len(ac) or (winners >= 0).all():
                break
            k *= 4
        if (winners < 0).any():
            raise ValueError("some combination has no active rule in accordance (is w∅ present?)")
        self._adapt_prefix(k, len(r))
        return order, winners

    def _adapt_prefix(self, k: int, used: int) -> None:
        """The prefix to start from next time: ``k`` if it had to be widened, else
        halfway to the ``used`` length (at least 64)."""
        self._prefix = max(64, k if k > self._prefix else (self._prefix + used) // 2)

    def _guesses(self, slots: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """q_w and guess q_w + 2 u ε_w of ``slots``, ``u`` uniform on [-1, 1] (one per slot)."""
        t = self.table
        q = t.q[slots]
        return q, eq.guess(q, eq.epsilon(t.e[slots], t.c[slots], self.e_bar), u)

    def _winners(self, ac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The winner of every valid combination: ``order`` (the distinct winners by
        decreasing relevance, ties by slot) and ``winners`` (each combination's position
        in it), the same as :meth:`_ranked` gives.  With one motor no ranking is needed:
        a combination's winner is the most relevant active rule giving the motor its
        value or, if more relevant, the most relevant rule with no command (w∅ among
        them); ties go to the lower slot, and ``ac`` is sorted by slot."""
        if self._values is None:
            return self._ranked(ac)
        t = self.table
        rho = t.rho[ac]
        vals = t.cmd[ac, 0] + 1                   # 0: no command
        best = np.full(len(self.space.motors[0].values) + 1, -np.inf)
        np.maximum.at(best, vals, rho)
        top = np.flatnonzero(rho == best[vals])
        first = np.full(len(best), len(ac))
        np.minimum.at(first, vals[top], top)      # the lowest slot among the most relevant
        own, free = first[self._values + 1], first[0]
        rho_own, rho_free = best[self._values + 1], best[0]
        pick = np.where((rho_own > rho_free) | ((rho_own == rho_free) & (own < free)), own, free)
        if (pick == len(ac)).any():
            raise ValueError("some combination has no active rule in accordance (is w∅ present?)")
        uniq, winners = np.unique(pick, return_inverse=True)
        r = np.lexsort((uniq, -rho[uniq]))
        rank_of = np.empty(len(r), dtype=np.int64)
        rank_of[r] = np.arange(len(r))
        return ac[uniq[r]], rank_of[winners]

    def _commands(self) -> np.ndarray:
        """The table's command masks, with scratch of one entry per command, for the kernels."""
        masks = self.table.command_masks()
        if len(self._best_slot) < len(masks):
            self._best_rho = np.zeros(2 * len(masks))
            self._best_slot = np.zeros(2 * len(masks), dtype=np.int64)
        return masks

    def _compiled_evaluation(self, ac: np.ndarray) -> Evaluation:
        """The evaluation by the compiled kernels: the winner of a combination is the
        best active rule of the best of the commands in accordance with it, so AC is
        not ranked (the ranking, :attr:`last_order`, and for brute force the winners'
        positions in it, are made only when read).  The random draws are the numpy
        path's: one per combination (brute) or per active rule, the j-th ranked getting
        the j-th (tree); the kernels turn them into ``uniform(-1, 1)``'s values."""
        t, nc = self.table, self.space.n_combinations
        args = (ac, t.rho, t.cmd_id, self._commands(), nc, self._best_rho, self._best_slot, t.q, t.e, t.c, self.e_bar)
        if self.config.evaluation == "tree":      # Algorithms 6.6-6.7's outcome, from the winners
            winners, vg, value, guess, best, cand, rho = self._kernels.evaluate_tree(*args, self.rng.random(len(ac)))
            if len(winners):
                ev = Evaluation(float(value), float(guess), int(best), cand, winners, vg[0], vg[1])
        else:                                     # Algorithm 6.2: one guess per combination
            won, vg, value, guess, cand, rho = self._kernels.evaluate_brute(*args, self.rng.random(nc))
            if len(won):
                ev = SlotEvaluation(float(value), float(guess), cand, vg[0], vg[1], won, ac, rho)
        if not len(rho):
            raise ValueError("some combination has no active rule in accordance (is w∅ present?)")
        self._last, self._compact = (ev, None), (ac, rho)
        return ev

    def _evaluate(self, ac: np.ndarray) -> Evaluation:
        """Action Evaluation: rank AC by relevance, winner-takes-all, and the guesses of
        Algorithm 6.2 (brute: one per combination, from its winner's interval I_w) or
        Algorithm 6.6 (tree: one per active rule).

        The tree is built on a prefix of the ranking, widened 4x while a node stays
        open (Algorithm 6.6 stops once every node is closed, so any prefix that closes
        them gives the same tree); one uniform number is drawn per active rule whatever
        the prefix, the j-th ranked rule getting the j-th, so the random stream and the
        decisions do not depend on it."""
        t = self.table
        if self._compiled_winners:
            return self._compiled_evaluation(ac)
        if self.config.evaluation == "tree":
            u = self.rng.uniform(-1.0, 1.0, len(ac))
            rho, k = t.rho[ac], self._prefix
            while True:                           # Algorithm 6.6 on a prefix of the ranking
                r = rank_prefix(ac, rho, k)
                order = ac[r]
                qo, ga = self._guesses(order, u[: len(r)])
                ev = self._tree.evaluate(t.cmd, qo, ga, prefix=len(r) < len(ac), rows=order)
                if ev is not None:
                    break
                k *= 4                            # a node stayed open: a longer prefix
            self._adapt_prefix(k, self._tree.rules_used)
        else:                                     # Algorithm 6.2: one guess per combination
            order, winners = self._winners(ac)
            u = self.rng.uniform(-1.0, 1.0, len(winners))
            ev = per_combination(winners, *self._guesses(order[winners], u))
        self.last_evaluation, self.last_order = ev, order
        return ev

    # the last evaluation and the ranking it used, for introspection (Table 6.1 traces)
    @property
    def last_evaluation(self) -> Evaluation | None:
        return self._ranked_last()[0]

    @last_evaluation.setter
    def last_evaluation(self, ev: Evaluation | None) -> None:
        self._last, self._compact = (ev, self._last[1]), None

    @property
    def last_order(self) -> np.ndarray | None:
        """The active rules of the last evaluation ranked by relevance (a prefix that
        holds the winners); the evaluation's ``best`` and ``winners`` are positions in it."""
        return self._ranked_last()[1]

    @last_order.setter
    def last_order(self, order: np.ndarray | None) -> None:
        self._last, self._compact = (self._last[0], order), None

    def _ranked_last(self) -> tuple[Evaluation | None, np.ndarray | None]:
        """The compiled path ranks AC only when the ranking is read, from the
        relevances its evaluation saw."""
        if self._compact is not None:
            ac, rho = self._compact
            self._last, self._compact = (self._last[0], ac[rank(ac, rho)]), None
        return self._last

    def goodness(self, ac: np.ndarray) -> float:
        """v = max over a' of q_winner(AC, a') (Algorithm 6.3), without random guesses."""
        if self._compiled_winners:
            t = self.table
            v = self._kernels.goodness(ac, t.rho, t.cmd_id, self._commands(), self.space.n_combinations,
                                       self._best_rho, self._best_slot, t.q)
            if np.isnan(v):
                raise ValueError("some combination has no active rule in accordance (is w∅ present?)")
            return float(v)
        order, winners = self._winners(ac)
        return float(self.table.q[order][winners].max())

    def _choose(self, ev: Evaluation) -> int:
        cand = ev.candidates
        if len(cand) == 1:
            return int(cand[0])
        if self.config.completion == "random":
            return int(cand[self.rng.integers(len(cand))])
        if self.last_action is None:
            return int(cand[0])
        combos = self.space.combinations
        changed = (combos[cand] != combos[self.last_action]).sum(axis=1)
        return int(cand[np.argmin(changed)])

    def _statistics_update(self, ant: np.ndarray, q: float) -> int | None:
        """Algorithm 6.3, vectorised over AC_ant(a), in the order the pseudocode writes it.
        The compiled kernel also returns winner(AC_ant, a) (-1: none), the numpy code None."""
        t, cfg = self.table, self.config
        w, compiled = None, self._kernels
        if compiled is not None:
            w = compiled.statistics_update(ant, q, t.q, t.e, t.i, t.c, t.rho, self._conf, cfg.alpha, cfg.eta,
                                                self.e_bar)
        else:
            self._statistics_update_numpy(ant, q)
        self.q_min, self.q_max = min(self.q_min, q), max(self.q_max, q)
        c0 = float(self._conf[min(int(t.i[0]), cfg.eta)])
        self.e_bar = float(t.e[0] * c0 + ((self.q_max - self.q_min) / 2.0) * (1.0 - c0))
        return w

    def _statistics_update_numpy(self, ant: np.ndarray, q: float) -> None:
        t, cfg = self.table, self.config
        i = t.i[ant]
        m = np.maximum(cfg.alpha, 1.0 / (i + 1.0))            # MAM learning rate
        qw = t.q[ant] * (1.0 - m) + q * m
        ew = t.e[ant] * (1.0 - m) + np.abs(qw - q) * m       # uses the updated q_w, as written
        c = t.c[ant]                                          # confidence of the old i_w
        eps = eq.epsilon(ew, c, self.e_bar)
        inside = np.abs(q - qw) <= 2.0 * eps                  # q ∈ I_w, tested after the update
        # a miss needs i_w >= 1 (at i_w = 0, m_w = 1 gives q_w = q): i_w stays >= 0
        t.i[ant] = i = np.where(inside, i + 1, np.minimum(cfg.eta - 1, i - 1))
        t.q[ant], t.e[ant] = qw, ew
        t.c[ant] = c = self._c(i)
        t.rho[ant] = eq.relevance(ew, c)

    def _rule_management(self, ant: np.ndarray, q: float, w: int | None = None) -> None:
        """Algorithm 6.4; ``w``: winner(AC_ant, a) if known."""
        if len(ant) == 0 or not self.config.generation:
            return
        t, cfg = self.table, self.config
        if w is None:
            w = ant[int(np.argmax(t.rho[ant]))]               # winner(AC_ant, a); ant is sorted by slot
        err = abs(float(t.q[w]) - q)
        if not err > self.e_bar:
            return
        if t.size > cfg.mu - cfg.tau:
            version = t.removals
            self._eliminate_redundant()
            if t.size > cfg.mu - cfg.tau:
                self._eliminate_by_creation_error(err)
            ant = t.still_in(ant, version)                    # rules just eliminated are gone
        self._generate(ant, q, err)

    def redundancy(self, slots: np.ndarray) -> np.ndarray:
        """redundancy(w) = max over the parents of |I_w ∩ I_p| / max{|I_w|, |I_p|} (section
        6.2.3); 0 for initial rules and for rules with i_w < η (low confidence)."""
        t = self.table
        p1, p2 = t.parent1[slots], t.parent2[slots]
        has = (p1 >= 0) & (t.i[slots] >= self.config.eta)
        red = np.zeros(len(slots))
        if has.any():
            s, a, b = slots[has], p1[has], p2[has]
            _, _, es = self._stats(s)
            _, _, ea = self._stats(a)
            _, _, eb = self._stats(b)
            red[has] = np.maximum(eq.similarity_of_intervals(t.q[s], es, t.q[a], ea),
                                  eq.similarity_of_intervals(t.q[s], es, t.q[b], eb))
        return red

    def _removable(self) -> np.ndarray:
        t = self.table
        live = t.live_slots()
        return live[(live != 0) & (t.children[live] == 0)]   # w∅ and parents protected

    def _eliminate_redundant(self) -> None:
        t, cfg = self.table, self.config
        if self._kernels is not None:
            drop = self._kernels.redundant(t.top, t.ids, t.children, t.parent1, t.parent2, t.i, t.q, t.e, t.c,
                                           cfg.eta, self.e_bar, cfg.lam)
        else:
            cand = self._removable()
            drop = cand[self.redundancy(cand) > cfg.lam]
        self.table.remove(drop)
        self.rules_removed += len(drop)
        self.removed_redundant += len(drop)

    def _eliminate_by_creation_error(self, err: float) -> None:
        t = self.table
        if self._kernels is not None:
            cand = self._kernels.low_creation_error(t.top, t.ids, t.children, t.creation_error, err)
            ce = t.creation_error[cand]
        else:
            cand = self._removable()
            ce = t.creation_error[cand]
            cand, ce = cand[ce < err], ce[ce < err]
        tau = self.config.tau
        if len(cand) > tau:                       # only the tau lowest need sorting
            kth = np.partition(ce, tau - 1)[tau - 1]
            cand, ce = cand[ce <= kth], ce[ce <= kth]
        drop = cand[np.lexsort((cand, ce))[:tau]]
        t.remove(drop)
        self.rules_removed += len(drop)
        self.removed_creation_error += len(drop)

    def _generate(self, ant: np.ndarray, q: float, err: float) -> None:
        """Partial Rule Generation (Algorithm 6.4): compose pairs of AC_ant(a) (never w∅),
        preferring pairs of small |q_wi - q| c_wi + e (1 - c_wi) (the sum over both
        members; ties at random), skipping pairs that would be a syntactic duplicate or
        could never be used, until τ rules are made or ‖C‖ = μ.

        Only the pairs among the ``k`` best rules are built, ``k`` starting at
        ``pair_candidates``: a pair holding a rule beyond them scores at least
        s_0 + s_k, so the pairs below that bound are, in the same order, the first of
        all the pairs of AC_ant(a); ``k`` doubles while they give too few new rules."""
        t, cfg = self.table, self.config
        cand = ant[ant != 0]
        room = min(cfg.tau, cfg.mu - t.size)
        if len(cand) < 2 or room <= 0:
            return
        c = t.c[cand]
        score = np.abs(t.q[cand] - q) * c + self.e_bar * (1.0 - c)
        o = np.lexsort((self.rng.random(len(cand)), score))
        cand, score = cand[o], score[o]
        k = min(len(cand), max(2, cfg.pair_candidates))
        while True:
            bound = score[0] + score[k] if k < len(cand) else np.inf
            new = self._new_pairs(cand[:k], score[:k], bound, room)
            if len(new) == room or k == len(cand):
                break
            k = min(len(cand), 2 * k)
        made = [t.insert_encoded(pos, neg, cmd, creation_error=err, parents=parents, key=key)
                for key, pos, neg, cmd, parents in new]
        if made:
            self.refresh(np.array(made))
        self.rules_created += len(made)

    def _new_pairs(self, cand: np.ndarray, score: np.ndarray, bound: float, room: int) -> list:
        """The first ``room`` compositions w1 ⊕ w2 of pairs of ``cand`` scoring below
        ``bound``, by score (then by position), that are consistent and not yet in C."""
        t = self.table
        if self._kernels is not None:
            a, b, pos, neg, cmd, keys = self._kernels.composed_pairs(cand, score, bound, t.pos, t.neg, t.cmd)
        else:
            a, b, pos, neg, cmd, keys = self._composed_pairs(cand, score, bound)
        new, seen = [], set()
        for j in range(len(a)):
            key = keys[j].tobytes()
            if key in t.keys or key in seen:     # no syntactic duplicates
                continue
            seen.add(key)
            new.append((key, pos[j], neg[j], cmd[j], (int(a[j]), int(b[j]))))
            if len(new) == room:
                break
        return new

    def _composed_pairs(self, cand: np.ndarray, score: np.ndarray, bound: float) -> tuple:
        """The usable compositions of the pairs of ``cand`` scoring below ``bound``, in
        order: members, views, commands and syntactic keys (the compiled
        ``composed_pairs`` gives the same)."""
        t = self.table
        ia, ib = np.triu_indices(len(cand), 1)
        total = score[ia] + score[ib]
        keep = total < bound
        ia, ib, total = ia[keep], ib[keep], total[keep]
        po = np.lexsort((ib, ia, total))
        a, b = cand[ia[po]], cand[ib[po]]
        ca, cb = t.cmd[a], t.cmd[b]
        ok = ~((((t.pos[a] & t.neg[b]) | (t.neg[a] & t.pos[b])) != 0).any(axis=1)
               | ((ca >= 0) & (cb >= 0) & (ca != cb)).any(axis=1))
        a, b, ca, cb = a[ok], b[ok], ca[ok], cb[ok]
        pos, neg, cmd = t.pos[a] | t.pos[b], t.neg[a] | t.neg[b], np.maximum(ca, cb)
        # the syntactic keys of all candidates at once (the bytes RuleTable.key makes)
        keys = np.concatenate([pos.view(np.uint8), neg.view(np.uint8),
                               cmd.astype(np.int16).view(np.uint8)], axis=1)
        return a, b, pos, neg, cmd, keys

    # -- introspection ----------------------------------------------------------------
    def rules(self) -> list[PartialRule]:
        return [self.table.rule(int(s)) for s in self.table.live_slots()]

    def explain(self, observation: np.ndarray) -> list[dict]:
        """For every valid combination: its winner rule and that rule's q, e, relevance
        (like Table 6.1), without drawing random numbers or changing any state."""
        t = self.table
        ac = t.active(self.features.pack(np.asarray(observation, dtype=bool)), self._full)
        _, rho, eps = self._stats(ac)
        r = rank(ac, rho)
        order = ac[r]
        winners = t.accordance(order).argmax(axis=0)
        out = []
        for k, pos in enumerate(winners):
            s = int(order[pos])
            out.append({"combination": self.space.describe(self.space.combinations[k]),
                        "rule": t.rule(s).describe(self.features, self.space),
                        "q": float(t.q[s]), "e": float(t.e[s]), "relevance": float(rho[r][pos]),
                        "epsilon": float(eps[r][pos])})
        return out


_COMPILED_WINNERS = 128
"""The most combinations for which the compiled winner search is used (the time of an
evaluation at mu = 10,000 on the reference task with 6 to 12 motors: the compiled
search is faster up to 128 combinations, slower from 256 on, 9x at 4,096)."""


def _same_observation(a: np.ndarray, b: np.ndarray) -> bool:
    """``np.array_equal`` of two observations, by their bytes when both are boolean."""
    if a.dtype == b.dtype == np.bool_:
        return a.shape == b.shape and a.tobytes() == b.tobytes()
    return bool(np.array_equal(a, b))


def initial_controller(features: FeatureDetectors, space: ActionSpace, kind: str) -> list[PartialRule]:
    """The initial rules of Algorithm 6.1 ("order2") or section 6.1 ("order1"), w∅ first."""
    rules = [EMPTY_RULE]
    lits = [Literal(k, p) for k in range(len(features)) for p in (True, False)]
    acts = space.elementary_actions()
    if kind == "order2":
        rules += [PartialRule(PartialView(frozenset([l])), PartialCommand(frozenset([a])))
                  for l in lits for a in acts]
    elif kind == "order1":
        rules += [PartialRule(PartialView(frozenset([l]))) for l in lits]
        rules += [PartialRule(PartialView(), PartialCommand(frozenset([a]))) for a in acts]
    elif kind != "empty":
        raise ValueError(f"unknown initial_rules {kind!r}")
    return rules


__all__ = ["PartialRuleConfig", "PartialRuleLearner", "initial_controller"]
