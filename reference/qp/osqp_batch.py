"""A batch of padded instances of QP (3) in the OSQP build (:class:`QPBatch`).

A batch of K problems is a :class:`QPBatch` whose arrays have a leading
axis K, all on one :class:`~reference.qp.osqp_pattern.BlockPattern`; a
block-diagonal matrix of the whole batch has the same CSC data laid end to
end.  :func:`reference.qp.osqp_assembly.assemble` builds it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .osqp_pattern import INF, BlockPattern

__all__ = ["QPBatch"]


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
