"""A dependency-free progress display for long commands, on standard error.

On a terminal it is a bar redrawn in place (at most ten times a second);
anywhere else -- a CI log, ``2>log`` -- it is a plain line with the rate and
the estimated time left, at most one every :data:`LINE_INTERVAL_S` seconds,
so that a long run shows it is alive without flooding the log.  ``--quiet``
turns it off altogether.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, TextIO

from reports.text import duration_text

__all__ = ["Progress", "LINE_INTERVAL_S"]

LINE_INTERVAL_S = 10.0
_REDRAW_S = 0.1


class Progress:
    """``Progress(total, label)`` then ``update(done, **figures)`` and ``close()``.

    Parameters
    ----------
    total : int
        Units of work (steps, scenarios).
    label : str
        Shown first.
    stream : text stream, optional
        Defaults to ``sys.stderr``.
    enabled : bool, optional
        False draws nothing (``--quiet``).
    unit : str
    interval : float, optional
        Seconds between two lines when ``stream`` is not a terminal (default :data:`LINE_INTERVAL_S`).
    clock : callable, optional
        Monotonic seconds (``time.monotonic``).
    """

    def __init__(self, total: int, label: str, *, stream: TextIO | None = None, enabled: bool | None = None,
                 unit: str = "it", interval: float | None = None, clock: Callable[[], float] = time.monotonic) -> None:
        self.total = max(int(total), 1)
        self.label = label
        self.unit = unit
        self.stream = stream or sys.stderr
        self.enabled = True if enabled is None else enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval = LINE_INTERVAL_S if interval is None else interval
        self.clock = clock
        self.started = clock()
        self._first: tuple[float, int] | None = None  # (time, units) of the first update: the rate counts from it
        self._last_draw = self.started
        self._width = 0

    def _rate(self, done: int, now: float) -> float:
        t0, done0 = self._first or (self.started, 0)
        return (done - done0) / max(now - t0, 1e-9)

    def _text(self, done: int, now: float, figures: dict[str, object]) -> str:
        rate = self._rate(done, now)
        speed = f"{rate:.1f} {self.unit}/s" if rate >= 1 else f"{60 * rate:.1f} {self.unit}/min"
        eta = duration_text((self.total - done) / rate) if rate > 0 else "unknown"
        extra = "".join(f", {v} {k}" for k, v in figures.items())
        return f"{done}/{self.total} {self.unit} ({100 * min(done / self.total, 1.0):.0f} %){extra}; {speed}, ETA {eta}"

    def update(self, done: int, **figures: object) -> None:
        """Show ``done`` units finished and extra ``figures`` (name=value, shown as "value name").

        The first update sets the origin of the rate: a resumed run calls it
        before its first new unit, with the units done by earlier runs.
        """
        if not self.enabled:
            return
        now = self.clock()
        if self._first is None:
            self._first = (now, done)
        if self.tty:
            if done < self.total and now - self._last_draw < _REDRAW_S:
                return
            frac = min(done / self.total, 1.0)
            bar = "#" * int(24 * frac) + "-" * (24 - int(24 * frac))
            line = f"\r{self.label} [{bar}] {self._text(done, now, figures)}"
            self._width = max(self._width, len(line))
            self.stream.write(line.ljust(self._width))
        else:
            if now - self._last_draw < self.interval:
                return
            self.stream.write(f"{self.label}: {self._text(done, now, figures)}\n")
        self._last_draw = now
        self.stream.flush()

    def close(self) -> None:
        """Clear the bar's line (a terminal); lines stay."""
        if self.enabled and self.tty and self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self.stream.flush()
