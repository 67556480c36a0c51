"""Defining a learning task in Python: feature detectors, actions grouped by motor, a
reward, the partial rule learner of chapter 6, reading what it learned, and saving it
as JSON.

    python docs/examples/learning.py
"""
from __future__ import annotations

import itertools
import json
import os
import tempfile

import numpy as np

from pcbl.learning import (
    ActionSpace,
    FeatureDetectors,
    PartialRuleConfig,
    PartialRuleLearner,
    persistence,
)

# Binary feature detectors (section 6.1): "noise" is irrelevant on purpose.
FEATURES = FeatureDetectors(("dark", "person", "noise"))
# Elementary actions grouped by motor: one value per motor makes a combination.
ACTIONS = ActionSpace.of({"lamp": ("off", "on"), "fan": ("off", "on")})


class Room:
    """Every slice a new random situation.  Reward: 1 for the lamp right (on exactly
    when it is dark and someone is there) plus 1 for the fan right (on exactly when
    someone is there).  The lamp needs a rule of order 3, v(dark, person) -> c(lamp on),
    which the learner must compose from the initial rules of order 2."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)
        self.observation = self._draw()

    def _draw(self) -> np.ndarray:
        return self.rng.random(len(FEATURES)) < 0.5

    def step(self, action) -> tuple[np.ndarray, float]:
        dark, person, _ = self.observation
        lamp, fan = (int(v) for v in action)
        reward = float(lamp == (dark and person)) + float(fan == person)
        self.observation = self._draw()
        return self.observation, reward


def best_combination(learner: PartialRuleLearner, observation: np.ndarray) -> str:
    """The combination whose winner rule predicts the most (no exploration noise)."""
    rows = learner.explain(observation)
    return max(rows, key=lambda row: row["q"])["combination"]


def main() -> None:
    # gamma 0: each slice's reward depends only on that slice's choice.
    config = PartialRuleConfig(gamma=0.0, mu=150)
    learner = PartialRuleLearner(FEATURES, ACTIONS, config, rng=np.random.default_rng(0))
    room = Room(seed=1)
    obs, total = room.observation, 0.0
    for _ in range(3000):
        action = learner.act(obs)               # a combination: one value index per motor
        obs, reward = room.step(action)
        learner.learn(reward, obs, terminated=False)
        total += reward
    print(f"3000 slices: mean reward {total / 3000:.3f} (best 2), {learner.table.size} rules, "
          f"{learner.rules_created} created")

    right = 0
    for dark, person, noise in itertools.product((False, True), repeat=3):
        situation = FEATURES.observation({"dark": dark, "person": person, "noise": noise})
        wanted = f"({'on' if dark and person else 'off'}, {'on' if person else 'off'})"
        got = best_combination(learner, situation)
        right += got == wanted
        print(f"dark={dark:d} person={person:d} noise={noise:d}: {got}")
    print(f"greedy policy right in {right}/8 situations")

    situation = FEATURES.observation({"dark", "person"})
    for row in learner.explain(situation):       # the winner rule of every combination
        print(f"  {row['combination']:<10} {row['rule']:<40} q={row['q']:.2f} e={row['e']:.2f}")

    with tempfile.TemporaryDirectory() as tmp:   # JSON, exact round trip
        path = os.path.join(tmp, "room-learner.json")
        persistence.save(learner, path)
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        again = persistence.load(path)
    print(f"saved: format {doc['format']}, {len(doc['table']['q'])} rule slots")
    pair, rooms = (learner, again), (Room(seed=2), Room(seed=2))   # both go on learning
    seen = [room.observation for room in rooms]
    same = True
    for _ in range(200):
        actions = [copy.act(o) for copy, o in zip(pair, seen)]
        same &= bool(np.array_equal(*actions))
        for k, (copy, room, action) in enumerate(zip(pair, rooms, actions)):
            seen[k], reward = room.step(action)
            copy.learn(reward, seen[k], terminated=False)
    print(f"loaded learner continues identically: {same}")


if __name__ == "__main__":
    main()
