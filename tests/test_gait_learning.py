"""The gait-learning task of section 6.4 (pcbl.genghis.gait_task) and its experiments."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pcbl import experiments
from pcbl.genghis.gait import rule_3_1_holds
from pcbl.genghis.gait_task import (FEATURES, NEXT, OPTIMUM, GaitLearning, GaitLearningConfig,
                                    TokenGait, action_space, feature_names, lift_sets, safety_rules,
                                    stepping_legs)
from pcbl.learning import FeatureDetectors, PartialRuleConfig, PartialRuleLearner
from sim2d.legs import LEGS, neighbours


def test_detectors_and_action_sets_have_the_dissertations_sizes():
    assert len(FEATURES) == 12 and FEATURES[0] == "In_the_air(1)" and FEATURES[6] == "Advanced(1)"
    assert feature_names(6)[-1] == "Random(6)" and len(feature_names(6)) == 18
    incompatible, compatible, safe = (action_space(a) for a in ("incompatible", "compatible", "safe"))
    assert (incompatible.n_motors, incompatible.n_combinations) == (1, 64)
    assert len(compatible.elementary_actions()) == 12 and compatible.n_combinations == 64
    assert safe.n_combinations == 18          # 1 + 6 + 9 + 2 (section 6.4.4)
    assert sorted(len(s) for s in lift_sets("safe")).count(3) == 2
    assert stepping_legs("compatible", compatible, (1, 0, 0, 1, 1, 0)) == {1, 4, 5}
    k = safe.motors[0].values.index("Step(2,3,6)")
    assert stepping_legs("safe", safe, (k,)) == {2, 3, 6}


def test_lifts_that_keep_rule_3_1_stand_and_all_others_fall_at_once():
    # rule 3.1 is necessary and sufficient for stability (section 3.6.1): every lift of two
    # neighbours is -50 in its own slice, and the robot is down again before the next action
    env = GaitLearning()
    for seed in range(4):
        for legs in lift_sets("incompatible"):
            env.reset(seed=seed)
            _, reward, terminated, _, info = env.step_legs(legs)
            assert info["fallen"] == (not rule_3_1_holds(legs)) and not terminated
            assert (reward == -50.0) == info["fallen"]
            assert all(info["down"].values()) or not info["fallen"]
    assert env.falls == 1          # the last lift: all six legs


def test_stepping_next_to_a_leg_in_the_air_is_a_fall():
    # the premise of section 6.4.4's hand-made rules: -50 "with confidence 1"
    env = GaitLearning()
    for seed in range(6):
        for lifted, neighbour in ((1, 2), (4, 6), (5, 3)):
            env.reset(seed=seed)
            _, _, _, _, info = env.step_legs(frozenset([lifted]))
            assert not info["fallen"] and not info["down"][lifted]
            _, reward, _, _, info = env.step_legs(frozenset([neighbour]))
            assert info["fallen"] and reward == -50.0 and all(info["down"].values())


def test_the_simulators_own_stability_test_holds_some_lifts_of_two_neighbours():
    env = GaitLearning(GaitLearningConfig(falls="physics"))
    falls = {True: 0, False: 0}
    for seed in range(4):
        for legs in lift_sets("incompatible"):
            env.reset(seed=seed)
            _, reward, _, _, info = env.step_legs(legs)
            falls[rule_3_1_holds(legs)] += info["fallen"]
            assert (reward == -50.0) == info["fallen"]
    assert falls[True] == 0
    assert 0.7 * 4 * 46 < falls[False] < 4 * 46          # 46 of the 64 lift two neighbours
    with pytest.raises(ValueError, match="falls"):
        GaitLearning(GaitLearningConfig(falls="sometimes"))


def test_the_token_gait_with_ccn_adjustment_reaches_the_tripod_optimum():
    env = GaitLearning()
    _, info = env.reset(seed=0)
    policy, rewards = TokenGait(adjust=True), []
    for _ in range(80):
        _, r, _, _, info = env.step_legs(policy.legs(info))
        rewards.append(r)
    tail = rewards[40:]
    assert env.falls == 0
    assert np.mean(tail) == pytest.approx(OPTIMUM)                 # 0, 50, 0, 50, ...
    assert sorted({round(r, 6) for r in tail}) == [0.0, 50.0]


def test_observations_follow_contacts_and_positions_and_are_deterministic():
    env = GaitLearning(GaitLearningConfig(irrelevant=3))
    runs = []
    for _ in range(2):
        obs, info = env.reset(seed=11)
        seen = [obs]
        rng = np.random.default_rng(5)
        for _ in range(30):
            a = env.space.combinations[rng.integers(env.space.n_combinations)]
            obs, _, _, _, info = env.step(a)
            seen.append(obs)
            for i, leg in enumerate(LEGS):
                assert obs[i] == (not info["down"][leg])
                assert obs[6 + i] == (info["x"][leg] > info["x"][NEXT[leg]])
        runs.append(np.array(seen))
    assert np.array_equal(runs[0], runs[1])
    assert runs[0][:, 12:].any() and not runs[0][:, 12:].all()    # the random detectors vary


def test_safety_rules_forbid_lifting_a_neighbour_of_a_lifted_leg():
    features, space = FeatureDetectors(FEATURES), action_space("safe")
    rules = safety_rules(features, space, eta=5)
    for rule in rules:
        (lit,), (act,) = rule.view.literals, rule.command.actions
        leg = LEGS[lit.index]
        lifted = stepping_legs("safe", space, (act.value,))
        assert lit.positive and lifted & set(neighbours(leg))
        assert (rule.q, rule.e, rule.i) == (-50.0, 0.0, 5)
    # every (lifted leg, action lifting one of its neighbours) pair has its rule
    expected = sum(1 for leg in LEGS for s in lift_sets("safe") if s & set(neighbours(leg)))
    assert len(rules) == expected


def test_the_free_gait_learner_never_falls_with_the_hand_made_rules():
    env = GaitLearning(GaitLearningConfig(actions="safe", heading_every=10))
    features = FeatureDetectors(env.detectors)
    config = PartialRuleConfig(gamma=0.2, eta=5, alpha=0.1, tau=150, mu=10000)
    learner = PartialRuleLearner(features, env.space, config, rng=np.random.default_rng(0),
                                 rules=safety_rules(features, env.space, 5))
    obs, _ = env.reset(seed=2)
    for _ in range(200):
        a = learner.act(obs)
        obs, r, term, trunc, _ = env.step(a)
        learner.learn(r, obs, term, trunc)
    assert env.falls == 0 and learner.rules_created > 0


def test_without_rule_generation_the_controller_keeps_its_initial_rules():
    env = GaitLearning(GaitLearningConfig(actions="compatible"))
    learner = PartialRuleLearner(FeatureDetectors(env.detectors), env.space,
                                 PartialRuleConfig(gamma=0.2, eta=22, tau=150, mu=10000, generation=False),
                                 rng=np.random.default_rng(0))
    size = learner.table.size
    obs, _ = env.reset(seed=1)
    for _ in range(150):
        a = learner.act(obs)
        obs, r, term, trunc, _ = env.step(a)
        learner.learn(r, obs, term, trunc)
    assert learner.table.size == size == 1 + 24 * 12 and learner.rules_created == 0


def test_gait_experiments_run_and_report_per_algorithm():
    known = experiments.experiments()
    for name in ("gait-incompatible", "q-exploration", "gait-irrelevant", "gait-compatible",
                 "gait-no-generation", "free-gait"):
        assert name in known
    exp = known["gait-incompatible"]
    params = exp.parameters(runs=2, slices=120, smooth=40, final=40, falls_after=60, mu=2000)
    lines = []
    report = exp.run(params, progress=lines.append)
    json.dumps(report)
    assert lines[-1].endswith("6/6")
    algos = report["algorithms"]
    assert set(algos) == {"partial_rule", "qlearning", "tokens_no_ccn"}
    assert len(algos["partial_rule"]["curve"]) == 3
    assert algos["qlearning"]["values_full_table"] == 4096 * 64
    assert algos["partial_rule"]["values_stored"] == 3 * algos["partial_rule"]["rules"]
    assert algos["tokens_no_ccn"]["falls_total"] == 0
    assert "partial_rule" in exp.format(report)
    again = exp.run(params)
    assert again["algorithms"]["partial_rule"]["curve"] == algos["partial_rule"]["curve"]
    assert report["task"]["falls"] == "rule"
    q = experiments.get("q-exploration")
    physics = q.run(q.parameters(runs=1, slices=80, smooth=40, falls="physics", explorations="1"))
    assert physics["task"]["falls"] == "physics"


def test_gait_experiment_parameters_are_checked():
    exp = experiments.get("gait-compatible")
    with pytest.raises(ValueError, match="unknown algorithm"):
        exp.check(exp.parameters(algorithms="sarsa"))
    with pytest.raises(ValueError, match="final"):
        exp.check(exp.parameters(slices=100, final=200))
    with pytest.raises(ValueError, match="falls"):
        exp.check(exp.parameters(falls="sometimes"))
    q = experiments.get("q-exploration")
    with pytest.raises(ValueError, match="explorations"):
        q.check(q.parameters(explorations="0.1,lots"))
    assert experiments.field_docs(exp.parameters)["runs"].startswith("Runs")   # inherited docs


def test_reset_with_a_seed_repeats_the_posture_and_without_one_draws_another():
    env = GaitLearning()
    first = env.reset(seed=1)[1]["x"]
    other = env.reset()[1]["x"]
    assert env.reset(seed=1)[1]["x"] == first != other
    assert all(-50.0 <= x <= 50.0 for x in other.values())


def test_the_learning_curve_figure_shades_one_standard_deviation_of_the_runs(tmp_path,
                                                                             saved_figures):
    from pcbl.experiments import gait_learning

    exp = experiments.get("gait-incompatible")
    params = exp.parameters(runs=3, slices=120, smooth=40, final=40, falls_after=60, mu=2000,
                            algorithms="partial_rule,tokens")
    report = exp.run(params)
    curve = report["algorithms"]["partial_rule"]
    assert len(curve["curve_std"]) == 3 and max(curve["curve_std"]) > 0   # the runs differ
    (axes,) = saved_figures[gait_learning.plot(report, str(tmp_path / "c.svg"))].axes
    assert (tmp_path / "c.svg").read_bytes().startswith(b"<?xml")
    bands = [band for band in axes.collections if len(band.get_paths()) and
             len(band.get_paths()[0].vertices)]
    assert len(bands) == 2                                     # one per algorithm
    top = bands[0].get_paths()[0].vertices[:, 1].max()
    assert top == pytest.approx(max(m + s for m, s in zip(curve["curve"], curve["curve_std"])))
    labels = [text.get_text() for text in axes.get_legend().get_texts()]
    assert labels == ["partial rules", "token gait (hand-coded)", "optimum (25)",
                      "band: mean \u00b1 one standard deviation of the 3 runs"]
    assert axes.get_title() == ("Gait learning, 64 incompatible actions (Figure 6.10): "
                                "3 runs x 120 slices")                # words, not the slug
    assert axes.get_xlabel() == "time (slice)"


def _tripod_rewards(timing: str) -> tuple[list[float], dict[int, float]]:
    """A scripted tripod from the posture of seed 3: Step(1,4,5), Step(), Step(2,3,6), Step(), ..."""
    env = GaitLearning(GaitLearningConfig(reward_timing=timing))
    env.reset(seed=3)
    rewards = []
    for legs in [frozenset({1, 4, 5}), frozenset(), frozenset({2, 3, 6}), frozenset()] * 4:
        _, r, _, _, info = env.step_legs(legs)
        rewards.append(r)
    assert env.falls == 0
    return rewards, info["x"]


def test_the_tripod_is_paid_0_then_50_by_the_text_and_50_then_0_with_same_slice_timing():
    nxt, x_next = _tripod_rewards("next")
    same, x_same = _tripod_rewards("same")
    # section 6.4.1: "a reward of 0 (when one group of three legs are lifted and advanced)
    # followed by a reward of 50 (when the legs in contact with the ground move backward)"
    assert nxt[:4] == pytest.approx([-5.082252, 18.139949, 15.960588, 34.039412], abs=1e-6)
    assert nxt[4:] == pytest.approx([0.0, 50.0] * 6, abs=1e-9)
    # the same advance, paid with the step that caused it
    assert same[:2] == pytest.approx([13.057697, 0.0], abs=1e-6)
    assert same[2:] == pytest.approx([50.0, 0.0] * 7, abs=1e-9)
    assert sum(same) == pytest.approx(sum(nxt)) and x_same == pytest.approx(x_next)
    assert x_next == pytest.approx({1: -25.0, 2: 25.0, 3: 25.0, 4: -25.0, 5: -25.0, 6: 25.0})


def test_reward_timing_is_validated_and_reported_and_next_is_the_default():
    with pytest.raises(ValueError, match="reward_timing"):
        GaitLearning(GaitLearningConfig(reward_timing="later"))
    exp = experiments.get("gait-incompatible")
    with pytest.raises(ValueError, match="reward_timing"):
        exp.check(exp.parameters(reward_timing="later"))
    assert exp.parameters().reward_timing == GaitLearningConfig().reward_timing == "next"
    params = exp.parameters(runs=2, slices=200, smooth=50, mu=2000, reward_timing="same")
    report = exp.run(params)
    assert report["parameters"]["reward_timing"] == report["task"]["reward_timing"] == "same"
    assert "reward timing same" in exp.format(report)
    # recorded on this code; "next" gives [-6.231, -4.622] (the test below)
    assert report["algorithms"]["partial_rule"]["final_per_run"] == [-12.503, -1.433]


def test_the_default_reward_timing_gives_the_results_of_before_it_was_an_option():
    # recorded with the code before the option existed: the same parameters, the same numbers
    exp = experiments.get("gait-incompatible")
    for params in (exp.parameters(runs=2, slices=200, smooth=50, mu=2000),):
        algos = exp.run(params)["algorithms"]
        assert algos["partial_rule"]["curve"] == [-23.057, -16.201, -9.837, -5.426]
        assert algos["partial_rule"]["final_per_run"] == [-6.231, -4.622]
        assert (algos["partial_rule"]["falls_total"], algos["partial_rule"]["rules"]) == (150, 1637.0)
        assert algos["qlearning"]["curve"] == [-32.449, -22.287, -15.102, -7.517]
        assert algos["tokens_no_ccn"]["final_per_run"] == [5.0, 10.714]
    q = experiments.get("q-exploration")
    report = q.run(q.parameters(runs=1, slices=200, smooth=50, explorations="0.1"))
    assert report["algorithms"]["qlearning_epsilon_0.1"]["curve"] == [-31.929, -20.279, -15.673, -12.034]
