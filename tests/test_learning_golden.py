"""The learners give, step by step, the choices, rules, q/e/i and eliminations recorded
in ``tests/golden/learning_steps.json`` from the learner before its speed-up (issue 13,
deliverable 5): the vectorised and compiled paths must not change a result."""
from __future__ import annotations

import json

import pytest

import golden_learning as golden

GOLD = json.loads(golden.GOLDEN.read_text())


@pytest.mark.parametrize("name", sorted(golden.CASES))
def test_partial_rule_learner_matches_the_golden_steps(name):
    got, want = golden.partial_rule_case(name), GOLD["partial_rule"][name]
    assert got["actions"] == want["actions"]
    first = next((k for k, (a, b) in enumerate(zip(got["digests"], want["digests"])) if a != b), None)
    assert first is None, f"the rule table first differs after step {first}"
    assert got == want


def test_qlearning_matches_the_golden_steps():
    assert golden.qlearning_case() == GOLD["qlearning"]
