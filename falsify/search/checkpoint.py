"""Per-run checkpoints of a campaign shard, and the clean-up of what a killed
writer leaves behind.

While a shard runs, every finished run is appended to
``shards/NNNNN.log.jsonl`` (one JSON object per line, flushed and synced
before the search goes on), after a header line naming the shard.  When the
shard is done its result is written atomically to ``shards/NNNNN.json`` and
the log is removed.  A kill therefore loses at most the run in flight:

* a torn last line (the writer died inside ``write``) is not a record: it
  is cut off when the log is read again;
* ``.NNNNN.json.*.tmp`` files of an interrupted atomic write are never read
  as results (only ``NNNNN.json`` is) and are removed on resume.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any, Mapping

from reference import schemas
from reference.json_numbers import json_text

__all__ = ["LOG_SCHEMA", "RunLog", "result_path", "log_path", "remove_leftovers"]

LOG_SCHEMA = schemas.SHARD_LOG


def result_path(out: Path, index: int) -> Path:
    """``out/shards/NNNNN.json``: a finished shard's result."""
    return out / "shards" / f"{index:05d}.json"


def log_path(out: Path, index: int) -> Path:
    """``out/shards/NNNNN.log.jsonl``: the checkpoint of a shard in progress."""
    return out / "shards" / f"{index:05d}.log.jsonl"


class RunLog:
    """The append-only checkpoint of one shard.

    Parameters
    ----------
    path : Path
    shard : mapping
        The shard's JSON; a log whose header names another shard is discarded.
    """

    def __init__(self, path: Path, shard: Mapping[str, Any]) -> None:
        self.path = path
        self.shard = dict(shard)

    def read(self, *, repair: bool = True) -> list[dict[str, Any]]:
        """The records written so far (after the header); with ``repair``, a torn
        or foreign tail is cut off the file so that appends continue after the last good record."""
        try:
            data = self.path.read_bytes()
        except FileNotFoundError:
            return []
        records: list[dict[str, Any]] = []
        good = 0
        for line in data.splitlines(keepends=True):
            record = _parse(line)
            if record is None or (good == 0 and record != self._header()):
                break
            if good:
                records.append(record)
            good += len(line)
        if repair and good < len(data):
            self._truncate(good)
        return records

    def append(self, record: Mapping[str, Any]) -> None:
        """Add one record durably (the header first, on the first call)."""
        lines = "" if self.path.exists() and self.path.stat().st_size else _line(self._header())
        with open(self.path, "a", encoding="utf-8") as f:
            f.write(lines + _line(record))
            f.flush()
            os.fsync(f.fileno())

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)

    def _header(self) -> dict[str, Any]:
        return {"schema": LOG_SCHEMA, "shard": self.shard}

    def _truncate(self, size: int) -> None:
        with open(self.path, "r+b") as f:
            f.truncate(size)
            f.flush()
            os.fsync(f.fileno())


def _line(record: Mapping[str, Any]) -> str:
    return json_text(record, separators=(",", ":")) + "\n"


def _parse(line: bytes) -> dict[str, Any] | None:
    if not line.endswith(b"\n"):
        return None
    try:
        record = json.loads(line)
    except (UnicodeDecodeError, json.JSONDecodeError):
        return None
    return record if isinstance(record, dict) else None


def remove_leftovers(out: Path, done: set[int]) -> list[Path]:
    """Delete what interrupted atomic writes left in a campaign directory
    (``.*.tmp`` files and directories, ``.*.old`` directories), and the logs
    of shards whose result was written before their log could be removed.

    Returns the removed paths.
    """
    removed = []
    for directory in (out, out / "shards", out / "counterexamples"):
        for path in sorted([*directory.glob(".*.tmp"), *directory.glob(".*.old")]):
            shutil.rmtree(path) if path.is_dir() else path.unlink(missing_ok=True)
            removed.append(path)
    for index in sorted(done):
        path = log_path(out, index)
        if path.exists():
            path.unlink()
            removed.append(path)
    return removed
