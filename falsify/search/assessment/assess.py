"""What a counterexample refutes: the labels a refutation must survive.

A counterexample refutes the paper only when it holds under the most
charitable reading of the paper, on a sturdy scenario inside the paper's
premises.  :func:`assess` collects the evidence:

* **label** -- ``confirmed`` by step-wise conformance (an execution of the
  controller as specified), or not;
* **sturdiness** -- the share of small perturbations of the scenario that
  still violate (``sturdiness``); below the threshold, a *knife edge*;
* **sampling** -- whether the violation survives 10x faster sampling
  (``sampling``); if not, a *sampling artifact* of the held input;
* **theorem premises** -- e.g. Theorem 1's smooth obstacle boundaries
  (``theorems``); if broken, *outside the premises*;
* **horizon** -- for goal reaching, whether a run five times longer
  still misses a goal (``horizon``); if not, a *bounded horizon*;
* **readings** -- whether the violation persists under each of the
  charitable reading sets (``readings``: default, literal, heading barriers
  within a radius); if not under all of them, *reading-dependent*.

The standing is ``refutation`` when none of these qualifies it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..counterexample import Counterexample, Label
from .horizon import HorizonCheck, horizon_check
from .readings import CHARITABLE_SETS, readings_check
from .sampling import SamplingCheck, sampling_check
from .sturdiness import Perturbation, Sturdiness, SturdinessLabel, sturdiness
from .theorems import PremiseCheck, theorem_premises

__all__ = ["Qualifier", "Assessment", "assess", "qualifiers_of"]


class Qualifier(enum.Enum):
    """Why a counterexample is not (yet) a refutation of the paper."""

    UNCONFIRMED = "unconfirmed"              #: not an execution of the controller as specified
    KNIFE_EDGE = "knife-edge"                #: most small perturbations do not violate
    SAMPLING_ARTIFACT = "sampling-artifact"  #: gone when the controller samples faster
    OUTSIDE_PREMISES = "outside-premises"    #: breaks a premise of the refuted theorem
    BOUNDED_HORIZON = "bounded-horizon"      #: a longer run reaches every goal
    READING_DEPENDENT = "reading-dependent"  #: some reasonable reading does not violate


@dataclass(frozen=True)
class Assessment:
    """The evidence on one counterexample (stored in its file as ``assessment``)."""

    label: Label
    sturdiness: Sturdiness | None = None
    sampling: SamplingCheck | None = None
    premises: PremiseCheck | None = None
    horizon: HorizonCheck | None = None
    readings: Mapping[str, Any] | None = None
    qualifiers: tuple[Qualifier, ...] = field(default=())

    @property
    def refutation(self) -> bool:
        return not self.qualifiers

    @property
    def standing(self) -> str:
        return "refutation" if self.refutation else ", ".join(q.value for q in self.qualifiers)

    def to_json(self) -> dict[str, Any]:
        return {"standing": self.standing, "qualifiers": [q.value for q in self.qualifiers],
                "label": self.label.value,
                "sturdiness": None if self.sturdiness is None else self.sturdiness.to_json(),
                "sampling": None if self.sampling is None else self.sampling.to_json(),
                "premises": None if self.premises is None else self.premises.to_json(),
                "horizon": None if self.horizon is None else self.horizon.to_json(),
                "readings": None if self.readings is None else dict(self.readings)}


def qualifiers_of(label: Label, sturdy: Sturdiness | None, sampling: SamplingCheck | None,
                  premises: PremiseCheck | None, horizon: HorizonCheck | None,
                  readings: Mapping[str, Any] | None) -> tuple[Qualifier, ...]:
    """The qualifiers the evidence gives (in the order of :class:`Qualifier`)."""
    out = []
    if label is not Label.CONFIRMED:
        out.append(Qualifier.UNCONFIRMED)
    if sturdy is not None and sturdy.label is SturdinessLabel.KNIFE_EDGE:
        out.append(Qualifier.KNIFE_EDGE)
    if sampling is not None and sampling.artifact:
        out.append(Qualifier.SAMPLING_ARTIFACT)
    if premises is not None and not premises.inside:
        out.append(Qualifier.OUTSIDE_PREMISES)
    if horizon is not None and horizon.bounded:
        out.append(Qualifier.BOUNDED_HORIZON)
    if readings is not None and not readings.get("robust", True):
        out.append(Qualifier.READING_DEPENDENT)
    return tuple(out)


def assess(cex: Counterexample, *, trials: int = 20, seed: int = 0, threshold: float = 0.5, factor: int = 10,
           perturbation: Perturbation = Perturbation(),
           reading_sets: Mapping[str, tuple[str, Mapping[str, Any]]] | None = CHARITABLE_SETS) -> Assessment:
    """Collect the evidence on ``cex`` (its label is taken as it is in the file); ``reading_sets=None``
    skips the readings check."""
    sturdy = sturdiness(cex, trials=trials, seed=seed, threshold=threshold, perturbation=perturbation)
    sampled = sampling_check(cex, factor=factor)
    premises = theorem_premises(cex)
    horizon = horizon_check(cex)
    checked = None if reading_sets is None else readings_check(cex, reading_sets)
    readings = None if checked is None else checked.to_json()
    return Assessment(cex.label, sturdy, sampled, premises, horizon, readings,
                      qualifiers_of(cex.label, sturdy, sampled, premises, horizon, readings))
