"""Candidate implementations that differ from the reference only where the
specification allows it (near-ties) -- or, deliberately, where it does not."""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np

import reference
from reference.decisions import DecisionKind, DecisionLog
from reference.events import AuctionEvent


class ContrarianLog(DecisionLog):
    """Takes the other branch at every near-tie of the given kinds: what an
    implementation whose rounding falls the other way does."""

    def __init__(self, kinds: Iterable[DecisionKind], **kw: Any) -> None:
        super().__init__(**kw)
        self.kinds = {k.value for k in kinds}

    def _take(self, kind, subject, test, chosen, alternatives, margin, epsilon, units, record):
        if kind.value in self.kinds and alternatives:
            self.forced[(kind.value, tuple(int(s) for s in subject), test)] = alternatives[-1]
        return super()._take(kind, subject, test, chosen, alternatives, margin, epsilon, units, record)


class Contrarian:
    """A built-in reference controller driven through :class:`ContrarianLog`."""

    def __init__(self, scenario: reference.Scenario, kind: str = "hierarchical", solver: str = "daqp",
                 kinds: Iterable[DecisionKind] = tuple(DecisionKind), **options: Any) -> None:
        self.inner = reference.make_controller(kind, scenario, solver=solver, **options)
        self.kinds = tuple(kinds)

    def step(self, state: reference.State) -> reference.Decision:
        return self.inner.step(state, ContrarianLog(self.kinds))


class FlipAt:
    """The reference, except that agent ``agent``'s speed has the wrong sign at step ``step``."""

    def __init__(self, scenario: reference.Scenario, step: int, agent: int = 0, kind: str = "hierarchical",
                 solver: str = "daqp") -> None:
        self.inner = reference.make_controller(kind, scenario, solver=solver)
        self.at, self.agent = step, agent

    def step(self, state: reference.State) -> reference.Decision:
        d = self.inner.step(state)
        if state.step == self.at:
            controls = np.array(d.controls, copy=True)
            controls[self.agent, 0] = -controls[self.agent, 0]
            return reference.Decision(**{**d.__dict__, "controls": controls})
        return d


class OtherChoicesSameWinners:
    """Takes the other branch at every near-tie of the auction's choices (4a)
    but keeps, where it is still a near-tie, the winner the reference's own
    branch elects: the other choices change the bids (the boost K_i of (4b)),
    so that winner is no longer the one the bids alone would give -- as when a
    build's rounding splits both the choices and a bid tie of one group."""

    def __init__(self, scenario: reference.Scenario, solver: str = "daqp") -> None:
        self.inner = reference.make_controller("hierarchical", scenario, solver=solver)

    def step(self, state: reference.State) -> reference.Decision:
        before = self.inner.snapshot()
        own = self.inner.step(state, DecisionLog())
        self.inner.restore(before)
        winners = {(DecisionKind.AUCTION_WINNER.value, (e.group,), "argmax"): e.winner
                   for e in own.events if isinstance(e, AuctionEvent) and e.winner is not None}
        log = ContrarianLog([DecisionKind.AUCTION_CHOICE])
        log.forced.update(winners)
        return self.inner.step(state, log)
