"""The schema ids of the suite's files are listed once (reference.schemas) and used from there."""

from __future__ import annotations

import re
from pathlib import Path

from reference import schemas

ROOT = Path(__file__).parents[2]


def test_every_id_is_listed_once_and_well_formed():
    assert len(schemas.ALL) == len(set(schemas.ALL)) == len(schemas.__all__) - 1
    assert all(re.fullmatch(r"[a-z][a-z-]*/[0-9]+", s) for s in schemas.ALL)
    assert {getattr(schemas, n) for n in schemas.__all__ if n != "ALL"} == set(schemas.ALL)


def test_the_modules_use_the_listed_ids():
    import falsify.gate.corpus
    import falsify.gate.external
    import falsify.gate.runner
    import falsify.search.campaign_config
    import falsify.search.checkpoint
    import falsify.search.counterexample
    import reference.scenario
    import reports.campaigns
    import reports.results

    assert reference.scenario.SCHEMA == schemas.SCENARIO == "scenario/1"
    assert reports.results.SCHEMA == schemas.REPORT and reports.campaigns.COUNTEREXAMPLE_SCHEMA == schemas.COUNTEREXAMPLE
    assert falsify.search.counterexample.SCHEMA == schemas.COUNTEREXAMPLE and falsify.search.checkpoint.LOG_SCHEMA == schemas.SHARD_LOG
    assert falsify.gate.runner.SCHEMA == schemas.GATE and falsify.gate.corpus.SCHEMA == schemas.CORPUS
    assert falsify.gate.external.PROTOCOL == schemas.STEP_PROTOCOL
    assert falsify.search.campaign_config.CONFIG_SCHEMA == schemas.CAMPAIGN


def test_no_module_spells_a_listed_id_itself():
    allowed = {ROOT / "reference" / "schemas.py"}
    quoted = [f'"{s}"' for s in schemas.ALL]
    offenders = [str(p.relative_to(ROOT)) for package in ("reference", "properties", "reports", "falsify")
                 for p in sorted((ROOT / package).rglob("*.py"))
                 if p not in allowed and any(q in line for line in p.read_text(encoding="utf-8").splitlines()
                                             if not line.lstrip().startswith(('"""', "#")) for q in quoted)]
    assert not offenders
