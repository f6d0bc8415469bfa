"""Theorem 1, feasibility: every local QP (3) solved to certified optimality.

Reads ``qp.csv`` (one row per solve: ``step, agent, status, ...``): a row
counts as a success only when ``status`` is ``optimal`` (A13: the solution
passed the certificate; a fallback input is recorded with another status or
``fallback = 1``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .defects import Defect, count_verdict
from .options import Options
from .verdict import Verdict

__all__ = ["check_feasibility"]


def check_feasibility(trace, options: Options | None = None) -> Verdict:
    """``feasibility``: every ``qp.csv`` row has status ``optimal`` (and no fallback).

    Returns
    -------
    Verdict
        Count-valued margin: +1 when every solve is optimal, else minus the
        number of failed solves; the witness is the first failure (step,
        agent, status).  NOT_APPLICABLE without ``qp.csv`` or with no rows.
    """
    pid = "feasibility"
    qp = trace.qp
    if qp is None:
        return Verdict.not_applicable(pid, "the trace has no qp.csv (no QP solves recorded)", "count")
    if len(qp) == 0:
        return Verdict.not_applicable(pid, "qp.csv has no rows", "count")
    status = qp["status"].astype(str).str.strip().str.lower()
    failed = (status != "optimal").to_numpy(dtype=bool).copy()
    fb = np.zeros(len(qp))
    if "fallback" in qp.columns:
        fb = pd.to_numeric(qp["fallback"], errors="coerce").fillna(0).to_numpy()
        failed |= fb != 0
    steps = pd.to_numeric(qp["step"], errors="coerce").to_numpy()
    agents = pd.to_numeric(qp["agent"], errors="coerce").to_numpy()
    t = np.asarray(trace.t, float)
    defects = []
    for r in np.flatnonzero(failed):
        k = int(steps[r]) if np.isfinite(steps[r]) else None
        a = (int(agents[r]),) if np.isfinite(agents[r]) else ()
        tk = float(t[k]) if k is not None and 0 <= k < len(t) else None
        defects.append(Defect(k, f"QP of agent {a[0] if a else '?'} not optimal (status {status.iloc[r]!r}"
                                 + (", fallback input applied)" if fb[r] != 0 else ")"),
                              agents=a, t=tk))
    counts = status.value_counts().to_dict()
    return count_verdict(pid, defects, int(len(qp)), f"all {len(qp)} QP solves optimal",
                         statuses={str(k): int(v) for k, v in counts.items()},
                         steps_covered=int(len(np.unique(steps[np.isfinite(steps)]))), steps=trace.n_steps)
