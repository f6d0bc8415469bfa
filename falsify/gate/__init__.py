"""Regression-gate other implementations against the reference."""

from .checks import CheckResult, Finding
from .containment import ContainedController, ContainedFault, ContainedSolver, Fault, FaultKind
from .corpus import CORPUS_DIR, CorpusEntry, load_corpus, record_outcomes
from .external import PROTOCOL, ExternalCommand, ExternalController
from .runner import GATE_PROPERTIES, GateOptions, GateTarget, generated_scenarios, run_gate

__all__ = [
    "CORPUS_DIR", "CheckResult", "ContainedController", "ContainedFault", "ContainedSolver", "CorpusEntry",
    "ExternalCommand", "ExternalController", "Fault", "FaultKind", "Finding", "GATE_PROPERTIES", "GateOptions",
    "GateTarget", "PROTOCOL", "generated_scenarios", "load_corpus", "record_outcomes", "run_gate",
]
