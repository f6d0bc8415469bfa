"""One BLAS thread per worker process: campaigns and sweeps run one simulation
per core, and a multithreaded BLAS in each would oversubscribe the machine."""

from __future__ import annotations

import os
from contextlib import contextmanager
from typing import Iterator

__all__ = ["THREAD_VARIABLES", "one_blas_thread", "default_one_blas_thread"]

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Set the thread variables to 1 for the processes spawned inside the block
    (they read them at start-up), and restore them afterwards."""
    saved = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    os.environ.update({name: "1" for name in THREAD_VARIABLES})
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def default_one_blas_thread() -> None:
    """In a worker: one BLAS thread unless the user set the variables."""
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
