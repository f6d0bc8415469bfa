"""The edge-deletion auction of Sec. III-C (after ref. [8]).

Three steps, per group, over the maintained graph:

1. every agent i computes its *safe neighbours* S_i (A16): the neighbours j
   such that, with edge (i, j) removed, j is still reachable from i through
   i's closed 2-hop neighbourhood -- so removing any *one* such edge keeps
   the local, hence the global, graph connected;
2. it picks the edge to bid for by the selection (4a) and bids (4b), boosted
   by K_i = 1 + epsilon when the choice is mutual, -1 with no safe neighbour;
3. a max-consensus run as synchronous message rounds over the maintained
   graph finds the winning bid; exactly one edge, the winner's choice, is
   removed (none when the rounds did not reach agreement or nobody bid).

This module is pure: the QP solves behind (4a)-(4b) come in through an
``evaluate(i, j)`` callable (``reference.hierarchical`` builds it from
``LocalProblem.without_connection``), so the logic is testable on its own.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from .decisions import DecisionKind, DecisionLog
from .events import AuctionEvent
from .graphs import hop_neighbourhood, lambda2, reachable

__all__ = [
    "BidRatio",
    "AuctionParams",
    "AgentBid",
    "ConsensusResult",
    "AuctionOutcome",
    "safe_neighbours",
    "local_lambda2",
    "select_and_bid",
    "bid_uncertainty",
    "mutual_boost",
    "max_consensus",
    "run_auction",
]

Adjacency = Sequence[frozenset[int]]


class BidRatio(enum.Enum):
    """Which speed ratio enters the bid (4b) (A26).

    ``MAX``: the maximum over all safe neighbours, as printed in (4b).
    ``CHOICE``: the ratio of the neighbour chosen by (4a), the edge the bid
    is actually for.
    """

    MAX = "max"
    CHOICE = "choice"


@dataclass(frozen=True)
class AuctionParams:
    """Constants of the auction (``docs/formalization.md``, A24-A29).

    Attributes
    ----------
    epsilon : float
        K_i = 1 + epsilon for a mutual choice (4b); > 0.
    bid_cap : float
        The 100 of (4b).
    safe_hops : int
        Radius (hops) of the neighbourhood through which a safe neighbour must
        stay reachable (A16; 2 after ref. [8]).
    local_hops : int
        A^i of (4a) is the subgraph induced by i's closed ``local_hops``-hop
        neighbourhood (A25; 1: i and its neighbours).
    bid_ratio : BidRatio
        A26.
    rounds : int or None
        Max-consensus rounds; None: n_g - 1 for a group of n_g agents, an
        upper bound on any connected graph's diameter that every agent knows
        (A28).
    min_bid : float
        The winner's edge is removed only when its bid is >= ``min_bid``
        (A29; 0: whenever somebody has a safe neighbour, as in the paper).
    floor : float
        Speeds (m/s) and distances (m) below it count as zero in the ratios
        of (4a)-(4b) (A27).
    """

    epsilon: float = 0.01
    bid_cap: float = 100.0
    safe_hops: int = 2
    local_hops: int = 1
    bid_ratio: BidRatio = BidRatio.MAX
    rounds: int | None = None
    min_bid: float = 0.0
    floor: float = 1e-6

    def __post_init__(self) -> None:
        if not self.epsilon > 0:
            raise ValueError(f"epsilon: expected > 0, got {self.epsilon!r}")
        if not self.bid_cap > 0:
            raise ValueError(f"bid_cap: expected > 0, got {self.bid_cap!r}")
        for name in ("safe_hops", "local_hops"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: expected >= 1, got {getattr(self, name)!r}")
        if self.rounds is not None and self.rounds < 0:
            raise ValueError(f"rounds: expected >= 0 or None, got {self.rounds!r}")


def safe_neighbours(adj: Adjacency, i: int, hops: int = 2) -> tuple[int, ...]:
    """The safe-neighbour set S_i of Sec. III-C, step 1 (A16).

    j in N_i is safe when, after removing edge (i, j), j is still reachable
    from i using only edges among i's closed ``hops``-hop neighbourhood
    (taken in the graph *with* the edge).  Removing one such edge keeps every
    path through it replaceable, so global connectivity is preserved.

    Parameters
    ----------
    adj : adjacency sets of the maintained graph
    i : int
    hops : int
        2 in ref. [8] (i, its neighbours and theirs).

    Returns
    -------
    tuple of int, sorted
    """
    region = hop_neighbourhood(adj, i, hops)
    return tuple(sorted(j for j in adj[i] if j in reachable(adj, i, within=region, without_edge=(i, j))))


def local_lambda2(adj: Adjacency, i: int, j: int, hops: int = 1) -> float:
    """lambda2(A^i minus (i, j)) of (4a): algebraic connectivity of the subgraph
    induced by i's closed ``hops``-hop neighbourhood with edge (i, j) removed (A25)."""
    return lambda2(adj, hop_neighbourhood(adj, i, hops), without_edge=(i, j))


def _ratio(num: float, den: float, floor: float, cap: float) -> float:
    if den > floor:
        return num / den
    return cap if num > floor else 1.0


@dataclass(frozen=True)
class AgentBid:
    """Agent i's selection (4a) and bid (4b) before the mutual boost.

    Attributes
    ----------
    agent : int
    safe : tuple of int
        S_i.
    choice : int or None
        g(S_i); None when S_i is empty.
    bid : float
        min(cap, speed ratio) of (4b) with K_i = 1; -1 when S_i is empty.
    scores : tuple of float
        The (4a) objective of each safe neighbour, in the order of ``safe``.
    speed_ratios : tuple of float
        ||p_dot|u*(N minus j)|| / ||p_dot|u*(N)|| per safe neighbour.
    """

    agent: int
    safe: tuple[int, ...]
    choice: int | None
    bid: float
    scores: tuple[float, ...] = ()
    speed_ratios: tuple[float, ...] = ()


def select_and_bid(
    agent: int,
    safe: Sequence[int],
    lambda2s: Sequence[float],
    d_now: float,
    d_next: Sequence[float],
    speed_with: float,
    speed_without: Sequence[float],
    params: AuctionParams = AuctionParams(),
    decisions: DecisionLog | None = None,
    position_uncertainty: float = 0.0,
) -> AgentBid:
    """Selection (4a) and bid (4b) of one agent.

    Parameters
    ----------
    agent : int
    safe : sequence of int, length s
        S_i.
    lambda2s : sequence of float, length s
        lambda2(A^i minus (i, j)) per safe neighbour.
    d_now : float
        d_i(t) = ||p_i - p_gi|| (m).
    d_next : sequence of float, length s
        d_i(t + 1, N_i minus j) (m), after one dt under u*(N_i minus j).
    speed_with : float
        ||p_dot_i|| under u*(N_i) (m/s), i.e. |v*|.
    speed_without : sequence of float, length s
        ||p_dot_i|| under u*(N_i minus j) (m/s).
    params : AuctionParams
    decisions : DecisionLog, optional
        Takes the choice (4a) (kind ``auction.choice``), each score carrying
        the uncertainty of its ``d_next``.
    position_uncertainty : float
        Uncertainty (m) of each ``d_next`` (QP accuracy times dt, A37).

    Returns
    -------
    AgentBid
        Ties in (4a) go to the smallest neighbour index.
    """
    log = decisions or DecisionLog()
    safe = tuple(int(j) for j in safe)
    if not safe:
        return AgentBid(agent, (), None, -1.0)
    f = params.floor
    l2 = np.asarray(lambda2s, dtype=float)
    dn = np.maximum(np.asarray(d_next, dtype=float), f)
    at_goal = (d_now <= f) & (np.asarray(d_next, dtype=float) <= f)
    scores = np.where(at_goal, l2, l2 * d_now / dn)
    width = np.where(at_goal, 0.0, l2 * d_now * position_uncertainty / dn**2)
    width = width + 0.5 * log.tolerances.state(float(np.max(np.abs(scores))))
    order = sorted(range(len(safe)), key=lambda k: safe[k])  # ties to the smallest neighbour index
    best_j = log.choose(DecisionKind.AUCTION_CHOICE, (agent,), "argmax", [safe[k] for k in order],
                        scores[order], uncertainty=width[order], best="max")
    best = safe.index(best_j)
    ratios = tuple(_ratio(float(s), speed_with, f, params.bid_cap) for s in speed_without)
    raw = max(ratios) if params.bid_ratio is BidRatio.MAX else ratios[best]
    return AgentBid(agent, safe, best_j, float(min(params.bid_cap, raw)), tuple(float(x) for x in scores), ratios)


def bid_uncertainty(bid: AgentBid, speed_with: float, speed_without: Sequence[float], qp_speed: float,
                    params: AuctionParams) -> float:
    """Half-width of the uncertainty of a bid (4b) before the boost K_i, when
    every speed is known to ``qp_speed`` m/s (A37): the ratios of (4b)
    evaluated at the corners of the speeds' intervals, floored and capped as
    in (4b)."""
    if bid.choice is None:
        return 0.0
    f, cap = params.floor, params.bid_cap

    def interval(s: float) -> tuple[float, float]:
        corners = [_ratio(max(a, 0.0), max(b, 0.0), f, cap)
                   for a in (s - qp_speed, s + qp_speed) for b in (speed_with - qp_speed, speed_with + qp_speed)]
        return min(min(corners), cap), min(max(corners), cap)

    spans = [interval(float(s)) for s in speed_without]
    if params.bid_ratio is BidRatio.MAX:
        lo, hi = max(a for a, _ in spans), max(b for _, b in spans)
    else:
        lo, hi = spans[bid.safe.index(bid.choice)]
    return float(max(hi - bid.bid, bid.bid - lo, 0.0))


def mutual_boost(bids: Mapping[int, AgentBid], epsilon: float) -> dict[int, float]:
    """Final bids b_i = K_i min(100, ...) of (4b).

    K_i = 1 + epsilon when i's choice j chose i back (i = g(S_{g(S_i)})),
    1 otherwise; an agent with no safe neighbour bids -1 (no boost).
    """
    out = {}
    for i, b in bids.items():
        j = b.choice
        mutual = j is not None and j in bids and bids[j].choice == i
        out[i] = b.bid * (1.0 + epsilon) if mutual and b.bid > 0 else b.bid
    return out


@dataclass(frozen=True)
class ConsensusResult:
    """Outcome of a max-consensus run.

    Attributes
    ----------
    beliefs : mapping of int to int
        Each agent's belief of the winner after the rounds.
    rounds : int
    agreed : bool
        Whether every agent holds the same belief.
    winner : int or None
        The common belief when ``agreed``.
    """

    beliefs: Mapping[int, int]
    rounds: int
    agreed: bool
    winner: int | None


def max_consensus(adj: Adjacency, values: Mapping[int, float], rounds: int, top: int | None = None) -> ConsensusResult:
    """Max-consensus of Sec. III-C step 3 as synchronous message rounds.

    Every agent starts with its own key (b_i, -i); in each round it sends its
    current key to its neighbours in ``adj`` (restricted to the agents of
    ``values``) and keeps the largest key it has seen.  After r rounds an
    agent holds the maximum over its r-hop neighbourhood, so every agent
    agrees after as many rounds as the graph's diameter (fewer may suffice;
    with fewer than the eccentricity of the winner they can disagree).  Ties
    in the bid go to the smallest agent index.

    Parameters
    ----------
    adj : adjacency sets
    values : mapping of agent to bid b_i
    rounds : int
    top : int, optional
        An agent whose key ranks above every other (the branch a near-tie of
        the bids took, ``reference.decisions``); None: keys (b_i, -i).

    Returns
    -------
    ConsensusResult
    """
    nodes = sorted(values)
    member = set(nodes)
    key = {v: (v == top, float(values[v]), -v) for v in nodes}
    for _ in range(rounds):
        key = {v: max([key[v], *(key[w] for w in adj[v] if w in member)]) for v in nodes}
    beliefs = {v: -key[v][2] for v in nodes}
    distinct = set(beliefs.values())
    agreed = len(distinct) <= 1
    winner = next(iter(distinct)) if agreed and distinct else None
    return ConsensusResult(beliefs, int(rounds), agreed, winner)


@dataclass(frozen=True)
class AuctionOutcome:
    """One group's auction at one step.

    Attributes
    ----------
    group : int
    bids : mapping of int to AgentBid
    final_bids : mapping of int to float
        After the mutual boost K_i.
    consensus : ConsensusResult
    winner : int or None
        The agent whose edge is removed.
    removed : (int, int) or None
        (winner, its choice).
    """

    group: int
    bids: Mapping[int, AgentBid]
    final_bids: Mapping[int, float]
    consensus: ConsensusResult
    winner: int | None
    removed: tuple[int, int] | None

    def event(self) -> AuctionEvent:
        """The ``auction`` event of ``events.jsonl`` (data contract)."""
        return AuctionEvent(
            group=int(self.group),
            safe_sets=tuple((int(i), tuple(b.safe)) for i, b in self.bids.items()),
            choices=tuple((int(i), b.choice) for i, b in self.bids.items()),
            bids=tuple((int(i), float(v)) for i, v in self.final_bids.items()),
            rounds=self.consensus.rounds, winner=self.winner, removed=self.removed,
        )


Evaluate = Callable[[int, int], tuple[float, float]]


def run_auction(
    adj: Adjacency,
    members: Iterable[int],
    d_now: Mapping[int, float],
    speed_with: Mapping[int, float],
    evaluate: Evaluate,
    params: AuctionParams = AuctionParams(),
    *,
    group: int = 0,
    decisions: DecisionLog | None = None,
    position_uncertainty: float = 0.0,
    prepare: Callable[[Sequence[tuple[int, int]]], None] | None = None,
) -> AuctionOutcome:
    """Run the three steps of Sec. III-C for one group.

    Parameters
    ----------
    adj : adjacency sets of the maintained graph
    members : iterable of int
        The agents of the group (the maintained graph has no edge leaving it).
    d_now : mapping of agent to d_i(t) (m)
    speed_with : mapping of agent to ||p_dot_i|u*(N_i)|| (m/s)
    evaluate : callable(i, j) -> (d_next, speed_without)
        d_i(t + 1, N_i minus j) (m) and ||p_dot_i|u*(N_i minus j)|| (m/s):
        one QP(N~_i minus j) solve and one exact propagation over dt.
    params : AuctionParams
    group : int
        Recorded in the event.
    decisions : DecisionLog, optional
        Takes the choices (4a), the winner among the bids (4b) and the
        acceptance against ``min_bid`` (A37 near-ties).
    position_uncertainty : float
        Uncertainty (m) of each d_next (see :func:`select_and_bid`).
    prepare : callable(pairs), optional
        Called once, before the first ``evaluate``, with every (i, j) the
        auction will evaluate, in the order it evaluates them (so that a
        caller can solve their QPs together).

    Returns
    -------
    AuctionOutcome
        ``removed`` is the winner's edge; None when nobody has a safe
        neighbour, the winning bid is below ``params.min_bid`` or the
        consensus rounds did not reach agreement.
    """
    log = decisions or DecisionLog()
    members = sorted(int(v) for v in members)
    bids: dict[int, AgentBid] = {}
    widths: dict[int, float] = {}
    safe_sets = {i: safe_neighbours(adj, i, params.safe_hops) for i in members}
    if prepare is not None:
        prepare([(i, j) for i in members for j in safe_sets[i]])
    for i in members:
        safe = safe_sets[i]
        outcomes = [evaluate(i, j) for j in safe]
        speeds = [o[1] for o in outcomes]
        bids[i] = select_and_bid(
            i, safe, [local_lambda2(adj, i, j, params.local_hops) for j in safe], d_now[i],
            [o[0] for o in outcomes], speed_with[i], speeds, params, log, position_uncertainty,
        )
        widths[i] = bid_uncertainty(bids[i], speed_with[i], speeds, log.tolerances.qp_speed, params)
    final = mutual_boost(bids, params.epsilon)
    rounds = max(len(members) - 1, 0) if params.rounds is None else params.rounds
    bidders = [i for i in members if bids[i].choice is not None]
    top = None
    if bidders:
        uncertainty = [widths[i] * (1.0 + params.epsilon) + 0.5 * log.tolerances.state(final[i]) for i in bidders]
        top = int(log.choose(DecisionKind.AUCTION_WINNER, (group,), "argmax", bidders, [final[i] for i in bidders],
                             uncertainty=uncertainty, best="max"))
    consensus = max_consensus(adj, final, rounds, top)
    winner = consensus.winner
    removed = None
    accept = winner is not None and bids[winner].choice is not None and log.test(
        DecisionKind.AUCTION_ACCEPT, (group,), "min_bid", final[winner], ">=", params.min_bid,
        epsilon=widths[winner] * (1.0 + params.epsilon) + log.tolerances.state(params.min_bid), units="")
    if accept:
        removed = (winner, int(bids[winner].choice))
    else:
        winner = None
    return AuctionOutcome(group, bids, final, consensus, winner, removed)
