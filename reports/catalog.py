"""What each property id claims, where in the paper, and the units of its
margin -- read from the :mod:`properties` registry (metadata only: reports
never evaluate a property, they render stored verdicts)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

__all__ = ["PropertyInfo", "property_info"]

# Pseudo-properties that the falsifier records but that are not in the registry.
_EXTRA = {
    "controller.fault": ("the controller under test returns finite controls without raising",
                         "docs/architecture.md", ""),
}


@dataclass(frozen=True)
class PropertyInfo:
    """Metadata of a property id.

    Attributes
    ----------
    id : str
    title : str
        What the property claims (empty when the id is unknown).
    source : str
        Where in the paper (``Problem 1.1``, ``Theorem 1``, ...).
    units : str
        Units of the margin (``m``, ``1``, ``m/s``, ``count``).
    """

    id: str
    title: str = ""
    source: str = ""
    units: str = ""

    @property
    def heading(self) -> str:
        """``title (source)``, or the id alone when nothing is known."""
        if not self.title:
            return self.id
        return f"{self.title} ({self.source})" if self.source else self.title


@lru_cache(maxsize=None)
def property_info(property_id: str) -> PropertyInfo:
    """Metadata of ``property_id``; unknown ids get an empty record.

    Parameters
    ----------
    property_id : str

    Returns
    -------
    PropertyInfo
    """
    if property_id in _EXTRA:
        return PropertyInfo(property_id, *_EXTRA[property_id])
    try:
        from properties import PROPERTIES
    except ImportError:  # pragma: no cover - the suite always installs properties
        return PropertyInfo(property_id)
    prop = PROPERTIES.get(property_id)
    if prop is None:
        return PropertyInfo(property_id)
    return PropertyInfo(property_id, str(getattr(prop, "title", "")), str(getattr(prop, "source", "")),
                        str(getattr(prop, "units", "")))
