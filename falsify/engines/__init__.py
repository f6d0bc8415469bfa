"""Search engines: hypothesis-driven generation with ``target()`` and
shrinking, and an optimizer over continuous perturbations (S-TaLiRo style)."""

from .hypothesis_engine import hypothesis_search
from .optimizer_engine import optimizer_search
from .result import Failure, RunRecord, SearchResult

__all__ = ["Failure", "RunRecord", "SearchResult", "hypothesis_search", "optimizer_search"]
