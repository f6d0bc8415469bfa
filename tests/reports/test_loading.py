"""Detecting the kind of a result directory; bad directories; extensibility."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import reports
from falsify.cli import main
from reports.model import Report

from .conftest import validate_junit


def test_kinds_are_detected(campaign_dir, trace_dir) -> None:
    assert reports.find_loader(campaign_dir).kind == "campaign"
    assert reports.find_loader(trace_dir).kind == "trace"


@pytest.mark.parametrize("make", [
    lambda d: None,  # empty directory
    lambda d: (d / "summary.json").write_text(json.dumps({"hello": 1})),
    lambda d: (d / "notes.txt").write_text("x"),
])
def test_not_a_result_directory(tmp_path, make) -> None:
    make(tmp_path)
    with pytest.raises(reports.NotAResultDirectory, match="not a result directory"):
        reports.render_directory(tmp_path)


def test_report_command_exit_codes(campaign_copy, tmp_path, capsys) -> None:
    assert main(["report", str(campaign_copy)]) == 0
    assert str(campaign_copy / "report.html") in capsys.readouterr().out
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["report", str(empty)]) == 2
    err = capsys.readouterr().err
    assert "not a result directory" in err and "Traceback" not in err
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert "not a directory" in capsys.readouterr().err
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "campaign.json").write_text("{}")
    (tmp_path / "broken" / "summary.json").write_text("{not json")
    assert main(["report", str(tmp_path / "broken")]) == 2
    assert "summary.json: not JSON" in capsys.readouterr().err


def test_an_interrupted_campaign_is_named_as_such(tmp_path) -> None:
    (tmp_path / "campaign.json").write_text("{}")
    with pytest.raises(reports.ResultFormatError, match="not been aggregated"):
        reports.render_directory(tmp_path)


def _gate_summary() -> dict:
    finding = {"check": "differential.closed-loop", "name": "control-mismatch", "case": "corpus/a",
               "message": "agent 1: recorded [0.3, 0.0] vs reference [0.3, 0.4]", "step": 4, "details": {"agent": 1}}
    known = {"check": "properties", "name": "safety.agents", "case": "corpus/a", "message": "shared",
             "step": 3, "details": {"margin": -0.1}}
    prop = {"check": "properties", "name": "safety.obstacles", "case": "gen/0", "message": "too close",
            "step": 9, "details": {"margin": -0.05}}
    return {"schema": "gate/1", "kind": "gate", "target": {"kind": "controller", "name": "pkg.mod:make"},
            "options": {"budget": 2, "seed": 0, "reference_kind": "hierarchical", "reference_solver": "cvxpy",
                        "tolerance": 0.001, "step_timeout": 10.0, "steps": None, "families": ["head-on"]},
            "checks": [{"name": "corpus", "verdict": "pass", "cases": ["corpus/a"], "findings": [], "known": [],
                        "note": ""},
                       {"name": "differential.closed-loop", "verdict": "fail", "cases": ["corpus/a"],
                        "findings": [finding], "known": [], "note": "largest control difference 0.4"},
                       {"name": "properties", "verdict": "fail", "cases": ["corpus/a", "gen/0"], "findings": [prop],
                        "known": [known], "note": ""},
                       {"name": "containment", "verdict": "pass", "cases": [], "findings": [], "known": [],
                        "note": ""}],
            "passed": False, "elapsed_s": 12.0}


def test_gate_directory_report(tmp_path) -> None:
    (tmp_path / "summary.json").write_text(json.dumps(_gate_summary()))
    paths = reports.render_directory(tmp_path)
    assert paths.kind == "gate"
    md = paths.markdown.read_text()
    assert "Gate FAILED" in md and "control-mismatch" in md and "falsify gate --controller pkg.mod:make" in md
    root = validate_junit(paths.junit)
    assert root.get("failures") == "2" and root.get("tests") == "5"
    failed = {(c.get("classname"), c.get("name")) for c in root.iter("testcase") if c.find("failure") is not None}
    assert failed == {("differential.closed-loop", "corpus/a"), ("properties", "gen/0")}
    data = json.loads(paths.json.read_text())
    assert reports.report_from_json(data) == reports.load_directory(tmp_path)
    assert [v["property"] for v in data["violations"]] == ["control-mismatch", "safety.obstacles"]


def test_a_campaign_like_summary_of_another_kind_is_read_generically(tmp_path) -> None:
    summary = {"kind": "nightly", "config": {"families": ["doorway"], "properties": ["safety.agents"]},
               "table": [{"property": "safety.agents", "family": "doorway", "runs": 5, "violations": 0,
                          "min_margin": 0.03, "counterexamples": []}],
               "counterexamples": [], "runs": 5, "machine": "ci-7"}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    paths = reports.render_directory(tmp_path)
    assert paths.kind == "nightly"
    md = paths.markdown.read_text()
    assert "| safety.agents | doorway | 5 | 0 | 0.03 m |" in md and "ci-7" in md
    validate_junit(paths.junit)


def test_a_registered_loader_takes_its_kind(tmp_path) -> None:
    class Custom:
        kind = "custom-test-kind"

        def detect(self, directory: Path) -> bool:
            return (directory / "custom.flag").exists()

        def load(self, directory: Path) -> Report:
            return Report(self.kind, directory, "Custom results")

    before = reports.loaders()
    with reports.registered_loader(Custom()) as custom:
        assert reports.loaders() == (custom, *before)
        (tmp_path / "custom.flag").write_text("")
        assert reports.render_directory(tmp_path).kind == "custom-test-kind"
        assert "Custom results" in (tmp_path / "report.md").read_text()
    assert reports.loaders() == before
    with pytest.raises(TypeError):
        reports.register_loader(object())
    with pytest.raises(RuntimeError), reports.registered_loader(Custom()):
        raise RuntimeError("the block fails")
    assert reports.loaders() == before
