"""Row access on one padded block of QP (3), compiled.

A block's constraint matrix A is stored as the CSC data of its
:class:`~reference.qp.osqp_assembly.BlockPattern`; every row has at most
``w`` entries (v, omega, its alpha or delta, the alpha bound), listed by the
pattern's ``row_pos`` (positions in the data) and ``row_col`` (columns),
padded with position ``nnz`` and column ``nz``.  The kernels read a row
through these two tables, never through a dense A.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["row_dot", "row_abs_dot", "row_norm", "row_dense"]


@jit
def row_dot(data: np.ndarray, row_pos: np.ndarray, row_col: np.ndarray, r: int, x: np.ndarray) -> float:
    """``A[r] . x`` for one block (``data`` its CSC data (nnz,), ``x`` (nz,))."""
    nnz, nz = data.shape[0], x.shape[0]
    total = 0.0
    for j in range(row_pos.shape[1]):
        p, c = row_pos[r, j], row_col[r, j]
        if p < nnz and c < nz:
            total += data[p] * x[c]
    return total


@jit
def row_abs_dot(data: np.ndarray, row_pos: np.ndarray, row_col: np.ndarray, r: int, x: np.ndarray) -> float:
    """``|A[r]| . |x|``: the scale of the rounding of ``A[r] . x``."""
    nnz, nz = data.shape[0], x.shape[0]
    total = 0.0
    for j in range(row_pos.shape[1]):
        p, c = row_pos[r, j], row_col[r, j]
        if p < nnz and c < nz:
            total += abs(data[p] * x[c])
    return total


@jit
def row_norm(data: np.ndarray, row_pos: np.ndarray, r: int) -> float:
    """``max_j |A[r, j]|`` (the scale of a row's violation), 0 for an empty row."""
    nnz = data.shape[0]
    out = 0.0
    for j in range(row_pos.shape[1]):
        p = row_pos[r, j]
        if p < nnz and abs(data[p]) > out:
            out = abs(data[p])
    return out


@jit
def row_dense(data: np.ndarray, row_pos: np.ndarray, row_col: np.ndarray, r: int, scale: float,
              out: np.ndarray) -> None:
    """``out[:] = scale * A[r]`` as a dense row (nz,)."""
    nnz, nz = data.shape[0], out.shape[0]
    out[:] = 0.0
    for j in range(row_pos.shape[1]):
        p, c = row_pos[r, j], row_col[r, j]
        if p < nnz and c < nz:
            out[c] = scale * data[p]
