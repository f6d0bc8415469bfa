"""``results.json`` (``report/1``): the report's content for machines, read back exactly."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import pytest

import reports
from reports.model import TableRow


def test_campaign_results_round_trip(campaign_copy) -> None:
    paths = reports.render_directory(campaign_copy)
    data = json.loads(paths.json.read_text())
    assert data["schema"] == "report/1" and data["kind"] == "campaign"
    assert reports.report_from_json(data) == reports.load_directory(campaign_copy)
    summary = json.loads((campaign_copy / "summary.json").read_text())
    assert len(data["violations"]) == len(summary["counterexamples"])
    assert data["violations_found"] is True
    for v in data["violations"]:
        assert v["replay"].startswith("falsify replay ") and v["units"] and v["margin"] < 0
    for fig in data["figures"]:
        assert (campaign_copy / fig["file"]).is_file()


def test_trace_results_round_trip(trace_dir) -> None:
    data = json.loads((trace_dir / "results.json").read_text())
    assert data["kind"] == "trace"
    assert reports.report_from_json(data) == reports.load_directory(trace_dir)


def test_infinite_margins_are_written_as_strings(tmp_path) -> None:
    report = reports.Report("campaign", tmp_path, "t", rows=(TableRow("no-deadlock", "f", 2, 0, math.inf, "m/s"),))
    data = json.loads(json.dumps(reports.report_to_json(report), allow_nan=False))
    assert data["table"][0]["min_margin"] == "inf"
    assert reports.report_from_json(data) == report


def test_a_wrong_schema_is_refused() -> None:
    with pytest.raises(reports.ResultFormatError, match="report/1"):
        reports.report_from_json({"schema": "report/0"})
    with pytest.raises(reports.ResultFormatError):
        reports.report_from_json([1, 2])


def test_round_trip_keeps_tuples_and_paths(tmp_path) -> None:
    v = reports.Violation("x", "safety.agents", "t", -0.1, "m", agents=(3, 4), violated=("safety.agents",))
    base = reports.Report("campaign", tmp_path / "d", "t", violations=(v,), suites=(("f", 1.0),))
    again = reports.report_from_json(json.loads(json.dumps(reports.report_to_json(base))))
    assert again == base
    assert again.violations[0].agents == (3, 4) and isinstance(again.directory, Path)
    assert replace(again, title="u") != base
