"""The paper's qualitative claims, scored per reading (``falsify readings``).

On each scenario, a combination of readings scores four claims of Sec. IV
(Figs. 3-5):

* the hierarchical controller **completes** (every agent at its goal);
* the CBF-QP baseline under the same low-level readings **does not**;
* the hierarchical run is **safe** (Problem 1.1 at the samples, within the
  outcomes' 1 nm slack) and
* **connected** (Problem 1.2: every group's proximity graph at every sample).

A combination *reproduces* a figure when all four hold on its scenario
(Fig. 3 apartment, Fig. 4 crossing, Fig. 5 narrow).  Outcomes and margins
are those of :mod:`falsify.outcomes`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from reference.atomic import write_json_atomic, write_text_atomic
from reference.readings import format_value, reading
from reports.reading_figure import outcome_grid_png

from .reading_sweep import Combination, SweepConfig, load_run

__all__ = ["FIGURES", "Claims", "Row", "claims", "rows", "markdown", "write_report"]

FIGURES = {"apartment": "Fig. 3", "crossing": "Fig. 4", "narrow": "Fig. 5"}
_SHORT = {"completed": "done", "deadlocked": "dead", "collided": "COLL", "disconnected": "DISC", "timed out": "time",
          "capped": "cap", "unavailable": "n/a", "error": "ERR", "missing": "-"}


@dataclass(frozen=True)
class Claims:
    """The four claims on one scenario (module docstring); None where a run is missing."""

    completes: bool | None
    baseline_stalls: bool | None
    safe: bool | None
    connected: bool | None

    @property
    def held(self) -> int:
        return sum(bool(c) for c in (self.completes, self.baseline_stalls, self.safe, self.connected))

    @property
    def reproduces(self) -> bool:
        return self.held == 4


def claims(hierarchical: Mapping[str, Any] | None, baseline: Mapping[str, Any] | None) -> Claims:
    """The claims from the two run records (``falsify.paper.RunResult.to_json``)."""
    ok = hierarchical is not None and hierarchical["outcome"] not in ("error", "unavailable")
    base_ok = baseline is not None and baseline["outcome"] not in ("error", "unavailable")
    margin = None if hierarchical is None else hierarchical.get("margin_connectivity")
    return Claims(
        completes=None if hierarchical is None else hierarchical["outcome"] == "completed",
        baseline_stalls=None if baseline is None else base_ok and baseline["outcome"] != "completed",
        safe=None if hierarchical is None else ok and hierarchical["outcome"] != "collided",
        connected=None if hierarchical is None else ok and (margin is None or margin >= 0),
    )


@dataclass(frozen=True)
class Row:
    """One combination: its varied readings, outcomes and claims per scenario."""

    index: int
    varied: Mapping[str, Any]
    outcomes: Mapping[tuple[str, str], str]
    claims: Mapping[str, Claims]

    @property
    def score(self) -> int:
        return sum(c.held for c in self.claims.values())

    @property
    def figures(self) -> tuple[str, ...]:
        return tuple(FIGURES.get(s, s) for s, c in self.claims.items() if c.reproduces)

    def to_json(self) -> dict[str, Any]:
        return {"index": self.index, "varied": dict(self.varied), "score": self.score, "figures": list(self.figures),
                "outcomes": {f"{s}/{k}": v for (s, k), v in self.outcomes.items()},
                "claims": {s: {"completes": c.completes, "baseline_stalls": c.baseline_stalls, "safe": c.safe,
                               "connected": c.connected} for s, c in self.claims.items()}}


def rows(out: Path, config: SweepConfig, combos: Sequence[Combination]) -> list[Row]:
    """One :class:`Row` per combination, from the run files in ``out``."""
    result = []
    for index, combo in enumerate(combos):
        records = {k: (load_run(out, r.key) or {}).get("result") for k, r in combo.runs.items()}
        outcomes = {k: (rec or {}).get("outcome", "missing") for k, rec in records.items()}
        per = {s: claims(records.get((s, "hierarchical")), records.get((s, "cbfqp"))) for s in config.scenarios}
        result.append(Row(index, combo.varied, outcomes, per))
    return result


def _value(name: str, value: Any) -> str:
    r = reading(name)
    return format_value(value, r.numeric.units if r.numeric else "")


def markdown(table: Sequence[Row], config: SweepConfig) -> str:
    """The sweep as Markdown: the table (best score first), the readings that
    reproduce each figure, and how often each claim held."""
    names = list(dict.fromkeys(n for row in table for n in row.varied))
    head = ["#", *names, *(f"{s} (H / C)" for s in config.scenarios), "claims", "figures"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in sorted(table, key=lambda r: (-r.score, r.index)):
        cells = [str(row.index), *(_value(n, row.varied[n]) if n in row.varied else "" for n in names)]
        cells += [f"{_SHORT.get(row.outcomes.get((s, 'hierarchical'), 'missing'), '?')} / "
                  f"{_SHORT.get(row.outcomes.get((s, 'cbfqp'), 'missing'), '?')}" for s in config.scenarios]
        cells += [f"{row.score}/{4 * len(config.scenarios)}", ", ".join(row.figures) or "-"]
        lines.append("| " + " | ".join(cells) + " |")
    text = [
        f"# Readings of the paper: sweep ({config.name})", "",
        f"{len(table)} combinations of {', '.join(config.vary) or 'no varied reading'} on top of the "
        f"`{config.base_set}` set" + (f" with {', '.join(f'{k}={v}' for k, v in config.fixed.items())}" if config.fixed
                                       else "") + "; runs capped at "
        + (f"{config.steps} steps" if config.steps else "the scenarios' max_steps")
        + (f" and {config.wall:g} s" if config.wall else "") + f", stopped after {config.deadlock_window} "
        "steps of mean speed below u_min. H: the hierarchical controller, C: the CBF-QP baseline under the same "
        "low-level readings. Outcomes: done (completed), dead (deadlocked), cap (step or wall cap), time "
        "(ran max_steps), COLL (collided), DISC (disconnected), ERR. Claims per scenario: H completes, C does "
        "not, H safe, H connected.", "", *lines, "", "## Readings that reproduce each figure", "",
    ]
    for s in config.scenarios:
        good = [r for r in table if r.claims[s].reproduces]
        listed = "; ".join(", ".join(f"{n}={_value(n, v)}" for n, v in r.varied.items()) or "base set" for r in good)
        text.append(f"- {FIGURES.get(s, s)} ({s}): {len(good)} of {len(table)}" + (f": {listed}" if good else ""))
    text += ["", "## How often each claim held", ""]
    for s in config.scenarios:
        c = [r.claims[s] for r in table]
        text.append(f"- {s}: H completes {sum(bool(x.completes) for x in c)}, C does not "
                    f"{sum(bool(x.baseline_stalls) for x in c)}, H safe {sum(bool(x.safe) for x in c)}, "
                    f"H connected {sum(bool(x.connected) for x in c)} (of {len(c)})")
    return "\n".join(text) + "\n"


def write_report(out: Path, config: SweepConfig, combos: Sequence[Combination]) -> dict[str, Path]:
    """``readings.md``, ``readings.json`` and the outcome figure ``readings.png`` into ``out``."""
    table = rows(out, config, combos)
    paths = {"markdown": out / "readings.md", "json": out / "readings.json", "figure": out / "readings.png"}
    write_text_atomic(paths["markdown"], markdown(table, config))
    write_json_atomic(paths["json"], {"schema": "reading-sweep/1", "config": config.to_json(),
                                      "rows": [r.to_json() for r in table]})
    labels = [f"{row.index}: " + (" / ".join(_value(n, v) for n, v in row.varied.items()) or "base set")
              for row in table]
    columns = [f"{s}\n{k[0].upper()}" for s in config.scenarios for k in ("hierarchical", "cbfqp")]
    cells = [[row.outcomes.get((s, k), "missing") for s in config.scenarios for k in ("hierarchical", "cbfqp")]
             for row in table]
    png = outcome_grid_png(labels, columns, cells, title=f"Outcome per reading ({config.name}): "
                                                          f"{' / '.join(config.vary)}")
    tmp = paths["figure"].with_suffix(".png.tmp")
    tmp.write_bytes(png)
    tmp.replace(paths["figure"])
    return paths

