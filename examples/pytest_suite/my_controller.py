"""Your controller: a stand-in for the implementation your own tests are about.

Here it is the suite's CBF-QP baseline behind the plug-in interface
(``factory(scenario) -> controller``, ``step(state) -> Decision``); a port
puts its own code in ``step``.
"""

from __future__ import annotations

import reference

__all__ = ["MyController", "make_controller"]


class MyController:
    """QP (3) per agent toward the terminal goals (the OSQP build)."""

    def __init__(self, scenario: reference.Scenario) -> None:
        self._qp = reference.make_controller("cbfqp", scenario, solver="osqp")

    def step(self, state: reference.State) -> reference.Decision:
        return self._qp.step(state)


def make_controller(scenario: reference.Scenario) -> MyController:
    """The factory: ``my_controller:make_controller`` wherever a controller is named."""
    return MyController(scenario)
