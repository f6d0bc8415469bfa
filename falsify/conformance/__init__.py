"""Step-wise conformance: is a trajectory an execution of the reference controller?

``check_conformance(trace, spec)`` drives the reference along the
candidate's trajectory, keeps its discrete state in step with the
candidate's, follows the candidate's branch at near-ties
(``reference.decisions``) and reports the first step whose decision is none
of the reference's.  The gate's deciding differential check and the label
of every counterexample (``confirmed`` / ``divergence``) are built on it.
"""

from .check import (ConformanceOptions, ConformanceReport, ConformanceStatus, NearTieBranch, NonConformance,
                    check_conformance)
from .observation import Aspect, Difference, Observation, observe

__all__ = ["Aspect", "ConformanceOptions", "ConformanceReport", "ConformanceStatus", "Difference", "NearTieBranch",
           "NonConformance", "Observation", "check_conformance", "observe"]
