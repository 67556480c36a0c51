"""docs/learning.md tells the truth: its complete example runs and learns, its Python
snippets run in order, and the experiments it names exist."""
from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys

from conftest import ROOT

DOC = ROOT / "docs" / "learning.md"


def test_learning_example_runs_and_learns():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    done = subprocess.run([sys.executable, str(ROOT / "docs" / "examples" / "learning.py")],
                          capture_output=True, text=True, env=env, timeout=120, cwd=ROOT,
                          check=False)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert float(re.search(r"mean reward ([0-9.]+)", out).group(1)) > 1.8
    assert "greedy policy right in 8/8 situations" in out
    assert "(on, on)   (v(dark, person), c(lamp<-on, fan<-on))" in out
    assert out.rstrip().endswith("loaded learner continues identically: True")


def test_python_snippets_run_in_order(gym_registry):
    blocks = re.findall(r"^```python\n(.*?)^```", DOC.read_text(encoding="utf-8"), re.DOTALL | re.MULTILINE)
    assert len(blocks) >= 6
    namespace: dict = {}
    for block in blocks:
        if "pcbl.experiments.gym" in block and importlib.util.find_spec("gymnasium") is None:
            continue                                     # the optional `gym` extra
        exec(compile(block, str(DOC), "exec"), namespace)   # noqa: S102 - our own docs


def test_named_experiments_exist():
    from pcbl import experiments

    named = set(re.findall(r"pcbl experiment ([a-z][a-z-]+)", DOC.read_text(encoding="utf-8")))
    assert {"landmarks", "tree-vs-brute"} <= named
    assert named <= set(experiments.experiments())
