"""The one way the kernels are compiled: nopython, cached on disk, no fast-math.

Fast-math is off so that the kernels round like NumPy (IEEE semantics, no
reassociation), which the differential tests against the NumPy path rely on.
"""

from __future__ import annotations

import numba

__all__ = ["jit"]

jit = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy")
