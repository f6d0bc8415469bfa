"""The OSQP build's per-step kernel, compiled with numba.

Everything here works on the padded arrays of the OSQP build
(:mod:`reference.qp.osqp_assembly`) with loops over blocks and rows inside
compiled code.  Nothing of it is imported by ``import reference``: numba and
the kernels load on the first solve that uses them, and compiled kernels are
kept in numba's on-disk cache, so only the first run on a machine compiles
(``docs/architecture.md``).  The cvxpy reference and the certificate check
never use this package.
"""
