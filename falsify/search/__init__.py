"""Searching for counterexamples: campaigns, engines, strategies, and what is found.

A campaign (:mod:`.campaign`, configured by :mod:`.campaign_config`) deals
its budget over the cells family x engine, runs them in shards
(:mod:`.shard`, checkpointed by :mod:`.checkpoint`, their confirmations
tasks of their own on a process pool, :mod:`.confirmations`) with the engines
(:mod:`.engines`) drawing scenarios from the strategies (:mod:`.strategies`),
and summarizes them (:mod:`.campaign_summary`).  What it finds is a
:class:`Counterexample` file (:mod:`.counterexample`), assessed by
:mod:`.assessment` and replayed as a regression test by :mod:`.regression`.
"""

from ..lazy import lazy_names as _lazy_names

# Imported on first use (falsify.lazy): a command line that only parses its options
# does not pay for hypothesis and the engines.
_LAZY = {
    "CampaignConfig": "campaign_config", "CampaignProgress": "campaign", "run_campaign": "campaign",
    "Counterexample": "counterexample", "Label": "counterexample",
    "FAMILY_DESCRIPTIONS": "family_catalog", "FAMILY_NAMES": "family_catalog",
    "Expect": "regression", "Replay": "regression", "counterexample_files": "regression", "regression_test": "regression",
    "replay": "regression",
}

__all__ = sorted(_LAZY)

__getattr__ = _lazy_names(__name__, _LAZY)
