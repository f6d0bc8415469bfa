"""``python -m reference.qp.compiled``: compile the kernels into numba's on-disk cache."""

from . import warm

print(f"compiled kernel ready in {warm():.1f} s", flush=True)
