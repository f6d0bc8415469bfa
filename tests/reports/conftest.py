"""Fixtures of the report tests: a real small campaign, a real trace
directory, and helpers to read the HTML report and validate JUnit XML."""

from __future__ import annotations

import base64
import io
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"
JUNIT_XSD = DATA / "jenkins-junit.xsd"


@pytest.fixture(scope="session")
def campaign_dir(tmp_path_factory) -> Path:
    """A tiny real nominal campaign (safety counterexamples on head-on and facing-obstacle)."""
    from falsify.controllers import ControllerSpec
    from falsify.search.campaign import CampaignConfig, run_campaign

    out = tmp_path_factory.mktemp("campaign") / "camp"
    config = CampaignConfig(families=("head-on", "facing-obstacle"), controller=ControllerSpec("nominal"),
                            budget=6, seed=3, shard_size=3, steps=100)
    summary = run_campaign(config, out)
    assert summary["counterexamples"], "the nominal controller should collide on these families"
    return out


@pytest.fixture()
def campaign_copy(campaign_dir, tmp_path) -> Path:
    """A private copy of the campaign directory (tests that write into it)."""
    return Path(shutil.copytree(campaign_dir, tmp_path / "camp"))


@pytest.fixture(scope="session")
def quiet_campaign_dir(tmp_path_factory) -> Path:
    """A real campaign in which nothing is violated (only input bounds checked)."""
    from falsify.controllers import ControllerSpec
    from falsify.search.campaign import CampaignConfig, run_campaign

    out = tmp_path_factory.mktemp("quiet") / "camp"
    config = CampaignConfig(families=("head-on",), controller=ControllerSpec("nominal"), properties=("input-bounds",),
                            budget=2, seed=1, shard_size=1, steps=40, engines=("hypothesis",))
    summary = run_campaign(config, out)
    assert not summary["counterexamples"]
    return out


@pytest.fixture(scope="session")
def trace_dir(tmp_path_factory) -> Path:
    """``falsify simulate crossing --controller nominal`` (which renders its report at the end)."""
    from falsify.cli import main

    out = tmp_path_factory.mktemp("trace") / "crossing"
    assert main(["simulate", "crossing", "--controller", "nominal", "--out", str(out), "--steps", "120",
                 "--quiet"]) == 1
    return out


class ReportHTML(HTMLParser):
    """The parts of report.html the tests look at."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[dict[str, str]] = []
        self.sections: list[dict[str, str]] = []
        self.tags: list[str] = []
        self.attrs: list[tuple[str, str, str]] = []

    def handle_starttag(self, tag, attrs):
        attrs = {k: v or "" for k, v in attrs}
        self.tags.append(tag)
        self.attrs.extend((tag, k, v) for k, v in attrs.items())
        if tag == "img":
            self.images.append(attrs)
        if tag == "section" and "violation" in attrs.get("class", "").split():
            self.sections.append(attrs)


def parse_html(path: Path) -> ReportHTML:
    parser = ReportHTML()
    parser.feed(path.read_text(encoding="utf-8"))
    parser.close()
    return parser


def decode_png(src: str) -> bytes:
    """The bytes of a ``data:image/png;base64,`` URI, checked to be a PNG that Pillow can open."""
    from PIL import Image

    prefix = "data:image/png;base64,"
    assert src.startswith(prefix), src[:40]
    data = base64.b64decode(src[len(prefix):], validate=True)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(io.BytesIO(data)) as image:
        image.verify()
    with Image.open(io.BytesIO(data)) as image:
        assert image.size[0] > 300 and image.size[1] > 300
    return data


def validate_junit(path: Path):
    """Parse ``path`` and validate it against the Jenkins JUnit schema; returns the root element."""
    from lxml import etree

    schema = etree.XMLSchema(etree.parse(str(JUNIT_XSD)))
    doc = etree.parse(str(path))
    assert schema.validate(doc), schema.error_log
    return doc.getroot()
