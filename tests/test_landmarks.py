"""The landmark navigation task (section 6.3) and learning it with the partial rule learner."""
import numpy as np
import pytest

from pcbl.learning.actions import ActionSpace
from pcbl.learning.features import FeatureDetectors
from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
from pcbl.learning.rules import PartialCommand, PartialRule, PartialView
from sim2d import landmarks as lm
from sim2d.landmarks import (DETECTORS, MOTORS, LandmarkNavigation, run_trials, transition)

W, STAY, E = 0, 1, 2
N, S = 0, 2


def test_environment_contract():
    env = LandmarkNavigation()
    obs, info = env.reset(seed=1)
    assert obs.shape == env.observation_shape and obs.dtype == bool and info == {"area": "A2"}
    out = env.step((W, N))
    assert len(out) == 5
    obs, reward, terminated, truncated, info = out
    assert info["area"] == "A4" and reward == 0.0 and not terminated and not truncated
    with pytest.raises(ValueError):
        env.step((3, 0))
    # same seed, same observations
    a = [LandmarkNavigation().reset(seed=5)[0] for _ in range(2)]
    assert np.array_equal(a[0], a[1])


def test_optimal_path_of_table_6_1_takes_three_steps():
    assert transition("A2", (W, N)) == "A4"
    assert transition("A4", (E, N)) == "A6"
    assert transition("A6", (E, STAY)) == "A7"
    assert lm.shortest_steps() == 3
    env = LandmarkNavigation()
    env.reset(seed=0)
    rewards = [env.step(a)[1:3] for a in ((W, N), (E, N), (E, STAY))]
    assert rewards == [(0.0, False), (0.0, False), (100.0, True)]


def test_lake_and_borders_keep_the_agent_in_place():
    assert transition("A2", (STAY, N)) == "A2"          # lake
    assert transition("A4", (E, STAY)) == "A4"          # lake
    assert transition("A1", (W, STAY)) == "A1"          # out of the terrain
    assert transition("A5", (STAY, N)) == "A5"
    assert transition("A4", (STAY, N)) == "A5"          # (-, N) from A4 is worth 81 (section 6.3)
    assert transition("A2", (STAY, STAY)) == "A2"


def test_detectors_follow_section_6_3_and_table_6_1():
    sets = {frozenset(v) for v in lm.VISIBLE.values()}
    assert len(sets) == 7                               # areas differ in visible landmarks
    assert {"rock"} <= lm.VISIBLE["A2"] and "boat" not in lm.VISIBLE["A2"]
    assert {"boat", "tree"} <= lm.VISIBLE["A4"] and "rock" not in lm.VISIBLE["A4"]
    assert "bush" not in lm.VISIBLE["A6"] and "bush" in lm.VISIBLE["A4"]
    env = LandmarkNavigation()
    obs = np.array([env.reset(seed=k)[0] for k in range(400)])
    idx = {n: k for k, n in enumerate(DETECTORS)}
    assert obs[:, idx["water"]].all()
    for name in lm.RANDOM:
        assert 0.4 < obs[:, idx[name]].mean() < 0.6


def test_table_6_1_winners_at_a4():
    """Table 6.1 (section 6.3): with w6 = (v(¬Bush), c(E,-)) at q 100, e 0
    and confidence β, the winner of (E,-) in A4 is still w5 = (v(¬Rock,Boat), c(E)), of
    error 4.58: A4 sees the bush.  In A6 w6 wins (E,-), and in A4 w4 wins (E,N)."""
    fd, space = FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS)

    def rule(view, q, e, **command):                    # confidence β: i = η = 5
        return PartialRule(PartialView.of(fd, *view), PartialCommand.of(space, **command), q=q, e=e, i=5)

    w4 = rule(["tree"], 90.0, 0.0, we="E", ns="N")
    w5 = rule(["¬rock", "boat"], 86.71, 4.58, we="E")
    w6 = rule(["¬bush"], 100.0, 0.0, we="E", ns="-")
    L = PartialRuleLearner(fd, space, PartialRuleConfig(), rng=np.random.default_rng(0), rules=[w4, w5, w6])
    env = LandmarkNavigation()
    for area, combination, winner in (("A4", "(E, -)", w5), ("A4", "(E, N)", w4), ("A6", "(E, -)", w6)):
        obs, _ = env.reset(seed=0, options={"area": area})
        rows = {row["combination"]: row["rule"] for row in L.explain(obs)}
        assert rows[combination] == winner.describe(fd, space), (area, combination)


def _landmark_runs(seeds, trials=50):
    fd, space = FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS)
    runs = []
    for seed in seeds:
        L = PartialRuleLearner(fd, space, PartialRuleConfig(), rng=np.random.default_rng(seed))
        runs.append(run_trials(LandmarkNavigation(), L, trials, seed=1000 + seed))
    return np.array(runs)


@pytest.mark.slow
def test_partial_rule_learner_learns_the_landmark_task():
    """Section 6.3 parameters (gamma 0.9, beta 0.99, eta 5, alpha 0.1, tau 5, mu 200,
    lambda 0.95), Algorithm 6.1.  Measured (``pcbl experiment landmarks --runs 20``):
    trials 40-50 average 5.01 steps over seeds 0-19 (median of runs 3.86), 8.39 over
    seeds 20-39 (median 4.27: one run locked in a loop, 85.2) and 7.00 over seeds 40-59
    (median 3.73); optimum 3, the issue's target <= 4 is missed (see docs/results.md).
    Here seeds 0-4 (4.53), with bounds that check learning without claiming the target."""
    runs = _landmark_runs(range(5))
    late = runs[:, 39:50].mean()
    assert late < 6.0
    assert runs[:, :10].mean() > 4 * late
    assert np.median(runs[:, 39:50]) <= 4


def test_learned_values_resemble_table_6_1():
    """After 50 trials the values of the optimal path approach 100 * 0.9^(n-1):
    81 in A2 for (W,N), 90 in A4 for (E,N), 100 in A6 for (E,-) (Table 6.1)."""
    fd, space = FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS)
    L = PartialRuleLearner(fd, space, PartialRuleConfig(), rng=np.random.default_rng(0))
    env = LandmarkNavigation()
    run_trials(env, L, 50, seed=1000)
    expected = {"A2": ("(W, N)", 81.0), "A4": ("(E, N)", 90.0), "A6": ("(E, -)", 100.0)}
    for area, (combination, value) in expected.items():
        obs, _ = env.reset(options={"area": area})
        rows = {row["combination"]: row for row in L.explain(obs)}
        assert rows[combination]["q"] == pytest.approx(value, abs=3.0)
    assert L.table.size <= 200


def test_run_trials_shows_every_step_before_learning():
    """``on_step`` sees the state the action was chosen in and the reward it earned."""
    class Scripted:
        path = iter([(W, N), (E, N), (E, STAY)])

        def act(self, obs):
            return next(self.path)

        def learn(self, reward, obs, terminated, truncated=False):
            seen.append(("learn", reward))

    seen = []
    steps = run_trials(LandmarkNavigation(), Scripted(), 1, seed=0,
                       on_step=lambda trial, info, a, r: seen.append((trial, info["area"], a, r)))
    assert steps == [3]
    assert seen == [(0, "A2", (W, N), 0.0), ("learn", 0.0), (0, "A4", (E, N), 0.0), ("learn", 0.0),
                    (0, "A6", (E, STAY), 100.0), ("learn", 100.0)]
