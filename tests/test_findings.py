"""Every counterexample file that docs/findings.md names replays as the page says."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from falsify.cli import main

ROOT = Path(__file__).resolve().parents[1]
FINDINGS = ROOT / "docs" / "findings.md"
PLACES = (ROOT / "falsify" / "corpus" / "counterexamples", ROOT / "docs" / "findings" / "counterexamples",
          ROOT / "tests" / "reference" / "data")
FIXED = {"divergence-feasibility-38d518dbe2f5.json",   # a defect of the OSQP build, fixed: replays clean
         "connectivity.maintained-fbdf0337f386.json"}  # a knife edge: the build now takes the connected branch


def _named_files() -> list[Path]:
    names = sorted(set(re.findall(r"[a-z.-]+-[0-9a-f]{12}\.json", FINDINGS.read_text())))
    found = []
    for name in names:
        existing = [place / name for place in PLACES if (place / name).exists()]
        assert existing, f"docs/findings.md names {name}, which is in none of {[str(p) for p in PLACES]}"
        found.append(existing[0])
    return found


def test_the_page_names_the_corpus_counterexamples():
    names = {p.name for p in _named_files()}
    corpus = {p.name for p in PLACES[0].glob("*.json")}
    assert corpus - names <= {"goal-reaching-259237d44b46.json"}     # a second goal-reaching file, not discussed


@pytest.mark.slow
@pytest.mark.parametrize("path", _named_files(), ids=lambda p: p.name)
def test_each_named_counterexample_replays(path: Path, tmp_path: Path, capsys):
    code = main(["replay", str(path), "--out", str(tmp_path / "replay")])
    out = capsys.readouterr().out
    expected = 0 if path.name in FIXED else 1
    assert code == expected, out
    assert ("REPRODUCED" if expected == 1 else "NOT REPRODUCED") in out
