"""A hypothesis search draws the same scenarios whatever else its process has imported."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

# Imports every module of the packages named on the command line.
IMPORT_ALL = """
import importlib, pkgutil, sys
for package in sys.argv[1:]:
    root = importlib.import_module(package)
    for info in pkgutil.walk_packages(root.__path__, prefix=package + "."):
        if not info.name.endswith("__main__"):
            importlib.import_module(info.name)
"""

# Draw 40 open-field scenarios with the search engine (a black box that never fails), after importing
# every module of the packages named on the command line; print the scenario keys.
PROGRAM = IMPORT_ALL + """
from falsify.evaluate import Evaluation
from falsify.search.engines import hypothesis_search
from falsify.search.shard import scenario_key
from falsify.search.strategies import FAMILIES
keys = []
def black_box(scenario, phase):
    keys.append(scenario_key(scenario))
    return Evaluation(margins={"p": 1.0}, violated=(), verdicts=(), steps=1, wall_time=0.0, robustness={"p": 1.0})
hypothesis_search(FAMILIES["obstacle-field"](max_steps=5), black_box, max_examples=40, seed_value=7,
                  property_ids=["p"], shrink=False)
print(" ".join(keys))
"""


def _printed(program: str, *packages: str) -> list[str]:
    """The words ``program`` prints after importing every module of ``packages``."""
    result = subprocess.run([sys.executable, "-c", program, *packages], capture_output=True, text=True, cwd=ROOT,
                            timeout=600)
    assert result.returncode == 0, result.stderr
    return result.stdout.split()


def test_the_search_draws_the_same_scenarios_after_unrelated_imports() -> None:
    alone = _printed(PROGRAM)
    # 40 distinct scenarios; a round of the generation begins with hypothesis's simplest example, a repeat
    # the evaluators answer from their cache
    assert len(set(alone)) == 40 and len(alone) < 60
    assert _printed(PROGRAM, "reference", "reports") == alone
    assert _printed(PROGRAM, "falsify") == alone


# The seeded draws outside the search: a family's example for a seed (campaign shards, the gate's generated
# cases, ``falsify scenarios --show``) and the gate's random local QPs.
DRAWS = IMPORT_ALL + """
import hashlib, json
from falsify.gate.qp_check import random_local_problems
from falsify.search.shard import draw_example, scenario_key
from falsify.search.strategies import FAMILIES
keys = [scenario_key(draw_example(FAMILIES[f](), s)) for f in ("obstacle-field", "disc-ahead") for s in range(8)]
keys += [hashlib.sha256(json.dumps(p.to_json(), sort_keys=True).encode()).hexdigest()[:12]
         for p in random_local_problems(30, 3)]
print(" ".join(keys))
"""


def test_seeded_examples_and_local_qps_do_not_depend_on_unrelated_imports() -> None:
    alone = _printed(DRAWS)
    assert len(alone) == 16 + 30 and len(set(alone[:16])) == 16 and len(set(alone[16:])) > 25
    assert _printed(DRAWS, "reference", "reports") == alone
    assert _printed(DRAWS, "falsify") == alone
