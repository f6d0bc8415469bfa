"""``differential.qp``: a local-QP implementation against the reference on single problems.

Two sources of problems: random local QPs (``falsify.search.strategies.qp``, the
corners of the input space) and closed-loop states -- the QP (3) instances
the reference met along the gated trajectories, where a disagreement
between two assemblies of the same problem shows even when the closed loop
looks fine.  A disagreement with the reference solver is settled by the
exact arbiter before anything is reported (the reference can be inexact
near a barrier).  :func:`diagnose_rows` names the constraint rows in which
two solutions of one problem differ.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

import reference
from reference.qp import LocalProblem

from .checks import CheckResult, Finding
from .containment import ContainedFault, ContainedSolver

__all__ = ["differential_qp", "diagnose_rows", "random_local_problems", "sample_problems"]


def _row_name(problem: LocalProblem, label: str) -> str:
    """``3d[1]`` -> ``3d[1] (agent 7)``: which neighbour or obstacle a row is about."""
    if label[:2] in ("3b", "3c", "3d", "3e", "3f", "3g") and "[" in label:
        k = int(label[3:-1])
        ids = problem.obstacle_ids if label[:2] in ("3b", "3c") else problem.neighbour_ids
        what = "obstacle" if label[:2] in ("3b", "3c") else "agent"
        if k < len(ids):
            return f"{label} ({what} {int(ids[k])})"
    return label


def diagnose_rows(problem: LocalProblem, candidate_z: np.ndarray | None, exact_z: np.ndarray | None,
                  tol: float = 1e-6) -> list[str]:
    """Constraint rows of QP (3) (``reference.qp.certificate.row_labels``) in
    which the candidate's solution differs from the exact one: the rows it
    violates, else the rows active in one solution and not the other."""
    from reference.qp.certificate import dense_qp

    if candidate_z is None or exact_z is None:
        return []
    qp = dense_qp(problem)
    zc, ze = np.asarray(candidate_z, dtype=float), np.asarray(exact_z, dtype=float)
    if zc.shape != (qp.A.shape[1],) or ze.shape != zc.shape or not np.all(np.isfinite(zc)):
        return []
    ac, ae = qp.A @ zc, qp.A @ ze
    scale = tol * (1 + np.maximum(np.abs(np.where(np.isfinite(qp.lower), qp.lower, 0)),
                                  np.abs(np.where(np.isfinite(qp.upper), qp.upper, 0))))
    violated = np.maximum(qp.lower - ac, ac - qp.upper) > scale
    if violated.any():
        return [_row_name(problem, qp.labels[r]) for r in np.flatnonzero(violated)]

    def active(az: np.ndarray) -> np.ndarray:
        return (np.abs(az - qp.lower) <= 1e3 * scale) | (np.abs(qp.upper - az) <= 1e3 * scale)

    differ = active(ac) != active(ae)
    return [_row_name(problem, qp.labels[r]) for r in np.flatnonzero(differ)]


def differential_qp(solver: str, problems: Sequence[LocalProblem], *, budget: int, seed: int, reference_solver: str,
                    tolerance: float, timeout: float, faults: list[Finding],
                    fault_finding: Callable[[Any, str], Finding], say: Callable[[str], None]) -> CheckResult:
    """Solve random local QPs and ``problems`` (closed-loop states) with the
    contained ``solver``; compare with ``reference_solver``, the exact
    arbiter and the certificate."""
    from reference.qp.certificate import certify

    say("differential.qp")
    if budget < 1:
        return CheckResult("differential.qp", (), (), (), "not run: --budget 0")
    want_solver = reference.make_solver(reference_solver)
    arbiter = reference.make_solver("daqp")
    try:
        contained = ContainedSolver(solver, timeout=timeout)
    except ContainedFault as exc:
        faults.append(fault_finding(exc.fault, "differential.qp"))
        return CheckResult("differential.qp", (), (), (), "the solver could not be started")
    findings: list[Finding] = []
    cases: list[str] = []
    arbitrated = [0]

    def check(problem: LocalProblem, case: str) -> None:
        cases.append(case)
        if len(findings) >= 10:
            return
        try:
            got = contained.solve(problem)
        except ContainedFault as exc:
            faults.append(fault_finding(exc.fault, case))
            return
        want = want_solver.solve(problem)
        if got.status.ok != want.status.ok or (want.status.ok and np.abs(got.u - want.u).max() > tolerance):
            exact = arbiter.solve(problem)
            agrees = exact.status.ok == got.status.ok and (
                not got.status.ok or float(np.abs(got.u - exact.u).max()) <= tolerance)
            # an optimum the independent certificate accepts is right whatever the references say -- if the
            # control the implementation returns is that optimum's (the certificate reads z, the loop u)
            if agrees or (got.status.ok and not exact.status.ok and got.z is not None
                          and float(np.abs(got.u - np.asarray(got.z)[:2]).max()) <= tolerance
                          and certify(problem, got).ok):
                arbitrated[0] += 1
                return
            want = exact if exact.status.ok else want
        details = {"problem": problem.to_json()}
        if got.status.ok != want.status.ok:
            findings.append(Finding("differential.qp", "status-mismatch", case,
                                    f"status {got.status.value} vs reference {want.status.value}", None, details))
            return
        if not want.status.ok:
            return  # neither is solved: both agents fall back (A13)
        gap = float(np.abs(got.u - want.u).max())
        if gap > tolerance:
            rows = diagnose_rows(problem, got.z, want.z)
            where = f"; rows that differ: {', '.join(rows)}" if rows else ""
            findings.append(Finding("differential.qp", "u-mismatch", case,
                                    f"u {got.u.tolist()} vs reference {want.u.tolist()} (|du| {gap:.3g}){where}", None,
                                    {**details, "rows": rows}))
            return
        if got.z is not None:
            cert = certify(problem, got)
            if not cert.ok:
                findings.append(Finding("differential.qp", "certificate", case,
                                        f"solution fails the certificate check ({cert})", None, details))

    try:
        for k, problem in enumerate(random_local_problems(10 * budget, seed)):
            check(problem, f"qp/{k + 1}")
        for k, problem in enumerate(problems):
            check(problem, f"closed-loop/{k + 1}")
    finally:
        contained.close()
    return CheckResult("differential.qp", tuple(cases), tuple(findings), (),
                       f"{10 * budget} random problems and {len(problems)} closed-loop states; {arbitrated[0]} "
                       "disagreements with the reference settled by the exact arbiter or the certificate in the implementation's favour")


def random_local_problems(count: int, seed: int) -> list[LocalProblem]:
    """``count`` local QPs drawn by ``falsify.search.strategies.qp.local_qp_problems``
    for ``seed``; the draw depends on the seed only, not on what the process
    has imported (:func:`falsify.search.seeded.without_local_constants`)."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hypothesis_seed

    from ..search.seeded import without_local_constants
    from ..search.strategies.qp import local_qp_problems

    drawn: list[LocalProblem] = []

    @settings(max_examples=count, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @hypothesis_seed(seed)
    @given(local_qp_problems())
    def collect(problem: LocalProblem) -> None:
        drawn.append(problem)

    with without_local_constants():
        collect()
    return drawn


def sample_problems(pool: Sequence[LocalProblem], count: int, seed: int) -> list[LocalProblem]:
    """``count`` problems of ``pool`` drawn without replacement (seeded), in pool order."""
    if len(pool) <= count:
        return list(pool)
    rng = np.random.default_rng(seed)
    keep = np.sort(rng.choice(len(pool), size=count, replace=False))
    return [pool[k] for k in keep]
