"""The report of a real small campaign: self-contained HTML with decodable
images and one section per counterexample, Markdown with the same sections,
a report for a campaign without violations."""

from __future__ import annotations

import json
import re

import reports
from reports.html import section_anchor

from .conftest import decode_png, parse_html


def test_render_directory_writes_every_output(campaign_copy) -> None:
    paths = reports.render_directory(campaign_copy)
    assert paths.kind == "campaign"
    for path in (paths.markdown, paths.html, paths.junit, paths.json):
        assert path.is_file() and path.parent == campaign_copy
    assert paths.figures.is_dir()


def test_html_is_self_contained_with_one_section_per_counterexample(campaign_copy) -> None:
    paths = reports.render_directory(campaign_copy)
    summary = json.loads((campaign_copy / "summary.json").read_text())
    stems = [c["file"].split("/")[-1].removesuffix(".json") for c in summary["counterexamples"]]
    page = parse_html(paths.html)
    assert [s["id"] for s in page.sections] == [section_anchor(s) for s in stems]
    # two figures (plane, time series) per counterexample with a trace, all embedded PNGs
    with_trace = sum(1 for c in summary["counterexamples"] if c["trace"])
    assert len(page.images) == 2 * with_trace
    for image in page.images:
        decode_png(image["src"])
        assert image["alt"]
    # nothing is fetched: no script, no style sheet link, no external URL in any attribute
    assert "script" not in page.tags and "link" not in page.tags
    assert not [a for a in page.attrs if re.match(r"(https?:)?//", a[2])]


def test_each_section_states_margin_semantics_and_the_replay_command(campaign_copy) -> None:
    paths = reports.render_directory(campaign_copy)
    html = paths.html.read_text()
    summary = json.loads((campaign_copy / "summary.json").read_text())
    for entry in summary["counterexamples"]:
        start = html.index(f'id="{section_anchor(entry["file"].split("/")[-1][:-5])}"')
        section = html[start:html.index("</section>", start)]
        assert f"falsify replay {entry['file']}" in section
        units = "m" if entry["property"].startswith("safety.") else ""
        assert f"{float(entry['margin']):.4g} {units}".strip() in section
        assert "at a sample" in section or "between samples" in section
        assert "Parameters" in section and "safety_distance" in section


def test_summary_table_has_every_property_and_family(campaign_copy) -> None:
    paths = reports.render_directory(campaign_copy)
    md = paths.markdown.read_text()
    summary = json.loads((campaign_copy / "summary.json").read_text())
    for row in summary["table"]:
        cells = [c.strip() for c in next(line for line in md.splitlines()
                                          if line.startswith(f"| {row['property']} | {row['family']} |")).split("|")]
        assert cells[3] == str(row["runs"]) and cells[4] == str(row["violations"])
    assert md.count("\n### ") == len(summary["counterexamples"])
    assert "confirmed" in md


def test_markdown_links_the_png_files_it_wrote(campaign_copy) -> None:
    paths = reports.render_directory(campaign_copy)
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", paths.markdown.read_text())
    assert links
    for link in links:
        assert (campaign_copy / link).read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in paths.figures.iterdir()) == sorted(link.split("/")[-1] for link in links)


def test_rendering_twice_gives_the_same_report_and_drops_stale_figures(campaign_copy) -> None:
    first = reports.render_directory(campaign_copy)
    stale = first.figures / "old-figure.png"
    stale.write_bytes(b"\x89PNG")
    text = first.markdown.read_text()
    again = reports.render_directory(campaign_copy)
    assert again.markdown.read_text() == text
    assert not stale.exists()


def test_a_campaign_without_violations_says_what_was_tried(quiet_campaign_dir, tmp_path) -> None:
    import shutil

    directory = shutil.copytree(quiet_campaign_dir, tmp_path / "quiet")
    paths = reports.render_directory(directory)
    md = paths.markdown.read_text()
    assert "No violation found" in md
    for label in ("Scenario families", "Budget", "Campaign seed", "Shard seeds", "Runs", "Throughput"):
        assert f"| {label} |" in md
    assert "head-on" in md and "input-bounds" in md
    page = parse_html(paths.html)
    assert page.sections == [] and page.images == []
    assert json.loads(paths.json.read_text())["violations"] == []
