"""Resolve a SCENARIO argument: a built-in name or a scenario file."""

from __future__ import annotations

from pathlib import Path

import reference

__all__ = ["resolve_scenario"]


def resolve_scenario(value: str) -> reference.Scenario:
    """The built-in scenario named ``value``, else the scenario file at ``value``.

    Raises
    ------
    reference.ScenarioError
        When ``value`` is neither a built-in name nor a readable valid file.
    """
    if value in reference.builtin_names():
        return reference.builtin_scenario(value)
    path = Path(value)
    if not path.exists():
        raise reference.ScenarioError(
            f"{value!r} is neither a built-in scenario ({', '.join(reference.builtin_names())}) nor a file"
        )
    return reference.load_scenario(path)
