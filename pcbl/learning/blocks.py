"""A checked learner block (:class:`pcbl.lang.learner_spec.LearnerSpec`) as the
learning library's objects, and partial rules as the PCBL text of a learner block.

The language layer keeps learner blocks as plain data (no numpy at check time); the
runtime's arbiter (:mod:`pcbl.runtime.arbiter`), the ``--emit afsm`` dump and the
exporter (:mod:`pcbl.learning.export`) build the detectors, the action space, the
configuration and the rules here.
"""
from __future__ import annotations

import dataclasses

from pcbl.lang.learner_spec import LearnerSpec, RuleSpec
from pcbl.learning.actions import ActionSpace, ElementaryAction, Motor
from pcbl.learning.features import FeatureDetectors, Literal
from pcbl.learning.partial_rule import PartialRuleConfig
from pcbl.learning.rules import PartialCommand, PartialRule, PartialView


def detectors(spec: LearnerSpec) -> FeatureDetectors:
    return FeatureDetectors(spec.features)


def action_space(spec: LearnerSpec) -> ActionSpace:
    return ActionSpace(tuple(Motor(name, values) for name, values in spec.motors))


def config(spec: LearnerSpec) -> PartialRuleConfig:
    """The algorithm's parameters; a frozen learner's controller is exactly its
    written rules (no generated initial rules)."""
    result = PartialRuleConfig(**spec.parameters)
    if spec.frozen:
        result = dataclasses.replace(result, initial_rules="empty")
    return result


def partial_rule(rule: RuleSpec) -> PartialRule:
    view = PartialView(frozenset(Literal(k, p) for k, p in rule.literals))
    command = PartialCommand(frozenset(ElementaryAction(m, v) for m, v in rule.actions))
    return PartialRule(view, command, rule.q, rule.e, rule.i)


def partial_rules(spec: LearnerSpec) -> list[PartialRule]:
    return [partial_rule(r) for r in spec.rules]


def view_text(features: tuple[str, ...], rule: PartialRule) -> str:
    lits = sorted(rule.view.literals, key=lambda l: (l.index, not l.positive))
    return " and ".join(("" if l.positive else "not ") + features[l.index] for l in lits) or "true"


def command_text(motors: tuple[tuple[str, tuple[str, ...]], ...], rule: PartialRule) -> str:
    acts = sorted(rule.command.actions, key=lambda a: a.motor)
    return ", ".join(f"{motors[a.motor][0]} = {motors[a.motor][1][a.value]}" for a in acts) or "true"


def rule_line(features, motors, rule: PartialRule) -> str:
    """``rule when <view> do <command> q Q e E i I``: floats with ``repr``, which reads
    back bit for bit."""
    return (f"rule when {view_text(features, rule)} do {command_text(motors, rule)} "
            f"q {rule.q!r} e {rule.e!r} i {rule.i}")
