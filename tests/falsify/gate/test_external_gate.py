"""The two external examples (a Python script, a C++ program) through the
gate: each passes, and each planted fault is a finding at its step."""

from __future__ import annotations

import json
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from falsify.gate import GateOptions, GateTarget, run_gate
from tests.falsify.gate.test_gate import FALSIFY, small_corpus  # noqa: F401 - the fixture

ROOT = Path(__file__).resolve().parents[3]
PYTHON_EXAMPLE = ROOT / "examples" / "external" / "python" / "cbfqp_candidate.py"
CPP_EXAMPLE = ROOT / "examples" / "external" / "cpp" / "cbfqp_candidate.cpp"
COMPILERS = ("g++", "c++", "clang++")


@pytest.fixture(scope="module")
def commands(tmp_path_factory) -> dict[str, str]:
    """The command line of each example; the C++ one built with the command its header gives."""
    out = {"python": shlex.join([sys.executable, str(PYTHON_EXAMPLE)])}
    compiler = next((c for c in COMPILERS if shutil.which(c)), None)
    if compiler is not None:
        build = next(line for line in CPP_EXAMPLE.read_text().splitlines() if "g++ -std=c++17" in line)
        argv = shlex.split(build.split(":", 1)[1])
        binary = tmp_path_factory.mktemp("cpp") / "cbfqp_candidate"
        argv = [compiler, *argv[1:]]
        argv[argv.index("-o") + 1], argv[-1] = str(binary), str(CPP_EXAMPLE)
        subprocess.run(argv, check=True, capture_output=True, timeout=600)
        out["cpp"] = str(binary)
    return out


def gate(commands, language: str, corpus: Path, out: Path, *faults: str) -> dict:
    if language not in commands:
        pytest.skip(f"no C++ compiler ({', '.join(COMPILERS)}) on PATH to build the C++ example")
    command = commands[language] + "".join(f" --fault {f}" for f in faults)
    options = GateOptions(budget=1, reference_kind="cbfqp", reference_solver="osqp", steps=30, families=("head-on",),
                          corpus_dir=corpus, step_timeout=5.0)
    return run_gate(GateTarget("command", command), out, options)


def findings(summary: dict) -> set[tuple[str, str, str, int | None]]:
    return {(f["check"], f["name"], f["case"], f["step"]) for c in summary["checks"] for f in c["findings"]}


def largest_difference(summary: dict) -> float:
    """The largest control difference over the conforming trajectories (m/s, rad/s)."""
    info = next(c["info"] for c in summary["checks"] if c["name"] == "conformance")
    return max(float(re.search(r"largest control difference ([0-9.e+-]+)\)", text).group(1)) for text in info.values())


@pytest.mark.parametrize("language", ["python", "cpp"])
def test_the_example_passes_the_gate(commands, small_corpus, tmp_path, language) -> None:
    summary = gate(commands, language, small_corpus, tmp_path / "gate")
    assert summary["passed"], findings(summary)
    assert [c["name"] for c in summary["checks"]] == ["corpus", "conformance", "differential.closed-loop", "properties",
                                                     "containment"]
    assert len(next(c for c in summary["checks"] if c["name"] == "containment")["cases"]) == 3
    assert largest_difference(summary) < 1e-6  # the same QP (3), solved exactly


CASES = ("corpus/edge-head-on-boundary", "corpus/edge-stretched-chain", "generated/head-on/0")
FAULTS = [
    # planted fault, the check and finding it must give at its step, in which cases
    ("sign-flip:7", "conformance", "nonconforming", 7, CASES),
    ("crash:4", "containment", "crashed", 4, CASES),
    ("exit:6", "containment", "crashed", 6, CASES),
    ("garbage:3", "containment", "protocol", 3, CASES),
    ("hang:5", "containment", "timeout", 5, CASES),
]


@pytest.mark.parametrize("language,fault,check,name,step,cases", [
    pytest.param(language, *case, marks=pytest.mark.slow if case[0].startswith("hang") else (),  # waits out timeouts
                 id=f"{language}-{case[0]}")
    for language in ("python", "cpp") for case in FAULTS])
def test_a_planted_fault_fails_the_gate_at_its_step(commands, small_corpus, tmp_path, language, fault, check, name,
                                                     step, cases) -> None:
    summary = gate(commands, language, small_corpus, tmp_path / "gate", fault)
    assert not summary["passed"]
    assert {(check, name, case, step) for case in cases} <= findings(summary)
    assert all(f[3] == step for f in findings(summary) if f[0] == check)


@pytest.mark.slow
def test_the_command_line_gates_the_cpp_example(commands, small_corpus, tmp_path) -> None:
    if "cpp" not in commands:
        pytest.skip(f"no C++ compiler ({', '.join(COMPILERS)}) on PATH to build the C++ example")
    out = tmp_path / "gate"
    result = subprocess.run([*FALSIFY, "gate", "--controller-cmd", commands["cpp"], "--reference", "cbfqp",
                             "--reference-solver", "osqp", "--steps", "30", "--budget", "1", "--family", "head-on",
                             "--corpus", str(small_corpus), "--out", str(out), "--quiet"],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stdout + result.stderr
    assert json.loads((out / "summary.json").read_text())["target"]["kind"] == "command"
    assert f"--controller-cmd {shlex.quote(commands['cpp'])}" in (out / "report.md").read_text()
    assert (out / "junit.xml").exists()
