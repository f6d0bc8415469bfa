"""Hypothesis runs whose examples depend on their seed only.

The search engine runs hypothesis inside :func:`without_local_constants`.
"""

from __future__ import annotations

import contextlib
from typing import Iterator

__all__ = ["without_local_constants"]


@contextlib.contextmanager
def without_local_constants() -> Iterator[None]:
    """Hypothesis without the literal constants it collects from the imported local modules.

    Hypothesis (6.175, the version tested) also draws the constants written in
    the source of every imported module outside site-packages.  A search would
    then depend on what its process has imported and on whether the suite is
    installed editable, not on its seed and its evaluations: the same search
    drew other scenarios after an unrelated import.  For the duration of a
    search the collection returns nothing (and the cache built from it is
    cleared on both sides); where a hypothesis version has no such collection,
    this does nothing.
    """
    try:
        from hypothesis.internal.conjecture import providers
        from hypothesis.internal.constants_ast import Constants
    except ImportError:  # pragma: no cover - a hypothesis without local constants
        yield
        return
    collect = getattr(providers, "_get_local_constants", None)
    cache = getattr(providers, "CONSTANTS_CACHE", None)
    if collect is None or cache is None:  # pragma: no cover - idem
        yield
        return
    providers._get_local_constants = Constants  # called without arguments: an empty collection
    cache.cache.clear()
    try:
        yield
    finally:
        providers._get_local_constants = collect
        cache.cache.clear()
