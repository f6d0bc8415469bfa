"""Which kind of result directory this is, and the loader that reads it.

Loaders are pluggable: a loader has a ``kind``, ``detect(directory)`` and
``load(directory) -> Report``.  The built-in ones read campaign directories
(``falsify search``), trace directories (``falsify simulate`` / ``check``)
and any *campaign-like* directory whose ``summary.json`` names its ``kind``
(e.g. the regression gate's): such a summary is dispatched to the loader
registered for that kind, or read like a campaign summary (``table`` and
``counterexamples``) when none is registered.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path
from typing import Any, Iterator, Protocol, runtime_checkable

from .errors import NotAResultDirectory, ResultFormatError
from .model import Report

__all__ = ["Loader", "register_loader", "registered_loader", "loaders", "find_loader", "load_directory", "read_json",
           "read_summary"]


@runtime_checkable
class Loader(Protocol):
    """Reads one kind of result directory into a :class:`~reports.model.Report`."""

    kind: str

    def detect(self, directory: Path) -> bool:  # pragma: no cover - protocol
        """Whether ``directory`` is of this kind (cheap: looks at file names and ``summary.json``)."""
        ...

    def load(self, directory: Path) -> Report:  # pragma: no cover - protocol
        """Read the stored results; raises :class:`~reports.errors.ReportError` naming the file and field."""
        ...


_LOADERS: list[Loader] = []


def register_loader(loader: Loader) -> Loader:
    """Register ``loader`` ahead of the others (it replaces one of the same kind).

    Returns the loader, so that it can be used as a class decorator on an
    instance factory or called directly.
    """
    if not isinstance(loader, Loader):
        raise TypeError(f"register_loader: {loader!r} lacks kind, detect() or load()")
    _LOADERS[:] = [loader] + [other for other in _LOADERS if other.kind != loader.kind]
    return loader


@contextlib.contextmanager
def registered_loader(loader: Loader) -> Iterator[Loader]:
    """Register ``loader`` (as :func:`register_loader` does) for the ``with`` block only; it is yielded.

    The loaders and their detection order are restored afterwards, whatever
    else the block registered and even when it raises (a loader refused
    with TypeError included).
    """
    saved = list(_LOADERS)
    try:
        yield register_loader(loader)
    finally:
        _LOADERS[:] = saved


def loaders() -> tuple[Loader, ...]:
    """The registered loaders, in detection order."""
    return tuple(_LOADERS)


def read_json(path: Path) -> Any:
    """Parse a JSON file, or raise :class:`ResultFormatError` naming it."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ResultFormatError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ResultFormatError(f"{path}: not JSON ({exc})") from None


def read_summary(directory: Path) -> dict[str, Any] | None:
    """``directory/summary.json`` as an object, None when absent."""
    path = directory / "summary.json"
    if not path.is_file():
        return None
    data = read_json(path)
    if not isinstance(data, dict):
        raise ResultFormatError(f"{path}: expected a JSON object")
    return data


def find_loader(directory: str | Path) -> Loader:
    """The loader for ``directory``.

    Raises
    ------
    NotAResultDirectory
        When no loader recognises it.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise NotAResultDirectory(f"{directory}: not a directory")
    summary = read_summary(directory) if (directory / "summary.json").is_file() else None
    kind = summary.get("kind") if summary is not None else None
    if isinstance(kind, str) and kind:
        for loader in _LOADERS:
            if loader.kind == kind:
                return loader
    for loader in _LOADERS:
        if loader.detect(directory):
            return loader
    raise NotAResultDirectory(
        f"{directory}: not a result directory (expected a campaign directory with campaign.json and summary.json, "
        "a directory whose summary.json names its \"kind\" (e.g. a gate), or a trace directory with scenario.json "
        "and states.csv)"
    )


def load_directory(directory: str | Path) -> Report:
    """Detect the kind of ``directory`` and read its stored results."""
    directory = Path(directory)
    return find_loader(directory).load(directory)
