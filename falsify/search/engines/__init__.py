"""Search engines: hypothesis-driven generation with ``target()`` and
shrinking, and an optimizer over continuous perturbations (S-TaLiRo style)."""

from .hypothesis_engine import hypothesis_search
from .optimizer_engine import optimizer_search
from .result import Evaluator, Failure, RunPhase, RunRecord, SearchExit, SearchResult

__all__ = ["Evaluator", "Failure", "RunPhase", "RunRecord", "SearchExit", "SearchResult", "hypothesis_search", "optimizer_search"]
