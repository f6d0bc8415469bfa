"""The text of ``falsify bench``: the closed-loop timings of the local-QP solvers as tables.

Rendering only: the measurements are ``falsify.experiments.bench.BenchResult`` records,
passed in with the paper's Table I and the throughput campaign they are
compared with.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

__all__ = ["render_bench"]


def _us(x: float) -> str:
    return "-" if not math.isfinite(x) else (f"{x * 1e6:8.0f}" if x * 1e6 >= 10 else f"{x * 1e6:8.1f}")


def render_bench(result: Any, *, paper_table: Mapping[str, tuple[int, float, float]], campaign: Any) -> str:
    """The benchmark as text tables: per-QP and per-agent-step times (wall
    and CPU), ratios to the cvxpy reference of the same run, Table I, the
    scaling run and the campaign throughput.

    Parameters
    ----------
    result : falsify.experiments.bench.BenchResult
        What one ``falsify bench`` run measured (``machine``, ``loops``,
        ``scaling``, ``compile_seconds``, ``throughput``).
    paper_table : mapping of str to (int, float, float)
        Table I of the paper per scenario: agents, the proposed method's and
        the CBF-QP's time per agent-step (s) (``falsify.experiments.bench.PAPER_TABLE_I``).
    campaign : falsify.experiments.throughput.Campaign
        The campaign of the throughput runs (``controller``, ``agents``, ``steps``).

    Returns
    -------
    str
        The lines of the tables, without a final newline.
    """
    m = result.machine
    out = [f"machine: {m['nproc']} cores, {m['cpu']}, load average {m.get('load_average')}, Python {m['python']}, "
           + ", ".join(f"{k} {v}" for k, v in m["versions"].items() if v)]
    out.append("times in microseconds, median (p90 in the JSON); wall = perf_counter, cpu = this thread's CPU time "
               "(robust to other load on the machine); ratio = cvxpy median / this median, same run")
    if result.compile_seconds is not None:
        out.append(f"compiled kernel ready in {result.compile_seconds:.1f} s before the loops (a first compile on "
                   "this machine, or a load from numba's on-disk cache)")
    by = {(r.scenario, r.controller, r.solver): r for r in result.loops}
    order = list(paper_table)
    combos = sorted({(r.scenario, r.controller) for r in result.loops},
                    key=lambda t: (order.index(t[0]) if t[0] in order else len(order), t[1]))
    for scen, ctrl in combos:
        rows = [r for r in result.loops if r.scenario == scen and r.controller == ctrl]
        ref = by.get((scen, ctrl, "cvxpy"))
        agents, proposed, cbfqp = paper_table.get(scen, (rows[0].agents, math.nan, math.nan))
        paper = cbfqp if ctrl == "cbfqp" else proposed
        out.append("")
        out.append(f"{scen} ({agents} agents), controller {ctrl}; paper Table I: {paper * 1e6:.0f} us per agent-step "
                   f"({'CBF-QP' if ctrl == 'cbfqp' else 'proposed method'})")
        out.append(f"  {'solver':<11} {'steps':>5} {'QP wall':>8} {'p90':>8} {'QP cpu':>8} {'ratio':>7} "
                   f"{'stp wall':>8} {'stp cpu':>8} {'ratio':>7} {'paper/x':>7}  statuses")
        for r in rows:
            def ratio(a: float, b: float) -> float:
                return a / b if math.isfinite(a) and b > 0 else math.nan
            q_ratio = ratio(ref.per_qp_cpu.median, r.per_qp_cpu.median) if ref else math.nan
            s_ratio = ratio(ref.per_agent_step_cpu.median, r.per_agent_step_cpu.median) if ref else math.nan
            st = ", ".join(f"{k} {v}" for k, v in sorted(r.statuses.items()))
            if r.hot_started:
                st += f" (hot-started {r.hot_started})"
            if r.recovered:
                st += f" (recovered {r.recovered})"
            out.append(f"  {r.solver:<11} {r.steps:>5} {_us(r.per_qp.median)} {_us(r.per_qp.p90)} {_us(r.per_qp_cpu.median)} "
                       f"{q_ratio:7.1f} {_us(r.per_agent_step.median)} {_us(r.per_agent_step_cpu.median)} {s_ratio:7.1f} "
                       f"{ratio(paper, r.per_agent_step.median):7.1f}  {st}")
    if result.scaling:
        out.append("")
        out.append("scaling: cbfqp + OSQP build on generated grids (fixed density: 1 agent per 0.36 m^2)")
        out.append(f"  {'N':>5} {'obstacles':>9} {'steps':>5} {'nbrs':>5} {'QP wall':>8} {'stp wall':>8} {'p90':>8} "
                   f"{'stp cpu':>8} {'cpu/N0':>6}")
        base = result.scaling[0].per_agent_step_cpu.median
        for r in result.scaling:
            out.append(f"  {r.agents:>5} {r.obstacles:>9} {r.steps:>5} {r.mean_neighbours:5.1f} {_us(r.per_qp.median)} "
                       f"{_us(r.per_agent_step.median)} {_us(r.per_agent_step.p90)} {_us(r.per_agent_step_cpu.median)} "
                       f"{r.per_agent_step_cpu.median / base:6.2f}")
    if result.throughput:
        out.append("")
        c = campaign
        out.append(f"campaign throughput: {c.controller}, {c.agents}-agent grids, {c.steps} steps, default properties, "
                   "no shrinking; scenarios per CPU minute")
        base = result.throughput[-1].per_minute
        for t in result.throughput:
            out.append(f"  {t.solver:<11} {t.scenarios:>3} scenarios {t.steps:>6} steps {t.cpu_seconds:8.1f} s cpu "
                       f"{t.per_minute:8.1f} per minute  x{t.per_minute / base:.2f}")
    return "\n".join(out)
