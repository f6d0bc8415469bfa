"""A synthetic campaign directory for the report tests and the rendering
benchmark: fake shard files and counterexample files, each with a small
trace directory, in the layout ``falsify search`` writes (docs/architecture.md data
flow: reports only read such files, so they can be fabricated).

Run ``python -m tests.reports.synthetic OUT [--runs 1000] [--counterexamples 50]``
to make one and time its rendering.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

import reference

__all__ = ["make_campaign", "make_trace"]

FAMILIES = ("head-on", "antipodal", "doorway", "obstacle-field")
PROPERTIES = ("safety.agents", "safety.obstacles", "connectivity.proximity", "no-deadlock", "goal-reaching")
UNITS = {"safety.agents": "m", "safety.obstacles": "m", "connectivity.proximity": "1", "no-deadlock": "m/s",
         "goal-reaching": "m"}
PARAMS = {"dt": 0.1, "sensing_radius": 1.7, "safety_distance": 0.1, "v_max": 0.3, "omega_max": 2.0, "u_min": 0.02,
          "d_min": 0.3, "goal_tolerance": 0.05, "max_steps": 1500, "gains": {}}


def _scenario(n: int, rng: np.random.Generator, name: str) -> dict[str, Any]:
    """``n`` agents on a circle driving to the antipodes, two contiguous groups, three obstacles."""
    radius = 1.2 if n <= 6 else 0.22 * n
    phase = rng.uniform(0, 2 * np.pi)
    angles = phase + 2 * np.pi * np.arange(n) / n
    agents = []
    for i, a in enumerate(angles):
        start = [radius * math.cos(a), radius * math.sin(a), a + math.pi]
        goal = [-radius * math.cos(a), -radius * math.sin(a)]
        agents.append({"start": start, "goal": goal, "group": int(i >= n // 2)})
    far = radius + 1.2
    obstacles = [
        {"kind": "circle", "center": [far, 0.0], "radius": 0.3},
        {"kind": "box", "min": [-far - 0.4, -0.3], "max": [-far, 0.3]},
        {"kind": "polygon", "vertices": [[-0.3, far], [0.3, far], [0.0, far + 0.5]]},
    ]
    return {"schema": "scenario/1", "name": name, "params": dict(PARAMS), "agents": agents, "obstacles": obstacles}


def make_trace(scenario_json: dict[str, Any], steps: int, violated: str, *, edges: bool) -> dict[str, str]:
    """The trace directory files of straight runs to the goals at v_max (they collide in the middle).

    Returns
    -------
    dict of str to str
        File name -> text (``reference.write_files`` writes them).
    """
    scenario = reference.scenario_from_json(scenario_json)
    p = scenario.params
    starts, goals = scenario.starts, scenario.goals
    t = np.arange(steps + 1) * p.dt
    delta = goals - starts[:, :2]
    length = np.linalg.norm(delta, axis=1)
    travelled = np.minimum(p.v_max * t[:, None], length[None])
    xy = starts[None, :, :2] + (travelled / length)[..., None] * delta[None]
    theta = np.broadcast_to(np.arctan2(delta[:, 1], delta[:, 0]), xy.shape[:2])
    poses = np.concatenate([xy, theta[..., None]], axis=-1)
    moving = (travelled[1:] - travelled[:-1]) > 0
    v = np.where(moving, (travelled[1:] - travelled[:-1]) / p.dt, 0.0)
    controls = np.stack([v, np.zeros_like(v)], axis=-1)
    edge_list = None
    if edges:
        groups = scenario.groups
        edge_list = []
        for k in range(steps):
            d = np.linalg.norm(xy[k, :, None] - xy[k, None], axis=-1)
            i, j = np.nonzero(np.triu(d <= p.sensing_radius, 1) & (groups[:, None] == groups[None]))
            edge_list.append(np.column_stack([i, j]))
        edge_list = tuple(edge_list)
    d = np.linalg.norm(xy[:, :, None] - xy[:, None], axis=-1) + np.eye(scenario.n_agents)[None] * 1e9
    k_hit = int(np.argmax(d.min(axis=(1, 2)) < p.agent_clearance))
    i, j = np.unravel_index(np.argmin(d[k_hit]), d[k_hit].shape)
    entry = {"verdict": "violated", "margin": -0.2 * float(np.random.default_rng(k_hit).uniform(0.2, 1.0)),
             "units": UNITS.get(violated, ""), "count": 3, "message": f"synthetic {violated} violation",
             "step": k_hit, "t": float(t[k_hit]), "agents": sorted([int(i), int(j)]), "obstacle": None, "group": None,
             "value": float(d[k_hit, i, j]), "semantics": "sample"}
    summary = {"scenario": scenario.name, "controller": "nominal", "solver": None, "seed": 0, "steps": steps,
               "properties": {pid: ({**entry, "units": UNITS[pid]} if pid == violated else
                                    {"verdict": "holds", "margin": 0.1, "units": UNITS[pid], "message": "synthetic"})
                              for pid in PROPERTIES}}
    trace = reference.Trace(scenario=scenario, t=t, poses=poses, controls=controls,
                            goals=np.broadcast_to(goals, (steps + 1, *goals.shape)).copy(), edges=edge_list,
                            summary=summary)
    return reference.trace_files(trace)


def make_campaign(out: str | Path, *, runs: int = 1000, counterexamples: int = 50, shard_size: int = 10,
                  steps: int = 150, seed: int = 0) -> Path:
    """Fabricate a campaign directory with ``runs`` runs and ``counterexamples`` counterexamples.

    Parameters
    ----------
    out : path
        Created; must not hold a campaign already.
    runs, counterexamples, shard_size, steps, seed : int

    Returns
    -------
    Path
    """
    out = Path(out)
    rng = np.random.default_rng(seed)
    (out / "shards").mkdir(parents=True)
    (out / "counterexamples").mkdir()
    n_shards = math.ceil(runs / shard_size)
    config = {"schema": "campaign/1", "families": list(FAMILIES),
              "controller": {"kind": "nominal", "solver": None, "options": {}}, "properties": list(PROPERTIES),
              "budget": runs, "seed": seed, "shard_size": shard_size, "engines": ["hypothesis", "optimizer"],
              "steps": steps, "confirm": True, "shrink": True}
    (out / "campaign.json").write_text(json.dumps(config, indent=2))
    cex_entries = []
    cex_at = set(rng.choice(runs, size=counterexamples, replace=False).tolist())
    table: dict[tuple[str, str], dict[str, Any]] = {}
    run_index = 0
    wall = 0.0
    violating = 0
    labels_of: dict[tuple[str, str], set[str]] = defaultdict(set)
    for s in range(n_shards):
        family = FAMILIES[s % len(FAMILIES)]
        engine = ("hypothesis", "optimizer")[(s // len(FAMILIES)) % 2]
        shard = {"index": s, "engine": engine, "family": family, "seed": int(rng.integers(2**32)),
                 "examples": shard_size, "target": None}
        shard_runs = []
        for _ in range(min(shard_size, runs - run_index)):
            margins = {pid: float(rng.uniform(0.01, 1.0)) for pid in PROPERTIES}
            violated = []
            if run_index in cex_at:
                pid = PROPERTIES[len(cex_entries) % 2]  # the safety properties, alternately
                margins[pid] = -float(rng.uniform(0.01, 0.2))
                violated = [pid]
                n = int(rng.integers(4, 9))
                name = f"synthetic-{len(cex_entries):03d}"
                scenario = _scenario(n, rng, name)
                key = f"{len(cex_entries):012x}"
                stem = f"{pid}-{key}"
                label = "divergence" if len(cex_entries) % 7 == 3 else "confirmed"
                files = make_trace(scenario, steps, pid, edges=len(cex_entries) % 2 == 0)
                entry_json = json.loads(files["summary.json"])["properties"][pid]
                reference.write_files(files, out / "counterexamples" / stem)
                witness = {k: entry_json[k] for k in ("step", "t", "agents", "obstacle", "group", "value", "semantics")}
                witness["note"] = entry_json["message"]
                cex = {"schema": "counterexample/1", "property": pid, "margin": margins[pid], "step": witness["step"],
                       "agents": witness["agents"], "witness": witness, "violated": violated, "label": label,
                       "reference": {"solver": "cvxpy", "margin": margins[pid] if label == "confirmed" else 0.05,
                                     "violated": label == "confirmed", "error": None},
                       "controller": config["controller"], "steps": steps, "seed": shard["seed"], "family": family,
                       "engine": engine, "versions": {"suite": reference.__version__}, "scenario": scenario}
                (out / "counterexamples" / f"{stem}.json").write_text(json.dumps(cex, indent=2))
                cex_entries.append({"file": f"counterexamples/{stem}.json", "property": pid, "margin": margins[pid],
                                    "label": label, "family": family, "engine": engine, "agents": n, "obstacles": 3,
                                    "step": witness["step"], "trace": f"counterexamples/{stem}",
                                    "semantics": witness["semantics"]})
                labels_of[(pid, family)].add(label)
            run_wall = float(rng.uniform(0.05, 0.3))
            wall += run_wall
            violating += bool(violated)
            shard_runs.append({"family": family, "agents": 4, "obstacles": 3, "margins": margins, "violated": violated,
                               "wall_time": run_wall, "error": None})
            for pid, m in margins.items():
                row = table.setdefault((pid, family), {"property": pid, "family": family, "runs": 0, "violations": 0,
                                                       "min_margin": math.inf})
                row["runs"] += 1
                row["violations"] += pid in violated
                row["min_margin"] = min(row["min_margin"], m)
            run_index += 1
        result = {"shard": shard, "runs": shard_runs, "counterexamples": [], "note": "synthetic",
                  "wall_time": sum(r["wall_time"] for r in shard_runs)}
        (out / "shards" / f"{s:05d}.json").write_text(json.dumps(result))
    rows = [{**row, "counterexamples": sorted(labels_of[k])} for k, row in sorted(table.items())]
    summary = {"schema": "campaign-summary/1", "config": config, "shards": {"total": n_shards, "done": n_shards},
               "scenarios_generated": runs, "runs": runs, "violating_runs": violating, "worker_seconds": wall,
               "elapsed_s": wall / 2, "scenarios_per_minute": 60 * runs / (wall / 2), "table": rows,
               "counterexamples": sorted(cex_entries, key=lambda f: (f["property"], f["file"]))}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return out


def main() -> None:  # pragma: no cover - a benchmark entry point
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--counterexamples", type=int, default=50)
    args = parser.parse_args()
    began = time.perf_counter()
    make_campaign(args.out, runs=args.runs, counterexamples=args.counterexamples)
    made = time.perf_counter()
    import reports

    reports.render_directory(args.out)
    print(f"generated in {made - began:.1f} s, rendered in {time.perf_counter() - made:.1f} s")


if __name__ == "__main__":  # pragma: no cover
    main()
