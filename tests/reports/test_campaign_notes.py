"""What a campaign report says beyond the table: premises a counterexample's
scenario breaks, near-duplicates merged, files that honour the umask."""

from __future__ import annotations

import json
import os

import reports


def test_a_broken_premise_and_merged_duplicates_are_noted_in_the_section(campaign_copy) -> None:
    path = campaign_copy / "summary.json"
    summary = json.loads(path.read_text())
    entry = summary["counterexamples"][0]
    entry["premises"] = [{"premise": "goals-too-close", "detail": "goals of agents 0 and 1 are 0.1 m apart"}]
    entry["duplicates"] = [{"shard": 5, "family": entry["family"], "engine": "optimizer", "margin": -0.1,
                            "file": "counterexamples/x.json"}]
    path.write_text(json.dumps(summary))
    report = reports.load_directory(campaign_copy)
    violation = next(v for v in report.violations if v.file == entry["file"])
    assert "breaks a premise of the paper: goals of agents 0 and 1 are 0.1 m apart" in violation.note
    assert "found again by 1 other shard(s)" in violation.note
    html = reports.render_directory(campaign_copy).html.read_text()
    assert "breaks a premise of the paper" in html


def test_reports_honour_the_umask(campaign_copy) -> None:
    old = os.umask(0o027)
    try:
        paths = reports.render_directory(campaign_copy)
    finally:
        os.umask(old)
    for path in (paths.markdown, paths.html, paths.junit, paths.json):
        assert path.stat().st_mode & 0o777 == 0o640
