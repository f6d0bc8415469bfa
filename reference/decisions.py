"""The controller's discrete decisions, and how close each came to going the other way.

Every discrete choice of the reference -- who is a neighbour (Sec. II), which
edge joins the maintained graph (A23), who swaps goals (A22), whether
Algorithm 1 triggers, who leads and follows ((1), (2)), which temporary goal
the leader gets, which edge each agent bids for (4a), who wins the auction
(4b) -- is taken through a :class:`DecisionLog`.  The log records the
decision's *margin*: how far the deciding quantity was from making another
option win.  A decision whose margin is within its epsilon is a **near-tie**
(``docs/formalization.md``, A37): two correct implementations may take
different branches there, so the options within epsilon are recorded as
*alternatives*, and a log built with ``forced`` choices takes a given
alternative instead (step-wise conformance uses this to follow the branch a
candidate took).  A forced choice that is not one of the near-tied
alternatives is ignored: the log never takes a branch the rule excludes.

Two kinds of epsilon (:class:`TieTolerances`):

* quantities computed from the recorded state (distances, the applied
  speeds): every implementation evaluates them on the same numbers, so they
  differ by rounding only -- ``relative * (1 + |bound|)``;
* quantities computed from QP solutions (speeds under probe goals, bids,
  one-step distances): certified solutions of the same QP agree to the QP
  accuracy ``qp_speed`` (m/s), which propagates into each score as stated
  where the score is computed.
"""

from __future__ import annotations

import enum
import math
import operator
from dataclasses import dataclass
from typing import Any, Callable, Hashable, Mapping, Sequence

import numpy as np

from .json_numbers import json_finite, json_value, number_from_json

__all__ = ["DecisionKind", "TieTolerances", "DecisionKey", "DecisionRecord", "DecisionLog"]


class DecisionKind(enum.Enum):
    """What a decision decides (``docs/formalization.md`` names each rule)."""

    NEIGHBOUR = "neighbour"            #: j in N_i: ||p_i - p_j|| <= R_s (Sec. II)
    OBSTACLE = "obstacle"              #: l in M_i: dist(p_i, O_l) <= R_s (Sec. II)
    JOIN = "graph.join"                #: a pair joins the maintained graph (A23)
    SWAP = "goal.swap"                 #: terminal goal re-assignment (A22)
    TRIGGER = "planner.trigger"        #: Algorithm 1's trigger (A19)
    MODE_END = "planner.end"           #: leader-follower mode ends (A20)
    LEADER = "planner.leader"          #: the leader by (1) (A21)
    FOLLOWER = "planner.follower"      #: follow_k and lead_k by (2)
    TEMP_GOAL = "planner.temp_goal"    #: who gets a temporary goal, and the leader's (A20, A21)
    AUCTION_CHOICE = "auction.choice"  #: g(S_i) of (4a)
    AUCTION_WINNER = "auction.winner"  #: the max-consensus winner of the bids (4b) (A28)
    AUCTION_ACCEPT = "auction.accept"  #: the winning bid against min_bid (A29)


@dataclass(frozen=True)
class TieTolerances:
    """Near-tie epsilons (A37).

    Attributes
    ----------
    relative : float
        For tests on quantities of the recorded state: a value within
        ``relative * (1 + |bound|)`` of its bound is a near-tie.
    qp_speed : float
        Accuracy (m/s) of a certified QP solution's speed |v*|; scores built
        from QP solutions carry it as their uncertainty.
    """

    relative: float = 1e-9
    qp_speed: float = 1e-4

    def __post_init__(self) -> None:
        if not (self.relative >= 0 and self.qp_speed >= 0):
            raise ValueError(f"tie tolerances must be >= 0, got {self}")

    def state(self, bound: float) -> float:
        """Epsilon of a test of a state quantity against ``bound``."""
        return self.relative * (1.0 + abs(float(bound)))


DecisionKey = tuple[str, tuple[int, ...], str]
"""(kind value, subject, test): identifies one decision within a step."""

_RELATIONS: Mapping[str, Callable[[float, float], bool]] = {
    "<=": operator.le, "<": operator.lt, ">=": operator.ge, ">": operator.gt,
}


@dataclass(frozen=True)
class DecisionRecord:
    """One decision and its margin.

    Attributes
    ----------
    kind : DecisionKind
    subject : tuple of int
        Who it is about: an agent ``(i,)``, a pair ``(i, j)`` with i < j, an
        agent and an obstacle ``(i, l)``, or a group ``(g,)``.
    test : str
        Which test of the rule (e.g. ``"within"``, ``"block_angle"``, ``"argmin"``).
    chosen : JSON value
        The option taken (a bool for a test, an agent or index for a choice).
    alternatives : tuple of JSON values
        The other options within epsilon (empty unless a near-tie).
    margin : float
        For a test, |value - bound|; for a choice, the gap between the taken
        option's score and the runner-up's (inf without a runner-up).
    epsilon : float
        The margin at or below which the decision is a near-tie.
    units : str
    forced : bool
        The log took an alternative because it was told to.
    """

    kind: DecisionKind
    subject: tuple[int, ...]
    test: str
    chosen: Any
    alternatives: tuple[Any, ...]
    margin: float
    epsilon: float
    units: str = ""
    forced: bool = False

    @property
    def near_tie(self) -> bool:
        return bool(self.alternatives)

    @property
    def key(self) -> DecisionKey:
        return (self.kind.value, self.subject, self.test)

    def to_json(self) -> dict[str, Any]:
        """The ``decisions.csv`` row (``docs/trace-format.md``) as a mapping."""
        return {
            "kind": self.kind.value,
            "subject": list(self.subject),
            "test": self.test,
            "chosen": json_value(self.chosen),
            "alternatives": json_value(list(self.alternatives)),
            "margin": json_finite(self.margin),
            "epsilon": self.epsilon,
            "units": self.units,
            "near_tie": self.near_tie,
            "forced": self.forced,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "DecisionRecord":
        margin = data.get("margin")
        return cls(
            kind=DecisionKind(data["kind"]), subject=tuple(int(s) for s in data["subject"]), test=str(data["test"]),
            chosen=_hashable(data["chosen"]), alternatives=tuple(_hashable(a) for a in data.get("alternatives") or ()),
            margin=number_from_json(margin, null=math.inf), epsilon=float(data["epsilon"]),
            units=str(data.get("units", "")), forced=bool(data.get("forced", False)),
        )


def _hashable(x: Any) -> Hashable:
    """JSON lists back to tuples, so that options compare and hash."""
    if isinstance(x, list):
        return tuple(_hashable(v) for v in x)
    return x


class DecisionLog:
    """Takes and records the decisions of one controller step.

    Parameters
    ----------
    tolerances : TieTolerances
    forced : mapping of DecisionKey to option, optional
        Branches to take at near-ties (ignored where the decision is not a
        near-tie or the option is not one of its alternatives).
    record_all : bool
        Record every decision, not only near-ties and ``choose`` calls.
    """

    def __init__(self, tolerances: TieTolerances | None = None, forced: Mapping[DecisionKey, Any] | None = None,
                 *, record_all: bool = False) -> None:
        self.tolerances = tolerances or TieTolerances()
        self.forced = dict(forced or {})
        self.record_all = record_all
        self.records: list[DecisionRecord] = []
        self._recorded: set[DecisionKey] = set()

    @property
    def near_ties(self) -> list[DecisionRecord]:
        return [r for r in self.records if r.near_tie]

    def _take(self, kind: DecisionKind, subject: tuple[int, ...], test: str, chosen: Any,
              alternatives: Sequence[Any], margin: float, epsilon: float, units: str, record: bool) -> Any:
        subject = tuple(int(s) for s in subject)
        key = (kind.value, subject, test)
        forced = False
        if key in self.forced and self.forced[key] in alternatives:
            want = self.forced[key]
            alternatives = tuple([chosen, *(a for a in alternatives if a != want)])
            chosen, forced = want, True
        if (record or alternatives or self.record_all) and key not in self._recorded:
            self._recorded.add(key)
            self.records.append(DecisionRecord(kind, subject, test, chosen, tuple(alternatives), float(margin),
                                               float(epsilon), units, forced))
        return chosen

    def test(self, kind: DecisionKind, subject: Sequence[int], test: str, value: float, relation: str, bound: float,
             *, epsilon: float | None = None, units: str = "m", record: bool = False) -> bool:
        """``value RELATION bound`` (``relation`` one of <=, <, >=, >), with its margin.

        ``epsilon`` defaults to the state epsilon of ``bound``.
        """
        eps = self.tolerances.state(bound) if epsilon is None else float(epsilon)
        value, bound = float(value), float(bound)
        result = bool(_RELATIONS[relation](value, bound))
        margin = abs(value - bound) if math.isfinite(value) else math.inf
        alternatives = (not result,) if margin <= eps else ()
        return bool(self._take(kind, tuple(subject), test, result, alternatives, margin, eps, units, record))

    def test_many(self, kind: DecisionKind, subjects: np.ndarray, test: str, values: np.ndarray, relation: str,
                  bound: float, *, epsilon: float | None = None, units: str = "m") -> np.ndarray:
        """:meth:`test` for many subjects at once; only near-ties are recorded.

        Parameters
        ----------
        subjects : ndarray of int, shape (K, s)
        values : ndarray, shape (K,)

        Returns
        -------
        ndarray of bool, shape (K,)
        """
        eps = self.tolerances.state(bound) if epsilon is None else float(epsilon)
        values = np.asarray(values, dtype=float)
        result = _RELATIONS[relation](values, float(bound)).astype(bool)
        near = self.near_tie_rows(values, bound, epsilon=eps)
        for k in near:
            result[k] = self._take(kind, tuple(subjects[k]), test, bool(result[k]), (not bool(result[k]),),
                                   abs(float(values[k]) - bound), eps, units, False)
        if self.record_all:
            for k in np.setdiff1d(np.arange(len(values)), near):
                self._take(kind, tuple(subjects[k]), test, bool(result[k]), (), abs(float(values[k]) - bound), eps,
                           units, True)
        return result

    def near_tie_rows(self, values: np.ndarray, bound: float, *, epsilon: float | None = None) -> np.ndarray:
        """Indices of the ``values`` within ``epsilon`` (default: the state epsilon of ``bound``) of
        ``bound``: the tests :meth:`test_many` records as near-ties and may decide either way."""
        eps = self.tolerances.state(bound) if epsilon is None else float(epsilon)
        return (np.abs(np.asarray(values, dtype=float) - bound) <= eps).ravel().nonzero()[0]

    def test_many_lazy(self, kind: DecisionKind, subjects_of: Callable[[np.ndarray], np.ndarray], test: str,
                       values: np.ndarray, relation: str, bound: float, *, epsilon: float | None = None,
                       units: str = "m") -> np.ndarray:
        """:meth:`test_many` with the subjects built only for the tests it records.

        ``subjects_of(rows)`` gives the subjects (K', s) of the tests ``rows``
        (indices into ``values``): the near-ties, or every test when
        ``record_all``.  Results and records are those of :meth:`test_many`.
        """
        eps = self.tolerances.state(bound) if epsilon is None else float(epsilon)
        values = np.asarray(values, dtype=float)
        result = _RELATIONS[relation](values, float(bound)).astype(bool)
        rows = np.arange(len(values)) if self.record_all else self.near_tie_rows(values, bound, epsilon=eps)
        if len(rows):
            result[rows] = self.test_many(kind, subjects_of(rows), test, values[rows], relation, bound,
                                          epsilon=eps, units=units)
        return result

    def choose(self, kind: DecisionKind, subject: Sequence[int], test: str, options: Sequence[Any],
               scores: Sequence[float], *, uncertainty: float | Sequence[float] | None = None, best: str = "min",
               units: str = "", record: bool = True) -> Any:
        """The option with the best score; ties go to the earliest option.

        Parameters
        ----------
        options : sequence, length K
            In the order of the rule's tie-break (the first best wins).
        scores : sequence of float, length K
        uncertainty : float or sequence of float, optional
            Half-width of each score's uncertainty; two options are tied when
            their scores are within the sum of their half-widths.  Default:
            the state epsilon of the best score, split evenly.
        best : {"min", "max"}
        """
        if not len(options):
            raise ValueError("choose: no options")
        s = np.asarray(scores, dtype=float)
        signed = s if best == "min" else -s
        k = min(range(len(options)), key=lambda i: (signed[i], i))
        if uncertainty is None:
            width = np.full(len(s), 0.5 * self.tolerances.state(s[k] if math.isfinite(s[k]) else 0.0))
        else:
            width = np.broadcast_to(np.asarray(uncertainty, dtype=float), s.shape)
        others = [i for i in range(len(options)) if i != k]
        gaps = {i: float(signed[i] - signed[k]) for i in others}
        finite_gaps = {i: g for i, g in gaps.items() if not math.isnan(g)}
        tied = [options[i] for i in others if gaps[i] <= width[i] + width[k] or (signed[i] == signed[k])]
        if finite_gaps:
            runner = min(finite_gaps, key=lambda i: (finite_gaps[i], i))
            margin, eps = finite_gaps[runner], float(width[runner] + width[k])
        else:
            margin, eps = math.inf, float(2 * width[k])
        return self._take(kind, tuple(subject), test, options[k], tied, margin, eps, units, record)
