"""The gait-learning experiments of section 6.4 (Figures 6.10-6.15).

Every experiment runs some algorithms on the task of :mod:`pcbl.genghis.gait_task` for
``runs`` runs of ``slices`` time slices, each run from its own random initial
posture (the same postures for every algorithm of the experiment):

* ``partial_rule`` -- the partial rule learner (Algorithm 6.1 with 6.3 and 6.4) with
  the experiment's parameters (the dissertation's, per section);
* ``no_generation`` -- the same without rule generation (Figure 6.14);
* ``qlearning`` -- Q-learning over the 2^n situations and the same actions
  (section 6.4.2: learning rate 0.5, exploration 0.1); γ is not given for it, we use
  the partial rule learner's 0.2;
* ``tokens`` / ``tokens_no_ccn`` -- the hand-coded token gait with / without the CCN
  adjustment (:class:`pcbl.genghis.gait_task.TokenGait`).

The report gives, per algorithm: the reward curve averaged over the runs and smoothed
over blocks of ``smooth`` slices (the dissertation's figures are "the smoothed
average of 10 experiments"); the final window (the last ``final`` slices: 3000-4000
for 4000 slices) as the mean over runs of each run's mean reward, with its spread
(sample standard deviation, min, max); the fraction of slices with a fall after slice
``falls_after``; rules (partial rule learner: live rules at the end, mean over runs)
and memory in stored values (3 per rule -- q, e, i -- against one per state and
action for Q-learning: the full table of 2^n states, as the dissertation counts, and
the rows actually visited); learning steps per second, the environment included and
the learner alone.

Run ``r`` of an experiment seeded ``s`` uses the environment seed and learner seed
spawned from ``SeedSequence([s, r])``.
"""
from __future__ import annotations

import statistics
import time
from dataclasses import asdict, dataclass, replace
from typing import Any, ClassVar

import numpy as np

from pcbl.core.limits import MAX_IRRELEVANT_DETECTORS, MAX_RUNS, MAX_SLICES
from pcbl.experiments import Experiment, Progress, register
from sim2d import options
from sim2d.options import SEED, OptionError, Range, shown

ALGORITHMS = ("partial_rule", "no_generation", "qlearning", "tokens", "tokens_no_ccn")
MAX_RULES = 1_000_000
"""Largest μ (and η, τ): the learner allocates its table of μ rules up front."""


@dataclass
class GaitLearningParameters:
    """Parameters common to every gait-learning experiment."""

    runs: int = 10
    """Runs (random initial postures) averaged (the dissertation: 10)."""
    slices: int = 4000
    """Time slices of each run (Figures 6.10, 6.12-6.15: 4000)."""
    seed: int = 0
    """Seed of the experiment (postures, irrelevant detectors, headings, learners)."""
    smooth: int = 100
    """The curve is the mean reward over blocks of this many slices."""
    final: int = 0
    """The final window: the last this-many slices; 0 = the last quarter (slices
    3000-4000 of 4000)."""
    falls_after: int = -1
    """Falls are counted as a fraction of the slices after this one; -1 = half the
    slices (slice 2000 of 4000)."""
    restep: bool = False
    """true: a step command lifts a leg already in the air again (it can hover); false: only
    legs on the ground step (see pcbl.genghis.gait_task, option restep)."""
    falls: str = "rule"
    """rule: two neighbouring legs in the air is a fall at once (rule 3.1, section 3.6.1);
    physics: only the simulator's centre-of-gravity test (see pcbl.genghis.gait_task)."""
    reward_timing: str = "next"
    """next: a step's advance is paid in the slice after it, the tripod earning 0 then 50
    (section 6.4.1); same: in the slice of the step, 50 then 0 (see pcbl.genghis.gait_task,
    option reward_timing)."""

    RANGES: ClassVar[dict[str, Range]] = {
        "runs": Range(int, 1, MAX_RUNS), "slices": Range(int, 1, MAX_SLICES), "seed": SEED,
        "smooth": Range(int, 1, MAX_SLICES), "final": Range(int, 0, MAX_SLICES),
        "falls_after": Range(int, -1, MAX_SLICES - 1),
        "falls": Range(str, choices=("rule", "physics")),
        "reward_timing": Range(str, choices=("next", "same"))}
    """The valid values of each parameter (:mod:`sim2d.options`); :func:`check`
    relates them to ``slices``."""


@dataclass
class PartialRuleParameters(GaitLearningParameters):
    """The partial rule learner's parameters (section 6.4.2's by default)."""

    algorithms: str = "partial_rule,qlearning,tokens_no_ccn"
    """Comma-separated algorithms: partial_rule, no_generation, qlearning, tokens, tokens_no_ccn."""
    gamma: float = 0.2
    """Discount factor γ (section 6.4: 0.2)."""
    beta: float = 0.99
    """Top confidence β (0.99)."""
    eta: int = 5
    """Confidence index η reaching β (6.4.2: 5; 6.4.3: 22; 6.4.4: 5)."""
    alpha: float = 0.2
    """Floor α of the MAM learning rate (6.4.2: 0.2; 6.4.3 and 6.4.4: 0.1)."""
    tau: int = 50
    """τ: most new rules per wrong prediction (6.4.2: 50; 6.4.3 and 6.4.4: 150)."""
    mu: int = 10000
    """μ: most partial rules in the controller (10000)."""
    lam: float = 0.95
    """λ: redundancy above which rules are eliminated (0.95)."""
    evaluation: str = "brute"
    """Action evaluation: brute (Algorithm 6.2, one guess per combination) or tree (6.6, one per rule)."""
    structure: str = "6.1"
    """Algorithm 6.1 (as in section 6.4) or 6.5 (the re-structured form of section 6.5.1:
    one action evaluation per slice, the reward used one slice late)."""
    q_alpha: float = 0.5
    """Q-learning's learning rate (section 6.4.2: 0.5)."""
    q_epsilon: float = 0.1
    """Q-learning's exploration probability (section 6.4.2: 0.1)."""
    q_gamma: float = 0.2
    """Q-learning's discount (not given; the partial rule learner's γ)."""
    irrelevant: int = 0
    """Irrelevant random detectors added to the 12 (Figure 6.12: 6)."""

    RANGES: ClassVar[dict[str, Range]] = {
        **dict.fromkeys(("gamma", "beta", "alpha", "lam", "q_alpha", "q_epsilon", "q_gamma"),
                        Range(float, 0.0, 1.0)),
        "eta": Range(int, 1, MAX_RULES), "tau": Range(int, 1, MAX_RULES),
        "mu": Range(int, 1, MAX_RULES), "irrelevant": Range(int, 0, MAX_IRRELEVANT_DETECTORS),
        "evaluation": Range(str, choices=("brute", "tree")),
        "structure": Range(str, choices=("6.1", "6.5"))}


@dataclass
class GaitIrrelevantParameters(PartialRuleParameters):
    """Figure 6.12: section 6.4.2's set-up with six irrelevant detectors."""

    irrelevant: int = 6


@dataclass
class GaitCompatibleParameters(PartialRuleParameters):
    """Section 6.4.3 (Figure 6.13): 12 compatible elementary actions."""

    algorithms: str = "partial_rule"
    eta: int = 22
    """Confidence index η reaching β (6.4.3: 22)."""
    alpha: float = 0.1
    """Floor α of the MAM learning rate (6.4.3: 0.1)."""
    tau: int = 150
    """τ: most new rules per wrong prediction (6.4.3: 150)."""


@dataclass
class GaitNoGenerationParameters(GaitCompatibleParameters):
    """Figure 6.14: section 6.4.3 with and without rule generation."""

    algorithms: str = "partial_rule,no_generation"


@dataclass
class FreeGaitParameters(PartialRuleParameters):
    """Section 6.4.4 (Figure 6.15): the 18 stable actions, hand-made rules, heading
    changes every 10 slices."""

    algorithms: str = "partial_rule,tokens,tokens_no_ccn"
    alpha: float = 0.1
    """Floor α of the MAM learning rate (6.4.4: 0.1)."""
    tau: int = 150
    """τ: most new rules per wrong prediction (6.4.4: 150)."""
    heading_every: int = 10
    """Slices between random heading commands (6.4.4: 10); 0 walks straight."""

    RANGES: ClassVar[dict[str, Range]] = {"heading_every": Range(int, 0, MAX_SLICES)}


@dataclass
class QExplorationParameters(GaitLearningParameters):
    """Figure 6.11: Q-learning on section 6.4.2's task with several exploration rates."""

    slices: int = 40000
    """Time slices of each run ("for a longer time": not given; our choice)."""
    smooth: int = 500
    """The curve is the mean reward over blocks of this many slices."""
    final: int = 0
    """The final window: the last this-many slices; 0 = the last quarter."""
    explorations: str = "0.1,0.01"
    """Comma-separated exploration probabilities (Figure 6.11: 0.1 and 0.01)."""
    q_alpha: float = 0.5
    """Q-learning's learning rate (section 6.4.2: 0.5)."""
    q_gamma: float = 0.2
    """Q-learning's discount (not given; the partial rule learner's γ)."""

    RANGES: ClassVar[dict[str, Range]] = dict.fromkeys(("q_alpha", "q_gamma"), Range(float, 0.0, 1.0))


# -- running -----------------------------------------------------------------------------

def _algorithms(text: str) -> list[str]:
    names = [s.strip() for s in text.split(",") if s.strip()]
    unknown = [s for s in names if s not in ALGORITHMS]
    if unknown or not names:
        raise OptionError(f"unknown algorithm {unknown[0] if unknown else '(none)'!r}; "
                         "algorithms: " + ", ".join(ALGORITHMS))
    return names


def _explorations(text: str) -> list[float]:
    try:
        values = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise OptionError(f"explorations must be numbers separated by commas, got {shown(text)}") from None
    if not values or not all(0.0 <= v <= 1.0 for v in values):       # NaN is not
        raise OptionError(f"explorations must be in 0..1, got {shown(text)}")
    return values


def _with_window(params):
    """``params`` with ``final = 0`` made the last quarter of the slices and
    ``falls_after = -1`` half of them (so any ``--slices`` works alone)."""
    if params.final == 0:
        params = replace(params, final=max(1, params.slices // 4))
    if params.falls_after == -1:
        params = replace(params, falls_after=params.slices // 2)
    return params


def check(params: GaitLearningParameters) -> None:
    """OptionError for parameters out of range, before anything runs."""
    options.check(params, "parameter")
    params = _with_window(params)
    if not 1 <= params.final <= params.slices:
        raise OptionError(f"final must be in 1..slices ({params.slices}), got {params.final}")
    if not 0 <= params.falls_after < params.slices:
        raise OptionError(f"falls_after must be in 0..slices-1 ({params.slices - 1}), "
                          f"got {params.falls_after}")
    if isinstance(params, PartialRuleParameters):
        _algorithms(params.algorithms)
    if isinstance(params, QExplorationParameters):
        _explorations(params.explorations)


def _seeds(seed: int, run: int) -> tuple[int, np.random.Generator]:
    env_seq, learner_seq = np.random.SeedSequence([seed, run]).spawn(2)
    return int(env_seq.generate_state(1)[0]), np.random.default_rng(learner_seq)


def _learner(algorithm: str, params, env, rng: np.random.Generator, epsilon: float | None = None):
    from pcbl.genghis.gait_task import safety_rules
    from pcbl.learning import (FeatureDetectors, PartialRuleConfig, PartialRuleLearner, QLearner,
                               QLearningConfig)

    features = FeatureDetectors(env.detectors)
    if algorithm == "qlearning":
        eps = params.q_epsilon if epsilon is None else epsilon
        return QLearner(features, env.space, QLearningConfig(alpha=params.q_alpha, gamma=params.q_gamma,
                                                             epsilon=eps), rng=rng)
    config = PartialRuleConfig(gamma=params.gamma, beta=params.beta, eta=params.eta, alpha=params.alpha,
                               tau=params.tau, mu=params.mu, lam=params.lam, evaluation=params.evaluation,
                               restructured=params.structure == "6.5", generation=algorithm == "partial_rule")
    rules = safety_rules(features, env.space, params.eta) if env.config.actions == "safe" else ()
    return PartialRuleLearner(features, env.space, config, rng=rng, rules=rules)


def _run_one(algorithm: str, params, env, env_seed: int, rng: np.random.Generator,
             epsilon: float | None = None) -> dict[str, Any]:
    """One run: the rewards and falls of every slice, rules, memory and timing."""
    from pcbl.genghis.gait_task import TokenGait

    obs, info = env.reset(seed=env_seed)
    rewards = np.zeros(params.slices)
    falls = np.zeros(params.slices, dtype=bool)
    out: dict[str, Any] = {}
    began = time.perf_counter()
    if algorithm in ("tokens", "tokens_no_ccn"):
        policy = TokenGait(adjust=algorithm == "tokens")
        for t in range(params.slices):
            obs, rewards[t], _, _, info = env.step_legs(policy.legs(info))
            falls[t] = info["fallen"]
    else:
        learner = _learner(algorithm, params, env, rng, epsilon)
        thinking = 0.0
        clock = time.perf_counter
        for t in range(params.slices):
            t0 = clock()
            a = learner.act(obs)
            t1 = clock()
            obs, rewards[t], terminated, truncated, info = env.step(a)
            t2 = clock()
            learner.learn(rewards[t], obs, terminated, truncated)
            thinking += (t1 - t0) + (clock() - t2)
            falls[t] = info["fallen"]
        out["learner_steps_per_s"] = params.slices / thinking if thinking > 0 else None
        out.update(_memory(algorithm, learner, env))
    wall = time.perf_counter() - began
    out["steps_per_s"] = params.slices / wall if wall > 0 else None
    out["rewards"], out["falls"] = rewards, falls
    return out


def _memory(algorithm: str, learner, env) -> dict[str, Any]:
    if algorithm == "qlearning":
        actions = env.space.n_combinations
        return {"states_visited": len(learner.states),
                "values_stored": len(learner.states) * actions,
                "values_full_table": 2 ** len(env.detectors) * actions}
    return {"rules": learner.table.size, "values_stored": 3 * learner.table.size,
            "rules_created": learner.rules_created, "rules_removed": learner.rules_removed}


def _summarize(params, runs: list[dict[str, Any]]) -> dict[str, Any]:
    rewards = np.array([r["rewards"] for r in runs])
    falls = np.array([r["falls"] for r in runs])
    blocks = params.slices // params.smooth
    per_run = rewards[:, : blocks * params.smooth].reshape(len(runs), blocks, params.smooth).mean(axis=2)
    curve = per_run.mean(axis=0)
    spread = per_run.std(axis=0, ddof=1) if len(runs) > 1 else np.zeros(blocks)
    final = rewards[:, params.slices - params.final:].mean(axis=1)
    out: dict[str, Any] = {
        "curve": [round(float(v), 3) for v in curve],
        "curve_std": [round(float(v), 3) for v in spread],
        "final_mean": round(float(final.mean()), 3),
        "final_std": round(float(final.std(ddof=1)), 3) if len(final) > 1 else 0.0,
        "final_min": round(float(final.min()), 3), "final_max": round(float(final.max()), 3),
        "final_per_run": [round(float(v), 3) for v in final],
        "falls_fraction_after": round(float(falls[:, params.falls_after:].mean()), 5),
        "falls_total": int(falls.sum()),
    }
    for key in ("steps_per_s", "learner_steps_per_s", "rules", "values_stored", "values_full_table",
                "states_visited", "rules_created", "rules_removed"):
        values = [r[key] for r in runs if r.get(key) is not None]
        if values:
            out[key] = round(statistics.fmean(values), 1)
    return out


def _run(name: str, params, env_config, algorithms: list[tuple[str, str, float | None]],
         progress: Progress | None, runner=None) -> dict[str, Any]:
    """Run ``algorithms`` (label, algorithm, exploration) on the task ``env_config``:
    one job per algorithm and run, mapped by ``runner`` (default: inline)."""
    from pcbl.experiments.parallel import INLINE
    from pcbl.genghis.gait_task import OPTIMUM

    check(params)
    params = _with_window(params)
    began = time.perf_counter()
    jobs = [(params, env_config, algorithm, epsilon, r)
            for _, algorithm, epsilon in algorithms for r in range(params.runs)]
    runs = (runner or INLINE).map(run_job, jobs, progress, label=f"{name}: run ")
    results = {label: _summarize(params, runs[i * params.runs:(i + 1) * params.runs])
               for i, (label, _, _) in enumerate(algorithms)}
    return {"experiment": name, "parameters": asdict(params), "task": asdict(env_config),
            "optimum": OPTIMUM, "algorithms": results, "wall_s": round(time.perf_counter() - began, 2)}


def run_job(job: tuple) -> dict[str, Any]:
    """Run ``r`` of one algorithm, ``job = (params, env_config, algorithm, epsilon, r)``:
    a job of :mod:`pcbl.experiments.parallel`, its randomness all from the seeds of
    (``params.seed``, ``r``)."""
    from pcbl.genghis.gait_task import GaitLearning

    params, env_config, algorithm, epsilon, r = job
    env_seed, rng = _seeds(params.seed, r)
    return _run_one(algorithm, params, GaitLearning(env_config), env_seed, rng, epsilon)


def _learning_run(name: str, actions: str):
    def run(params: PartialRuleParameters, progress: Progress | None = None,
            runner=None) -> dict[str, Any]:
        from pcbl.genghis.gait_task import GaitLearningConfig

        config = GaitLearningConfig(actions=actions, irrelevant=params.irrelevant, restep=params.restep,
                                    falls=params.falls, heading_every=getattr(params, "heading_every", 0),
                                    reward_timing=params.reward_timing)
        algorithms = [(a, a, None) for a in _algorithms(params.algorithms)]
        return _run(name, params, config, algorithms, progress, runner)
    return run


def run_q_exploration(params: QExplorationParameters, progress: Progress | None = None,
                      runner=None) -> dict[str, Any]:
    """Figure 6.11: Q-learning with each exploration probability."""
    from pcbl.genghis.gait_task import GaitLearningConfig

    algorithms = [(f"qlearning_epsilon_{e:g}", "qlearning", e) for e in _explorations(params.explorations)]
    config = GaitLearningConfig(restep=params.restep, falls=params.falls,
                                reward_timing=params.reward_timing)
    return _run("q-exploration", params, config, algorithms, progress, runner)


# -- reporting ---------------------------------------------------------------------------

def format_report(report: dict[str, Any]) -> str:
    p = report["parameters"]
    head = (f"{report['experiment']}: {p['runs']} runs x {p['slices']} slices, seed {p['seed']}, "
            f"actions {report['task']['actions']}, {report['task']['irrelevant']} irrelevant detectors, "
            f"reward timing {report['task'].get('reward_timing', 'next')} (optimum {report['optimum']:g}; {report['wall_s']:.0f} s)")
    columns = (f"  {'algorithm':<24} {'final':>7} {'std':>6} {'min':>7} {'max':>7} {'falls>':>7}"
               f" {'rules':>7} {'values':>8} {'steps/s':>8} {'learner/s':>9}")
    lines = [head, columns]
    for label, a in report["algorithms"].items():
        extra = " ".join(format(a[key], fmt) if key in a else format("-", ">" + fmt.split(".")[0])
                         for key, fmt in (("rules", "7.0f"), ("values_stored", "8.0f"),
                                          ("steps_per_s", "8.0f"), ("learner_steps_per_s", "9.0f")))
        lines.append(f"  {label:<24} {a['final_mean']:7.2f} {a['final_std']:6.2f} {a['final_min']:7.2f}"
                     f" {a['final_max']:7.2f} {a['falls_fraction_after']:7.3f} {extra}")
    lines.append(f"  (final: mean reward over the last {p['final']} slices, mean and spread over runs; "
                 f"falls>: fraction of slices with a fall after slice {p['falls_after']})")
    return "\n".join(lines)


def headline(report: dict[str, Any]) -> dict[str, float]:
    """What a sweep tabulates: each algorithm's final mean reward (mean over the runs)."""
    return {f"{label} final": a["final_mean"] for label, a in report["algorithms"].items()}


def plot(report: dict[str, Any], path: str):
    """The smoothed reward curves (Figures 6.10-6.15): each algorithm's mean over the
    runs, shaded one standard deviation of the runs either side."""
    from pcbl.core.figures import new_figure, save_figure

    p = report["parameters"]
    figure = new_figure(9.0, 5.4)
    axes = figure.add_subplot()
    for label, a in report["algorithms"].items():
        xs = (np.arange(len(a["curve"])) + 1) * p["smooth"]
        mean, spread = np.array(a["curve"]), np.array(a.get("curve_std", [0.0] * len(xs)))
        (line,) = axes.plot(xs, mean, label=_algorithm_name(label), linewidth=1.5,
                            linestyle="--" if label.startswith("tokens") else "-")
        axes.fill_between(xs, mean - spread, mean + spread, color=line.get_color(),
                          alpha=0.18, linewidth=0)
    axes.axhline(report["optimum"], color="grey", linestyle=":", linewidth=1,
                 label=f"optimum ({report['optimum']:g})")
    axes.fill_between([], [], [], color="0.5", alpha=0.18,
                      label=f"band: mean \u00b1 one standard deviation of the {p['runs']} runs")
    axes.set_xlabel("time (slice)")
    axes.set_ylabel(f"reward per slice (mean of each block of {p['smooth']} slices)")
    axes.set_title(f"{_TITLES.get(report['experiment'], report['experiment'])}: "
                   f"{p['runs']} runs x {p['slices']} slices")
    axes.grid(color="0.92", linewidth=0.6)
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize="small",
                frameon=False)
    return save_figure(figure, path)


_TITLES = {
    "gait-incompatible": "Gait learning, 64 incompatible actions (Figure 6.10)",
    "q-exploration": "Q-learning of the gait with several exploration rates (Figure 6.11)",
    "gait-irrelevant": "Gait learning with irrelevant detectors (Figure 6.12)",
    "gait-compatible": "Gait learning, 12 compatible elementary actions (Figure 6.13)",
    "gait-no-generation": "Compatible actions with and without rule generation (Figure 6.14)",
    "free-gait": "Free gait: 18 stable actions, hand-made rules (Figure 6.15)",
}
"""Each experiment's figure title in words."""


def _algorithm_name(label: str) -> str:
    """An algorithm's label in a legend: words, not the report's key."""
    names = {"partial_rule": "partial rules", "no_generation": "partial rules, no generation",
             "qlearning": "Q-learning", "tokens": "token gait (hand-coded)",
             "tokens_no_ccn": "token gait, no CCN adjustment"}
    if label.startswith("qlearning_epsilon_"):
        return f"Q-learning, exploration {label.removeprefix('qlearning_epsilon_')}"
    return names.get(label, label.replace("_", " "))


def _register(name: str, summary: str, parameters: type, run) -> Experiment:
    return register(Experiment(name=name, summary=summary, parameters=parameters, run=run,
                               format=format_report, plot=plot, check=check,
                               parallel=True, headline=headline))


_register("gait-incompatible", "gait learning with 64 incompatible actions vs Q-learning and the "
          "hand-coded gait (Figure 6.10)", PartialRuleParameters, _learning_run("gait-incompatible", "incompatible"))
_register("gait-irrelevant", "gait learning with 6 irrelevant detectors vs Q-learning (Figure 6.12)",
          GaitIrrelevantParameters, _learning_run("gait-irrelevant", "incompatible"))
_register("gait-compatible", "gait learning with 12 compatible elementary actions (Figure 6.13)",
          GaitCompatibleParameters, _learning_run("gait-compatible", "compatible"))
_register("gait-no-generation", "compatible actions with and without rule generation (Figure 6.14)",
          GaitNoGenerationParameters, _learning_run("gait-no-generation", "compatible"))
_register("free-gait", "free gait: 18 stable actions, hand-made rules, heading changes every 10 "
          "slices, vs the token gait (Figure 6.15)", FreeGaitParameters, _learning_run("free-gait", "safe"))
_register("q-exploration", "Q-learning on the gait task with several exploration rates (Figure 6.11)",
          QExplorationParameters, run_q_exploration)

__all__ = ["ALGORITHMS", "FreeGaitParameters", "GaitCompatibleParameters", "GaitIrrelevantParameters",
           "GaitLearningParameters", "GaitNoGenerationParameters", "PartialRuleParameters",
           "QExplorationParameters", "check", "format_report", "headline", "plot", "run_job",
           "run_q_exploration"]
