"""The controller's events (``events.jsonl``, ``docs/trace-format.md``) as frozen records.

The hierarchical controller reports what its discrete layers did in a step
as events: edges joining the maintained graph (A23), goal swaps (A22),
Algorithm 1's trigger, leader-follower assignment and the end of a
leader-follower mode (Sec. III-A, A19-A21), and each group's auction
(Sec. III-C).  Each kind is a frozen dataclass here, named by
:class:`EventKind`.  ``to_json`` gives the event's line of ``events.jsonl``
without its ``step`` (the simulator adds that, as for the decisions of
``reference.decisions``); :func:`event_from_json` reads such a line back,
so that a trace written from these records is the file written before
them, byte for byte.  Numbers go through ``reference.json_numbers``.

``Decision.events`` of the built-in controllers holds these records; a
controller of another package may return JSON objects instead
(:func:`event_json` takes either).  ``Trace.events`` holds the JSON objects
of ``events.jsonl`` as any implementation writes them: the properties read
those, with their own parser.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping, Union

from .json_numbers import json_number, number_from_json

__all__ = ["EventKind", "EndReason", "JoinEvent", "SwapEvent", "TriggerEvent", "AssignEvent", "ModeEndEvent",
           "AuctionEvent", "Event", "EVENT_TYPES", "event_from_json", "event_json"]


class EventKind(enum.Enum):
    """The ``kind`` of an event of ``events.jsonl``."""

    JOIN = "graph.join"             #: edges joined the maintained graph (A23)
    SWAP = "goal.swap"              #: two agents exchanged their terminal goals (A22)
    TRIGGER = "planner.trigger"     #: Algorithm 1's trigger fired for a group (A19)
    ASSIGN = "planner.assign"       #: the leader and follower tree of (1), (2) (A20, A21)
    MODE_END = "planner.end"        #: a group left leader-follower mode (A20)
    AUCTION = "auction"             #: one group's edge-deletion auction (Sec. III-C)


class EndReason(enum.Enum):
    """Why a leader-follower mode ended (A20): the ``reason`` of a ``planner.end`` event."""

    TEMP_GOAL_REACHED = "temp_goal_reached"
    GOAL_REACHED = "goal_reached"
    GROUP_AT_GOALS = "group_at_goals"
    TIMEOUT = "timeout"
    SPEED_RECOVERED = "speed_recovered"  #: ModeEnd.UNTRIGGERED


def _point(value: Any) -> tuple[float, float]:
    x, y = value
    return (number_from_json(x), number_from_json(y))


def _point_json(point: tuple[float, float]) -> list[Any]:
    return [json_number(point[0]), json_number(point[1])]


def _agent(key: Any) -> int:
    """An agent index from a JSON object key (``"3"``) or number."""
    return int(key)


@dataclass(frozen=True)
class JoinEvent:
    """``graph.join``: edges that joined the maintained graph at the start of
    the step, before its auction (A23; informational, no property reads it).

    Attributes
    ----------
    edges : tuple of (int, int)
        The joined pairs of agents (i, j), in the order they joined.
    """

    kind: ClassVar[EventKind] = EventKind.JOIN
    edges: tuple[tuple[int, int], ...]

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind.value, "edges": [[i, j] for i, j in self.edges]}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "JoinEvent":
        return cls(tuple((int(i), int(j)) for i, j in data["edges"]))


@dataclass(frozen=True)
class SwapEvent:
    """``goal.swap``: agents i and j exchanged their terminal goals (A22).

    Attributes
    ----------
    agents : (int, int)
        (i, j).
    goals : ((float, float), (float, float))
        The terminal goals (m) of i and of j *after* the swap, in that order.
    """

    kind: ClassVar[EventKind] = EventKind.SWAP
    agents: tuple[int, int]
    goals: tuple[tuple[float, float], tuple[float, float]]

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind.value, "agents": list(self.agents), "goals": [_point_json(g) for g in self.goals]}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "SwapEvent":
        i, j = data["agents"]
        first, second = data["goals"]
        return cls((int(i), int(j)), (_point(first), _point(second)))


@dataclass(frozen=True)
class TriggerEvent:
    """``planner.trigger``: Algorithm 1's condition (mean speed < u_min over
    the trigger window, A19) fired for a group; its assignment follows.

    Attributes
    ----------
    group : int
    mean_speed : float
        The mean speed (m/s) compared with u_min.
    """

    kind: ClassVar[EventKind] = EventKind.TRIGGER
    group: int
    mean_speed: float

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind.value, "group": self.group, "mean_speed": json_number(self.mean_speed)}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "TriggerEvent":
        return cls(int(data["group"]), number_from_json(data["mean_speed"]))


@dataclass(frozen=True)
class AssignEvent:
    """``planner.assign``: the body of Algorithm 1 for a group (Sec. III-A):
    the leader by (1), the follower tree by (2) and the temporary goals (A21).

    Attributes
    ----------
    group, leader : int
    parents : tuple of (int, int)
        (follower, the agent it follows) for every member but the leader, in
        the order of the follower tree (follow_1, follow_2, ...).
    temp_goals : tuple of (int, (float, float))
        (agent, its temporary goal in m) for the agents given one at the
        assignment, followers first and the leader last.
    """

    kind: ClassVar[EventKind] = EventKind.ASSIGN
    group: int
    leader: int
    parents: tuple[tuple[int, int], ...]
    temp_goals: tuple[tuple[int, tuple[float, float]], ...]

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind.value,
            "group": self.group,
            "leader": self.leader,
            "parents": {str(k): v for k, v in self.parents},
            "temp_goals": {str(k): _point_json(g) for k, g in self.temp_goals},
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "AssignEvent":
        return cls(int(data["group"]), int(data["leader"]),
                   tuple((_agent(k), int(v)) for k, v in data["parents"].items()),
                   tuple((_agent(k), _point(g)) for k, g in data["temp_goals"].items()))


@dataclass(frozen=True)
class ModeEndEvent:
    """``planner.end``: a group left leader-follower mode (A20).

    Attributes
    ----------
    group : int
    reason : EndReason
    """

    kind: ClassVar[EventKind] = EventKind.MODE_END
    group: int
    reason: EndReason

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind.value, "group": self.group, "reason": self.reason.value}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "ModeEndEvent":
        return cls(int(data["group"]), EndReason(data["reason"]))


@dataclass(frozen=True)
class AuctionEvent:
    """``auction``: one group's edge-deletion auction at one step (Sec. III-C).

    The per-agent fields list the group's members in the same order.

    Attributes
    ----------
    group : int
    safe_sets : tuple of (int, tuple of int)
        (agent i, its safe neighbours S_i, A16) on the graph the auction ran on.
    choices : tuple of (int, int or None)
        (agent i, its choice g(S_i) of (4a)); None when S_i is empty.
    bids : tuple of (int, float)
        (agent i, its final bid b_i of (4b), after the mutual boost K_i);
        -1 when S_i is empty.
    rounds : int
        Max-consensus rounds run.
    winner : int or None
        The agent whose edge was removed; None when none was.
    removed : (int, int) or None
        The removed edge (winner, its choice).
    """

    kind: ClassVar[EventKind] = EventKind.AUCTION
    group: int
    safe_sets: tuple[tuple[int, tuple[int, ...]], ...]
    choices: tuple[tuple[int, int | None], ...]
    bids: tuple[tuple[int, float], ...]
    rounds: int
    winner: int | None
    removed: tuple[int, int] | None

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind.value,
            "group": self.group,
            "safe_sets": {str(i): list(s) for i, s in self.safe_sets},
            "choices": {str(i): c for i, c in self.choices},
            "bids": {str(i): json_number(b) for i, b in self.bids},
            "rounds": self.rounds,
            "winner": self.winner,
            "removed": None if self.removed is None else list(self.removed),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "AuctionEvent":
        removed, winner = data["removed"], data["winner"]
        return cls(
            group=int(data["group"]),
            safe_sets=tuple((_agent(i), tuple(int(j) for j in s)) for i, s in data["safe_sets"].items()),
            choices=tuple((_agent(i), None if c is None else int(c)) for i, c in data["choices"].items()),
            bids=tuple((_agent(i), number_from_json(b)) for i, b in data["bids"].items()),
            rounds=int(data["rounds"]), winner=None if winner is None else int(winner),
            removed=None if removed is None else (int(removed[0]), int(removed[1])),
        )


Event = Union[JoinEvent, SwapEvent, TriggerEvent, AssignEvent, ModeEndEvent, AuctionEvent]
"""Any event record."""

EVENT_TYPES: Mapping[EventKind, type] = {t.kind: t for t in (JoinEvent, SwapEvent, TriggerEvent, AssignEvent,
                                                             ModeEndEvent, AuctionEvent)}
"""The record type of each kind."""


def event_from_json(data: Mapping[str, Any]) -> Event:
    """The record of one line of ``events.jsonl`` (its ``step`` is not part of it).

    Raises
    ------
    ValueError
        For an unknown kind, or a field missing or not of its kind's layout.
    """
    raw = data.get("kind")
    try:
        kind = EventKind(raw)
    except ValueError:
        raise ValueError(f"unknown event kind {raw!r} (known: {', '.join(k.value for k in EventKind)})") from None
    try:
        return EVENT_TYPES[kind].from_json(data)
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"{kind.value} event: malformed ({type(exc).__name__}: {exc})") from None


def event_json(event: Event | Mapping[str, Any]) -> dict[str, Any]:
    """The JSON object of ``event``: a record's ``to_json()``, or a copy of a
    mapping (the events a controller of another package returns)."""
    to_json = getattr(event, "to_json", None)
    return to_json() if to_json is not None else dict(event)
