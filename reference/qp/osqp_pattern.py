"""The padded block of QP (3) in the OSQP build and its fixed sparsity pattern.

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
Written from ``docs/formalization.md`` independently of the cvxpy reference
(see :mod:`reference.qp.osqp_assembly`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

__all__ = ["Padding", "BlockPattern", "pattern_for", "padding_for", "INF"]

INF = math.inf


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
        ``S = Mp + Np + 1``) times ``row_sign[r]`` (see :func:`reference.qp.osqp_assembly.assemble`).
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


@lru_cache(maxsize=256)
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
