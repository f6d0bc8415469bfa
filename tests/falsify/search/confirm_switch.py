"""``python -m tests.falsify.search.confirm_switch ARGS`` runs ``falsify ARGS``
with the kill switch (``kill_switch``) in front of every run that confirms a
counterexample, the search's runs left alone.

The switch is set when this module is imported, and a worker of a spawned
process pool imports the main module of its parent: so the pool's workers
take their tickets from the confirmations' runs too, and a test can kill a
campaign after a shard's search and before its confirmations are in.
"""

from __future__ import annotations

import sys

from falsify.search import counterexample

from .kill_switch import block_if_due

__all__ = ["evaluate_after_the_switch"]

_evaluate = counterexample.evaluate


def evaluate_after_the_switch(*args, **kwargs):
    """``falsify.evaluate.evaluate``, after the kill switch (when armed)."""
    block_if_due()
    return _evaluate(*args, **kwargs)


counterexample.evaluate = evaluate_after_the_switch

if __name__ == "__main__":
    from falsify.cli import main

    sys.exit(main(sys.argv[1:]))
