"""A dependency-free progress bar for long commands.

It draws on standard error only when that is a terminal, so that logs of CI
runs and pipes stay clean; ``--quiet`` turns it off altogether.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """``Progress(total, label)`` then ``update(done, **figures)`` and ``close()``.

    Parameters
    ----------
    total : int
        Units of work (steps, runs).
    label : str
        Shown before the bar.
    stream : text stream, optional
        Defaults to ``sys.stderr``.
    enabled : bool, optional
        Defaults to whether ``stream`` is a terminal.
    """

    def __init__(self, total: int, label: str, *, stream: TextIO | None = None, enabled: bool | None = None, unit: str = "it") -> None:
        self.total = max(int(total), 1)
        self.label = label
        self.unit = unit
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.started = time.monotonic()
        self._last_draw = 0.0
        self._width = 0

    def update(self, done: int, **figures: object) -> None:
        """Redraw with ``done`` units finished and extra ``figures`` (name=value)."""
        if not self.enabled:
            return
        now = time.monotonic()
        if done < self.total and now - self._last_draw < 0.1:
            return
        self._last_draw = now
        frac = min(done / self.total, 1.0)
        bar = "#" * int(24 * frac) + "-" * (24 - int(24 * frac))
        rate = done / max(now - self.started, 1e-9)
        extra = "".join(f" {k}={v}" for k, v in figures.items())
        line = f"\r{self.label} [{bar}] {done}/{self.total} {rate:.1f} {self.unit}/s{extra}"
        self._width = max(self._width, len(line))
        self.stream.write(line.ljust(self._width))
        self.stream.flush()

    def close(self) -> None:
        """Clear the bar's line."""
        if self.enabled and self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self.stream.flush()
