"""A hypothesis search draws the same scenarios whatever else its process has imported."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# Draw 40 open-field scenarios with the search engine (a black box that never fails), after importing
# every module of the packages named on the command line; print the scenario keys.
PROGRAM = """
import importlib, pkgutil, sys
for package in sys.argv[1:]:
    root = importlib.import_module(package)
    for info in pkgutil.walk_packages(root.__path__, prefix=package + "."):
        if not info.name.endswith("__main__"):
            importlib.import_module(info.name)
from falsify.engines import hypothesis_search
from falsify.evaluate import Evaluation
from falsify.shard import scenario_key
from falsify.strategies import FAMILIES
keys = []
def black_box(scenario, phase):
    keys.append(scenario_key(scenario))
    return Evaluation(margins={"p": 1.0}, violated=(), verdicts=(), steps=1, wall_time=0.0, robustness={"p": 1.0})
hypothesis_search(FAMILIES["obstacle-field"](max_steps=5), black_box, max_examples=40, seed_value=7,
                  property_ids=["p"], shrink=False)
print(" ".join(keys))
"""


def _keys(*packages: str) -> list[str]:
    result = subprocess.run([sys.executable, "-c", PROGRAM, *packages], capture_output=True, text=True, cwd=ROOT,
                            timeout=600)
    assert result.returncode == 0, result.stderr
    return result.stdout.split()


def test_the_search_draws_the_same_scenarios_after_unrelated_imports() -> None:
    alone = _keys()
    assert len(alone) == 40 and len(set(alone)) > 30
    assert _keys("reference", "reports") == alone
    assert _keys("falsify") == alone
