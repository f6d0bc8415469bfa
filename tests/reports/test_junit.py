"""``junit.xml``: valid against the Jenkins JUnit schema, one test case per
property and family, failures carrying the margin and the replay command."""

from __future__ import annotations

import json

import reports

from .conftest import validate_junit


def test_campaign_junit_is_valid_and_counts_add_up(campaign_copy) -> None:
    paths = reports.render_directory(campaign_copy)
    root = validate_junit(paths.junit)
    assert root.tag == "testsuites"
    summary = json.loads((campaign_copy / "summary.json").read_text())
    config = json.loads((campaign_copy / "campaign.json").read_text())
    suites = root.findall("testsuite")
    assert sorted(s.get("name") for s in suites) == sorted(config["families"])
    cases = root.findall("testsuite/testcase")
    # every configured property on every family: a test case each
    assert {(c.get("classname"), c.get("name")) for c in cases} == {
        (f, p) for f in config["families"] for p in config["properties"]}
    assert int(root.get("tests")) == len(cases)
    violated = {(r["family"], r["property"]) for r in summary["table"] if r["violations"]}
    failed = {(c.get("classname"), c.get("name")) for c in cases if c.find("failure") is not None}
    assert failed == violated
    assert int(root.get("failures")) == len(failed)
    for suite in suites:
        own = suite.findall("testcase")
        assert int(suite.get("tests")) == len(own)
        assert int(suite.get("failures")) == sum(c.find("failure") is not None for c in own)
        assert int(suite.get("skipped")) == sum(c.find("skipped") is not None for c in own)
        assert int(suite.get("errors")) == 0
        assert float(suite.get("time")) >= 0


def test_failures_carry_margin_and_replay_command(campaign_copy) -> None:
    paths = reports.render_directory(campaign_copy)
    root = validate_junit(paths.junit)
    summary = json.loads((campaign_copy / "summary.json").read_text())
    for entry in summary["counterexamples"]:
        case = root.find(f"testsuite/testcase[@classname='{entry['family']}'][@name='{entry['property']}']")
        failure = case.find("failure")
        assert "smallest margin" in failure.get("message")
        assert failure.get("type") == entry["property"]
        assert f"falsify replay {entry['file']}" in failure.text
        assert f"{float(entry['margin']):.4g}" in failure.text


def test_not_applicable_properties_are_skipped(campaign_copy) -> None:
    root = validate_junit(reports.render_directory(campaign_copy).junit)
    skipped = root.findall("testsuite/testcase[skipped]")
    # the nominal controller records no maintained graph: never applicable
    assert any(c.get("name") == "connectivity.maintained" for c in skipped)
    assert all(c.find("skipped").text for c in skipped)


def test_trace_junit_is_valid(trace_dir) -> None:
    root = validate_junit(trace_dir / "junit.xml")
    summary = json.loads((trace_dir / "summary.json").read_text())
    cases = root.findall("testsuite/testcase")
    assert {c.get("name") for c in cases} == set(summary["properties"])
    assert {c.get("classname") for c in cases} == {"crossing"}
    failed = {c.get("name") for c in cases if c.find("failure") is not None}
    assert failed == {p for p, e in summary["properties"].items() if e["verdict"] == "violated"}
    skipped = {c.get("name") for c in cases if c.find("skipped") is not None}
    assert skipped == {p for p, e in summary["properties"].items() if e["verdict"] == "not_applicable"}


def test_controller_faults_are_junit_errors(tmp_path) -> None:
    from reports.junit import render_junit
    from reports.model import Report, TableRow

    report = Report("campaign", tmp_path, "t", rows=(TableRow("controller.fault", "head-on", 3, 2, -1.0, "", "violated"),
                                                     TableRow("safety.agents", "head-on", 3, 0, 0.1, "m", "holds")),
                    suites=(("head-on", 1.5),))
    (tmp_path / "junit.xml").write_text(render_junit(report))
    root = validate_junit(tmp_path / "junit.xml")
    assert root.get("errors") == "1" and root.get("failures") == "0" and root.get("tests") == "2"
    assert root.find("testsuite/testcase[@name='controller.fault']/error") is not None
