"""Exception root of the :mod:`properties` package.

A property never raises on a trace that *violates* it -- that is a verdict.
It raises :class:`PropertyError` only for bad requests: an unknown property
id, an invalid option value, a solver that is not a solver.
"""

from __future__ import annotations

__all__ = ["PropertyError", "UnknownPropertyError", "OptionError"]


class PropertyError(Exception):
    """Root of every error raised by :mod:`properties` on bad input."""


class UnknownPropertyError(PropertyError):
    """A property id or selector names no registered property."""


class OptionError(PropertyError):
    """An option of :class:`properties.Options` has an invalid name or value."""
