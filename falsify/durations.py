"""Durations on the command line: ``30s``, ``5m``, ``1h30m``, ``90`` (seconds)."""

from __future__ import annotations

import re

from .errors import UsageError

__all__ = ["parse_duration"]

_UNITS = {"": 1.0, "s": 1.0, "m": 60.0, "min": 60.0, "h": 3600.0}
_PART = re.compile(r"(\d+(?:\.\d*)?|\.\d+)\s*(min|[smh]?)")


def parse_duration(text: str, option: str) -> float:
    """Seconds in ``text`` (a number with an optional unit s, m/min or h, or several, as ``1h30m``).

    Raises
    ------
    UsageError
        Naming ``option`` when ``text`` is not a positive duration.
    """
    compact = text.strip().lower()
    parts = list(_PART.finditer(compact))
    if not compact or "".join(p.group(0) for p in parts).replace(" ", "") != compact.replace(" ", "") \
            or (len(parts) > 1 and not all(p.group(2) for p in parts)):
        raise UsageError(f"{option}: expected a duration such as 30s, 5m or 1h30m, got {text!r}")
    seconds = sum(float(p.group(1)) * _UNITS[p.group(2)] for p in parts)
    if seconds <= 0:
        raise UsageError(f"{option}: expected a positive duration, got {text!r}")
    return seconds
