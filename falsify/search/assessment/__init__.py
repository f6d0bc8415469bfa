"""Whether a counterexample refutes the paper: sturdiness under small
perturbations, sampling artifacts, the premises of the refuted theorem and
robustness across the charitable readings of the paper."""

from .assess import Assessment, Qualifier, assess, qualifiers_of
from .horizon import HorizonCheck, horizon_check
from .readings import CHARITABLE_SETS, ReadingOutcome, ReadingsCheck, readings_check
from .sampling import SAMPLED_PROPERTIES, SamplingCheck, sampling_check
from .sturdiness import Perturbation, Sturdiness, SturdinessLabel, perturbed_scenarios, sturdiness
from .theorems import PremiseCheck, theorem_premises

__all__ = ["Assessment", "CHARITABLE_SETS", "ReadingOutcome", "ReadingsCheck", "readings_check", "HorizonCheck", "horizon_check", "Perturbation", "PremiseCheck", "Qualifier", "SAMPLED_PROPERTIES", "SamplingCheck",
           "Sturdiness", "SturdinessLabel", "assess", "perturbed_scenarios", "qualifiers_of", "sampling_check",
           "sturdiness", "theorem_premises"]
