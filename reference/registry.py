"""Built-in controllers and QP solvers by name (docs/architecture.md, docs/gate.md).

``make_controller(kind, scenario, solver=...)`` is the one way the CLI, the
falsifier and the gate build a built-in controller; later modules register
themselves here.
"""

from __future__ import annotations

from typing import Any, Callable

from .controller import Controller
from .errors import ControllerError
from .scenario import Scenario

__all__ = ["make_controller", "register_controller", "controller_names", "solver_names", "register_solver", "DEFAULT_SOLVER"]

_CONTROLLERS: dict[str, tuple[Callable[..., Controller], bool]] = {}
_SOLVERS: dict[str, Callable[[], Any]] = {}
DEFAULT_SOLVER = "osqp"


def register_controller(name: str, factory: Callable[..., Controller], *, uses_solver: bool) -> None:
    """Register ``factory(scenario, solver=..., **options)`` under ``name``."""
    _CONTROLLERS[name] = (factory, uses_solver)


def register_solver(name: str, factory: Callable[[], Any]) -> None:
    """Register a local-QP solver factory (QP plug-in, docs/gate.md) under ``name``."""
    _SOLVERS[name] = factory


def controller_names() -> tuple[str, ...]:
    return tuple(_CONTROLLERS)


def solver_names() -> tuple[str, ...]:
    return tuple(_SOLVERS)


def uses_solver(kind: str) -> bool:
    """Whether the controller ``kind`` solves a local QP (and so takes a solver)."""
    _check_kind(kind)
    return _CONTROLLERS[kind][1]


def _check_kind(kind: str) -> None:
    if kind not in _CONTROLLERS:
        raise ControllerError(f"unknown controller {kind!r} (known: {', '.join(_CONTROLLERS)})")


def make_solver(name: str) -> Any:
    """A fresh local-QP solver by name."""
    if name not in _SOLVERS:
        known = ", ".join(_SOLVERS) or "none registered"
        raise ControllerError(f"unknown solver {name!r} (known: {known})")
    return _SOLVERS[name]()


def make_controller(kind: str, scenario: Scenario, *, solver: str | None = None, **options: Any) -> Controller:
    """A built-in controller for ``scenario``.

    Parameters
    ----------
    kind : str
        One of :func:`controller_names` (``nominal``, ...).
    scenario : Scenario
    solver : str, optional
        Local-QP solver name for QP-based controllers (default
        ``DEFAULT_SOLVER``); refused for controllers that solve no QP.
    **options
        Controller-specific options (e.g. ``horizon`` for MPC).
    """
    _check_kind(kind)
    factory, takes_solver = _CONTROLLERS[kind]
    if takes_solver:
        return factory(scenario, solver=solver or DEFAULT_SOLVER, **options)
    if solver is not None:
        raise ControllerError(f"controller {kind!r} solves no QP; it takes no solver (got {solver!r})")
    return factory(scenario, **options)
