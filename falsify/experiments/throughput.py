"""Campaign throughput: scenarios per minute of a fixed small campaign (``falsify bench``).

The campaign is what a search shard does with each scenario, without
shrinking: simulate the hierarchical controller for a fixed horizon and
check the default properties (:func:`falsify.evaluate.evaluate`).  Its
scenarios are 10-agent grids of :func:`falsify.experiments.grid.grid_scenario`, one
seed each, so that two solvers run exactly the same campaign.  CPU time of
this process is the clock (robust to other load on the machine); the rate
is scenarios per CPU minute.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

__all__ = ["CAMPAIGN", "Throughput", "run_throughput"]


@dataclass(frozen=True)
class Campaign:
    """The fixed campaign: controller, agents, steps per scenario."""

    controller: str = "hierarchical"
    agents: int = 10
    steps: int = 300


CAMPAIGN = Campaign()


@dataclass(frozen=True)
class Throughput:
    """One solver's run of the campaign.

    Attributes
    ----------
    solver : str
    scenarios : int
    cpu_seconds, wall_seconds : float
        Of the whole campaign.
    steps : int
        Simulated steps in all (a run that reaches every goal stops early).
    """

    solver: str
    scenarios: int
    cpu_seconds: float
    wall_seconds: float
    steps: int

    @property
    def per_minute(self) -> float:
        """Scenarios per CPU minute."""
        return 60.0 * self.scenarios / self.cpu_seconds if self.cpu_seconds > 0 else float("nan")


def run_throughput(solver: str, scenarios: int, *, campaign: Campaign = CAMPAIGN) -> Throughput:
    """The campaign's first ``scenarios`` scenarios with the local-QP solver ``solver``."""
    from ..controllers import ControllerSpec
    from ..evaluate import evaluate
    from .grid import grid_scenario

    spec = ControllerSpec(campaign.controller, solver)
    cpu, wall = time.process_time(), time.perf_counter()
    steps = 0
    for seed in range(scenarios):
        result = evaluate(grid_scenario(campaign.agents, seed=seed), spec, steps=campaign.steps)
        if result.error is not None:
            raise RuntimeError(f"throughput campaign, scenario {seed}, solver {solver}: {result.error}")
        steps += result.steps
    return Throughput(solver, scenarios, time.process_time() - cpu, time.perf_counter() - wall, steps)
