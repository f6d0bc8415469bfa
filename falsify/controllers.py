"""Which controller a run uses: a built-in name or a ``module:factory`` plug-in.

A :class:`ControllerSpec` is plain data (JSON in counterexample files and
campaign configurations) that any process can turn into a controller.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Mapping

import reference

from .errors import FalsifyError

__all__ = ["ControllerSpec", "load_factory"]


def load_factory(spec: str) -> Any:
    """The callable named by ``module:attribute``.

    Raises
    ------
    FalsifyError
        When the module cannot be imported or has no such callable.
    """
    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise FalsifyError(f"{spec!r}: expected a built-in name or MODULE:FACTORY")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # a plug-in's import can fail in any way
        raise FalsifyError(f"{spec!r}: cannot import module {module_name!r} ({type(exc).__name__}: {exc})") from None
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise FalsifyError(f"{spec!r}: module {module_name!r} has no callable {attribute!r}")
    return factory


@dataclass(frozen=True)
class ControllerSpec:
    """A controller by name, with its QP solver and options.

    Attributes
    ----------
    kind : str
        A built-in controller name (``reference.controller_names()``) or a
        ``module:factory`` plug-in (``factory(scenario) -> controller``).
    solver : str or None
        Local-QP solver name for QP-based built-in controllers (default
        ``reference.DEFAULT_SOLVER``), or a ``module:factory`` QP plug-in.
    options : mapping
        Keyword options for the built-in or the plug-in factory (JSON values).
    """

    kind: str
    solver: str | None = None
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "options", dict(sorted(dict(self.options).items())))
        if self.is_plugin:
            load_factory(self.kind)  # fail now, with a clear message, not inside a worker
            return
        if self.kind not in reference.controller_names():
            raise FalsifyError(f"unknown controller {self.kind!r} (built-in: {', '.join(reference.controller_names())}; "
                               "or MODULE:FACTORY)")
        if reference.uses_solver(self.kind):
            if self.solver is None:
                object.__setattr__(self, "solver", reference.DEFAULT_SOLVER)
            elif ":" in self.solver:
                load_factory(self.solver)
            elif self.solver not in reference.solver_names():
                raise FalsifyError(f"unknown solver {self.solver!r} (known: {', '.join(reference.solver_names())}; "
                                   "or MODULE:FACTORY)")
        elif self.solver is not None:
            raise FalsifyError(f"controller {self.kind!r} solves no QP; it takes no solver (got {self.solver!r})")

    @property
    def is_plugin(self) -> bool:
        return ":" in self.kind

    @property
    def uses_solver(self) -> bool:
        return not self.is_plugin and reference.uses_solver(self.kind)

    def with_solver(self, solver: str) -> "ControllerSpec":
        return ControllerSpec(self.kind, solver, self.options)

    def build(self, scenario: reference.Scenario) -> reference.Controller:
        """A fresh controller for ``scenario``."""
        if self.is_plugin:
            return load_factory(self.kind)(scenario, **self.options)
        solver: Any = self.solver
        if solver is not None and ":" in solver:
            solver = load_factory(solver)()
        return reference.make_controller(self.kind, scenario, solver=solver, **self.options)

    @property
    def label(self) -> str:
        return self.kind + (f"[{self.solver}]" if self.solver else "")

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind, "solver": self.solver, "options": dict(self.options)}

    @classmethod
    def from_json(cls, data: Any, where: str = "controller") -> "ControllerSpec":
        if not isinstance(data, Mapping) or not isinstance(data.get("kind"), str):
            raise FalsifyError(f"{where}: expected an object with a string 'kind'")
        solver = data.get("solver")
        if solver is not None and not isinstance(solver, str):
            raise FalsifyError(f"{where}.solver: expected a string or null, got {solver!r}")
        options = data.get("options", {})
        if not isinstance(options, Mapping):
            raise FalsifyError(f"{where}.options: expected an object")
        return cls(data["kind"], solver, options)
