"""The schema ids of the suite's files and messages, in one place.

Every JSON document the suite writes names its format in a ``"schema"``
entry (``"<name>/<version>"``); readers refuse another id.  The formats are
described in docs/trace-format.md (the trace directory, its numbers) and
the pages of the commands that write them.
"""

from __future__ import annotations

__all__ = [
    "SCENARIO", "REPORT", "GATE", "CORPUS", "COUNTEREXAMPLE", "CAMPAIGN", "CAMPAIGN_SUMMARY", "SHARD_LOG",
    "STEP_PROTOCOL", "BENCH", "SEARCH_BENCH", "SEARCH_BENCH_RUN", "READING_RUN", "READING_COMBINATION",
    "READING_SWEEP", "PAPER_RESULTS", "ALL",
]

SCENARIO = "scenario/1"
"""``scenario.json`` and scenario files (:mod:`reference.scenario`)."""
REPORT = "report/1"
"""``results.json``: the report for machines (:mod:`reports.results`)."""
GATE = "gate/1"
"""The summary of ``falsify gate`` (:mod:`falsify.gate.runner`)."""
CORPUS = "corpus/1"
"""A gate corpus manifest (:mod:`falsify.gate.corpus`)."""
COUNTEREXAMPLE = "counterexample/1"
"""A counterexample file (:mod:`falsify.search.counterexample`)."""
CAMPAIGN = "campaign/3"
"""``campaign.json``: a search campaign's configuration (:mod:`falsify.search.campaign_config`)."""
CAMPAIGN_SUMMARY = "campaign-summary/1"
"""``summary.json`` of a search campaign (:mod:`falsify.search.campaign_summary`)."""
SHARD_LOG = "shard-log/1"
"""The header of a shard's checkpoint log (:mod:`falsify.search.checkpoint`)."""
STEP_PROTOCOL = "step-protocol/1"
"""The messages between the gate and an external candidate (:mod:`falsify.gate.external`)."""
BENCH = "bench/1"
"""``falsify bench --json`` (:mod:`falsify.experiments.bench`)."""
SEARCH_BENCH = "search-bench/1"
"""``summary.json`` of ``falsify search-bench`` (:mod:`falsify.commands.search_bench`)."""
SEARCH_BENCH_RUN = "search-bench-run/1"
"""One run of the search benchmark, a line of its log (:mod:`falsify.experiments.search_bench`)."""
READING_RUN = "reading-run/1"
"""One run of the readings sweep (:mod:`falsify.experiments.reading_sweep`)."""
READING_COMBINATION = "reading-combination/1"
"""One combination of the readings sweep (:mod:`falsify.experiments.reading_sweep`)."""
READING_SWEEP = "reading-sweep/1"
"""The readings sweep's results (:mod:`falsify.experiments.reading_report`)."""
PAPER_RESULTS = "paper-results/1"
"""The results of ``falsify paper`` (:mod:`falsify.experiments.paper_report`)."""

ALL = (SCENARIO, REPORT, GATE, CORPUS, COUNTEREXAMPLE, CAMPAIGN, CAMPAIGN_SUMMARY, SHARD_LOG, STEP_PROTOCOL, BENCH,
       SEARCH_BENCH, SEARCH_BENCH_RUN, READING_RUN, READING_COMBINATION, READING_SWEEP, PAPER_RESULTS)
"""Every schema id, each once."""
