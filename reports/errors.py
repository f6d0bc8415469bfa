"""Exception root of the :mod:`reports` package."""

from __future__ import annotations

__all__ = ["ReportError", "NotAResultDirectory", "ResultFormatError"]


class ReportError(Exception):
    """Root of every error raised by :mod:`reports`."""


class NotAResultDirectory(ReportError):
    """The directory holds no campaign, gate or trace results."""


class ResultFormatError(ReportError):
    """A stored result file is unreadable or lacks a field the report needs."""
