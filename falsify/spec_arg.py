"""``--spec FILE``: the user's STL requirements (``properties.stl``), registered as properties."""

from __future__ import annotations

import argparse
from pathlib import Path

from .errors import UsageError

__all__ = ["add_spec_argument", "spec_requirements", "register_spec"]


def add_spec_argument(parser: argparse.ArgumentParser, use: str) -> None:
    parser.add_argument("--spec", type=Path, metavar="FILE",
                        help=f"STL requirements, one 'name := formula' per line over the trace's signals "
                             f"(docs/properties.md, STL requirements); each is property stl.NAME and {use}")


def spec_requirements(path: Path | None) -> tuple:
    """The requirements of ``--spec FILE`` (none without it).

    Raises
    ------
    UsageError
        With the parser's message, for a file that cannot be read or a requirement that does not parse.
    """
    if path is None:
        return ()
    from properties.stl import RequirementError, load_requirements

    try:
        return load_requirements(path)
    except RequirementError as exc:
        raise UsageError(f"--spec: {exc}") from None


def register_spec(requirements) -> tuple[str, ...]:
    """Register ``requirements`` as properties; their ids."""
    from properties.stl import RequirementError, register_requirements

    try:
        return register_requirements(requirements)
    except RequirementError as exc:
        raise UsageError(f"--spec: {exc}") from None
