"""Reports of trace directories: written by ``simulate`` and ``check`` at the
end of their work, the verdict table and the plots of the run."""

from __future__ import annotations

import json
import math

import numpy as np

import reference
import reports
from falsify.cli import main
from tests.properties.builders import scenario, still, trace

from .conftest import decode_png, parse_html


def test_simulate_writes_the_report_and_prints_its_path(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "crossing", "--controller", "nominal", "--out", str(out), "--steps", "60",
                 "--quiet"]) in (0, 1)
    assert f"report written to {out / 'report.html'}" in capsys.readouterr().out
    for name in ("report.md", "report.html", "junit.xml", "results.json"):
        assert (out / name).is_file()
    reference.read_trace(out)  # the report files do not spoil the trace directory


def test_trace_report_shows_the_verdict_table_and_the_plots(trace_dir) -> None:
    summary = json.loads((trace_dir / "summary.json").read_text())
    md = (trace_dir / "report.md").read_text()
    for pid, entry in summary["properties"].items():
        assert f"| {pid} | {entry['verdict'].replace('_', ' ').upper()} |" in md
    violated = [p for p, e in summary["properties"].items() if e["verdict"] == "violated"]
    assert violated
    page = parse_html(trace_dir / "report.html")
    assert len(page.sections) == len(violated)
    # the run's time series, and the plane at each violation
    assert len(page.images) == 1 + len(violated)
    for image in page.images:
        decode_png(image["src"])
    assert "falsify simulate" in md and "--controller nominal" in md


def test_check_writes_the_report_unless_told_not_to(tmp_path, capsys) -> None:
    s = scenario([(0, 0, 0), (0.5, 0, 0)], goals=[(0, 0), (0.5, 0)])
    directory = tmp_path / "safe"
    reference.write_trace(trace(s, still(3, 2)), directory)
    assert main(["check", str(directory), "--out", str(directory), "--no-report"]) == 0
    assert not (directory / "report.html").exists()
    assert main(["check", str(directory), "--out", str(directory)]) == 0
    assert f"report written to {directory / 'report.html'}" in capsys.readouterr().out
    assert "All 8 applicable properties hold" in (directory / "report.md").read_text() or \
        "applicable properties hold" in (directory / "report.md").read_text()
    page = parse_html(directory / "report.html")
    assert page.sections == [] and len(page.images) == 2  # plane at the last sample, time series


def test_check_without_out_writes_no_report(tmp_path) -> None:
    s = scenario([(0, 0, 0), (0.5, 0, 0)], goals=[(0, 0), (0.5, 0)])
    directory = tmp_path / "safe"
    reference.write_trace(trace(s, still(3, 2)), directory)
    main(["check", str(directory)])
    assert not (directory / "report.html").exists()


def test_a_violation_between_samples_of_a_one_step_trace(tmp_path) -> None:
    # the agents pass through each other inside the only period; every sample is safe
    s = scenario([(-0.3, 0.0, 0.0), (0.3, 0.0, math.pi)], goals=[(5, 0), (-5, 0)], v_max=50.0)
    directory = tmp_path / "crossing"
    reference.write_trace(trace(s, np.array([[[6.0, 0.0], [6.0, 0.0]]])), directory)
    assert main(["check", str(directory), "--out", str(directory), "--no-report"]) == 1
    paths = reports.render_directory(directory)
    data = json.loads(paths.json.read_text())
    safety = next(v for v in data["violations"] if v["property"] == "safety.agents")
    assert safety["semantics"] == "between_samples" and 0 < safety["t"] < 0.1
    assert "between samples" in paths.markdown.read_text()
    for image in parse_html(paths.html).images:
        decode_png(image["src"])


def test_a_trace_without_verdicts_gets_a_report_that_says_so(tmp_path) -> None:
    s = scenario([(0, 0, 0)], goals=[(1, 0)], obstacles=[reference.Box((0.5, 1.0), (0.7, 1.4))])
    directory = tmp_path / "single"
    reference.write_trace(trace(s, np.full((20, 1, 2), [0.2, 0.1])), directory)
    (directory / "summary.json").unlink()
    paths = reports.render_directory(directory)
    md = paths.markdown.read_text()
    assert "falsify check" in md and "No property verdicts" in md
    assert len(parse_html(paths.html).images) == 2
