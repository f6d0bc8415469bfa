"""The system under study: scenarios, unicycle dynamics, controllers, simulator.

Data flows one way: a :class:`Scenario` is simulated in closed loop with a
controller into a :class:`Trace`, which the ``properties`` package checks.
"""

from importlib import import_module

from .builtin import BUILTIN_SCENARIOS, PAPER_SCENARIOS, builtin_names, builtin_scenario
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
    registered_controller,
    registered_solver,
    solver_names,
    uses_solver,
)
from .scenario import SCHEMA, Agent, Scenario, load_scenario, save_scenario, scenario_from_json

# Imported on first use (PEP 562), so that a command line that only parses its
# options does not pay for SciPy, pandas and the QP stack.
_LAZY = {
    "CBFQPController": "cbfqp", "HierarchicalController": "hierarchical", "simulate": "simulator",
    "summarize": "simulator", **{name: "trace" for name in (
        "STATE_COLUMNS", "Trace", "holds_trace", "read_trace", "trace_files", "update_summary", "write_files",
        "write_trace")},
}


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
    globals()[name] = value
    return value


def _cbfqp_controller(scenario, **options):
    """The CBF-QP baseline (``reference.cbfqp``)."""
    return __getattr__("CBFQPController")(scenario, **options)


def _hierarchical_controller(scenario, **options):
    """The paper's hierarchical controller (``reference.hierarchical``)."""
    return __getattr__("HierarchicalController")(scenario, **options)


register_controller("nominal", NominalController, uses_solver=False)
register_controller("cbfqp", _cbfqp_controller, uses_solver=True)
register_controller("hierarchical", _hierarchical_controller, uses_solver=True)


def _mpc_controller(scenario, **options):
    """The centralized MPC baseline (``reference.mpc``; imports casadi on first use)."""
    from .mpc import MPCController

    return MPCController(scenario, **options)


register_controller("mpc", _mpc_controller, uses_solver=False)


def _cvxpy_reference_solver():
    """The cvxpy/Clarabel reference solver of QP (3) (imports cvxpy on first use)."""
    from .qp.cvxpy_ref import CvxpyReferenceSolver

    return CvxpyReferenceSolver()


register_solver("cvxpy", _cvxpy_reference_solver)


def _osqp_build_solver():
    """The optimized OSQP build of QP (3), the default solver (``reference.qp.osqp_build``)."""
    from .qp.osqp_build import OSQPBuildSolver

    return OSQPBuildSolver()


def _daqp_arbiter_solver():
    """The exact active-set arbiter of QP (3) (``reference.qp.arbiter``)."""
    from .qp.arbiter import DAQPArbiter

    return DAQPArbiter()


def _osqp_numpy_solver():
    """The OSQP build without its compiled kernel (the NumPy hot start; ``reference.qp.osqp_build``)."""
    from .qp.osqp_build import OSQPBuildSolver

    return OSQPBuildSolver(kernel="numpy")


def _exact_kernel_solver():
    """QP (3) exactly on the compiled kernel, DAQP as the last resort (``reference.qp.exact``)."""
    from .qp.exact import ExactKernelSolver

    return ExactKernelSolver()


register_solver("osqp", _osqp_build_solver)
register_solver("osqp-numpy", _osqp_numpy_solver)
register_solver("daqp", _daqp_arbiter_solver)
register_solver("exact", _exact_kernel_solver)

__version__ = "0.1.0"

__all__ = [
    "Agent", "BUILTIN_SCENARIOS", "Box", "CBFQPController", "Circle", "Controller", "ControllerError", "ControllerFactory",
    "DEFAULT_SOLVER", "Decision", "HierarchicalController", "ModelError", "NominalController", "Obstacle", "PAPER_SCENARIOS",
    "Params", "Polygon", "SCHEMA", "STATE_COLUMNS", "Scenario", "ScenarioError", "State", "Trace", "TraceError", "arc",
    "builtin_names", "builtin_scenario", "clip_controls", "controller_names", "holds_trace", "integrate",
    "load_scenario", "make_controller", "make_solver", "read_trace", "register_controller", "register_solver",
    "registered_controller", "registered_solver", "save_scenario", "scenario_from_json", "simulate", "solver_names", "summarize", "trace_files", "update_summary",
    "uses_solver", "wrap_angle", "write_files", "write_trace", "__version__",
]
