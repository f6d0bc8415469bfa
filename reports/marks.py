"""The violations a report marks on its plots (:class:`Mark`)."""

from __future__ import annotations

from dataclasses import dataclass

import reference

__all__ = ["Mark"]


@dataclass(frozen=True)
class Mark:
    """A violation to mark on the plots.

    Attributes
    ----------
    property : str
    step : int or None
        Witness sample (or period) index k.
    t : float or None
        Witness time (s); strictly inside (t_k, t_{k+1}) for ``between_samples``.
    agents : tuple of int
    obstacle : int or None
    value : float or None
        The property's quantity at the witness (distance in m for safety).
    semantics : str or None
    """

    property: str
    step: int | None
    t: float | None
    agents: tuple[int, ...] = ()
    obstacle: int | None = None
    value: float | None = None
    semantics: str | None = None

    def time(self, trace: reference.Trace) -> float | None:
        """The witness time, from ``t`` or the sample of ``step``."""
        if self.t is not None:
            return float(self.t)
        if self.step is not None and 0 <= self.step < len(trace.t):
            return float(trace.t[self.step])
        return None
