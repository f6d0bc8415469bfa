"""The system under study: scenarios, unicycle dynamics, controllers, simulator.

Data flows one way: a :class:`Scenario` is simulated in closed loop with a
controller into a :class:`Trace`, which the ``properties`` package checks.
"""

from .builtin import BUILTIN_SCENARIOS, builtin_names, builtin_scenario
from .controller import Controller, ControllerFactory, Decision, State
from .dynamics import arc, clip_controls, integrate, wrap_angle
from .errors import ControllerError, ModelError, ScenarioError, TraceError
from .nominal import NominalController
from .obstacles import Box, Circle, Obstacle, Polygon
from .params import Params
from .registry import (
    DEFAULT_SOLVER,
    controller_names,
    make_controller,
    make_solver,
    register_controller,
    register_solver,
    solver_names,
    uses_solver,
)
from .scenario import SCHEMA, Agent, Scenario, load_scenario, save_scenario, scenario_from_json
from .simulator import simulate, summarize
from .trace import STATE_COLUMNS, Trace, holds_trace, read_trace, update_summary, write_trace

register_controller("nominal", NominalController, uses_solver=False)

__version__ = "0.1.0"

__all__ = [
    "Agent", "BUILTIN_SCENARIOS", "Box", "Circle", "Controller", "ControllerError", "ControllerFactory",
    "DEFAULT_SOLVER", "Decision", "ModelError", "NominalController", "Obstacle", "Params", "Polygon",
    "SCHEMA", "STATE_COLUMNS", "Scenario", "ScenarioError", "State", "Trace", "TraceError", "arc",
    "builtin_names", "builtin_scenario", "clip_controls", "controller_names", "holds_trace", "integrate",
    "load_scenario", "make_controller", "make_solver", "read_trace", "register_controller", "register_solver",
    "save_scenario", "scenario_from_json", "simulate", "solver_names", "summarize", "update_summary",
    "uses_solver", "wrap_angle", "write_trace", "__version__",
]
