"""The hostile inputs of ``tests/hostile_inputs.py``, every class: each case ends within
its time limit under the memory cap, with exit 0, 1 or 2, no internal error, no
traceback and no forged output line.  One child process per class runs its cases in
turn (``python tests/hostile_inputs.py`` runs each in a process of its own, and prints
a table)."""
from __future__ import annotations

import pytest
from hostile_inputs import CLASSES, all_cases, batch_results


@pytest.mark.parametrize("klass", sorted(CLASSES))
def test_every_hostile_input_of_the_class_ends_cleanly(klass):
    results = batch_results(klass)
    failed = [f"{r['name']!r}: {'; '.join(r['problems'])}\n    {r['output'][-400:]!r}"
              for r in results if r["problems"]]
    assert not failed, f"{len(failed)} of {len(all_cases(klass))} cases:\n" + "\n".join(failed)
    assert len(results) == len(all_cases(klass))
