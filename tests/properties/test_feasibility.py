import math

import pandas as pd
import pytest

from properties import Semantics, Status, check_feasibility

from .builders import scenario, still, trace


def _trace(rows):
    s = scenario([(0, 0, 0), (1, 0, 0)], goals=[(5, 5), (5, 6)])
    return trace(s, still(3, 2), qp=None if rows is None else pd.DataFrame(rows, columns=["step", "agent", "status", "fallback"]))


def test_not_applicable_without_qp_csv_or_rows():
    assert check_feasibility(_trace(None)).status is Status.NOT_APPLICABLE
    v = check_feasibility(_trace([]))
    assert v.status is Status.NOT_APPLICABLE and math.isnan(v.margin)


def test_all_optimal_holds():
    v = check_feasibility(_trace([(k, a, "optimal", 0) for k in range(3) for a in range(2)]))
    assert v.status is Status.HOLDS and v.margin == 1.0 and v.details["checked"] == 6


def test_first_failure_is_the_witness():
    rows = [(k, a, "optimal", 0) for k in range(3) for a in range(2)]
    rows[3] = (1, 1, "infeasible", 1)
    rows[5] = (2, 1, " Optimal ", 1)  # optimal status but the fallback input was applied
    v = check_feasibility(_trace(rows))
    assert v.status is Status.VIOLATED and v.margin == -2.0 and v.count == 2
    assert v.witness.step == 1 and v.witness.agents == (1,) and v.witness.semantics is Semantics.RECORD
    assert "infeasible" in v.message and v.witness.t == pytest.approx(0.1)
    assert v.details["statuses"] == {"optimal": 5, "infeasible": 1}


def _qp_trace(frame: pd.DataFrame):
    s = scenario([(0, 0, 0), (1, 0, 0)], goals=[(5, 5), (5, 6)])
    return trace(s, still(3, 2), qp=frame)


def test_the_not_applicable_verdicts_say_what_is_missing():
    for v, what in ((check_feasibility(_trace(None)), "no qp.csv"), (check_feasibility(_trace([])), "no rows")):
        assert v.status is Status.NOT_APPLICABLE and v.units == "count" and v.property_id == "feasibility"
        assert what in v.message


def test_a_non_optimal_status_fails_whatever_the_fallback_column_says():
    rows = [(0, 0, "optimal", 0), (0, 1, "optimal", ""), (1, 0, "infeasible", 0), (1, 1, "optimal", "n/a"),
            (2, 0, "optimal", 0), (2, 1, "optimal", 2)]
    v = check_feasibility(_trace(rows))
    # an empty or unreadable fallback cell is no fallback; a non-zero one is
    assert v.status is Status.VIOLATED and v.count == 2 and v.margin == -2.0
    assert v.witness.step == 1 and v.witness.agents == (0,) and "fallback" not in v.witness.note
    assert v.details == {"checked": 6, "statuses": {"optimal": 5, "infeasible": 1}, "steps_covered": 3, "steps": 3}


def test_a_fallback_is_named_in_the_note():
    v = check_feasibility(_trace([(0, 0, "optimal", 0), (2, 1, "optimal", 1)]))
    assert v.count == 1 and v.witness.step == 2 and "fallback input applied" in v.witness.note
    assert v.witness.t == pytest.approx(0.2)


def test_without_a_fallback_column_only_the_status_counts():
    frame = pd.DataFrame([(0, 0, "optimal"), (1, 1, "solver_error")], columns=["step", "agent", "status"])
    v = check_feasibility(_qp_trace(frame))
    assert v.count == 1 and v.witness.step == 1 and v.witness.agents == (1,) and "solver_error" in v.witness.note
    h = check_feasibility(_qp_trace(frame.iloc[:1]))
    assert h.status is Status.HOLDS and h.count == 0 and "all 1 QP solves optimal" in h.message


def test_unreadable_steps_and_agents_leave_the_witness_blank_and_times_stay_in_the_trace():
    frame = pd.DataFrame([("x", "y", "infeasible"), (0, 1, "infeasible"), (3, 0, "infeasible"), (4, 0, "infeasible")],
                         columns=["step", "agent", "status"])
    v = check_feasibility(_qp_trace(frame))
    assert v.count == 4 and v.details["steps_covered"] == 3
    first = v.witness  # the defect without a step sorts first
    assert first.step is None and first.agents == () and first.t is None and "agent ?" in first.note
    by_step = check_feasibility(_qp_trace(frame.iloc[1:]))
    assert by_step.witness.step == 0 and by_step.witness.t == 0.0  # step 0 is a sample: t_0 = 0
    # step 3 is the last sample (t = 0.3 s); step 4 is past the trace: no time
    assert check_feasibility(_qp_trace(frame.iloc[2:3])).witness.t == pytest.approx(0.3)
    assert check_feasibility(_qp_trace(frame.iloc[3:])).witness.t is None
