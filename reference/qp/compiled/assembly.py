"""The OSQP build's assembly of QP (3), compiled: one call fills a whole batch.

The same padded blocks as :func:`reference.qp.osqp_assembly.assemble` (the
same :class:`~reference.qp.osqp_assembly.BlockPattern`, the same
:class:`~reference.qp.osqp_assembly.QPBatch`), written from the row table of
that function's docstring (``docs/formalization.md`` §QP (3)) as loops over
blocks, slots and rows instead of (K, S) array expressions.  Python only
gathers the problems' arrays into a few flat arrays; :func:`_assemble_blocks`
does the rest in one compiled call.

The arrays are bit for bit those of the NumPy assembly (signed zeros
included): every entry is computed with the same IEEE operations in the
same order, without fused multiply-adds, and ``sqrt`` (correctly rounded),
``atan2``, ``cos``, ``sin`` are the C library's in the kernel and -- on
most builds -- in NumPy.  Where NumPy dispatches float64 ``arctan2``,
``cos``, ``sin`` to its AVX-512 SVML kernels (Intel CPUs with AVX-512; up to
4 ulp from the C library) these entries can differ: the v coefficients of
(3b)-(3i) (they use e_i = (cos theta_i, sin theta_i)); the omega
coefficients, the alpha coefficients of (3c), (3e), (3g) and the bound of
(3i) (they use eps, through atan2); the lower bounds of (3c)-(3g) (they use
pdot_j = v_j (cos theta_j, sin theta_j) and eps; (3c) only in the sign of
a zero).  A few ulp in atan2 is an absolute error of about 1e-15 rad in eps,
so an entry that multiplies eps by g (up to 1 / ||q||^2) is not within a few
of its own ulp.  P, q, the masks, counts, the box and alpha bound rows, the
alpha coefficients of (3b), (3d), (3f) and the bound of (3h) never differ.

One detail is reproduced on purpose: the NumPy assembly squares the
parameters d_m, 2 d_m, theta_threshold, R_c, theta_connect_threshold and
theta_goal_threshold with Python's ``**`` (C ``pow``) when all problems share
one QPParams and with ``x * x`` (NumPy's ``**`` on arrays) when they differ,
and the two round differently for about one value in a thousand;
:func:`_param_constants` does the same.
"""

from __future__ import annotations

import math
from operator import attrgetter
from typing import Sequence

import numpy as np

from ..osqp_assembly import Padding, QPBatch, pattern_for
from ..osqp_pattern import BlockPattern
from ..problem import LocalProblem, QPParams
from ..step_problems import StepProblems, problem_counts
from ._jit import jit
from .slots import AV, AW, BB, LO, block_slots

__all__ = ["assemble_compiled", "gather", "pattern_arguments", "raise_for_status", "COUNTS", "PARAM_COLUMNS"]

#: The QPParams fields in the order of the columns of the kernel's parameter array.
PARAM_COLUMNS = (
    "safety_distance", "connect_radius", "v_max", "omega_max", "v_min", "lambda_p", "lambda_theta",
    "theta_threshold", "theta_goal_threshold", "theta_connect_threshold",
    "weight_v", "weight_omega", "weight_alpha", "weight_delta", "alpha_min", "alpha_max",
)
(_D_M, _R_C, _V_MAX, _OMEGA_MAX, _V_MIN, _LAMBDA_P, _LAMBDA_THETA, _THR, _THR_GOAL, _THR_CONNECT,
 _W_V, _W_OMEGA, _W_ALPHA, _W_DELTA, _ALPHA_MIN, _ALPHA_MAX) = range(len(PARAM_COLUMNS))
_param_row = attrgetter(*PARAM_COLUMNS)
_PARAM_ARRAYS: dict[int, tuple[QPParams, np.ndarray]] = {}
"""The kernel's parameter array of a QPParams, by identity: a run hands every step the same instance."""


def _param_array(params: QPParams) -> np.ndarray:
    """``params`` as the kernel's (1, len(PARAM_COLUMNS)) parameter array, made once per instance."""
    held = _PARAM_ARRAYS.get(id(params))
    if held is None:          # an id in the cache is that of the live instance the cache keeps
        if len(_PARAM_ARRAYS) >= 64:
            _PARAM_ARRAYS.pop(next(iter(_PARAM_ARRAYS)))
        held = _PARAM_ARRAYS[id(params)] = (params, np.array([_param_row(params)], dtype=np.float64))
    return held[1]


# Status codes of the kernel.
_OK, _DOES_NOT_FIT, _RAGGED, _NO_SLOT = 0, 1, 2, 3


# -- compiled helpers -------------------------------------------------------------------------

@jit
def _square(x, by_pow, two):
    """``x ** 2``: C ``pow(x, two)`` when ``by_pow``, else ``x * x``.

    ``two`` is 2.0 passed in at run time, so that the compiler cannot turn
    the ``pow`` into ``x * x`` (the two round differently now and then).
    """
    return math.pow(x, two) if by_pow else x * x


@jit
def _param_constants(params, two):
    """The constants of the alpha coefficients of (3b)-(3g) and 1/2 thr_g^2, per parameter row.

    Parameters
    ----------
    params : ndarray, shape (1, 16) or (K, 16)
        QPParams (``PARAM_COLUMNS`` order), shared or one row per problem.
        A shared row is squared by ``pow`` (as Python's ``**`` on floats),
        per-problem rows by ``x * x`` (as NumPy's ``**`` on arrays); see
        :func:`_square`.
    two : float
        2.0.

    Returns
    -------
    ndarray, shape (len(params), 7)
        Columns 0..5 are added to the alpha coefficient of a row of kind
        0..5 = (3b)..(3g): -1/2 d_m^2, -1/2 thr^2, -1/2 (2 d_m)^2 (agents
        keep 2 d_m, A3), -1/2 thr^2, 1/2 R_c^2, 1/2 thr_c^2 (A4-A6); column 6
        is 1/2 theta_{g,thresh}^2 of V_theta (A8).
    """
    by_pow = params.shape[0] == 1
    out = np.empty((params.shape[0], 7))
    for i in range(params.shape[0]):
        d_m, thr = params[i, _D_M], params[i, _THR]
        out[i, 0] = -0.5 * _square(d_m, by_pow, two)
        out[i, 1] = -0.5 * _square(thr, by_pow, two)
        out[i, 2] = -0.5 * _square(2.0 * d_m, by_pow, two)
        out[i, 3] = -0.5 * _square(thr, by_pow, two)
        out[i, 4] = 0.5 * _square(params[i, _R_C], by_pow, two)
        out[i, 5] = 0.5 * _square(params[i, _THR_CONNECT], by_pow, two)
        out[i, 6] = 0.5 * _square(params[i, _THR_GOAL], by_pow, two)
    return out


@jit
def _check(counts, Mp, Np, Cp, n_points, n_curvature, n_poses, n_controls, n_obstacle_masks, n_agent_masks,
           row_slot):
    """Whether the kernel can fill the blocks (it reads only what this admits).

    Returns ``_DOES_NOT_FIT`` if a problem has more than (Mp, Np, Cp)
    obstacles, neighbours, connected; ``_RAGGED`` if the gathered arrays do
    not have one row per obstacle and per neighbour; ``_NO_SLOT`` if a row of
    the pattern takes its terms from a slot that does not exist (a padding
    with more than Np + 1 connected slots); else ``_OK`` (the order in which
    ``assemble`` fails).
    """
    total_m = total_n = 0
    for k in range(counts.shape[0]):
        if counts[k, 0] > Mp or counts[k, 1] > Np or counts[k, 2] > Cp:
            return _DOES_NOT_FIT
        total_m += counts[k, 0]
        total_n += counts[k, 1]
    if (n_points != total_m or n_curvature != total_m or n_obstacle_masks != total_m
            or n_poses != total_n or n_controls != total_n or n_agent_masks != total_n):
        return _RAGGED
    for r in range(row_slot.size):
        if not 0 <= row_slot[r] < 2 * (Mp + Np + 1):
            return _NO_SLOT
    return _OK


@jit
def _cbf_rows(A_k, lo_k, hi_k, var_mask_k, row_mask_k, terms, prm, consts, counts_k, obstacle_active, agent_active,
              o0, n0, nc, R, alpha_bounds, pos_v, pos_alpha, omega_pos, row_slot, row_sign, row_kind, row_local,
              row_count):
    """CBF rows (3b)-(3g) of one block, a signed gather of slot terms, and their alpha bounds (A7).

    Inactive rows and heading rows out of scope (A38) have zero coefficients and no bounds.
    """
    for r in range(nc):
        t, sign, kind = row_slot[r], row_sign[r], row_kind[r]
        act = row_local[r] < counts_k[row_count[r]]
        bounded = act
        if kind == 1:                # (3c)
            bounded = act and obstacle_active[o0 + row_local[r]]
        elif kind == 3:              # (3e)
            bounded = act and agent_active[n0 + row_local[r]]
        if bounded:
            A_k[pos_v[r]] = terms[t, AV] * sign
            A_k[pos_alpha[r]] = terms[t, BB] * sign + consts[kind]
            lo_k[r] = terms[t, LO] * sign
        else:
            A_k[pos_v[r]] = 0.0
            A_k[pos_alpha[r]] = 0.0
            lo_k[r] = -np.inf
        if omega_pos[r] >= 0:
            A_k[omega_pos[r]] = terms[t, AW] * sign if bounded else 0.0
        hi_k[r] = np.inf
        var_mask_k[2 + r] = act
        row_mask_k[r] = act
        if alpha_bounds:             # (A7)
            lo_k[R + 2 + r] = prm[_ALPHA_MIN] if act else -np.inf
            hi_k[R + 2 + r] = prm[_ALPHA_MAX] if act else np.inf
            row_mask_k[R + 2 + r] = act


@jit
def _clf_rows(A_k, lo_k, hi_k, terms, prm, consts, qq_goal, eps_goal, nc, R, pos_v, omega_pos, row_slot, row_sign):
    """CLF rows (3h), (3i) of one block (A8): V_p = 1/2 ||p - p_g||^2, V_theta = 1/2 eps_g^2 - 1/2 thr_g^2."""
    for r in range(nc, R):
        t, sign = row_slot[r], row_sign[r]
        A_k[pos_v[r]] = terms[t, AV] * sign
        if omega_pos[r] >= 0:
            A_k[omega_pos[r]] = terms[t, AW] * sign
        lo_k[r] = -np.inf
    hi_k[nc] = -prm[_LAMBDA_P] * 0.5 * qq_goal
    hi_k[nc + 1] = -prm[_LAMBDA_THETA] * (0.5 * (eps_goal * eps_goal) - consts[6])


@jit
def _objective(P_k, q_k, prm, var_mask_k, v_prev, omega_prev, R):
    """Objective (3a) of one block (A9): Q = diag(w_v, w_omega, w_alpha.., w_delta, w_delta),
    F = (-w_v v_prev, -w_omega omega_prev, -1 per active alpha (0 at the others), +1, +1)."""
    P_k[0], P_k[1] = prm[_W_V], prm[_W_OMEGA]
    q_k[0], q_k[1] = -P_k[0] * v_prev, -P_k[1] * omega_prev
    for i in range(2, R):
        P_k[i] = prm[_W_ALPHA]
        q_k[i] = -1.0 if var_mask_k[i] else 0.0
    for i in range(R, P_k.shape[0]):
        P_k[i] = prm[_W_DELTA]
        q_k[i] = 1.0


@jit
def _assemble_blocks(poses, goals, u_prev, params, two, counts, points, curvature, nb_poses, nb_controls,
                     obstacle_active, agent_active, Mp, Np, Cp, alpha_bounds,
                     template, pos_v, pos_w, pos_alpha, theta_rows, row_slot, row_sign, row_kind, row_local,
                     row_count):
    """Fill the padded QP (3) of every block (the kernel of :func:`assemble_compiled`).

    Parameters
    ----------
    poses, goals, u_prev : ndarray, shape (K, 3), (K, 2), (K, 2)
        Pose x_i (m, m, rad), goal p_g (m) and u_prev (m/s, rad/s) per problem.
    params : ndarray, shape (1, 16) or (K, 16)
        QPParams (``PARAM_COLUMNS``): one row shared by all problems, or one
        per problem.
    two : float
        2.0 (see :func:`_square`; shared parameters are squared by ``pow``).
    counts : ndarray of int, shape (K, 3)
        (m, n, c) per problem.
    points, curvature : ndarray, shape (M, 2), (M,)
        Obstacle closest points p_o (m) and curvature scales rho (m, may be
        0 or inf) of all problems in problem order, M = sum of m.
    nb_poses, nb_controls : ndarray, shape (N, 3), (N, 2)
        Neighbour poses x_j and controls (v_j, omega_j), N = sum of n.
    obstacle_active, agent_active : ndarray of bool, shape (M,), (N,)
        Heading-barrier scope of the rows (3c), (3e) (A38).
    Mp, Np, Cp : int
        Slots of the padding.
    alpha_bounds : bool
        Whether the pattern has the alpha bound rows (A7).
    template, pos_v, pos_w, pos_alpha, theta_rows, row_slot, row_sign, row_kind, row_local, row_count : ndarray
        The arrays of the block's :class:`BlockPattern`.

    Returns
    -------
    status : int
        ``_OK``, else the code of :func:`_check` (then the arrays are empty).
    P, q : ndarray, shape (K, nz)
        Diagonal of Q and F of the objective (3a) (A9).
    A : ndarray, shape (K, nnz)
        CSC data of the rows (3b)-(3j) and the alpha bounds (A7).
    l, u : ndarray, shape (K, n_con)
    var_mask, row_mask : ndarray of bool, shape (K, nz), (K, n_con)
    """
    K = poses.shape[0]
    S = Mp + Np + 1
    R = 2 * (Mp + Np + Cp) + 2          # rows (3b)-(3i)
    nc = R - 2                          # CBF rows (3b)-(3g), one alpha each
    nz = R + 2
    n_con = R + 2 + (nc if alpha_bounds else 0)
    nnz = template.size
    status = _check(counts, Mp, Np, Cp, points.shape[0], curvature.shape[0], nb_poses.shape[0],
                    nb_controls.shape[0], obstacle_active.shape[0], agent_active.shape[0], row_slot)
    if status != _OK:
        K = 0
    P = np.empty((K, nz))
    q = np.empty((K, nz))
    A = np.empty((K, nnz))
    lo = np.empty((K, n_con))
    hi = np.empty((K, n_con))
    var_mask = np.ones((K, nz), dtype=np.bool_)
    row_mask = np.ones((K, n_con), dtype=np.bool_)
    terms = np.empty((2 * S, 4))
    omega_pos = np.full(R, -1)           # CSC position of the omega entry of each row, -1: none
    for j in range(theta_rows.size):
        omega_pos[theta_rows[j]] = pos_w[j]
    constants = _param_constants(params, two)
    o0 = n0 = 0                          # first obstacle and neighbour of block k
    for k in range(K):
        row = k if params.shape[0] > 1 else 0
        prm, consts = params[row], constants[row]
        m, n = counts[k, 0], counts[k, 1]
        qq_goal, eps_goal = block_slots(terms, poses[k, 0], poses[k, 1], poses[k, 2], goals[k, 0], goals[k, 1],
                                        points, curvature, o0, m, nb_poses, nb_controls, n0, n,
                                        counts[k, 2], Mp, Np)
        A[k, :] = template               # box (3j), alpha bound and delta entries
        _cbf_rows(A[k], lo[k], hi[k], var_mask[k], row_mask[k], terms, prm, consts, counts[k], obstacle_active,
                  agent_active, o0, n0, nc, R, alpha_bounds, pos_v, pos_alpha, omega_pos, row_slot, row_sign,
                  row_kind, row_local, row_count)
        _clf_rows(A[k], lo[k], hi[k], terms, prm, consts, qq_goal, eps_goal, nc, R, pos_v, omega_pos, row_slot,
                  row_sign)
        # input box (3j) (A10)
        lo[k, R], hi[k, R] = prm[_V_MIN], prm[_V_MAX]
        lo[k, R + 1], hi[k, R + 1] = -prm[_OMEGA_MAX], prm[_OMEGA_MAX]
        _objective(P[k], q[k], prm, var_mask[k], u_prev[k, 0], u_prev[k, 1], R)
        o0 += m
        n0 += n
    return status, P, q, A, lo, hi, var_mask, row_mask


# -- Python side: gather, one call ------------------------------------------------------------

def assemble_compiled(problems: Sequence[LocalProblem], padding: Padding) -> QPBatch:
    """QP (3) of every problem on one padded pattern, in one compiled call.

    The same batch as :func:`reference.qp.osqp_assembly.assemble` (see its
    docstring for the slot formulation and the row table (3b)-(3i)),
    bit for bit (module docstring).  The objective (3a) has Q and F of A9; the
    CBF rows (3b)-(3g) use the barriers of A4-A6 with the neighbour term
    dB/dx_j x_j' (A11); the CLF rows (3h), (3i) are those of A8 (the goal has
    no bearing within 1e-8 m); (3j) is the input box (A10); the alpha bound
    rows (A7) are present when ``padding.alpha_bounds``; a heading row (3c),
    (3e) out of the heading-barrier scope (A38) keeps its place and its
    alpha but has zero coefficients and infinite bounds.

    Parameters
    ----------
    problems : sequence of LocalProblem, length K >= 1
        Each must fit ``padding`` (:meth:`Padding.fits`).  Their QPParams may
        be one shared instance or differ between problems.
    padding : Padding

    Returns
    -------
    QPBatch
        P, q of shape (K, nz), A of shape (K, nnz), l, u, row_mask of shape
        (K, n_con), var_mask of shape (K, nz), counts (m, n, c) of shape (K, 3).

    Raises
    ------
    ValueError
        If a problem has more obstacles, neighbours or connected neighbours
        than ``padding`` holds (as ``assemble``), or its obstacle and
        neighbour arrays do not have one row per id.
    IndexError
        If ``padding.connected > padding.neighbours + 1`` (as ``assemble``:
        its connectivity rows would read slots that do not exist; paddings
        from :func:`padding_for` and :meth:`Padding.grown` never are).
    """
    pat = pattern_for(padding)
    gathered = gather(problems)
    status, P, q, A, lo, hi, var_mask, row_mask = _assemble_blocks(
        *gathered, padding.obstacles, padding.neighbours, padding.connected, padding.alpha_bounds,
        *pattern_arguments(pat))
    raise_for_status(status, padding)
    return QPBatch(pattern=pat, P=P, q=q, A=A, l=lo, u=hi, var_mask=var_mask, row_mask=row_mask,
                   counts=gathered[COUNTS])


COUNTS = 5
"""The position of the (K, 3) counts (m, n, c) in :func:`gather`'s tuple."""


def gather(problems: Sequence[LocalProblem]) -> tuple:
    """The problems' data as the first twelve arguments of :func:`_assemble_blocks` (poses .. agent_active).

    A whole step (:class:`~reference.qp.step_problems.StepProblems`) hands over its row arrays as they
    are: they are the concatenation of its problems' arrays, agent by agent.
    """
    if isinstance(problems, StepProblems):
        return _gather_step(problems)
    K = len(problems)
    first = problems[0].params
    shared = all(p.params is first for p in problems) or all(p.params == first for p in problems)
    params = (_param_array(first) if shared
              else np.array([_param_row(p.params) for p in problems], dtype=np.float64))
    counts = problem_counts(problems)
    poses = np.concatenate([p.pose for p in problems], dtype=np.float64).reshape(K, 3)
    goals = np.concatenate([p.goal for p in problems], dtype=np.float64).reshape(K, 2)
    u_prev = np.concatenate([p.u_prev for p in problems], dtype=np.float64).reshape(K, 2)
    points = np.concatenate([p.obstacle_points for p in problems], dtype=np.float64).reshape(-1, 2)
    curvature = np.concatenate([p.obstacle_curvature for p in problems], dtype=np.float64).reshape(-1)
    nb_poses = np.concatenate([p.neighbour_poses for p in problems], dtype=np.float64).reshape(-1, 3)
    nb_controls = np.concatenate([p.neighbour_controls for p in problems], dtype=np.float64).reshape(-1, 2)
    obstacle_active = np.concatenate([p.obstacle_heading_active for p in problems], dtype=np.bool_)
    agent_active = np.concatenate([p.agent_heading_active for p in problems], dtype=np.bool_)
    return (poses, goals, u_prev, params, 2.0, counts, points, curvature, nb_poses, nb_controls, obstacle_active,
            agent_active)


def _gather_step(step: StepProblems) -> tuple:
    """:func:`gather` of a whole step, from its row arrays."""
    return (np.asarray(step.poses, np.float64), np.asarray(step.goals, np.float64),
            np.asarray(step.u_prev, np.float64), _param_array(step.params), 2.0, step.counts,
            np.asarray(step.obstacle_points, np.float64).reshape(-1, 2),
            np.asarray(step.obstacle_curvature, np.float64).reshape(-1),
            np.asarray(step.neighbour_poses, np.float64).reshape(-1, 3),
            np.asarray(step.neighbour_controls, np.float64).reshape(-1, 2),
            np.asarray(step.obstacle_heading_active, np.bool_), np.asarray(step.agent_heading_active, np.bool_))


def pattern_arguments(pat: BlockPattern) -> tuple:
    """The arrays of ``pat`` that :func:`_assemble_blocks` takes after the padding (template .. row_count)."""
    return (pat.template, pat.pos_v, pat.pos_w, pat.pos_alpha, pat.theta_rows, pat.row_slot, pat.row_sign,
            pat.row_kind, pat.row_local, pat.row_count)


def raise_for_status(status: int, padding: Padding) -> None:
    """The error of :func:`reference.qp.osqp_assembly.assemble` for a kernel status other than ``_OK``."""
    if status == _NO_SLOT:   # osqp_assembly.assemble fails on such a padding with an IndexError too
        raise IndexError(f"{padding} has more connected slots than neighbour slots + 1")
    if status == _DOES_NOT_FIT:
        raise ValueError(f"a problem does not fit {padding}")
    if status == _RAGGED:
        raise ValueError("obstacle and neighbour arrays must have one row per obstacle and per neighbour id")
