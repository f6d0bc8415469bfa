"""Atomic file and directory writes, so that an interrupted run never leaves
a half-written result behind (a reader sees the old content or the new)."""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from .json_numbers import json_text

__all__ = ["write_text_atomic", "write_json_atomic", "replace_directory", "umask_mode"]


def umask_mode(mode: int) -> int:
    """``mode`` (0o666 for files, 0o777 for directories) less the process umask,
    as ``open`` and ``mkdir`` give; the temporary files here start at 0600/0700."""
    mask = os.umask(0)
    os.umask(mask)
    return mode & ~mask


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, umask_mode(0o666))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_atomic(path: str | Path, data: Any) -> None:
    """Write ``data`` as indented JSON atomically, non-finite numbers by :mod:`reference.json_numbers`."""
    write_text_atomic(path, json_text(data, indent=2, sort_keys=False) + "\n")


@contextmanager
def replace_directory(out: str | Path) -> Iterator[Path]:
    """Yield a fresh temporary directory that replaces ``out`` on success.

    On an exception the temporary directory is removed and ``out`` is left
    exactly as it was.  The caller decides beforehand whether ``out`` may be
    replaced.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        tmp.chmod(umask_mode(0o777))
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
        old.rmdir()
        out.rename(old)
        tmp.rename(out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        tmp.rename(out)
