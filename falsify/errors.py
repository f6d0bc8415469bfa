"""Exception root of the :mod:`falsify` package."""

from __future__ import annotations

__all__ = ["FalsifyError", "UsageError"]


class FalsifyError(Exception):
    """Root of every input error raised by :mod:`falsify`."""


class UsageError(FalsifyError):
    """A command-line argument or combination of arguments is invalid."""
