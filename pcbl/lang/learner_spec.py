"""A checked learner block: what the runtime's arbiter and the exporter trust.

The checker (:mod:`pcbl.lang.learner_lowering`) turns each ``learner`` block
(docs/language.md, "Learner blocks") into an ordinary behavior, its wires and one
:class:`LearnerSpec`: the feature detectors and motors by display name, the parameters
of the partial rule algorithm and the hand-written rules, all resolved to indices.
Plain data: :mod:`pcbl.learning.blocks` makes the learning library's objects of it.  The generated behavior
calls the arbiter through :data:`ARBITER_CALL`, a name no PCBL text can spell (names
starting with ``__`` are reserved), so a program still never reaches Python.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from pcbl.core.source import NO_SPAN, Span

#: The generated call ``__arbiter(decide, reward, feature, ...)`` -> chosen value per motor.
ARBITER_CALL = "__arbiter"

#: PCBL parameter name -> PartialRuleConfig field (the dissertation's names, section 6.2).
PARAMETER_FIELDS = {"gamma": "gamma", "beta": "beta", "eta": "eta", "alpha": "alpha",
                    "tau": "tau", "mu": "mu", "lambda": "lam", "initial": "initial_rules",
                    "evaluation": "evaluation", "restructured": "restructured"}
#: Parameters of the arbiter, not of the algorithm: ``e_bar``, the learner's average
#: error e-bar of epsilon_w (section 6.2), state that ``pcbl learn`` writes so that a
#: frozen learner guesses exactly as the learner did; ``greedy``, a frozen learner
#: that chooses by the winners' q without the guesses (:func:`pcbl.runtime.arbiter.greedy`).
ARBITER_PARAMETERS = ("e_bar", "greedy")


@dataclass(frozen=True)
class RuleSpec:
    """A hand-written partial rule: literals (feature index, positive), actions (motor
    index, action index) and its statistics q, e, i."""

    literals: tuple[tuple[int, bool], ...]
    actions: tuple[tuple[int, int], ...]
    q: float = 0.0
    e: float = 0.0
    i: int = 0
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class LearnerSpec:
    """One learner: the instance that runs it and everything the arbiter needs."""

    name: str
    """The generated behavior's instance name (also the learner's name)."""
    features: tuple[str, ...]
    """Feature detector names in argument order: ``in_air[1]``, ..."""
    motors: tuple[tuple[str, tuple[str, ...]], ...]
    """(motor name, its action names) in order: ``("step[1]", ("stay", "go"))``."""
    parameters: dict
    """PartialRuleConfig keyword arguments given in the block."""
    rules: tuple[RuleSpec, ...]
    frozen: bool
    span: Span = field(default=NO_SPAN, compare=False)
    """The whole ``learner`` block (the exporter replaces its rules)."""
    arbiter: dict = field(default_factory=dict)
    """The :data:`ARBITER_PARAMETERS` given in the block."""

    def e_bar(self) -> float | None:
        """The starting e-bar written in the block (``None``: the learner's own, 0)."""
        return self.arbiter.get("e_bar")

    def greedy(self) -> bool:
        return bool(self.arbiter.get("greedy", False))
