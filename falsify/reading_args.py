"""The command-line options that select readings of the paper, shared by every
command that names a controller: ``--reading NAME=VALUE`` (repeatable) and
``--readings SET`` (``reference.readings``)."""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from reference.reading_apply import applies, select
from reference.readings import READING_SETS, ReadingError, reading, reading_names

from .errors import UsageError

__all__ = ["ReadingChoice", "add_reading_arguments", "reading_choice", "parse_pairs"]


@dataclass(frozen=True)
class ReadingChoice:
    """A named reading set (or none) and single readings on top of it."""

    set_name: str | None = None
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return self.set_name is not None or bool(self.overrides)

    def for_controller(self, kind: str, *, only_concerning: bool = False) -> dict[str, Any]:
        """The resolved selection for controller ``kind``: the set restricted to
        the readings that concern it, the single readings checked against it
        (or, with ``only_concerning``, those that do not concern it left out:
        for commands that run several controllers).

        Raises
        ------
        UsageError
            For an unknown set, reading or value (the message lists the known ones).
        """
        try:
            overrides = dict(self.overrides)
            if only_concerning:
                overrides = {k: v for k, v in overrides.items() if applies(reading(k), kind)}
            return select(self.set_name, overrides, kind)
        except ReadingError as exc:
            raise UsageError(f"--reading: {exc}") from None


def add_reading_arguments(parser: argparse.ArgumentParser, *, subject: str = "the controller") -> None:
    """Add ``--reading`` and ``--readings`` to ``parser``."""
    group = parser.add_argument_group("readings of the paper (docs/formalization.md, section Readings)")
    group.add_argument("--reading", action="append", default=[], metavar="NAME=VALUE",
                       help=f"run {subject} under this reading (repeatable; known readings: {', '.join(reading_names())})")
    group.add_argument("--readings", metavar="SET",
                       help=f"a named reading set for {subject} ({', '.join(READING_SETS)}; default: no selection, "
                            "i.e. the default set); --reading values override it")


def reading_choice(args: argparse.Namespace) -> ReadingChoice:
    """The :class:`ReadingChoice` of parsed ``args``.

    Raises
    ------
    UsageError
        For a malformed ``NAME=VALUE``, a reading given twice, or an unknown set.
    """
    set_name = getattr(args, "readings", None)
    if set_name is not None and set_name not in READING_SETS:
        raise UsageError(f"--readings: unknown reading set {set_name!r} (known: {', '.join(READING_SETS)})")
    return ReadingChoice(set_name, parse_pairs(getattr(args, "reading", None) or ()))


def parse_pairs(items: Sequence[str]) -> dict[str, str]:
    """``NAME=VALUE`` strings as a mapping (values stay text; readings parse them)."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise UsageError(f"--reading: expected NAME=VALUE, got {item!r} (known readings: {', '.join(reading_names())})")
        if name in out:
            raise UsageError(f"--reading: {name} given twice")
        out[name] = value
    return out
