"""The versioned regression corpus shipped with the suite (``falsify/corpus``).

``manifest.json`` (``corpus/1``) lists the entries -- the built-in scenarios,
the counterexamples found so far, hand-made edge cases -- each with a
simulation length and the reference's recorded outcome (verdict and margin
of every property) for each reference controller kind.  The gate compares an
implementation's verdicts with these records: a property the reference keeps
but the implementation violates is a regression; one the reference violates
too is a known failure of the paper's controller, listed separately.

:func:`record_outcomes` re-runs the reference and rewrites the outcomes
(for maintainers, after a deliberate change of the reference).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import reference
from reference.atomic import write_json_atomic
from reference.json_numbers import json_number
from reference import schemas

from ..controllers import ControllerSpec
from ..errors import FalsifyError
from ..evaluate import DEFAULT_PROPERTIES, evaluate
from ..search.counterexample import Counterexample

__all__ = ["CORPUS_DIR", "SCHEMA", "CorpusEntry", "load_corpus", "record_outcomes"]

CORPUS_DIR = Path(__file__).resolve().parent.parent / "corpus"
SCHEMA = schemas.CORPUS


@dataclass(frozen=True, eq=False)
class CorpusEntry:
    """One regression case.

    Attributes
    ----------
    id : str
    kind : str
        ``builtin``, ``counterexample`` or ``edge-case``.
    source : str
        ``builtin:NAME`` or a path relative to the corpus directory.
    scenario : reference.Scenario
    steps : int
    outcomes : mapping
        Reference controller kind -> property id -> {"verdict", "margin"}.
    note : str
    """

    id: str
    kind: str
    source: str
    scenario: reference.Scenario
    steps: int
    outcomes: Mapping[str, Mapping[str, Mapping[str, Any]]] = field(default_factory=dict)
    note: str = ""

    def reference_verdict(self, kind: str, property_id: str) -> str | None:
        return self.outcomes.get(kind, {}).get(property_id, {}).get("verdict")

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "kind": self.kind, "source": self.source, "steps": self.steps, "note": self.note,
                "outcomes": {k: dict(v) for k, v in self.outcomes.items()}}


def _scenario(source: str, directory: Path) -> reference.Scenario:
    if source.startswith("builtin:"):
        return reference.builtin_scenario(source.removeprefix("builtin:"))
    path = directory / source
    data = json.loads(path.read_text())
    if data.get("schema") == schemas.COUNTEREXAMPLE:
        return Counterexample.from_json(data, str(path)).scenario
    return reference.load_scenario(path)


def load_corpus(directory: str | Path = CORPUS_DIR) -> tuple[int, tuple[CorpusEntry, ...]]:
    """The corpus version and its entries.

    Raises
    ------
    FalsifyError
        When the manifest or an entry is missing or invalid.
    """
    directory = Path(directory)
    path = directory / "manifest.json"
    try:
        manifest = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise FalsifyError(f"{path}: cannot read the corpus manifest ({exc})") from None
    if manifest.get("schema") != SCHEMA:
        raise FalsifyError(f"{path}: schema: expected {SCHEMA!r}")
    entries = []
    for k, item in enumerate(manifest.get("entries", [])):
        try:
            scenario = _scenario(item["source"], directory)
        except (KeyError, OSError, json.JSONDecodeError, reference.ScenarioError, FalsifyError) as exc:
            raise FalsifyError(f"{path}: entries[{k}]: cannot load its scenario ({exc})") from None
        entries.append(CorpusEntry(item["id"], item["kind"], item["source"], scenario, int(item["steps"]),
                                   item.get("outcomes", {}), item.get("note", "")))
    return int(manifest.get("version", 0)), tuple(entries)


def record_outcomes(directory: str | Path = CORPUS_DIR, *, kinds: Sequence[str] = ("hierarchical", "cbfqp"),
                    solver: str = "cvxpy", property_ids: Sequence[str] = DEFAULT_PROPERTIES,
                    progress=None, only_missing: bool = False) -> int:
    """Re-run the reference on every entry (or, with ``only_missing``, on the
    entries without outcomes) and rewrite the recorded outcomes.

    Returns the new corpus version (the old one plus one).
    """
    directory = Path(directory)
    path = directory / "manifest.json"
    manifest = json.loads(path.read_text())
    version, entries = load_corpus(directory)
    items = []
    for n, entry in enumerate(entries):
        if only_missing and entry.outcomes:
            items.append(entry.to_json())
            continue
        outcomes: dict[str, Any] = {}
        for kind in kinds:
            run = evaluate(entry.scenario, ControllerSpec(kind, solver), property_ids=property_ids, steps=entry.steps)
            outcomes[kind] = {v.property_id: {"verdict": v.status.value, "margin": json_number(v.margin)}
                              for v in run.verdicts}
        items.append({**entry.to_json(), "outcomes": outcomes})
        if progress is not None:
            progress(n + 1, len(entries))
    manifest.update({"version": version + 1, "recorded_with": {"solver": solver, "kinds": list(kinds),
                                                               "suite": reference.__version__},
                     "entries": items})
    write_json_atomic(path, manifest)
    return version + 1
