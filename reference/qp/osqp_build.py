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

Tolerances (measured against the exact arbiter, ``falsify bench`` and
``tests/reference/test_osqp_differential.py``): ADMM to
``eps_abs = eps_rel = 1e-5`` and then *polishing*, which solves the KKT
system of the guessed active set exactly; when polishing succeeds u agrees
with the exact solution to ~1e-12.  When it does not, the KKT check at
:data:`~reference.qp.osqp_settings.KKT_CHECK` decides; it bounds the error in u by roughly
``kappa * 1e-6`` where kappa is the conditioning of the active rows.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any, Sequence

import numpy as np
import scipy.sparse as sp

from .hot_start import active_signs, solve_on_active_set
from .kkt import farkas_certificate_ok, kkt_residuals
from .osqp_assembly import BlockPattern, Padding, QPBatch, assemble, pattern_for
from .osqp_settings import OSQPBuildSettings
from .problem import LocalProblem, LocalSolution, SolveStatus

__all__ = ["OSQPBuildSolver"]

_OSQP_INFTY = 1e30


# ---------------------------------------------------------------------------------------------
# A thin, fast handle on one OSQP workspace.


class _Workspace:
    """One OSQP problem, set up once and then updated in place.

    Uses the extension object behind ``osqp.OSQP`` directly for the hot-path
    calls (``update_data_vec``, ``update_data_mat``, ``solve``), which avoids
    the Python wrapper's per-call bookkeeping, and falls back to the public
    methods when that object is not there.
    """

    __slots__ = ("wrapper", "raw", "n", "m")

    def __init__(self, P: sp.csc_matrix, q: np.ndarray, A: sp.csc_matrix, l: np.ndarray, u: np.ndarray,
                 settings: dict[str, Any]) -> None:
        import osqp

        self.wrapper = osqp.OSQP()
        self.wrapper.setup(P, q, A, l, u, **settings)
        raw = getattr(self.wrapper, "_solver", None)
        self.raw = raw if all(hasattr(raw, a) for a in ("update_data_vec", "update_data_mat", "solve", "solution", "info")) else None
        self.n, self.m = A.shape[1], A.shape[0]

    def update(self, q: np.ndarray, l: np.ndarray, u: np.ndarray, Ax: np.ndarray, Px: np.ndarray | None) -> None:
        if self.raw is None:
            kwargs: dict[str, Any] = {"q": q, "l": l, "u": u, "Ax": Ax}
            if Px is not None:
                kwargs["Px"] = Px
            self.wrapper.update(**kwargs)
            return
        self.raw.update_data_vec(q=q, l=np.maximum(l, -_OSQP_INFTY), u=np.minimum(u, _OSQP_INFTY))
        self.raw.update_data_mat(P_x=Px, P_i=None, A_x=Ax, A_i=None)

    def warm_start(self, x: np.ndarray, y: np.ndarray) -> None:
        if self.raw is None:
            self.wrapper.warm_start(x=x, y=y)
        else:
            self.raw.warm_start(x, y)

    def solve(self) -> tuple[np.ndarray, np.ndarray, Any, np.ndarray | None]:
        """(x, y, info, prim_inf_cert) after one solve (arrays copied)."""
        if self.raw is None:
            r = self.wrapper.solve(raise_error=False)
            return np.array(r.x), np.array(r.y), r.info, np.array(r.prim_inf_cert)
        self.raw.solve()
        sol = self.raw.solution
        info = self.raw.info
        cert = np.array(sol.prim_inf_cert) if info.status_val in (3, 4) else None
        return np.array(sol.x), np.array(sol.y), info, cert


# OSQP status values (osqp.SolverStatus).
_SOLVED, _SOLVED_INACCURATE, _PRIMAL_INF, _PRIMAL_INF_INACC = 1, 2, 3, 4
_DUAL_INF, _DUAL_INF_INACC, _MAX_ITER, _TIME_LIMIT = 5, 6, 7, 8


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
    workspace: _Workspace
    Px: np.ndarray


@dataclass(frozen=True)
class _SubMap:
    """Where the entries of a smaller padded block sit in a larger one."""

    var: np.ndarray
    con: np.ndarray
    nnz: np.ndarray


def _submap(big: BlockPattern, small: BlockPattern) -> _SubMap:
    """Index maps from ``small``'s padded block into ``big``'s (same block order)."""
    bp, sp_ = big.padding, small.padding
    offsets_big = np.cumsum([2, bp.obstacles, bp.obstacles, bp.neighbours, bp.neighbours, bp.connected, bp.connected])
    sizes_small = [sp_.obstacles, sp_.obstacles, sp_.neighbours, sp_.neighbours, sp_.connected, sp_.connected]
    alpha = np.concatenate([offsets_big[i] + np.arange(k) for i, k in enumerate(sizes_small)]).astype(int)
    var = np.r_[0, 1, alpha, big.nz - 2, big.nz - 1].astype(int)
    rows = var[2:] - 2                      # CBF/CLF row r <-> alpha / delta column r + 2
    con = np.r_[rows, big.n_rows, big.n_rows + 1].astype(int)
    if sp_.alpha_bounds:
        con = np.r_[con, big.n_rows + 2 + (alpha - 2)].astype(int)
    # Entry (row, col) of small -> position of (con[row], var[col]) in big's CSC data.
    key_big = big.col_of * big.n_con + big.row_of
    order = np.argsort(key_big)
    key_small = var[small.col_of] * big.n_con + con[small.row_of]
    nnz = order[np.searchsorted(key_big, key_small, sorter=order)]
    assert np.array_equal(key_big[nnz], key_small)
    return _SubMap(var=var, con=con, nnz=nnz)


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
        self._maps: dict[tuple[Padding, Padding], _SubMap] = {}
        self._block: dict[str, Any] | None = None
        self.stats = {"setups": 0, "updates": 0, "recoveries": 0, "hot_starts": 0, "active_set": 0}

    # -- public -----------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget every workspace and warm start."""
        self._agents.clear()
        self._last.clear()
        self._block = None

    def solve(self, problem: LocalProblem) -> LocalSolution:
        """Solve one local QP (3) (see :meth:`solve_many`)."""
        return self.solve_many([problem])[0]

    def solve_many(self, problems: Sequence[LocalProblem]) -> list[LocalSolution]:
        """Solve the local QPs of one step, assembled together.

        Parameters
        ----------
        problems : sequence of LocalProblem
            Usually one per agent (``problem.agent`` keys the workspace and
            the warm start); repeated agents are solved in order.

        Returns
        -------
        list of LocalSolution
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
        batch = self._assemble(problems)
        hot = None
        if self.settings.mode == "block":
            assembled = time.perf_counter()
            out = self._solve_block(problems, batch)
        else:
            hot = self._hot_start(problems, batch) if self.settings.hot_start else None
            assembled = time.perf_counter()
            if hot is not None and hot.accepted.all():     # the common case: nothing left for OSQP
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
        passed_before_recovery = passed.copy()
        held = np.zeros(batch.l.shape, np.int8) if hot is None else hot.held.copy()
        if self.settings.recover:
            for k in np.flatnonzero(~passed):
                t0 = time.perf_counter()
                found = self._recover(batch, k, z[k], y[k], problems[k])
                times[k] += time.perf_counter() - t0
                self.stats["recoveries"] += 1
                if isinstance(found, str):
                    infos[k]["recovered"] = True
                    infos[k]["recovered_by"] = "reduced"
                    infos[k]["infeasible"] = True       # the exact emptiness test
                    continue
                infos[k]["recovered"] = found is not None
                if found is not None:
                    z[k], y[k], how, rows = found
                    infos[k]["recovered_by"] = how
                    passed[k] = True
                    if rows is not None:
                        held[k] = rows
            if (~passed_before_recovery).any():   # the info reports the residuals of the accepted answers
                res = kkt_residuals(batch, z, y, held=held)
        finite = np.isfinite(z).all(axis=1)
        if self.settings.mode == "per-agent":
            for k in np.flatnonzero(finite & np.isfinite(y).all(axis=1)):
                self._last[problems[k].agent] = (z[k], y[k])
        shared = (assembled - began + time.perf_counter() - checked) / len(problems)
        objective = batch.objective(z).tolist()
        zs, duals = batch.spec_all(z, y)
        solve_times = (times + shared).tolist()
        residuals = zip(res.primal.tolist(), res.dual.tolist(), res.complementarity.tolist())
        solutions = []
        for k, (ok, usable, (r_p, r_d, r_c)) in enumerate(zip(passed.tolist(), finite.tolist(), residuals)):
            status = self._status(batch, k, ok, infos[k], certs[k])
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
        """The solutions of a step whose every block the exact solves settled (``solve_many``'s result)."""
        if self.settings.mode == "per-agent":
            for k, problem in enumerate(problems):
                self._last[problem.agent] = (hot.z[k], hot.y[k])
        objective = batch.objective(hot.z).tolist()
        zs, duals = batch.spec_all(hot.z, hot.y)
        res = hot.residuals
        residuals = zip(res.primal.tolist(), res.dual.tolist(), res.complementarity.tolist())
        return [LocalSolution(u=z[:2].copy(), status=SolveStatus.OPTIMAL, objective=f, z=z, duals=d,
                              solve_time=shared, info={**_EXACT_INFO[how], "prim_res": r_p, "dual_res": r_d,
                                                       "comp_res": r_c, "kkt_passed": True,
                                                       "mode": self.settings.mode})
                for z, d, f, how, (r_p, r_d, r_c) in zip(zs, duals, objective, hot.settled_by, residuals)]

    # -- assembly ---------------------------------------------------------------------------

    def _assemble(self, problems: Sequence[LocalProblem]) -> QPBatch:
        m = max(p.n_obstacles for p in problems)
        n = max(p.n_neighbours for p in problems)
        c = max(p.n_connected for p in problems)
        bounded = any(math.isfinite(p.params.alpha_min) or math.isfinite(p.params.alpha_max) for p in problems)
        if not self._assembly.fits(m, n, c, bounded):
            old, self._assembly = self._assembly, self._assembly.grown(m, n, c, bounded)
            self._repad_last(old)
        if self.settings.kernel == "compiled":
            from .compiled.assembly import assemble_compiled

            return assemble_compiled(problems, self._assembly)
        return assemble(problems, self._assembly)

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

    def _submap(self, big: Padding, small: Padding) -> _SubMap:
        key = (big, small)
        found = self._maps.get(key)
        if found is None:
            found = self._maps[key] = _submap(pattern_for(big), pattern_for(small))
        return found

    # -- per-agent mode ---------------------------------------------------------------------

    def _hot_start(self, problems: Sequence[LocalProblem], batch: QPBatch) -> "_HotStart | None":
        """The blocks solved exactly without OSQP (``kernel``; None: none was tried)."""
        last = [self._last.get(problem.agent) for problem in problems]
        known = np.array([entry is not None for entry in last])
        if not known.any() and self.settings.kernel == "numpy":
            return None
        y_last = np.zeros((batch.size, batch.pattern.n_con))
        if known.any():
            y_last[known] = [entry[1] for entry in last if entry is not None]
        signs = active_signs(y_last)
        if self.settings.kernel == "compiled":
            from .compiled.step import Settled, solve_step

            step = solve_step(batch, signs, known, self.settings.kkt)
            z, y, held, residuals, accepted = step.z, step.y, step.held, step.residuals, step.accepted
            names = {Settled.HOT_START: "hot-start", Settled.ACTIVE_SET: "active-set"}
            settled_by = tuple(names.get(int(s)) for s in step.settled)
            self.stats["active_set"] += int((step.settled == Settled.ACTIVE_SET).sum())
        else:
            z, y, held = solve_on_active_set(batch, signs)
            residuals = kkt_residuals(batch, z, y, held=held)
            accepted = known & residuals.passed(self.settings.kkt)
            settled_by = tuple("hot-start" if a else None for a in accepted)
        self.stats["hot_starts"] += sum(1 for s in settled_by if s == "hot-start")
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
        infos: list[dict[str, Any]] = [_EXACT_INFO[how] for how in hot.settled_by] if hot is not None else [{}] * K
        for k in todo:
            problem = problems[k]
            t0 = time.perf_counter()
            mm, nn, cc = batch.counts[k]
            slot = self._agents.get(problem.agent)
            bounded = big.padding.alpha_bounds
            if slot is None or not _within(slot.padding, big.padding) or not slot.padding.fits(mm, nn, cc, bounded):
                base = slot.padding if slot is not None else Padding(0, 0, 0, False)
                slot = self._setup_agent(problem.agent, _cap(base.grown(mm, nn, cc, bounded), big.padding), batch, k)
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
            infos[k] = _info(info, fresh)
            times[k] = time.perf_counter() - t0
        return z, y, infos, times, certs

    def _setup_agent(self, agent: int, padding: Padding, batch: QPBatch, k: int) -> _AgentSlot:
        small = pattern_for(padding)
        smap = self._submap(batch.pattern.padding, padding)
        Px = batch.P[k, smap.var]
        ws = _Workspace(small.P_matrix(Px), batch.q[k, smap.var], small.A_matrix(batch.A[k, smap.nnz]),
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
            ws = _Workspace(P, batch.q.ravel(), A, batch.l.ravel(), batch.u.ravel(), self._osqp_settings)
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
        base = _info(info, fresh)
        infos = [dict(base) for _ in range(K)]
        certs: list[np.ndarray | None] = [None] * K
        if cert is not None:
            c2 = cert.reshape(K, pat.n_con)
            certs = [c2[k].copy() for k in range(K)]
        times = np.full(K, (time.perf_counter() - t0) / K)
        if info.status_val not in (_SOLVED, _SOLVED_INACCURATE):
            # One block can spoil the whole problem: solve each block alone.
            for k in range(K):
                t1 = time.perf_counter()
                bz, by, binfo, bcert = self._solve_single(batch, k, self._osqp_settings)
                z[k], y[k], infos[k], certs[k] = bz, by, binfo, bcert
                times[k] += time.perf_counter() - t1
        return z, y, infos, times, certs

    # -- single-block solves (recovery) -----------------------------------------------------

    def _solve_single(self, batch: QPBatch, k: int, settings: dict[str, Any]):
        pat = batch.pattern
        ws = _Workspace(pat.P_matrix(batch.P[k]), batch.q[k], pat.A_matrix(batch.A[k]), batch.l[k], batch.u[k], settings)
        x, yy, info, cert = ws.solve()
        return x, yy, _info(info, True), cert

    def _recover(self, batch: QPBatch, k: int, z0: np.ndarray, y0: np.ndarray, problem: LocalProblem):
        """An answer for block ``k`` (``problem``) that passes the KKT check, or None.

        First the exact re-solve on the active set of ADMM's answer
        (:mod:`reference.qp.hot_start`; ``"active-set"``); then
        ``recover_with="daqp"`` (default): the exact active-set method of the
        arbiter on the same padded block, at DAQP's default and at a tiny
        ``zero_tol`` (see :mod:`reference.qp.arbiter`), the exact emptiness
        test (returns ``"infeasible"``), and last the arbiter itself on the
        unpadded problem (``"arbiter"``: where several hard rows (B = 0) meet
        at a vertex, the multipliers are not unique and the padded block's
        can grow to ~1e30, failing the check on rounding); ``"osqp"``: OSQP
        again, warm-started, at ``recover_eps``.  A candidate that misses the
        check by rounding (multipliers ~1/B near a barrier boundary) is
        re-solved once on its own active set.
        """
        one = batch.take(slice(k, k + 1))

        def passes(z: np.ndarray, y: np.ndarray, held: np.ndarray | None = None) -> bool:
            return bool(kkt_residuals(one, z[None], y[None], held=held).passed(self.settings.kkt)[0])

        def resolved(y: np.ndarray, how: str):
            """The exact re-solve on ``y``'s active set, if it passes."""
            zp, yp, held = solve_on_active_set(one, active_signs(y[None]))
            return (zp[0], yp[0], how, held[0]) if passes(zp[0], yp[0], held) else None

        def accept(z: np.ndarray, y: np.ndarray, how: str):
            return (z, y, how, None) if passes(z, y) else resolved(y, f"{how}+active-set")

        if np.isfinite(y0).all() and (answer := resolved(y0, "active-set")) is not None:
            return answer
        if self.settings.recover_with == "daqp":
            from .arbiter import daqp_block, reduced_block

            for zero_tol in (1e-11, 1e-16):
                found = daqp_block(batch, k, zero_tol=zero_tol)
                if found is not None and (answer := accept(found[0], found[1], "daqp")) is not None:
                    return answer
            for hard_ratio in (0.0, 1e-9):
                red = reduced_block(batch, k, hard_ratio)
                if red == "infeasible":
                    if hard_ratio == 0.0:        # with hard_ratio > 0 emptiness is an artefact
                        return "infeasible"
                    continue
                if red is not None and (answer := accept(red[0], red[1], "reduced")) is not None:
                    return answer
            from .arbiter import DAQPArbiter

            exact = DAQPArbiter().solve(problem)      # accepted by its own, stricter, check
            if exact.status is SolveStatus.OPTIMAL:
                return batch.padded_z(k, exact.z), batch.padded_duals(k, exact.duals), "arbiter", None
            return None
        pat = batch.pattern
        ws = _Workspace(pat.P_matrix(batch.P[k]), batch.q[k], pat.A_matrix(batch.A[k]), batch.l[k], batch.u[k],
                        self.settings.recovery_settings())
        if np.isfinite(z0).all() and np.isfinite(y0).all() and np.abs(z0).max(initial=0) < 1e8:
            ws.warm_start(z0, y0)
        x, yy, _info_, _cert = ws.solve()
        return accept(x, yy, "osqp")

    # -- status -----------------------------------------------------------------------------

    def _status(self, batch: QPBatch, k: int, passed: bool, info: dict[str, Any], cert: np.ndarray | None) -> SolveStatus:
        if passed:
            return SolveStatus.OPTIMAL
        if info.get("infeasible"):
            return SolveStatus.INFEASIBLE
        code = info.get("osqp_status_val")
        if code in (_PRIMAL_INF, _PRIMAL_INF_INACC):
            # An approximate Farkas certificate proves nothing here (the alphas
            # are unbounded; near-degenerate rows give ones for feasible QPs):
            # INFEASIBLE comes only from the exact test of the recovery.
            info["farkas_certificate_ok"] = bool(cert is not None and farkas_certificate_ok(batch, k, cert))
            return SolveStatus.ERROR          # an unverified infeasibility claim: no usable z
        if code in (_DUAL_INF, _DUAL_INF_INACC):
            return SolveStatus.UNBOUNDED
        if code in (_MAX_ITER, _TIME_LIMIT):
            return SolveStatus.MAX_ITER
        if code in (_SOLVED, _SOLVED_INACCURATE):
            return SolveStatus.INACCURATE
        return SolveStatus.ERROR


def _within(small: Padding, big: Padding) -> bool:
    """Whether ``small``'s block embeds in ``big``'s (same alpha-bound rows)."""
    return (small.obstacles <= big.obstacles and small.neighbours <= big.neighbours
            and small.connected <= big.connected and small.alpha_bounds == big.alpha_bounds)


def _cap(p: Padding, big: Padding) -> Padding:
    """``p`` clipped to ``big`` (an agent's workspace never outgrows the step's assembly)."""
    return Padding(min(p.obstacles, big.obstacles), min(p.neighbours, big.neighbours),
                   min(p.connected, big.connected), big.alpha_bounds)


def _exact_info(how: str) -> MappingProxyType:
    return MappingProxyType({"osqp_status": f"not called ({how})", "osqp_status_val": 0, "iterations": 0,
                             "polished": False, "osqp_run_time": 0.0, "setup": False,
                             "hot_start": how == "hot-start", "settled_by": how})


# the info of a block settled without OSQP, by the method that settled it (None: OSQP's info replaces it)
_EXACT_INFO = {"hot-start": _exact_info("hot-start"), "active-set": _exact_info("active-set"), None: {}}


def _info(info: Any, fresh: bool) -> dict[str, Any]:
    return {
        "osqp_status": str(info.status), "osqp_status_val": int(info.status_val), "iterations": int(info.iter),
        "polished": int(info.status_polish) == 1, "osqp_run_time": float(info.run_time), "setup": fresh, "hot_start": False,
    }
