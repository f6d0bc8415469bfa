"""A fabricated campaign of 1000 runs with 50 counterexamples renders completely
(the timing is printed, never asserted: docs/architecture.md, performance)."""

from __future__ import annotations

import json
import resource
import time

import pytest

import reports

from .conftest import decode_png, parse_html, validate_junit
from .synthetic import make_campaign


@pytest.mark.slow
def test_a_thousand_runs_and_fifty_counterexamples(tmp_path, capsys) -> None:
    directory = make_campaign(tmp_path / "big", runs=1000, counterexamples=50)
    def children() -> float:
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime

    began, cpu, cpu_children = time.perf_counter(), time.process_time(), children()
    paths = reports.render_directory(directory)
    wall, cpu, cpu_children = time.perf_counter() - began, time.process_time() - cpu, children() - cpu_children
    with capsys.disabled():
        print(f"\nrender of 1000 runs / 50 counterexamples: {wall:.1f} s wall, {cpu:.1f} s CPU here "
              f"+ {cpu_children:.1f} s in drawing processes")
    page = parse_html(paths.html)
    assert len(page.sections) == 50
    assert len(page.images) == 100
    for image in page.images[:: 10]:
        decode_png(image["src"])
    root = validate_junit(paths.junit)
    summary = json.loads((directory / "summary.json").read_text())
    assert int(root.get("failures")) == sum(1 for r in summary["table"] if r["violations"])
    data = json.loads(paths.json.read_text())
    assert len(data["violations"]) == 50 and data["facts"][0]["key"] == "controller"
    assert next(f for f in data["facts"] if f["key"] == "runs")["value"] == 1000
