"""Exception root of the :mod:`reference` package.

Every error the package raises on bad input derives from :class:`ModelError`,
so that command-line front ends can turn it into one clear message and exit
code 2 without catching unrelated exceptions.
"""

from __future__ import annotations

__all__ = ["ModelError", "ScenarioError", "TraceError", "ControllerError"]


class ModelError(Exception):
    """Root of every input error raised by :mod:`reference`."""


class ScenarioError(ModelError):
    """A scenario file or object is malformed or violates Problem 1's preconditions.

    Parameters
    ----------
    message
        What is wrong, naming the field (for example ``agents[3].start``)
        and the offending value.
    source
        The file the scenario came from, if any; prefixed to the message.
    """

    def __init__(self, message: str, source: str | None = None) -> None:
        self.detail = message
        self.source = source
        super().__init__(f"{source}: {message}" if source else message)


class TraceError(ModelError):
    """A trace directory is missing files or columns, or holds bad values."""


class ControllerError(ModelError):
    """A controller name, factory or decision is invalid."""
