"""Smaller padded blocks inside larger ones, for the OSQP build (:mod:`reference.qp.osqp_build`).

An agent's OSQP workspace has its own padding, at most the step's assembly's
(:func:`within`, :func:`capped`); :func:`submap` says where the entries of
its block sit in the assembled one, which also carries stored solutions over
when the assembly grows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .osqp_pattern import BlockPattern, Padding

__all__ = ["SubMap", "submap", "within", "capped"]


@dataclass(frozen=True)
class SubMap:
    """Where the entries of a smaller padded block sit in a larger one."""

    var: np.ndarray
    con: np.ndarray
    nnz: np.ndarray


def submap(big: BlockPattern, small: BlockPattern) -> SubMap:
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
    return SubMap(var=var, con=con, nnz=nnz)


def within(small: Padding, big: Padding) -> bool:
    """Whether ``small``'s block embeds in ``big``'s (same alpha-bound rows)."""
    return (small.obstacles <= big.obstacles and small.neighbours <= big.neighbours
            and small.connected <= big.connected and small.alpha_bounds == big.alpha_bounds)


def capped(p: Padding, big: Padding) -> Padding:
    """``p`` clipped to ``big`` (an agent's workspace never outgrows the step's assembly)."""
    return Padding(min(p.obstacles, big.obstacles), min(p.neighbours, big.neighbours),
                   min(p.connected, big.connected), big.alpha_bounds)
