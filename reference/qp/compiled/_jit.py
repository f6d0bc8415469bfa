"""The one way the kernels are compiled: nopython, cached on disk, no fast-math.

Fast-math is off so that the kernels round like NumPy (IEEE semantics, no
reassociation), which the differential tests against the NumPy path rely on.

numba's on-disk cache checks only the source file of the function it
caches, not the files of the functions it calls: a kernel compiled against
an older ``active_set.py`` would be loaded unchanged.  The cache therefore
lives in a directory named by a hash of every source file of this package
(``__pycache__/numba-<hash>`` beside them, or the user's cache directory
when that is not writable), so that any change compiles everything anew.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path
from typing import Callable, TypeVar

import numba

__all__ = ["jit", "CACHE_DIR"]

F = TypeVar("F", bound=Callable)

_HERE = Path(__file__).resolve().parent


def _cache_dir() -> str:
    digest = hashlib.sha256()
    for source in sorted(_HERE.glob("*.py")):
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    name = f"numba-{digest.hexdigest()[:16]}"
    beside = _HERE / "__pycache__"
    try:
        beside.mkdir(exist_ok=True)
        if os.access(beside, os.W_OK):
            return _fresh(beside, name)
    except OSError:
        pass
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "cbf-deadlock-falsify"
    return _fresh(user, name)


def _fresh(parent: Path, name: str) -> str:
    """``parent / name``; the caches of earlier sources beside it are removed (best effort)."""
    if not (parent / name).exists() and parent.is_dir():
        for stale in parent.glob("numba-*"):
            shutil.rmtree(stale, ignore_errors=True)
    return str(parent / name)


CACHE_DIR = _cache_dir()
"""Where the compiled kernels are cached (see the module docstring)."""

_compile = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy")


def jit(function: F) -> F:
    """``function`` compiled lazily on its first call, cached in :data:`CACHE_DIR`."""
    # numba picks the cache directory when a function is decorated; set it for ours only
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = CACHE_DIR
    try:
        return _compile(function)
    finally:
        numba.config.CACHE_DIR = previous
