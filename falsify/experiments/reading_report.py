"""The paper's qualitative claims, scored per reading (``falsify readings``).

On each scenario, a combination of readings scores four claims of Sec. IV
(Figs. 3-5):

* the hierarchical controller **completes** (every agent at its goal);
* the CBF-QP baseline under the same low-level readings **does not**;
* the hierarchical run is **safe** (Problem 1.1 at the samples, within the
  outcomes' 1 nm slack) and
* **connected** (Problem 1.2: every group's proximity graph at every sample).

A combination *reproduces* a figure when all four hold on its scenario
(Fig. 3 apartment, Fig. 4 crossing, Fig. 5 narrow).  On any other scenario
-- a variant, or a family's example such as ``disc-ahead@3``, the situation
of Fig. 2 -- the paper claims nothing of the CBF-QP, so the hierarchical
controller's three claims decide; a family's figure is reproduced when they
hold on every example of it in the sweep.  Outcomes and margins are those of
:mod:`falsify.experiments.outcomes`.

The **charitable** combination (:func:`charitable`) is the one that
reproduces the most of Figs. 3-5: the most figures, then the most claims,
then the largest share of agents its hierarchical runs bring to their goals
on the paper's scenarios (the graded form of "completes"); ties broken
toward the most literal (the most varied readings at their ``literal``
value, ``reference.readings.LITERAL``), then the grid order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from reference import schemas
from reference.atomic import write_json_atomic, write_text_atomic
from reference.readings import LITERAL
from reports.reading_figure import sweep_grid_png
from reports.reading_text import sweep_markdown

from .reading_sweep import Combination, SweepConfig, family_of, load_run

__all__ = ["FIGURES", "FAMILY_FIGURES", "figure_of", "Claims", "Row", "claims", "rows", "charitable", "literalness",
           "FigureGroup", "SweepTable", "sweep_table", "write_report"]

FIGURES = {"apartment": "Fig. 3", "crossing": "Fig. 4", "narrow": "Fig. 5"}
"""The paper's scenarios (``reference.PAPER_SCENARIOS``) and the figures that report them."""
FAMILY_FIGURES = {"disc-ahead": "Fig. 2"}


def _group(scenario: str) -> str:
    """Where a scenario is counted: its family for a drawn example, else itself."""
    drawn = family_of(scenario)
    return scenario if drawn is None else drawn[0]


def _group_figure(group: str) -> str:
    return FIGURES.get(group) or FAMILY_FIGURES.get(group, group)


def figure_of(scenario: str) -> str:
    """The figure of the paper a sweep scenario stands for (its name, or its family's, when none)."""
    return _group_figure(_group(scenario))


@dataclass(frozen=True)
class Claims:
    """The claims on one scenario (module docstring); None where a run is missing.

    ``baseline_claimed`` is False where the paper claims nothing of the CBF-QP
    (``baseline_stalls`` is then recorded but not counted)."""

    completes: bool | None
    baseline_stalls: bool | None
    safe: bool | None
    connected: bool | None
    baseline_claimed: bool = True

    @property
    def counted(self) -> tuple[bool | None, ...]:
        mine = (self.completes, self.safe, self.connected)
        return (*mine, self.baseline_stalls) if self.baseline_claimed else mine

    @property
    def held(self) -> int:
        return sum(bool(c) for c in self.counted)

    @property
    def reproduces(self) -> bool:
        return self.held == len(self.counted)


def claims(hierarchical: Mapping[str, Any] | None, baseline: Mapping[str, Any] | None, *,
           baseline_claimed: bool = True) -> Claims:
    """The claims from the two run records (``falsify.experiments.paper.RunResult.to_json``)."""
    ok = hierarchical is not None and hierarchical["outcome"] not in ("error", "unavailable")
    base_ok = baseline is not None and baseline["outcome"] not in ("error", "unavailable")
    margin = None if hierarchical is None else hierarchical.get("margin_connectivity")
    return Claims(
        completes=None if hierarchical is None else hierarchical["outcome"] == "completed",
        baseline_stalls=None if baseline is None else base_ok and baseline["outcome"] != "completed",
        safe=None if hierarchical is None else ok and hierarchical["outcome"] != "collided",
        connected=None if hierarchical is None else ok and (margin is None or margin >= 0),
        baseline_claimed=baseline_claimed,
    )


@dataclass(frozen=True)
class Row:
    """One combination: its varied readings, outcomes and claims per scenario."""

    index: int
    varied: Mapping[str, Any]
    outcomes: Mapping[tuple[str, str], str]
    claims: Mapping[str, Claims]
    at_goal: Mapping[str, tuple[int, int]] = field(default_factory=dict)
    """Per scenario, (agents at their goals at the end, agents) of the hierarchical run."""

    @property
    def score(self) -> int:
        return sum(c.held for c in self.claims.values())

    @property
    def possible(self) -> int:
        return sum(len(c.counted) for c in self.claims.values())

    @property
    def reproduced(self) -> tuple[str, ...]:
        """The scenarios and families (every example of it) on which every claim holds."""
        groups: dict[str, bool] = {}
        for s, c in self.claims.items():
            groups[_group(s)] = groups.get(_group(s), True) and c.reproduces
        return tuple(g for g, ok in groups.items() if ok)

    @property
    def figures(self) -> tuple[str, ...]:
        return tuple(_group_figure(g) for g in self.reproduced)

    @property
    def goal_share(self) -> float:
        """Share of the agents at their goals at the end, over the hierarchical runs on the paper's scenarios."""
        pairs = [v for s, v in self.at_goal.items() if s in FIGURES]
        total = sum(n for _, n in pairs)
        return sum(g for g, _ in pairs) / total if total else 0.0

    @property
    def literal_readings(self) -> int:
        """How many of the varied readings take their ``literal`` value (``reference.readings.LITERAL``)."""
        return sum(1 for n, v in self.varied.items() if n in LITERAL and LITERAL[n] == v)

    @property
    def paper_figures(self) -> int:
        """How many of Figs. 3-5 this combination reproduces."""
        return sum(1 for g in self.reproduced if g in FIGURES)

    def to_json(self) -> dict[str, Any]:
        return {"index": self.index, "varied": dict(self.varied), "score": self.score, "figures": list(self.figures),
                "at_goal": {s: list(v) for s, v in self.at_goal.items()},
                "outcomes": {f"{s}/{k}": v for (s, k), v in self.outcomes.items()},
                "claims": {s: {"completes": c.completes, "baseline_stalls": c.baseline_stalls, "safe": c.safe,
                               "connected": c.connected} for s, c in self.claims.items()}}


def rows(out: Path, config: SweepConfig, combos: Sequence[Combination]) -> list[Row]:
    """One :class:`Row` per combination, from the run files in ``out``."""
    result = []
    for index, combo in enumerate(combos):
        records = {k: (load_run(out, r.key) or {}).get("result") for k, r in combo.runs.items()}
        outcomes = {k: (rec or {}).get("outcome", "missing") for k, rec in records.items()}
        per = {s: claims(records.get((s, "hierarchical")), records.get((s, "cbfqp")),
                         baseline_claimed=s in FIGURES) for s in config.scenarios}
        at_goal = {s: (int(rec.get("agents_at_goal", 0)), int(rec.get("agents", 0))) for (s, kind), rec in records.items()
                   if kind == "hierarchical" and rec}
        result.append(Row(index, combo.varied, outcomes, per, at_goal))
    return result


def literalness(row: Row) -> int:
    """How many of the row's varied readings take their ``literal`` value."""
    return row.literal_readings


def _rank(row: Row) -> tuple[float, ...]:
    return (-row.paper_figures, -row.score, -row.goal_share, -literalness(row), row.index)


def charitable(table: Sequence[Row]) -> Row | None:
    """The charitable combination (module docstring); None for an empty table."""
    return min(table, key=_rank, default=None)


def _charitable_of(table: Sequence[Row], config: SweepConfig) -> Row | None:
    """The charitable combination of a sweep that runs some of the paper's scenarios, else None."""
    return charitable(table) if any(s in FIGURES for s in config.scenarios) else None


@dataclass(frozen=True)
class FigureGroup:
    """A figure of the paper as the sweep counts it: the scenarios that stand for it and the combinations
    that reproduce it."""

    group: str
    """The scenario, or the family of its drawn examples."""
    figure: str
    """The figure's name (``Fig. 2`` .. ``Fig. 5``; the group's name where the paper has none)."""
    scenarios: tuple[str, ...]
    reproduced_by: tuple[Row, ...]


@dataclass(frozen=True)
class SweepTable:
    """What ``readings.md`` shows (:func:`reports.reading_text.sweep_markdown` renders it).

    ``rows`` in the order of :func:`charitable` (the charitable combination first), ``charitable`` None
    when the sweep runs none of the paper's scenarios.
    """

    config: SweepConfig
    rows: tuple[Row, ...]
    charitable: Row | None
    figures: tuple[FigureGroup, ...]


def sweep_table(table: Sequence[Row], config: SweepConfig) -> SweepTable:
    """The scored rows of a sweep, ranked, with its charitable combination and the figures it reproduces."""
    figures = []
    for group in dict.fromkeys(_group(s) for s in config.scenarios):
        members = tuple(s for s in config.scenarios if _group(s) == group)
        figures.append(FigureGroup(group, figure_of(members[0]), members,
                                   tuple(r for r in table if group in r.reproduced)))
    return SweepTable(config, tuple(sorted(table, key=_rank)), _charitable_of(table, config), tuple(figures))


def write_report(out: Path, config: SweepConfig, combos: Sequence[Combination]) -> dict[str, Path]:
    """``readings.md``, ``readings.json`` and the outcome figure ``readings.png`` into ``out``."""
    table = rows(out, config, combos)
    paths = {"markdown": out / "readings.md", "json": out / "readings.json", "figure": out / "readings.png"}
    view = sweep_table(table, config)
    write_text_atomic(paths["markdown"], sweep_markdown(view))
    best = view.charitable
    write_json_atomic(paths["json"], {"schema": schemas.READING_SWEEP, "config": config.to_json(),
                                      "charitable": None if best is None else best.index,
                                      "rows": [r.to_json() for r in table]})
    png = sweep_grid_png(table, config)
    tmp = paths["figure"].with_suffix(".png.tmp")
    tmp.write_bytes(png)
    tmp.replace(paths["figure"])
    return paths

