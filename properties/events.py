"""The events of ``events.jsonl`` the planner and auction properties read
(``docs/trace-format.md`` §Events), parsed into frozen records.

Unknown kinds are ignored; a known kind with a malformed field is returned
as a :class:`Malformed` record, which the property reports as a violation of
the trace contract (the implementation under test wrote it), not as bad
input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

__all__ = ["Malformed", "PlannerAssign", "Auction", "GoalSwap", "parse_events"]


@dataclass(frozen=True)
class Malformed:
    """An event of a known kind that does not follow the contract."""

    index: int  # 0-based position in events.jsonl (non-empty lines)
    step: int | None
    kind: str
    problem: str


@dataclass(frozen=True)
class PlannerAssign:
    """``{"kind": "planner.assign", "group": g, "leader": i, "parents": {...}, "temp_goals": {...}}``."""

    index: int
    step: int
    group: int
    leader: int
    parents: tuple[tuple[int, int], ...]  # (follower, its leader), sorted
    temp_goals: tuple[tuple[int, tuple[float, float]], ...]


@dataclass(frozen=True)
class Auction:
    """``{"kind": "auction", "group": g, "safe_sets": ..., "choices": ..., "bids": ...,
    "rounds": r, "winner": i or null, "removed": [i, j] or null}``."""

    index: int
    step: int
    group: int
    safe_sets: tuple[tuple[int, frozenset[int]], ...]
    choices: tuple[tuple[int, int | None], ...]
    bids: tuple[tuple[int, float], ...]
    rounds: int | None
    winner: int | None
    removed: tuple[int, int] | None  # (min, max)

    def safe_set(self, agent: int) -> frozenset[int] | None:
        for a, s in self.safe_sets:
            if a == agent:
                return s
        return None

    def choice(self, agent: int) -> int | None:
        for a, c in self.choices:
            if a == agent:
                return c
        return None


@dataclass(frozen=True)
class GoalSwap:
    """``{"kind": "goal.swap", "agents": [i, j], "goals": [[x, y], [x, y]]}``: after
    the swap agent i's goal is goals[0] and agent j's is goals[1]."""

    index: int
    step: int
    agents: tuple[int, int]
    goals: tuple[tuple[float, float], tuple[float, float]] | None


class _Bad(Exception):
    pass


def _int(value: Any, what: str, n: int | None = None, allow_none: bool = False) -> int | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or isinstance(value, float) and not value.is_integer():
        raise _Bad(f"{what}: expected an integer, got {value!r}")
    value = int(value)
    if n is not None and not 0 <= value < n:
        raise _Bad(f"{what}: {value} is not an agent index 0..{n - 1}")
    return value


def _key(key: Any, what: str, n: int) -> int:
    try:
        value = int(key)
    except (TypeError, ValueError):
        raise _Bad(f"{what}: key {key!r} is not an agent index") from None
    if not 0 <= value < n:
        raise _Bad(f"{what}: key {value} is not an agent index 0..{n - 1}")
    return value


def _mapping(item: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    value = item.get(name)
    if not isinstance(value, Mapping):
        raise _Bad(f"{name}: expected an object, got {value!r}")
    return value


def _point(value: Any, what: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise _Bad(f"{what}: expected [x, y], got {value!r}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise _Bad(f"{what}: expected finite numbers, got {value!r}")
        out.append(float(v))
    return (out[0], out[1])


def _parse(index: int, item: Mapping[str, Any], step: int, kind: str, n: int, groups: set[int]):
    if kind == "planner.assign":
        group = _int(item.get("group"), "group")
        if group not in groups:
            raise _Bad(f"group: {group} is not a group of the scenario")
        leader = _int(item.get("leader"), "leader", n)
        parents = tuple(sorted((_key(k, "parents", n), _int(v, f"parents[{k}]", n)) for k, v in _mapping(item, "parents").items()))
        raw_goals = item.get("temp_goals", {})
        if not isinstance(raw_goals, Mapping):
            raise _Bad(f"temp_goals: expected an object, got {raw_goals!r}")
        temp = tuple(sorted((_key(k, "temp_goals", n), _point(v, f"temp_goals[{k}]")) for k, v in raw_goals.items()))
        return PlannerAssign(index, step, group, leader, parents, temp)
    if kind == "auction":
        group = _int(item.get("group"), "group")
        if group not in groups:
            raise _Bad(f"group: {group} is not a group of the scenario")
        safe_sets = []
        for k, v in _mapping(item, "safe_sets").items():
            if not isinstance(v, (list, tuple)):
                raise _Bad(f"safe_sets[{k}]: expected a list of agents, got {v!r}")
            safe_sets.append((_key(k, "safe_sets", n), frozenset(_int(j, f"safe_sets[{k}]", n) for j in v)))
        choices = tuple(sorted((_key(k, "choices", n), _int(v, f"choices[{k}]", n, allow_none=True))
                               for k, v in item.get("choices", {}).items())) if isinstance(item.get("choices", {}), Mapping) else None
        if choices is None:
            raise _Bad(f"choices: expected an object, got {item.get('choices')!r}")
        bids_raw = item.get("bids", {})
        if not isinstance(bids_raw, Mapping):
            raise _Bad(f"bids: expected an object, got {bids_raw!r}")
        bids = []
        for k, v in bids_raw.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise _Bad(f"bids[{k}]: expected a finite number, got {v!r}")
            bids.append((_key(k, "bids", n), float(v)))
        rounds = _int(item.get("rounds"), "rounds", allow_none=True)
        winner = _int(item.get("winner"), "winner", n, allow_none=True)
        removed_raw = item.get("removed")
        removed = None
        if removed_raw is not None:
            if not isinstance(removed_raw, (list, tuple)) or len(removed_raw) != 2:
                raise _Bad(f"removed: expected [i, j] or null, got {removed_raw!r}")
            a, b = (_int(x, "removed", n) for x in removed_raw)
            if a == b:
                raise _Bad(f"removed: [{a}, {b}] is not an edge")
            removed = (min(a, b), max(a, b))
        return Auction(index, step, group, tuple(sorted(safe_sets)), choices, tuple(sorted(bids)), rounds, winner, removed)
    if kind == "goal.swap":
        agents = item.get("agents")
        if not isinstance(agents, (list, tuple)) or len(agents) != 2:
            raise _Bad(f"agents: expected [i, j], got {agents!r}")
        a, b = (_int(x, "agents", n) for x in agents)
        if a == b:
            raise _Bad(f"agents: [{a}, {b}] names one agent twice")
        goals = item.get("goals")
        parsed = None
        if goals is not None:
            if not isinstance(goals, (list, tuple)) or len(goals) != 2:
                raise _Bad(f"goals: expected [[x, y], [x, y]], got {goals!r}")
            parsed = (_point(goals[0], "goals[0]"), _point(goals[1], "goals[1]"))
        return GoalSwap(index, step, (a, b), parsed)
    return None


KNOWN_KINDS = ("planner.assign", "planner.trigger", "planner.end", "goal.swap", "auction")


def parse_events(trace, kinds: tuple[str, ...]) -> tuple[list[Any], list[Malformed]]:
    """Events of the given kinds, parsed, and the malformed ones.

    Returns
    -------
    records : list
        :class:`PlannerAssign`, :class:`Auction` or :class:`GoalSwap`, in file order.
    malformed : list of Malformed
    """
    n = trace.n_agents
    groups = set(int(g) for g in trace.scenario.group_ids)
    last_step = trace.n_steps
    records, malformed = [], []
    for index, item in enumerate(trace.events or ()):
        kind = item.get("kind")
        if kind not in kinds:
            continue
        raw_step = item.get("step")
        try:
            step = _int(raw_step, "step")
            if not 0 <= step <= last_step:
                raise _Bad(f"step: {step} outside 0..{last_step}")
            rec = _parse(index, item, step, kind, n, groups)
        except _Bad as exc:
            malformed.append(Malformed(index, raw_step if isinstance(raw_step, int) else None, str(kind), str(exc)))
            continue
        if rec is not None:
            records.append(rec)
    return records, malformed
