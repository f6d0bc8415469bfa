"""The gate against deliberately broken implementations: each makes it fail
with the right finding, the faithful one passes."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import reference

FALSIFY = [sys.executable, "-m", "falsify"]
CORPUS = Path(__file__).resolve().parents[3] / "falsify" / "corpus"


def _sub_corpus(d: Path, ids: tuple[str, ...], steps: int, kinds: tuple[str, ...]) -> Path:
    """Entries ``ids`` of the shipped corpus, ``steps`` long, with the reference's
    outcomes recorded afresh with the OSQP build (the fastest solver)."""
    from falsify.gate import record_outcomes

    manifest = json.loads((CORPUS / "manifest.json").read_text())
    keep = [e for e in manifest["entries"] if e["id"] in ids]
    for e in keep:
        if not e["source"].startswith("builtin:"):
            (d / e["source"]).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(CORPUS / e["source"], d / e["source"])
        e["outcomes"], e["steps"] = {}, steps
    (d / "manifest.json").write_text(json.dumps({**manifest, "entries": keep}))
    record_outcomes(d, kinds=kinds, solver="osqp")
    return d


@pytest.fixture(scope="module")
def small_corpus(tmp_path_factory) -> Path:
    return _sub_corpus(tmp_path_factory.mktemp("corpus"), ("edge-head-on-boundary", "edge-stretched-chain"), 30,
                       ("cbfqp",))


@pytest.fixture(scope="module")
def crowded_corpus(tmp_path_factory) -> Path:
    """Agents packed together from the start (the built-in apartment's clump): every barrier row is live."""
    return _sub_corpus(tmp_path_factory.mktemp("crowded"), ("builtin-apartment",), 10, ("cbfqp",))


def gate(tmp_path, corpus, *args, steps=30, budget=1, reference_kind="cbfqp"):
    out = tmp_path / "gate"
    cmd = [*FALSIFY, "gate", *args, "--reference", reference_kind, "--reference-solver", "osqp", "--steps", str(steps),
           "--budget", str(budget), "--step-timeout", "5", "--family", "head-on", "--corpus", str(corpus),
           "--out", str(out), "--quiet"]
    env = {"GATE_TEST_SOLVER": "osqp"}
    import os

    result = subprocess.run(cmd, capture_output=True, text=True, timeout=900, env={**os.environ, **env})
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None
    return result, summary


def _junit_failures(path: Path) -> set[tuple[str, str]]:
    """(test suite, failure type) pairs of a JUnit file: check and finding name."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    return {(suite.get("name"), failure.get("type")) for suite in root.iter("testsuite")
            for failure in suite.iter("failure")}


def _findings(summary) -> set[tuple[str, str]]:
    return {(f["check"], f["name"]) for c in summary["checks"] for f in c["findings"]}


BROKEN = [
    ("too_fast", ("corpus", "input-bounds")),
    ("stale_neighbours", ("conformance", "nonconforming")),
    ("duplicate_goal", ("corpus", "goals.permutation")),
    ("rare_crash", ("containment", "raised")),
    ("hang", ("containment", "timeout")),
    ("nan_control", ("containment", "not_finite")),
]


@pytest.mark.slow
@pytest.mark.parametrize("factory,finding", BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_controller_fails_the_gate_with_the_right_finding(tmp_path, small_corpus, factory, finding) -> None:
    result, summary = gate(tmp_path, small_corpus, "--controller", f"tests.falsify.gate_plugins:{factory}")
    assert result.returncode == 1, result.stderr
    assert finding in _findings(summary), _findings(summary)
    assert "Traceback" not in result.stderr
    assert finding in _junit_failures(tmp_path / "gate" / "junit.xml")


@pytest.mark.slow
def test_faithful_plugin_passes(tmp_path, small_corpus) -> None:
    result, summary = gate(tmp_path, small_corpus, "--controller", "tests.falsify.gate_plugins:faithful")
    assert result.returncode == 0, (result.stdout, _findings(summary))
    assert summary["passed"]
    conformance = next(c for c in summary["checks"] if c["name"] == "conformance")
    assert conformance["note"].startswith("3 of 3 trajectories conform")
    gaps = [float(re.search(r"largest control difference ([0-9.e+-]+)\)", text).group(1))
            for text in conformance["info"].values()]
    assert len(gaps) == 3 and max(gaps) < 1e-9


@pytest.mark.slow
def test_wrong_sign_solver_fails_the_qp_differential(tmp_path, small_corpus) -> None:
    result, summary = gate(tmp_path, small_corpus, "--solver", "tests.falsify.gate_plugins:wrong_sign_solver")
    assert result.returncode == 1
    assert ("differential.qp", "u-mismatch") in _findings(summary)


def test_bad_plugin_name_is_bad_usage(tmp_path) -> None:
    result = subprocess.run([*FALSIFY, "gate", "--controller", "no_such_module:f", "--out", str(tmp_path / "g")],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert "cannot import module 'no_such_module'" in result.stderr


def test_unreadable_trace_is_bad_input(tmp_path) -> None:
    (tmp_path / "t").mkdir()
    result = subprocess.run([*FALSIFY, "gate", "--traces", str(tmp_path / "t"), "--out", str(tmp_path / "g")],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert "scenario.json: missing" in result.stderr


@pytest.mark.slow
def test_the_example_package_passes_the_gate(tmp_path, small_corpus) -> None:
    import os

    example = Path(__file__).resolve().parents[3] / "examples" / "adapter_controller" / "src"
    out = tmp_path / "gate"
    cmd = [*FALSIFY, "gate", "--controller", "adapter_controller:make_controller", "--reference", "cbfqp",
           "--reference-solver", "osqp", "--steps", "30", "--budget", "1", "--family", "head-on",
           "--corpus", str(small_corpus), "--out", str(out), "--quiet"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(example), os.environ.get("PYTHONPATH")]))}
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=900, env=env)
    assert result.returncode == 0, result.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] and {c["name"] for c in summary["checks"]} >= {"corpus", "conformance",
                                                                             "properties", "containment"}
    assert (out / "junit.xml").exists()


@pytest.fixture(scope="module")
def chain_corpus(tmp_path_factory) -> Path:
    """The stretched chain alone, 300 steps, hierarchical outcomes recorded with the OSQP build."""
    return _sub_corpus(tmp_path_factory.mktemp("chain"), ("edge-stretched-chain",), 300, ("hierarchical",))


@pytest.mark.slow
def test_an_assembly_bug_is_caught_with_the_step_and_the_row(tmp_path, crowded_corpus) -> None:
    result, summary = gate(tmp_path, crowded_corpus, "--solver", "tests.falsify.gate_plugins:flipped_row_solver",
                           steps=10)
    assert result.returncode == 1
    conformance = next(c for c in summary["checks"] if c["name"] == "conformance")
    finding = conformance["findings"][0]
    assert finding["name"] == "nonconforming" and isinstance(finding["step"], int)
    assert any(row.startswith("3d[1]") for row in finding["details"]["rows"]), finding["details"]["rows"]
    qp = next(c for c in summary["checks"] if c["name"] == "differential.qp")
    assert any(f["case"].startswith("closed-loop/") for f in qp["findings"])


@pytest.mark.slow
def test_the_hierarchical_controller_through_the_plugin_interface_passes(tmp_path, chain_corpus) -> None:
    result, summary = gate(tmp_path, chain_corpus, "--controller", "tests.falsify.gate_plugins:faithful_hierarchical",
                           budget=0, reference_kind="hierarchical")
    assert result.returncode == 0, (result.stdout, _findings(summary))


@pytest.mark.slow
def test_a_violation_through_a_near_tie_is_known_not_a_failure(tmp_path, chain_corpus) -> None:
    result, summary = gate(tmp_path, chain_corpus, "--controller", "tests.falsify.gate_plugins:rounding_the_other_way",
                           "--readings", "former-default", budget=0, reference_kind="hierarchical")
    assert result.returncode == 0, (result.stdout, _findings(summary))
    corpus = next(c for c in summary["checks"] if c["name"] == "corpus")
    known = {f["name"]: f for f in corpus["known"]}
    assert "connectivity.proximity" in known
    assert "violation through a near-tie at step" in known["connectivity.proximity"]["message"]
    conformance = next(c for c in summary["checks"] if c["name"] == "conformance")
    assert "through 1 near-tie(s)" in conformance["info"]["corpus/edge-stretched-chain"]


def test_every_generated_case_and_every_seed_is_another_scenario() -> None:
    """Regression: the gate drew each family's simplest example whatever the
    seed, so that its generated cases were four scenarios, the same for every
    --seed (open fields whose agents start at their goals: one step each)."""
    from falsify.gate import GateOptions, generated_scenarios

    def drawn(seed):
        return [(case, json.dumps(s.to_json(), sort_keys=True)) for case, s in
                generated_scenarios(GateOptions(budget=8, seed=seed, steps=20))]

    one, two = drawn(1), drawn(2)
    assert [c for c, _ in one] == [f"generated/{f}/{k}" for k, f in
                                   enumerate(["open-field", "obstacle-field", "head-on", "doorway"] * 2)]
    assert len({s for _, s in one}) == 8                        # each case its own scenario
    assert not {s for _, s in one} & {s for _, s in two}          # and each seed its own cases
    assert drawn(1) == one                                        # the same for the same seed
    for _, text in one[:2]:                                       # not the agents-at-their-goals example
        scenario = json.loads(text)
        assert any(math.dist(a["start"][:2], a["goal"]) > 0.1 for a in scenario["agents"])
