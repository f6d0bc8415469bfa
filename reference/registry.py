"""Built-in controllers and QP solvers by name (docs/architecture.md, docs/gate.md).

``make_controller(kind, scenario, solver=...)`` is the one way the CLI, the
falsifier and the gate build a built-in controller; ``reference/__init__.py``
registers the built-in ones.  :func:`registered_controller` and
:func:`registered_solver` register one for a ``with`` block only (a test's
stand-in), and restore the registry afterwards.
"""

from __future__ import annotations

import contextlib
from typing import Any, Callable, Iterator

from .controller import Controller
from .errors import ControllerError
from .scenario import Scenario

__all__ = ["DEFAULT_SOLVER", "controller_names", "make_controller", "make_solver", "register_controller", "register_solver",
           "registered_controller", "registered_solver", "solver_names", "uses_solver"]

_CONTROLLERS: dict[str, tuple[Callable[..., Controller], bool]] = {}
_SOLVERS: dict[str, Callable[[], Any]] = {}
DEFAULT_SOLVER = "osqp"


def register_controller(name: str, factory: Callable[..., Controller], *, uses_solver: bool) -> None:
    """Register ``factory(scenario, solver=..., **options)`` under ``name``."""
    _CONTROLLERS[name] = (factory, uses_solver)


def register_solver(name: str, factory: Callable[[], Any]) -> None:
    """Register a local-QP solver factory (QP plug-in, docs/gate.md) under ``name``."""
    _SOLVERS[name] = factory


@contextlib.contextmanager
def registered_controller(name: str, factory: Callable[..., Controller], *, uses_solver: bool) -> Iterator[str]:
    """Register ``factory`` under ``name`` for the ``with`` block only (``name`` is yielded).

    A controller of that name is replaced meanwhile; the controllers are
    restored afterwards, whatever else the block registered and even when it
    raises.
    """
    with _restored(_CONTROLLERS):
        register_controller(name, factory, uses_solver=uses_solver)
        yield name


@contextlib.contextmanager
def registered_solver(name: str, factory: Callable[[], Any]) -> Iterator[str]:
    """Register the solver ``factory`` under ``name`` for the ``with`` block only (``name`` is yielded).

    A solver of that name (a built-in one too) is replaced meanwhile; the
    solvers are restored afterwards, whatever else the block registered and
    even when it raises.
    """
    with _restored(_SOLVERS):
        register_solver(name, factory)
        yield name


@contextlib.contextmanager
def _restored(table: dict) -> Iterator[None]:
    """Put ``table`` back as it is now when the block ends."""
    saved = dict(table)
    try:
        yield
    finally:
        table.clear()
        table.update(saved)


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
