"""Vectorized assembly of QP (3) as padded sparse blocks (the OSQP build).

Written from ``docs/formalization.md`` (§QP (3): the functions, the program)
independently of the cvxpy reference (docs/architecture.md, independent oracles): it shares the problem
records of :mod:`reference.qp.problem` and nothing else.

Every agent's QP is laid out on a *padded* block with room for ``Mp``
obstacles, ``Np`` neighbours and ``Cp`` connected neighbours
(:class:`Padding`), so that the sparsity pattern (:class:`BlockPattern`) is
fixed while the neighbour and obstacle counts change from step to step.
Inactive slots have zero coefficients and infinite bounds; their alphas have
``q = 0`` and sit at zero.  The padded z has the block order of
``VariableLayout``::

    z = (v, omega, a_op[Mp], a_ot[Mp], a_ap[Np], a_at[Np], a_cp[Cp], a_ct[Cp], d_p, d_t)

and the padded rows (``l <= A z <= u``, OSQP's form) are::

    (3b)[Mp], (3c)[Mp], (3d)[Np], (3e)[Np], (3f)[Cp], (3g)[Cp], (3h), (3i),
    box v, box omega (3j), [alpha bounds (A7), one per alpha, only when finite]

so that alpha ``k`` (column ``2 + k``) is the multiplier of row ``k``.
A batch of K problems is a :class:`QPBatch` whose arrays have a leading
axis K; a block-diagonal matrix of the whole batch has the same CSC data
laid end to end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from .problem import LocalProblem, QPParams

__all__ = ["Padding", "BlockPattern", "QPBatch", "pattern_for", "assemble", "padding_for", "INF", "GOAL_RESOLUTION"]

INF = math.inf
_TWO_PI = 2.0 * math.pi
GOAL_RESOLUTION = 1e-8
"""m: closer than this to its goal an agent has no bearing to it (docs/formalization.md, A8)."""


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi) (A15)."""
    return (a + math.pi) % _TWO_PI - math.pi


@dataclass(frozen=True, order=True)
class Padding:
    """Slots of a padded block: obstacles ``Mp``, neighbours ``Np``, connected ``Cp``.

    ``alpha_bounds`` adds one bound row per alpha (A7), needed only when
    ``alpha_min`` or ``alpha_max`` is finite.
    """

    obstacles: int
    neighbours: int
    connected: int
    alpha_bounds: bool = False

    def fits(self, m: int, n: int, c: int, alpha_bounds: bool) -> bool:
        """Whether a problem with m obstacles, n neighbours, c connected fits."""
        return (m <= self.obstacles and n <= self.neighbours and c <= self.connected
                and (self.alpha_bounds or not alpha_bounds))

    def grown(self, m: int, n: int, c: int, alpha_bounds: bool) -> "Padding":
        """The smallest padding with headroom (+25 %, at least +2) that holds both."""
        def up(have: int, need: int) -> int:
            have, need = int(have), int(need)
            return have if need <= have else need + max(2, need // 4)
        neighbours = up(self.neighbours, n)
        # connected neighbours are a subset of the neighbours' slots: the
        # headroom must not give them more slots than there are neighbours
        return Padding(up(self.obstacles, m), neighbours, min(up(self.connected, c), neighbours),
                       self.alpha_bounds or alpha_bounds)


def padding_for(m: int, n: int, c: int, alpha_bounds: bool = False) -> Padding:
    """A padding with headroom for a problem with m obstacles, n neighbours, c connected."""
    return Padding(0, 0, 0, False).grown(m, n, c, alpha_bounds)


@dataclass(frozen=True, eq=False)
class BlockPattern:
    """The fixed CSC pattern of one padded block (P upper triangle = diagonal).

    Attributes
    ----------
    padding : Padding
    nz : int
        Padded number of variables, ``2 + 2 Mp + 2 Np + 2 Cp + 2``.
    n_rows : int
        R = number of CBF/CLF rows (3b)-(3i), ``nz - 2``.
    n_con : int
        OSQP rows: R, the two box rows (3j) and the alpha bound rows.
    A_indices, A_indptr : ndarray of int32
        CSC pattern of A, shape (n_con, nz).
    row_of, col_of : ndarray of int, shape (nnz,)
        Row and column of every stored entry of A (CSC order).
    csr_perm, csr_indptr : ndarray
        Permutation of the entries into row order and its row pointer
        (every row and every column holds at least one entry).
    pos_v, pos_w, pos_alpha, pos_box_v, pos_box_w, pos_alpha_bound, pos_dp, pos_dt : ndarray
        Positions in the data array of the v coefficients of rows 0..R-1, the
        omega coefficients of the heading rows, the alpha coefficients
        (B of each CBF row), the box and alpha-bound ones, and the -1 of
        each delta.
    theta_rows : ndarray of int
        The rows with an omega entry: (3c), (3e), (3g), (3i).
    template : ndarray, shape (nnz,)
        Constant entries (the ones and minus ones); the rest are zero.
    row_slot, row_sign : ndarray, shape (R,)
        Row r of (3b)-(3i) takes its coefficients from stacked slot
        ``row_slot[r]`` (``< S``: position part, ``>= S``: heading part,
        ``S = Mp + Np + 1``) times ``row_sign[r]`` (see :func:`assemble`).
    row_kind : ndarray of int, shape (R - 2,)
        Which constant the alpha coefficient of a CBF row adds (0..5 for
        (3b)..(3g)).
    row_local, row_count : ndarray of int, shape (R - 2,)
        Index of a CBF row inside its family and which count (0 = m,
        1 = n, 2 = c) makes it active (``row_local < count``).
    row_pos, row_col : ndarray of int, shape (n_con, w)
        The entries of every row (at most w = 4: v, omega, its alpha or
        delta, in column order) as positions in the CSC data and columns;
        shorter rows are padded with position ``nnz`` and column ``nz``
        (point a zero-extended data and z there).
    """

    padding: Padding
    nz: int
    n_rows: int
    n_con: int
    A_indices: np.ndarray
    A_indptr: np.ndarray
    row_of: np.ndarray
    col_of: np.ndarray
    csr_perm: np.ndarray
    csr_indptr: np.ndarray
    pos_v: np.ndarray
    pos_w: np.ndarray
    pos_alpha: np.ndarray
    pos_box_v: int
    pos_box_w: int
    pos_alpha_bound: np.ndarray
    pos_dp: int
    pos_dt: int
    theta_rows: np.ndarray
    template: np.ndarray
    row_slot: np.ndarray
    row_sign: np.ndarray
    row_kind: np.ndarray
    row_local: np.ndarray
    row_count: np.ndarray
    row_pos: np.ndarray
    row_col: np.ndarray

    @property
    def nnz(self) -> int:
        return int(self.A_indptr[-1])

    @property
    def n_alpha(self) -> int:
        return self.nz - 4

    def P_matrix(self, diag: np.ndarray) -> sp.csc_matrix:
        """The diagonal P of one block (upper triangle), shape (nz, nz)."""
        idx = np.arange(self.nz, dtype=np.int32)
        return sp.csc_matrix((np.asarray(diag, float), idx, np.arange(self.nz + 1, dtype=np.int32)),
                             shape=(self.nz, self.nz))

    def A_matrix(self, data: np.ndarray) -> sp.csc_matrix:
        """A of one block from its CSC data, shape (n_con, nz)."""
        return sp.csc_matrix((np.asarray(data, float), self.A_indices, self.A_indptr), shape=(self.n_con, self.nz))

    def block_diagonal(self, K: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """CSC patterns (P_indices, P_indptr, A_indices, A_indptr) of K blocks on the diagonal."""
        nnz = self.nnz
        a_idx = (self.A_indices[None, :] + self.n_con * np.arange(K)[:, None]).ravel().astype(np.int32)
        a_ptr = np.r_[(self.A_indptr[:-1][None, :] + nnz * np.arange(K)[:, None]).ravel(), K * nnz].astype(np.int32)
        p_idx = np.arange(K * self.nz, dtype=np.int32)
        p_ptr = np.arange(K * self.nz + 1, dtype=np.int32)
        return p_idx, p_ptr, a_idx, a_ptr


@lru_cache(maxsize=64)
def pattern_for(padding: Padding) -> BlockPattern:
    """The CSC pattern of a padded block (cached per padding)."""
    Mp, Np, Cp = padding.obstacles, padding.neighbours, padding.connected
    R = 2 * Mp + 2 * Np + 2 * Cp + 2
    nz = R + 2
    n_alpha = R - 2
    n_con = R + 2 + (n_alpha if padding.alpha_bounds else 0)
    o_t = np.arange(Mp, 2 * Mp)
    a_t = np.arange(2 * Mp + Np, 2 * Mp + 2 * Np)
    c_t = np.arange(2 * Mp + 2 * Np + Cp, 2 * Mp + 2 * Np + 2 * Cp)
    theta_rows = np.r_[o_t, a_t, c_t, R - 1].astype(int)
    columns: list[np.ndarray] = [np.r_[np.arange(R), R], np.r_[theta_rows, R + 1]]
    for k in range(n_alpha):
        columns.append(np.array([k, R + 2 + k]) if padding.alpha_bounds else np.array([k]))
    columns.append(np.array([R - 2]))
    columns.append(np.array([R - 1]))
    counts = np.array([len(c) for c in columns])
    indptr = np.r_[0, np.cumsum(counts)].astype(np.int32)
    indices = np.concatenate(columns).astype(np.int32)
    nnz = int(indptr[-1])
    col_of = np.repeat(np.arange(nz), counts)
    row_of = indices.astype(int)
    csr_perm = np.lexsort((col_of, row_of))
    row_counts = np.bincount(row_of, minlength=n_con)
    assert (row_counts > 0).all() and (counts > 0).all()
    csr_indptr = np.r_[0, np.cumsum(row_counts)]
    row_pos = np.full((n_con, int(row_counts.max())), nnz)
    in_row = np.arange(row_pos.shape[1])[None, :] < row_counts[:, None]
    row_pos[in_row] = csr_perm
    row_col = np.where(in_row, col_of[np.minimum(row_pos, nnz - 1)], nz)
    pos_v = np.arange(R)
    pos_box_v = R
    pos_w = R + 1 + np.arange(len(theta_rows))
    pos_box_w = R + 1 + len(theta_rows)
    alpha_start = indptr[2:2 + n_alpha]
    pos_alpha = alpha_start.astype(int)
    pos_alpha_bound = (alpha_start + 1).astype(int) if padding.alpha_bounds else np.empty(0, int)
    pos_dp, pos_dt = int(indptr[nz - 2]), int(indptr[nz - 1])
    template = np.zeros(nnz)
    template[[pos_box_v, pos_box_w]] = 1.0
    template[pos_alpha_bound] = 1.0
    template[[pos_dp, pos_dt]] = -1.0
    S = Mp + Np + 1
    o, a, cc = np.arange(Mp), np.arange(Np), np.arange(Cp)
    row_slot = np.r_[o, S + o, Mp + a, S + Mp + a, Mp + cc, S + Mp + cc, S - 1, 2 * S - 1].astype(int)
    row_sign = np.r_[np.ones(2 * Mp + 2 * Np), -np.ones(2 * Cp), 1.0, 1.0]
    sizes = (Mp, Mp, Np, Np, Cp, Cp)
    row_kind = np.repeat(np.arange(6), sizes)
    row_local = np.concatenate([np.arange(k) for k in sizes]).astype(int)
    row_count = np.repeat([0, 0, 1, 1, 2, 2], sizes)
    return BlockPattern(
        padding=padding, nz=nz, n_rows=R, n_con=n_con, A_indices=indices, A_indptr=indptr,
        row_of=row_of, col_of=col_of, csr_perm=csr_perm, csr_indptr=csr_indptr,
        pos_v=pos_v, pos_w=pos_w, pos_alpha=pos_alpha, pos_box_v=pos_box_v, pos_box_w=pos_box_w,
        pos_alpha_bound=pos_alpha_bound, pos_dp=pos_dp, pos_dt=pos_dt, theta_rows=theta_rows,
        template=template, row_slot=row_slot, row_sign=row_sign, row_kind=row_kind,
        row_local=row_local, row_count=row_count, row_pos=row_pos, row_col=row_col,
    )


@dataclass(frozen=True, eq=False)
class QPBatch:
    """K padded instances of QP (3) on one :class:`BlockPattern`.

    ``min 1/2 z^T P z + q^T z  s.t.  l <= A z <= u`` per block, with

    Attributes
    ----------
    pattern : BlockPattern
    P : ndarray, shape (K, nz)
        Diagonal of Q (A9), padded slots included (weight w_alpha).
    q : ndarray, shape (K, nz)
        F (A9); zero at inactive alpha slots.
    A : ndarray, shape (K, nnz)
        CSC data of A in ``pattern`` order.
    l, u : ndarray, shape (K, n_con)
        Row bounds, +-inf for inactive rows and one-sided rows.
    var_mask : ndarray of bool, shape (K, nz)
        Active variables; ``z[k][var_mask[k]]`` is z in ``VariableLayout`` order.
    row_mask : ndarray of bool, shape (K, n_con)
        Active OSQP rows (CBF/CLF rows of the problem, the box, the alpha
        bounds of its alphas).
    counts : ndarray of int, shape (K, 3)
        (m, n, c) of each problem.
    """

    pattern: BlockPattern
    P: np.ndarray
    q: np.ndarray
    A: np.ndarray
    l: np.ndarray
    u: np.ndarray
    var_mask: np.ndarray
    row_mask: np.ndarray
    counts: np.ndarray

    @property
    def size(self) -> int:
        return int(self.P.shape[0])

    def take(self, index: np.ndarray | slice) -> "QPBatch":
        """The blocks ``index`` (an index array or slice) as a batch of their own."""
        return QPBatch(pattern=self.pattern, P=self.P[index], q=self.q[index], A=self.A[index], l=self.l[index],
                       u=self.u[index], var_mask=self.var_mask[index], row_mask=self.row_mask[index],
                       counts=self.counts[index])

    def dense(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Unpadded dense (Q diag, F, G, lo, hi) of problem ``k``.

        G has the CBF/CLF rows (3b)-(3i) of the problem in the order of
        ``docs/formalization.md``; the bounds on z are returned separately by
        :meth:`bounds`.  Shapes: (nv,), (nv,), (nr, nv), (nr,), (nr,).
        """
        pat = self.pattern
        vm = self.var_mask[k]
        rm = self.row_mask[k, :pat.n_rows]
        A = pat.A_matrix(self.A[k]).toarray()[:pat.n_rows]
        return self.P[k, vm], self.q[k, vm], A[np.ix_(rm, vm)], self.l[k, :pat.n_rows][rm], self.u[k, :pat.n_rows][rm]

    def spec_z(self, k: int, z_pad: np.ndarray) -> np.ndarray:
        """Padded primal of block ``k`` -> z in ``VariableLayout`` order, shape (layout.size,)."""
        return np.asarray(z_pad, float)[self.var_mask[k]]

    def alpha_rows(self, k: int) -> bool:
        """Whether block ``k`` has finite alpha bounds (A7), i.e. alpha bound rows."""
        return bool(self._alpha_row_blocks[k])

    @cached_property
    def _alpha_row_blocks(self) -> np.ndarray:
        """:meth:`alpha_rows` of every block, shape (K,)."""
        pat = self.pattern
        if not pat.padding.alpha_bounds:
            return np.zeros(self.size, bool)
        R = pat.n_rows
        finite = np.isfinite(self.l[:, R + 2:]) | np.isfinite(self.u[:, R + 2:])
        return (finite & self.row_mask[:, R + 2:]).any(axis=1)

    def spec_duals(self, k: int, y_pad: np.ndarray) -> np.ndarray:
        """Padded OSQP multipliers of block ``k`` -> the spec's dual vector.

        Order (``docs/formalization.md`` §QP (3), the rows of
        ``reference.qp.certificate.row_labels``): the CBF/CLF rows (3b)-(3i)
        of the problem, the input box (3j) for v and omega, then -- only when
        the alpha bounds (A7) are finite -- one row per alpha; OSQP sign
        convention.  Shape (n_rows + 2 [+ n_alpha],).
        """
        return np.asarray(y_pad, float)[self.dual_mask[k]]

    @cached_property
    def dual_mask(self) -> np.ndarray:
        """The padded rows of every block's spec dual vector (:meth:`spec_duals`), shape (K, n_con)."""
        mask = self.row_mask.copy()
        mask[~self._alpha_row_blocks, self.pattern.n_rows + 2:] = False
        return mask

    def spec_all(self, z_pad: np.ndarray, y_pad: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """:meth:`spec_z` and :meth:`spec_duals` of every block at once: two lists of K arrays."""
        z_pad, y_pad = np.asarray(z_pad, float), np.asarray(y_pad, float)
        return ([z[m] for z, m in zip(z_pad, self.var_mask)], [y[m] for y, m in zip(y_pad, self.dual_mask)])

    def padded_duals(self, k: int, duals: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`spec_duals`: the padded OSQP multipliers, shape (n_con,)."""
        pat = self.pattern
        R = pat.n_rows
        duals = np.asarray(duals, float)
        rows = np.flatnonzero(self.row_mask[k, :R])
        y = np.zeros(pat.n_con)
        y[rows] = duals[:rows.size]
        y[R:R + 2] = duals[rows.size:rows.size + 2]
        if self.alpha_rows(k):
            y[R + 2 + np.flatnonzero(self.row_mask[k, R + 2:])] = duals[rows.size + 2:]
        return y

    def padded_z(self, k: int, z: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`spec_z` (zeros in inactive slots), shape (nz,)."""
        out = np.zeros(self.pattern.nz)
        out[self.var_mask[k]] = z
        return out

    def objective(self, z_pad: np.ndarray) -> np.ndarray:
        """(1/2) z^T Q z + F^T z of every block over its active variables, shape (K,).

        ``z_pad`` has shape (K, nz); inactive slots are ignored.
        """
        z = np.where(self.var_mask, np.asarray(z_pad, float), 0.0)
        return np.sum(0.5 * self.P * z * z + self.q * z, axis=1)

    def bounds(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Bounds (lo, hi) on every active variable of problem ``k`` (box (3j), A7)."""
        pat = self.pattern
        lo = np.full(pat.nz, -INF)
        hi = np.full(pat.nz, INF)
        R = pat.n_rows
        lo[:2], hi[:2] = self.l[k, R:R + 2], self.u[k, R:R + 2]
        if pat.padding.alpha_bounds:
            lo[2:2 + pat.n_alpha], hi[2:2 + pat.n_alpha] = self.l[k, R + 2:], self.u[k, R + 2:]
        vm = self.var_mask[k]
        return lo[vm], hi[vm]


_PARAM_NAMES = tuple(QPParams.__dataclass_fields__)


def _param_arrays(problems: Sequence[LocalProblem]) -> dict[str, np.ndarray | float]:
    """The fields of QPParams as scalars (one shared params) or (K,) arrays."""
    first = problems[0].params
    if all(p.params is first for p in problems) or all(p.params == first for p in problems):
        return {name: float(getattr(first, name)) for name in _PARAM_NAMES}
    return {name: np.array([float(getattr(p.params, name)) for p in problems]) for name in _PARAM_NAMES}


def _ragged(parts: list[np.ndarray], width: int) -> np.ndarray:
    """Concatenate per-problem arrays (each (n_k, width) or (n_k,)) into (sum n_k, width)."""
    return np.concatenate(parts).reshape(-1, width) if parts else np.empty((0, width))


def _col(x: np.ndarray | float) -> np.ndarray | float:
    """A parameter as a column for (K, S) broadcasting (scalars unchanged)."""
    return x[:, None] if np.ndim(x) else x


def _heading_out_of_scope(problems: Sequence[LocalProblem], pat: BlockPattern, padding: Padding) -> np.ndarray:
    """Heading rows (3c), (3e) outside the heading-barrier scope (A38), shape (K, R - 2).

    Such a row keeps its place among the rows and its alpha among the
    variables, with zero coefficients and no bounds (its multiplier is 0).
    """
    K, nc = len(problems), pat.n_rows - 2
    off = np.zeros((K, nc), dtype=bool)
    if not any(p.heading_masked for p in problems):
        return off
    obstacles = np.zeros((K, padding.obstacles), dtype=bool)
    agents = np.zeros((K, padding.neighbours), dtype=bool)
    for k, p in enumerate(problems):
        obstacles[k, :p.n_obstacles] = ~p.obstacle_heading_active
        agents[k, :p.n_neighbours] = ~p.agent_heading_active
    for kind, mask in ((1, obstacles), (3, agents)):      # row kinds of (3c) and (3e)
        rows = np.flatnonzero(pat.row_kind[:nc] == kind)
        off[:, rows] = mask[:, pat.row_local[rows]]
    return off


def assemble(problems: Sequence[LocalProblem], padding: Padding) -> QPBatch:
    """QP (3) of every problem on one padded pattern, vectorized over the K problems.

    All targets an agent steers relative to -- its obstacles' closest points
    ``p_o``, its neighbours ``p_j`` and its goal ``p_g`` -- are handled as one
    (K, S) array of *slots*, ``S = Mp + Np + 1``, with ``q = target - p_i``
    (so ``d = -q``), ``eps = wrap(theta_i - atan2(q))`` and
    ``g = perp(q) / (||q|| s)`` where ``s = rho`` for an obstacle (A4) and
    ``||q||`` for a point; ``eps := 0, g := 0`` where ``q = 0``
    (``docs/formalization.md``).  Each row of (3b)-(3i) is then a signed
    gather of these slot quantities (``BlockPattern.row_slot``,
    ``row_sign``):

    ====== ================ ============== ======================== =====================
    row    v coefficient    omega coeff.   alpha coefficient (B)    bound
    ====== ================ ============== ======================== =====================
    (3b)   d.e              0              1/2|d|^2 - 1/2 d_m^2     >= 0
    (3c)   -eps g.e         eps            1/2 eps^2 - 1/2 thr^2    >= 0
    (3d)   d.e              0              1/2|d|^2 - 1/2 (2d_m)^2  >= d.pdot_j
    (3e)   -eps g.e         eps            1/2 eps^2 - 1/2 thr^2    >= -eps g.pdot_j
    (3f)   -d.e             0              1/2 R_c^2 - 1/2|d|^2     >= -d.pdot_j
    (3g)   eps g.e          -eps           1/2 thr_c^2 - 1/2 eps^2  >= eps g.pdot_j
    (3h)   (p - p_g).e      0              (delta_p: -1)            <= -lambda_p V_p
    (3i)   -eps_g g_g.e     eps_g          (delta_theta: -1)        <= -lambda_theta V_theta
    ====== ================ ============== ======================== =====================

    A heading row (3c) or (3e) out of scope (``LocalProblem.obstacle_heading_active``,
    ``agent_heading_active``, A38) has zero coefficients and no bounds; its
    alpha keeps F = -1 and takes its free value.

    Parameters
    ----------
    problems : sequence of LocalProblem, length K >= 1
        Each must fit ``padding`` (:meth:`Padding.fits`).
    padding : Padding

    Returns
    -------
    QPBatch
    """
    K = len(problems)
    pat = pattern_for(padding)
    Mp, Np, Cp = padding.obstacles, padding.neighbours, padding.connected
    S = Mp + Np + 1
    R = pat.n_rows
    prm = _param_arrays(problems)
    counts = np.array([(len(p.obstacle_ids), len(p.neighbour_ids), p.n_connected) for p in problems], dtype=int).reshape(K, 3)
    m, n = counts[:, 0], counts[:, 1]
    if (counts > np.array([Mp, Np, Cp])).any():
        raise ValueError(f"a problem does not fit {padding}")
    head = np.concatenate([np.concatenate((p.pose, p.goal, p.u_prev)) for p in problems]).astype(float).reshape(K, 7)
    pos, theta, goal, u_prev = head[:, 0:2], head[:, 2:3], head[:, 3:5], head[:, 5:7]

    # Slots: targets (K, S, 2), curvature scale, neighbour velocities pdot_j.
    target = np.zeros((K, S, 2))
    scale = np.zeros((K, S))         # 0 -> ||q|| (points); rho for obstacles
    pdot = np.zeros((K, S, 2))
    target[:, S - 1] = goal
    total_m, total_n = int(m.sum()), int(n.sum())
    if total_m:
        rows = np.repeat(np.arange(K), m)
        cols = np.arange(total_m) - np.repeat(np.cumsum(m) - m, m)
        target[rows, cols] = _ragged([p.obstacle_points for p in problems], 2)
        scale[rows, cols] = _ragged([p.obstacle_curvature for p in problems], 1)[:, 0]
    if total_n:
        rows = np.repeat(np.arange(K), n)
        cols = Mp + np.arange(total_n) - np.repeat(np.cumsum(n) - n, n)
        nb = _ragged([p.neighbour_poses for p in problems], 3)
        speed = _ragged([p.neighbour_controls for p in problems], 2)[:, 0]
        target[rows, cols] = nb[:, :2]
        pdot[rows, cols] = speed[:, None] * np.column_stack((np.cos(nb[:, 2]), np.sin(nb[:, 2])))
    is_point = np.ones(S, dtype=bool)
    is_point[:Mp] = False

    q = target - pos[:, None, :]
    qx, qy = q[..., 0], q[..., 1]
    qq = qx * qx + qy * qy
    norm = np.sqrt(qq)
    zero = norm == 0.0
    zero[:, S - 1] = norm[:, S - 1] <= GOAL_RESOLUTION  # at the goal (A8)
    cos_t, sin_t = np.cos(theta), np.sin(theta)          # (K, 1)
    eps = np.where(zero, 0.0, _wrap(theta - np.arctan2(qy, qx)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        den = norm * np.where(is_point, norm, scale)      # 0 * inf (agent on a flat face) -> nan -> g = 0
        inv = 1.0 / den                                   # a subnormal den overflows: inv = inf
        inv = np.where((den > 0.0) & np.isfinite(inv) & ~zero, inv, 0.0)
    gx, gy = qy * inv, -qx * inv                          # g = perp(q) / (||q|| s)
    d_e = -(qx * cos_t + qy * sin_t)                      # d . e_i, d = -q
    ge = gx * cos_t + gy * sin_t                          # g . e_i
    d_pd = -(qx * pdot[..., 0] + qy * pdot[..., 1])       # d . pdot_j
    g_pd = gx * pdot[..., 0] + gy * pdot[..., 1]          # g . pdot_j

    # Stacked (K, 2S): position part then heading part of every slot.
    AV = np.concatenate((d_e, -eps * ge), axis=1)
    AW = np.concatenate((np.zeros((K, S)), eps), axis=1)
    BB = np.concatenate((0.5 * qq, 0.5 * eps * eps), axis=1)
    LO = np.concatenate((d_pd, -eps * g_pd), axis=1)

    slot, sign = pat.row_slot, pat.row_sign
    av = AV[:, slot] * sign
    aw = AW[:, slot] * sign
    nc = R - 2
    d_m = prm["safety_distance"]
    thr = prm["theta_threshold"]
    consts = np.stack(np.broadcast_arrays(
        -0.5 * d_m ** 2, -0.5 * thr ** 2, -0.5 * (2.0 * d_m) ** 2, -0.5 * thr ** 2,
        0.5 * prm["connect_radius"] ** 2, 0.5 * prm["theta_connect_threshold"] ** 2), axis=-1)
    coef = BB[:, slot[:nc]] * sign[:nc] + consts[..., pat.row_kind[:nc]]
    act = pat.row_local[None, :] < counts[:, pat.row_count[:nc]]   # (K, R - 2)
    bounded = act & ~_heading_out_of_scope(problems, pat, padding)  # A38: such a row stays, without bounds

    lo = np.full((K, pat.n_con), -INF)
    hi = np.full((K, pat.n_con), INF)
    lo[:, :nc] = np.where(bounded, LO[:, slot[:nc]] * sign[:nc], -INF)
    # CLFs (3h), (3i) (A8): V_p = 1/2 ||p - p_g||^2, V_theta = 1/2 eps_g^2 - 1/2 thr_g^2.
    hi[:, nc] = -prm["lambda_p"] * 0.5 * qq[:, S - 1]
    hi[:, nc + 1] = -prm["lambda_theta"] * (0.5 * eps[:, S - 1] ** 2 - 0.5 * prm["theta_goal_threshold"] ** 2)
    # Input box (3j) (A10) and alpha bounds (A7).
    lo[:, R], hi[:, R] = prm["v_min"], prm["v_max"]
    lo[:, R + 1], hi[:, R + 1] = -prm["omega_max"], prm["omega_max"]
    if padding.alpha_bounds:
        lo[:, R + 2:] = np.where(act, _col(prm["alpha_min"]), -INF)
        hi[:, R + 2:] = np.where(act, _col(prm["alpha_max"]), INF)

    av[:, :nc] = np.where(bounded, av[:, :nc], 0.0)
    aw[:, :nc] = np.where(bounded, aw[:, :nc], 0.0)
    data = np.empty((K, pat.nnz))
    data[:] = pat.template
    data[:, pat.pos_v] = av
    data[:, pat.pos_w] = aw[:, pat.theta_rows]
    data[:, pat.pos_alpha] = np.where(bounded, coef, 0.0)

    var_mask = np.ones((K, pat.nz), dtype=bool)
    var_mask[:, 2:R] = act
    row_mask = np.ones((K, pat.n_con), dtype=bool)
    row_mask[:, :nc] = act
    if padding.alpha_bounds:
        row_mask[:, R + 2:] = act

    # Objective (3a) (A9): Q = diag(w_v, w_omega, w_alpha.., w_delta, w_delta),
    # F = (-w_v v_prev, -w_omega omega_prev, -1.., +1, +1); F = 0 at inactive alphas.
    P = np.empty((K, pat.nz))
    P[:, 0], P[:, 1] = prm["weight_v"], prm["weight_omega"]
    P[:, 2:R] = _col(prm["weight_alpha"])
    P[:, R:] = _col(prm["weight_delta"])
    qv = np.empty((K, pat.nz))
    qv[:, 0:2] = -P[:, 0:2] * u_prev
    qv[:, 2:R] = np.where(act, -1.0, 0.0)
    qv[:, R:] = 1.0
    return QPBatch(pattern=pat, P=P, q=qv, A=data, l=lo, u=hi, var_mask=var_mask, row_mask=row_mask,
                   counts=counts)
