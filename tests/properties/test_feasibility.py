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
