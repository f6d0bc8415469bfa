"""Named signals of a trace, sampled at its samples: what an STL requirement (:mod:`.stl`) speaks of.

Every signal has one value per sample t_k, k = 0..K (shape (K+1,)), in SI
units.  Agents, obstacles and groups are numbered as in the scenario.

====================  ===============================================================  =====
name                  value at sample t_k                                              units
====================  ===============================================================  =====
``x_i``, ``y_i``      agent i's position                                               m
``theta_i``           agent i's heading                                                rad
``v_i``, ``omega_i``  agent i's control held over [t_k, t_{k+1}) (the last one at t_K)  m/s, rad/s
``goal_i``            distance from agent i to its goal in force at t_k                m
``d_i_j``             distance between agents i and j (i < j)                          m
``o_i_l``             distance from agent i to obstacle l (0 inside)                   m
``dmin``              smallest distance between two agents                             m
``omin``              smallest distance from an agent to an obstacle                   m
``speed``             the team's mean speed ``(1/N) sum_i |v_i|`` (Appendix I)         m/s
``bottleneck_g``      longest edge of group g's Euclidean minimum spanning tree        m
``bottleneck``        the largest ``bottleneck_g`` over the groups                     m
====================  ===============================================================  =====

The signals are read at the samples only: what happens between two samples
(which the built-in properties check on the held-input arcs) is not seen.
"""

from __future__ import annotations

import re
from typing import Mapping

import numpy as np

from .geometry import point_distances, shapes
from .graphs import bottlenecks
from .tracedata import group_of

__all__ = ["SIGNAL_PATTERNS", "SignalError", "is_signal_name", "signal_names", "trace_signals"]


class SignalError(ValueError):
    """A signal name no trace has, or one this trace does not have (an index out of range)."""


SIGNAL_PATTERNS: Mapping[str, str] = {
    r"(x|y|theta|v|omega|goal)_(\d+)": "per agent i",
    r"d_(\d+)_(\d+)": "per pair of agents i < j",
    r"o_(\d+)_(\d+)": "per agent i and obstacle l",
    r"bottleneck_(\d+)": "per group g",
    r"dmin|omin|speed|bottleneck": "of the whole team",
}
_PATTERN = re.compile("|".join(f"(?:{p})" for p in SIGNAL_PATTERNS))


def is_signal_name(name: str) -> bool:
    """Whether ``name`` is the name of a signal of some trace (module table)."""
    return _PATTERN.fullmatch(name) is not None


def signal_names(n_agents: int, n_obstacles: int, groups: tuple[int, ...]) -> tuple[str, ...]:
    """Every signal of a trace with these agents, obstacles and group ids."""
    names = [f"{q}_{i}" for i in range(n_agents) for q in ("x", "y", "theta", "v", "omega", "goal")]
    names += [f"d_{i}_{j}" for i in range(n_agents) for j in range(i + 1, n_agents)]
    names += [f"o_{i}_{l}" for i in range(n_agents) for l in range(n_obstacles)]
    names += [f"bottleneck_{g}" for g in groups]
    return tuple(names + ["dmin", "omin", "speed", "bottleneck"])


def _held_controls(trace) -> np.ndarray:
    """(K+1, N, 2): the control held from each sample, the last one repeated at t_K."""
    controls = np.asarray(trace.controls, float)
    if len(controls) == 0:
        return np.zeros((1, trace.n_agents, 2))
    return np.concatenate((controls, controls[-1:]))


def trace_signals(trace, names) -> dict[str, np.ndarray]:
    """The named signals of ``trace`` (module table), each of shape (K+1,).

    Raises
    ------
    SignalError
        For a name that is no signal, or whose agent, pair, obstacle or group
        this trace does not have.
    """
    names = list(dict.fromkeys(names))
    pos = np.asarray(trace.poses[..., :2], float)
    n = trace.n_agents
    obstacles = shapes(trace.scenario.obstacles)
    groups = group_of(trace)
    known = set(signal_names(n, len(obstacles), tuple(int(g) for g in np.unique(groups))))
    for name in names:
        if name not in known:
            why = "is no signal" if not is_signal_name(name) else "is not in this trace"
            raise SignalError(f"signal {name!r} {why} ({n} agents, {len(obstacles)} obstacles, groups "
                              f"{sorted(set(groups.tolist()))}; the names are in docs/properties.md, STL requirements)")
    out: dict[str, np.ndarray] = {}
    cache: dict[str, np.ndarray] = {}

    def pair_distances() -> np.ndarray:
        if "pairs" not in cache:
            d = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1)
            d[:, np.arange(n), np.arange(n)] = np.inf
            cache["pairs"] = d
        return cache["pairs"]

    def obstacle_distances() -> np.ndarray:
        if "obstacles" not in cache:
            flat = pos.reshape(-1, 2)
            cache["obstacles"] = np.stack([point_distances(s, flat).reshape(pos.shape[:2]) for s in obstacles], axis=-1) \
                if obstacles else np.full(pos.shape[:2] + (0,), np.inf)
        return cache["obstacles"]

    def group_bottleneck(g: int) -> np.ndarray:
        key = f"bottleneck_{g}"
        if key not in cache:
            members = np.flatnonzero(groups == g)
            cache[key] = bottlenecks(pos[:, members]) if len(members) > 1 else np.zeros(len(pos))
        return cache[key]

    held = _held_controls(trace)
    for name in names:
        head, *index = name.split("_")
        idx = [int(i) for i in index if i.isdigit()]
        if head in ("x", "y", "theta"):
            out[name] = np.asarray(trace.poses[:, idx[0], ("x", "y", "theta").index(head)], float)
        elif head in ("v", "omega"):
            out[name] = held[:, idx[0], ("v", "omega").index(head)]
        elif head == "goal":
            out[name] = np.linalg.norm(pos[:, idx[0]] - np.asarray(trace.goals, float)[:, idx[0]], axis=-1)
        elif head == "d":
            out[name] = pair_distances()[:, idx[0], idx[1]]
        elif head == "o":
            out[name] = obstacle_distances()[:, idx[0], idx[1]]
        elif name == "dmin":
            out[name] = pair_distances().min(axis=(1, 2)) if n > 1 else np.full(len(pos), np.inf)
        elif name == "omin":
            out[name] = obstacle_distances().min(axis=(1, 2), initial=np.inf)
        elif name == "speed":
            out[name] = np.abs(held[..., 0]).mean(axis=1)
        elif name == "bottleneck":
            out[name] = np.max([group_bottleneck(int(g)) for g in np.unique(groups)], axis=0)
        else:  # bottleneck_g
            out[name] = group_bottleneck(idx[0])
    return out
