"""The optimized OSQP build of QP (3): the suite's default local-QP solver ``"osqp"``.

The matrices come from :mod:`reference.qp.osqp_assembly` (written from
``docs/formalization.md``, sharing no constraint code with the cvxpy
reference), assembled for all agents of a step at once on a padded, fixed
sparsity pattern.  Two ways of handing them to OSQP are implemented
(``OSQPBuildSettings.mode``):

``"per-agent"`` (default)
    One persistent OSQP workspace per agent (keyed by ``problem.agent``),
    each with its own padding, grown (and set up again) only when a problem
    does not fit; every step updates values only (``q``, ``l``, ``u``,
    ``A`` data) and warm-starts from the agent's previous solution.
``"block"``
    One block-diagonal OSQP problem holding every agent of the step, updated
    and warm-started the same way; blocks that fail the KKT check are solved
    again one by one.

In per-agent mode each step starts with exact solves that need no OSQP
(``hot_start=True``).  With the compiled kernel (``kernel="compiled"``,
:mod:`reference.qp.compiled`, the default) every agent's QP is re-solved on
the active set of its previous solution and, where that fails, solved by a
dual active-set method, all agents in one compiled loop; with
``kernel="numpy"`` only the re-solve on the previous active set is tried,
batched in NumPy (:mod:`reference.qp.hot_start`).  An answer is taken when
it passes the KKT check below; OSQP runs only for the agents neither
settles (``stats["hot_starts"]`` and ``stats["active_set"]`` count the
others; ``info["settled_by"]`` names the method).

Whatever OSQP's status says, a solution is OPTIMAL only if the KKT check of
:mod:`reference.qp.kkt` on the build's own matrices passes
(:data:`~reference.qp.osqp_settings.KKT_CHECK`).  A problem that fails it (OSQP at its iteration cap,
an inexact polish, a false infeasibility claim -- all of which happen near
barrier boundaries, where the exact multipliers grow like 1/B) is solved
again by the exact active-set method of the arbiter on the same padded
block (``recover_with="daqp"``); INFEASIBLE needs the exact emptiness
test of :mod:`reference.qp.reduced` (OSQP's approximate Farkas
certificates are recorded but prove nothing: with free alphas and
near-degenerate rows they exist for feasible QPs too).  ``info["recovered_by"]`` says which
problems were finished that way (``falsify bench`` counts them).
The recovery is :mod:`reference.qp.osqp_recovery`; the OSQP workspaces and
their statuses are :mod:`reference.qp.osqp_workspace`, the maps between an
agent's padded block and the step's :mod:`reference.qp.osqp_submap`.

Tolerances (measured against the exact arbiter, ``falsify bench`` and
``tests/reference/test_osqp_differential.py``): ADMM to
``eps_abs = eps_rel = 1e-5`` and then *polishing*, which solves the KKT
system of the guessed active set exactly; when polishing succeeds u agrees
with the exact solution to ~1e-12.  When it does not, the KKT check at
:data:`~reference.qp.osqp_settings.KKT_CHECK` decides; it bounds the error in u by roughly
``kappa * 1e-6`` where kappa is the conditioning of the active rows.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import scipy.sparse as sp

from .compiled.lazy import kernel
from .hot_start import active_signs, solve_on_active_set
from .kkt import kkt_residuals
from .osqp_assembly import Padding, QPBatch, assemble, pattern_for
from .osqp_recovery import RecoveryOutcome, recover
from .osqp_settings import OSQPBuildSettings
from .osqp_submap import SubMap, capped, submap, within
from .osqp_workspace import EXACT_INFO, Workspace, osqp_info, solve_status, solved
from .problem import LocalProblem, LocalSolution, SolveStatus
from .step_problems import alpha_bounded, problem_agents, problem_counts
from .step_solutions import StepSolutions

if TYPE_CHECKING:
    from .compiled.pipeline import PipelineResult

__all__ = ["OSQPBuildSolver"]


def _exact_solution(z: np.ndarray, duals: np.ndarray, objective: float, how: str, residuals: Sequence[float],
                    solve_time: float, mode: str) -> LocalSolution:
    """The OPTIMAL answer of a block an exact solve settled (``how``), with its KKT residuals (primal, dual,
    complementarity)."""
    r_p, r_d, r_c = residuals
    return LocalSolution(u=z[:2].copy(), status=SolveStatus.OPTIMAL, objective=objective, z=z, duals=duals,
                         solve_time=solve_time, info={**EXACT_INFO[how], "prim_res": r_p, "dual_res": r_d,
                                                      "comp_res": r_c, "kkt_passed": True, "mode": mode})


@dataclass(frozen=True, eq=False)
class _HotStart:
    """The exact solves of one step: which blocks they settled and how, their (z, y), the rows they held and
    the KKT residuals."""

    accepted: np.ndarray
    z: np.ndarray
    y: np.ndarray
    held: np.ndarray
    residuals: Any
    settled_by: tuple[str | None, ...]


@dataclass
class _AgentSlot:
    padding: Padding
    workspace: Workspace
    Px: np.ndarray


class OSQPBuildSolver:
    """QP (3) with OSQP on a fixed, padded sparsity pattern (solver name ``"osqp"``).

    Parameters
    ----------
    settings : OSQPBuildSettings, optional
    **changes
        Shorthand for fields of ``OSQPBuildSettings`` (e.g. ``mode="block"``).

    Notes
    -----
    The solver keeps state between calls (one workspace per agent and its
    last solution, for warm starts); use one instance per closed-loop run.
    ``solve_many(problems)`` is the vectorized path the simulator takes
    (``reference.qp.apply.solve_all``); ``solve(problem)`` solves one.
    """

    name = "osqp"

    def __init__(self, settings: OSQPBuildSettings | None = None, **changes: Any) -> None:
        base = settings or OSQPBuildSettings()
        self.settings = replace(base, **changes) if changes else base
        self._osqp_settings = self.settings.osqp_settings()
        self._agents: dict[int, _AgentSlot] = {}
        # each agent's last (z, y), padded like the current assembly: warm and hot starts
        self._last: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._assembly = Padding(0, 0, 0, False)
        self._maps: dict[tuple[Padding, Padding], SubMap] = {}
        self._block: dict[str, Any] | None = None
        self.stats = {"setups": 0, "updates": 0, "recoveries": 0, "hot_starts": 0, "active_set": 0}

    # -- public -----------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget every workspace and warm start."""
        self._agents.clear()
        self._last.clear()
        self._block = None

    def warm(self) -> None:
        """Compile the kernel this build uses (or load it from numba's on-disk cache) now, so that
        the first solve does not pay it; nothing to do with the NumPy kernel."""
        if self.settings.kernel == "compiled":
            from .compiled import warm

            warm()

    def solve(self, problem: LocalProblem) -> LocalSolution:
        """Solve one local QP (3) (see :meth:`solve_many`)."""
        return self.solve_many([problem])[0]

    def solve_many(self, problems: Sequence[LocalProblem]) -> Sequence[LocalSolution]:
        """Solve the local QPs of one step, assembled together.

        Parameters
        ----------
        problems : sequence of LocalProblem
            Usually one per agent (``problem.agent`` keys the workspace and
            the warm start); repeated agents are solved in order.

        Returns
        -------
        sequence of LocalSolution
            A :class:`~reference.qp.step_solutions.StepSolutions` when the
            compiled kernel settled every problem, else a list.
            ``z`` in ``VariableLayout`` order, ``objective`` =
            1/2 z^T Q z + F^T z (3a), ``duals`` in the order of the rows of
            ``docs/formalization.md`` -- (3b)-(3i), the box (3j), the alpha
            bounds (A7) when finite -- in OSQP's sign convention, ``info``
            with OSQP's status and
            iterations, whether polishing succeeded, and the KKT residuals.
        """
        if not problems:
            return []
        began = time.perf_counter()
        hot = None
        if self.settings.mode == "block":
            batch = self._assemble(problems)
            assembled = time.perf_counter()
            out = self._solve_block(problems, batch)
        else:
            if self.settings.hot_start and self.settings.kernel == "compiled":
                run = self._run_kernel(problems)
                if not run.unsettled:                      # the common case: nothing left for OSQP
                    return self._settled_by_kernel(problems, run, (time.perf_counter() - began) / len(problems))
                batch, hot = run.batch, self._hot_from_kernel(run)
            else:
                batch = self._assemble(problems)
                hot = self._hot_start(problems, batch) if self.settings.hot_start else None
            assembled = time.perf_counter()
            if hot is not None and hot.accepted.all():
                return self._settled(problems, batch, hot, (assembled - began) / len(problems))
            out = self._solve_agents(problems, batch, hot)
        z, y, infos, times, certs = out
        checked = time.perf_counter()
        if hot is None:
            res = kkt_residuals(batch, z, y)
        else:                              # only ADMM's answers still need the check
            todo = np.flatnonzero(~hot.accepted)
            res = hot.residuals
            if todo.size:
                res = res.updated(todo, kkt_residuals(batch.take(todo), z[todo], y[todo]))
        passed = res.passed(self.settings.kkt)
        held = np.zeros(batch.l.shape, np.int8) if hot is None else hot.held.copy()
        if self.settings.recover and not passed.all():
            self._recover_failed(problems, batch, z, y, infos, times, passed, held)
            res = kkt_residuals(batch, z, y, held=held)   # the info reports the residuals of the accepted answers
        finite = np.isfinite(z).all(axis=1)
        if self.settings.mode == "per-agent":
            for k in np.flatnonzero(finite & np.isfinite(y).all(axis=1)):
                self._last[problems[k].agent] = (z[k], y[k])
        shared = (assembled - began + time.perf_counter() - checked) / len(problems)
        return self._solutions(batch, z, y, res, passed, finite, infos, certs, (times + shared).tolist())

    def _recover_failed(self, problems: Sequence[LocalProblem], batch: QPBatch, z: np.ndarray, y: np.ndarray,
                        infos: list[dict[str, Any]], times: np.ndarray, passed: np.ndarray, held: np.ndarray) -> None:
        """Solve the blocks that failed the KKT check again (:func:`~reference.qp.osqp_recovery.recover`).

        Updates ``z``, ``y``, ``infos``, ``times``, ``passed`` and ``held`` in place.
        """
        for k in np.flatnonzero(~passed):
            t0 = time.perf_counter()
            found = recover(batch, k, z[k], y[k], problems[k], self.settings)
            times[k] += time.perf_counter() - t0
            self.stats["recoveries"] += 1
            if found.outcome is RecoveryOutcome.INFEASIBLE:
                infos[k]["recovered"] = True
                infos[k]["recovered_by"] = "reduced"
                infos[k]["infeasible"] = True       # the exact emptiness test
                continue
            infos[k]["recovered"] = found.outcome is RecoveryOutcome.FOUND
            if found.outcome is RecoveryOutcome.FOUND:
                z[k], y[k], how, rows = found.z, found.y, found.how, found.held
                infos[k]["recovered_by"] = how
                passed[k] = True
                if rows is not None:
                    held[k] = rows

    def _solutions(self, batch: QPBatch, z: np.ndarray, y: np.ndarray, res: Any, passed: np.ndarray,
                   finite: np.ndarray, infos: list[dict[str, Any]], certs: list[np.ndarray | None],
                   solve_times: list[float]) -> list[LocalSolution]:
        """The LocalSolutions of a step from the padded answers and their KKT residuals (``solve_many``'s result)."""
        objective = batch.objective(z).tolist()
        zs, duals = batch.spec_all(z, y)
        residuals = zip(res.primal.tolist(), res.dual.tolist(), res.complementarity.tolist())
        solutions = []
        for k, (ok, usable, (r_p, r_d, r_c)) in enumerate(zip(passed.tolist(), finite.tolist(), residuals)):
            status = solve_status(batch, k, ok, infos[k], certs[k])
            info = {**infos[k], "prim_res": r_p, "dual_res": r_d, "comp_res": r_c, "kkt_passed": ok,
                    "mode": self.settings.mode}
            if usable and status in (SolveStatus.OPTIMAL, SolveStatus.INACCURATE, SolveStatus.MAX_ITER):
                solutions.append(LocalSolution(u=zs[k][:2].copy(), status=status, objective=objective[k], z=zs[k],
                                               duals=duals[k], solve_time=solve_times[k], info=info))
            else:
                solutions.append(LocalSolution(u=np.full(2, np.nan), status=status, solve_time=solve_times[k],
                                               info=info))
        return solutions

    def _settled(self, problems: Sequence[LocalProblem], batch: QPBatch, hot: "_HotStart",
                 shared: float) -> list[LocalSolution]:
        """The solutions of a step whose every block the NumPy hot start settled (``solve_many``'s result)."""
        if self.settings.mode == "per-agent":
            for k, problem in enumerate(problems):
                self._last[problem.agent] = (hot.z[k], hot.y[k])
        objective = batch.objective(hot.z).tolist()
        zs, duals = batch.spec_all(hot.z, hot.y)
        res = hot.residuals
        residuals = zip(res.primal.tolist(), res.dual.tolist(), res.complementarity.tolist())
        return [_exact_solution(z, d, f, how, r, shared, self.settings.mode)
                for z, d, f, how, r in zip(zs, duals, objective, hot.settled_by, residuals)]

    def _settled_by_kernel(self, problems: Sequence[LocalProblem], run: "PipelineResult",
                           shared: float) -> StepSolutions:
        """The solutions of a step whose every block the compiled kernel settled (``solve_many``'s result)."""
        for agent, z, y in zip(problem_agents(problems), run.z, run.y):
            self._last[agent] = (z, y)
        notes = tuple(EXACT_INFO[how] for how in self._count_settled(run.settled))
        return run.solutions(shared, notes, MappingProxyType({"kkt_passed": True, "mode": self.settings.mode}))

    # -- assembly ---------------------------------------------------------------------------

    def _fit(self, problems: Sequence[LocalProblem]) -> Padding:
        """The assembly's padding, grown (and the stored solutions re-padded) until every problem fits."""
        m, n, c = problem_counts(problems).max(axis=0).tolist()
        bounded = alpha_bounded(problems)
        if not self._assembly.fits(m, n, c, bounded):
            old, self._assembly = self._assembly, self._assembly.grown(m, n, c, bounded)
            self._repad_last(old)
        return self._assembly

    def _assemble(self, problems: Sequence[LocalProblem]) -> QPBatch:
        padding = self._fit(problems)
        if self.settings.kernel == "compiled":
            from .compiled.assembly import assemble_compiled

            return assemble_compiled(problems, padding)
        return assemble(problems, padding)

    def _repad_last(self, old: Padding) -> None:
        """Carry the stored solutions over from padding ``old`` to the grown assembly."""
        if not self._last:
            return
        new = pattern_for(self._assembly)
        smap = self._submap(self._assembly, old)
        for agent, (z_old, y_old) in self._last.items():
            z, y = np.zeros(new.nz), np.zeros(new.n_con)
            z[smap.var], y[smap.con] = z_old, y_old
            self._last[agent] = (z, y)

    def _submap(self, big: Padding, small: Padding) -> SubMap:
        key = (big, small)
        found = self._maps.get(key)
        if found is None:
            found = self._maps[key] = submap(pattern_for(big), pattern_for(small))
        return found

    # -- per-agent mode ---------------------------------------------------------------------

    def _previous(self, problems: Sequence[LocalProblem], n_con: int) -> tuple[np.ndarray, np.ndarray]:
        """Each problem's previous multipliers on the current padding (zeros where none), and which have them."""
        y_last = np.zeros((len(problems), n_con))
        known = np.zeros(len(problems), bool)
        for k, agent in enumerate(problem_agents(problems)):
            entry = self._last.get(agent)
            if entry is not None:
                y_last[k] = entry[1]
                known[k] = True
        return y_last, known

    def _run_kernel(self, problems: Sequence[LocalProblem]) -> "PipelineResult":
        """The compiled kernel on a step: assembly, hot start, dual active set, KKT check (one call)."""
        padding = self._fit(problems)
        y_last, known = self._previous(problems, pattern_for(padding).n_con)
        return kernel().solve_problems(problems, padding, y_last, known, self.settings.kkt)

    def _hot_from_kernel(self, run: "PipelineResult") -> "_HotStart":
        """The kernel's answers as the exact solves of a step it did not settle in full."""
        step = run.step
        accepted = step.accepted
        return _HotStart(accepted=accepted, z=step.z, y=step.y,
                         held=np.where(accepted[:, None], step.held, 0).astype(np.int8), residuals=step.residuals,
                         settled_by=self._count_settled(step.settled))

    def _count_settled(self, settled: np.ndarray) -> tuple[str | None, ...]:
        """The method that settled each block (``info["settled_by"]``), counted in ``stats``."""
        by = kernel().SETTLED_BY
        names = tuple(by[s] for s in settled.tolist())
        self.stats["hot_starts"] += names.count("hot-start")
        self.stats["active_set"] += names.count("active-set")
        return names

    def _hot_start(self, problems: Sequence[LocalProblem], batch: QPBatch) -> "_HotStart | None":
        """The blocks the NumPy hot start settles (None: no agent has a previous answer)."""
        y_last, known = self._previous(problems, batch.pattern.n_con)
        if not known.any():
            return None
        z, y, held = solve_on_active_set(batch, active_signs(y_last))
        residuals = kkt_residuals(batch, z, y, held=held)
        accepted = known & residuals.passed(self.settings.kkt)
        settled_by = tuple("hot-start" if a else None for a in accepted)
        self.stats["hot_starts"] += sum(accepted.tolist())
        held = np.where(accepted[:, None], held, 0).astype(np.int8)
        return _HotStart(accepted=accepted, z=z, y=y, held=held, residuals=residuals, settled_by=settled_by)

    def _solve_agents(self, problems: Sequence[LocalProblem], batch: QPBatch, hot: "_HotStart | None"):
        K = batch.size
        big = batch.pattern
        times = np.zeros(K)
        certs: list[np.ndarray | None] = [None] * K
        if hot is None:
            z, y = np.zeros((K, big.nz)), np.zeros((K, big.n_con))
            todo = range(K)
        else:
            z, y = hot.z.copy(), hot.y.copy()
            todo = np.flatnonzero(~hot.accepted)
        infos: list[dict[str, Any]] = [EXACT_INFO[how] for how in hot.settled_by] if hot is not None else [{}] * K
        for k in todo:
            problem = problems[k]
            t0 = time.perf_counter()
            mm, nn, cc = batch.counts[k]
            slot = self._agents.get(problem.agent)
            bounded = big.padding.alpha_bounds
            if slot is None or not within(slot.padding, big.padding) or not slot.padding.fits(mm, nn, cc, bounded):
                base = slot.padding if slot is not None else Padding(0, 0, 0, False)
                slot = self._setup_agent(problem.agent, capped(base.grown(mm, nn, cc, bounded), big.padding), batch, k)
                fresh = True
            else:
                fresh = False
            smap = self._submap(big.padding, slot.padding)
            if not fresh:
                Px = batch.P[k, smap.var]
                new_P = None if np.array_equal(Px, slot.Px) else Px
                if new_P is not None:
                    slot.Px = Px
                slot.workspace.update(batch.q[k, smap.var], batch.l[k, smap.con], batch.u[k, smap.con],
                                      batch.A[k, smap.nnz], new_P)
                last = self._last.get(problem.agent)
                if last is not None:
                    slot.workspace.warm_start(last[0][smap.var], last[1][smap.con])
                self.stats["updates"] += 1
            x, yy, info, cert = slot.workspace.solve()
            z[k, smap.var] = x
            y[k, smap.con] = yy
            if cert is not None:
                full = np.zeros(big.n_con)
                full[smap.con] = cert
                certs[k] = full
            infos[k] = osqp_info(info, fresh)
            times[k] = time.perf_counter() - t0
        return z, y, infos, times, certs

    def _setup_agent(self, agent: int, padding: Padding, batch: QPBatch, k: int) -> _AgentSlot:
        small = pattern_for(padding)
        smap = self._submap(batch.pattern.padding, padding)
        Px = batch.P[k, smap.var]
        ws = Workspace(small.P_matrix(Px), batch.q[k, smap.var], small.A_matrix(batch.A[k, smap.nnz]),
                        batch.l[k, smap.con], batch.u[k, smap.con], self._osqp_settings)
        slot = _AgentSlot(padding=padding, workspace=ws, Px=Px)
        self._agents[agent] = slot
        self.stats["setups"] += 1
        return slot

    # -- block-diagonal mode ----------------------------------------------------------------

    def _solve_block(self, problems: Sequence[LocalProblem], batch: QPBatch):
        K = batch.size
        pat = batch.pattern
        t0 = time.perf_counter()
        agents = tuple(p.agent for p in problems)
        key = (agents, pat.padding)
        Px = batch.P.ravel()
        st = self._block
        fresh = st is None or st["key"] != key
        if fresh:
            p_idx, p_ptr, a_idx, a_ptr = pat.block_diagonal(K)
            nz, nc = K * pat.nz, K * pat.n_con
            P = sp.csc_matrix((Px, p_idx, p_ptr), shape=(nz, nz))
            A = sp.csc_matrix((batch.A.ravel(), a_idx, a_ptr), shape=(nc, nz))
            ws = Workspace(P, batch.q.ravel(), A, batch.l.ravel(), batch.u.ravel(), self._osqp_settings)
            st = self._block = {"key": key, "ws": ws, "Px": Px}
            self.stats["setups"] += 1
        else:
            new_P = None if np.array_equal(Px, st["Px"]) else Px
            if new_P is not None:
                st["Px"] = Px
            st["ws"].update(batch.q.ravel(), batch.l.ravel(), batch.u.ravel(), batch.A.ravel(), new_P)
            st["ws"].warm_start(st["x"], st["y"])
            self.stats["updates"] += 1
        x, yy, info, cert = st["ws"].solve()
        st["x"], st["y"] = x, yy
        z = x.reshape(K, pat.nz).copy()
        y = yy.reshape(K, pat.n_con).copy()
        base = osqp_info(info, fresh)
        infos = [dict(base) for _ in range(K)]
        certs: list[np.ndarray | None] = [None] * K
        if cert is not None:
            c2 = cert.reshape(K, pat.n_con)
            certs = [c2[k].copy() for k in range(K)]
        times = np.full(K, (time.perf_counter() - t0) / K)
        if not solved(info):
            # One block can spoil the whole problem: solve each block alone.
            for k in range(K):
                t1 = time.perf_counter()
                bz, by, binfo, bcert = self._solve_single(batch, k, self._osqp_settings)
                z[k], y[k], infos[k], certs[k] = bz, by, binfo, bcert
                times[k] += time.perf_counter() - t1
        return z, y, infos, times, certs

    # -- single-block solves --------------------------------------------------------------

    def _solve_single(self, batch: QPBatch, k: int, settings: dict[str, Any]):
        x, yy, info, cert = Workspace.for_block(batch, k, settings).solve()
        return x, yy, osqp_info(info, True), cert
