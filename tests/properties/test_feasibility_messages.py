"""feasibility: the exact messages of its NOT_APPLICABLE verdicts and of a failed solve,
with and without the fallback input, and the agent it names."""

from __future__ import annotations

import pandas as pd

from properties import Semantics, Status, check_feasibility

from .builders import scenario, still, trace


def qp_trace(rows):
    """Three agents near (300, -200) m, 4 periods of 1.25 s, the given qp.csv rows (None: no file)."""
    s = scenario([(300, -200, 0), (301, -200, 0), (302, -200, 0)], goals=[(310, -195), (311, -195), (312, -195)],
                 dt=1.25)
    qp = None if rows is None else pd.DataFrame(rows, columns=["step", "agent", "status", "fallback"])
    return trace(s, still(4, 3), qp=qp)


def optimal():
    return [(k, a, "optimal", 0) for k in range(4) for a in range(3)]


def test_no_qp_csv_is_not_applicable_and_says_so():
    v = check_feasibility(qp_trace(None))
    assert v.status is Status.NOT_APPLICABLE and v.units == "count"
    assert v.message == "the trace has no qp.csv (no QP solves recorded)"


def test_an_empty_qp_csv_is_not_applicable_and_says_so():
    v = check_feasibility(qp_trace([]))
    assert v.status is Status.NOT_APPLICABLE and v.units == "count"
    assert v.message == "qp.csv has no rows"


def test_a_failed_solve_names_its_agent_and_status():
    rows = optimal()
    rows[3 * 2 + 1] = (2, 1, "Infeasible", 0)
    rows[3 * 3 + 2] = (3, 2, "max_iter", 0)
    v = check_feasibility(qp_trace(rows))
    assert v.status is Status.VIOLATED and v.count == 2 and v.margin == -2.0
    assert v.message == "step 2: QP of agent 1 not optimal (status 'infeasible') (and 1 more)"
    w = v.witness
    assert (w.step, w.t, w.agents, w.semantics) == (2, 2.5, (1,), Semantics.RECORD)
    assert w.note == "QP of agent 1 not optimal (status 'infeasible')"


def test_an_optimal_solve_with_the_fallback_applied_says_so():
    rows = optimal()
    rows[3 * 3 + 2] = (3, 2, " Optimal ", 1)
    v = check_feasibility(qp_trace(rows))
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.message == "step 3: QP of agent 2 not optimal (status 'optimal', fallback input applied)"
    assert (v.witness.step, v.witness.t, v.witness.agents) == (3, 3.75, (2,))
