"""What a campaign searches and how its budget is shared: the configuration,
the cells (family x engine) and the deterministic shard plan.

The budget (generated scenarios) is dealt round-robin over the cells,
engines outermost -- ``(f1, hypothesis), (f2, hypothesis), ..., (f1,
optimizer), ...`` -- so that a small budget reaches every family before it
reaches the second engine; a cell that gets nothing is *not reachable* and
the command says so before it starts.  Each cell's share is cut into shards
of at most ``shard_size`` scenarios (an optimizer cell's into shards of at
least ``OPTIMIZER_MIN_SHARD``: an optimizer that starts afresh every few
scenarios never gets past its first population, and is random sampling),
and the shards of all cells are
interleaved (every cell's first shard, then every cell's second, ...), so
that a campaign stopped early has sampled every cell.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from reference import schemas

from ..controllers import ControllerSpec
from ..errors import FalsifyError
from ..evaluate import DEFAULT_PROPERTIES
from ..horizon import BOUNDED_PROPERTIES
from .engines.optimizers import DEFAULT_OPTIMIZER, OPTIMIZERS
from .family_catalog import FAMILY_NAMES

__all__ = ["CONFIG_SCHEMA", "ENGINES", "OPTIMIZER_MIN_SHARD", "OPTIMIZER_TARGETS", "Cell", "ShardSpec", "CampaignConfig"]

ENGINES = ("hypothesis", "optimizer")
CONFIG_SCHEMA = schemas.CAMPAIGN
OPTIMIZER_MIN_SHARD = 40
"""Least scenarios of an optimizer shard (four generations of a ten-member population), whatever ``shard_size``."""
# Margins the optimizer engine minimises, one per shard of a cell in turn.
OPTIMIZER_TARGETS = ("safety.agents", "safety.obstacles", "connectivity.proximity", "no-deadlock", "goal-reaching")


@dataclass(frozen=True)
class Cell:
    """One engine on one family, with its share of the budget (scenarios)."""

    family: str
    engine: str
    scenarios: int

    @property
    def name(self) -> str:
        return f"{self.family} x {self.engine}"


@dataclass(frozen=True)
class ShardSpec:
    """One unit of work: an engine on a family with its own seed.

    Attributes
    ----------
    index : int
    engine, family : str
    seed : int
    examples : int
        Scenarios to generate.
    target : str or None
        The margin the optimizer minimises (None for hypothesis).
    """

    index: int
    engine: str
    family: str
    seed: int
    examples: int
    target: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {"index": self.index, "engine": self.engine, "family": self.family, "seed": self.seed,
                "examples": self.examples, "target": self.target}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "ShardSpec":
        return cls(int(data["index"]), data["engine"], data["family"], int(data["seed"]), int(data["examples"]),
                   data.get("target"))


@dataclass(frozen=True)
class CampaignConfig:
    """What to search, with what, and how much.

    Attributes
    ----------
    families : tuple of str
        Scenario families (``falsify.search.strategies.FAMILIES``).
    controller : ControllerSpec
    properties : tuple of str
        Property ids that count as violations.
    budget : int
        Scenarios to generate in total (shrinking and confirmation runs come on top).
    seed : int
    shard_size : int
        Largest number of scenarios per shard.
    engines : tuple of str
        ``hypothesis`` and/or ``optimizer``.
    steps : int or None
        Override of each scenario's ``max_steps``.
    confirm : bool
        Re-run every counterexample with the cvxpy reference.
    shrink : bool
    count_bounded : bool
        Count goal-reaching and no-deadlock violations of runs cut short by
        ``steps`` (``falsify.horizon``) as violations.
    optimizer : str
        The optimizer of the optimizer engine (``falsify.search.engines.optimizers``).
    requirements : tuple of (name, formula)
        The user's STL requirements (``--spec``, ``properties.stl``); their
        ids are among ``properties`` and they are the optimizer's targets.
    """

    families: tuple[str, ...]
    controller: ControllerSpec
    properties: tuple[str, ...] = DEFAULT_PROPERTIES
    budget: int = 100
    seed: int = 0
    shard_size: int = 10
    engines: tuple[str, ...] = ENGINES
    steps: int | None = None
    confirm: bool = True
    shrink: bool = True
    count_bounded: bool = False
    optimizer: str = DEFAULT_OPTIMIZER
    requirements: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "families", tuple(self.families))
        object.__setattr__(self, "requirements", tuple((str(n), str(f)) for n, f in self.requirements))
        object.__setattr__(self, "properties", tuple(self.properties))
        object.__setattr__(self, "engines", tuple(self.engines))
        unknown = [f for f in self.families if f not in FAMILY_NAMES]
        if unknown or not self.families:
            raise FalsifyError(f"--family: unknown family {unknown[0] if unknown else ''!r} "
                               f"(known: {', '.join(FAMILY_NAMES)})")
        bad = [e for e in self.engines if e not in ENGINES]
        if bad or not self.engines:
            raise FalsifyError(f"--engine: unknown engine {bad[0] if bad else ''!r} (known: {', '.join(ENGINES)})")
        for name in ("budget", "shard_size", "steps"):
            value = getattr(self, name)
            if value is not None and value < 1:
                raise FalsifyError(f"--{name.replace('_', '-')}: expected a positive integer, got {value}")
        if not self.properties:
            raise FalsifyError("--properties: no property selected")
        if self.optimizer not in OPTIMIZERS:
            raise FalsifyError(f"--optimizer: unknown optimizer {self.optimizer!r} (known: {', '.join(OPTIMIZERS)})")

    def cells(self) -> list[Cell]:
        """Every family x engine with its share of the budget (module docstring); shares may be 0."""
        pairs = [(f, e) for e in self.engines for f in self.families]
        base, extra = divmod(self.budget, len(pairs))
        return [Cell(f, e, base + (k < extra)) for k, (f, e) in enumerate(pairs)]

    def unreachable(self) -> list[Cell]:
        """The cells the budget is too small to reach."""
        return [c for c in self.cells() if c.scenarios == 0]

    def stl_requirements(self) -> tuple:
        """The requirements as ``properties.stl.Requirement`` (to register where the runs are checked)."""
        from properties.stl import Requirement

        return tuple(Requirement(name, formula) for name, formula in self.requirements)

    def optimizer_targets(self) -> tuple[str, ...]:
        """The robustness the optimizer shards minimise in turn: the STL requirements' when there
        are any, else those of ``OPTIMIZER_TARGETS`` that count, else the first property."""
        if self.requirements:
            return tuple(f"stl.{name}" for name, _ in self.requirements)
        bounded = () if self.steps is None or self.count_bounded else BOUNDED_PROPERTIES
        targets = tuple(t for t in OPTIMIZER_TARGETS if t in self.properties and t not in bounded)
        return targets or self.properties[:1]

    def shards(self) -> list[ShardSpec]:
        """The deterministic shard plan (module docstring)."""
        pieces = []  # (round, cell order, cell, scenarios)
        for order, cell in enumerate(self.cells()):
            size = self.shard_size if cell.engine != "optimizer" else max(self.shard_size, OPTIMIZER_MIN_SHARD)
            sizes = [size] * (cell.scenarios // size)
            if cell.scenarios % size:
                sizes.append(cell.scenarios % size)
            pieces.extend((r, order, cell, n) for r, n in enumerate(sizes))
        pieces.sort(key=lambda piece: piece[:2])
        seeds = np.random.SeedSequence(self.seed).generate_state(len(pieces), dtype=np.uint32)
        targets = self.optimizer_targets()
        return [ShardSpec(k, cell.engine, cell.family, int(seeds[k]), n,
                          targets[r % len(targets)] if cell.engine == "optimizer" else None)
                for k, (r, _, cell, n) in enumerate(pieces)]

    def to_json(self) -> dict[str, Any]:
        return {"schema": CONFIG_SCHEMA, "families": list(self.families), "controller": self.controller.to_json(),
                "properties": list(self.properties), "budget": self.budget, "seed": self.seed,
                "shard_size": self.shard_size, "engines": list(self.engines), "steps": self.steps,
                "confirm": self.confirm, "shrink": self.shrink, "count_bounded": self.count_bounded,
                "optimizer": self.optimizer,
                "requirements": [{"name": n, "formula": f} for n, f in self.requirements]}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "CampaignConfig":
        if data.get("schema") != CONFIG_SCHEMA:
            raise FalsifyError(f"campaign.json: schema: expected {CONFIG_SCHEMA!r}, got {data.get('schema')!r} "
                               "(written by another version of the suite)")
        return cls(families=tuple(data["families"]), controller=ControllerSpec.from_json(data["controller"]),
                   properties=tuple(data["properties"]), budget=int(data["budget"]), seed=int(data["seed"]),
                   shard_size=int(data["shard_size"]), engines=tuple(data["engines"]), steps=data.get("steps"),
                   confirm=bool(data["confirm"]), shrink=bool(data["shrink"]),
                   count_bounded=bool(data.get("count_bounded", False)),
                   optimizer=str(data.get("optimizer", DEFAULT_OPTIMIZER)),
                   requirements=tuple((r["name"], r["formula"]) for r in data.get("requirements", ())))
