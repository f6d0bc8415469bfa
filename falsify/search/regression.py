"""Counterexample files as regression tests in your own pytest suite.

A counterexample file (``counterexample/1``, written by ``falsify search``)
holds everything needed to re-run a violation.  :func:`replay` re-runs one,
with its own controller or with yours; :func:`regression_test` turns a file
into a test function that pytest collects::

    from falsify.search.regression import regression_test

    test_no_collision_head_on = regression_test("counterexamples/safety.agents-2f1c.json",
                                                controller="my_package:make_controller")

The test fails while the property is violated again (``expect="holds"``:
a fixed bug stays fixed) or, with ``expect="violated"``, once it no longer
is (a documented failure that should be noticed when it goes away).
"""

from __future__ import annotations

import enum
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..controllers import ControllerSpec
from ..errors import FalsifyError
from ..evaluate import FAULT, evaluate
from .counterexample import Counterexample

__all__ = ["Expect", "Replay", "replay", "regression_test", "counterexample_files"]


class Expect(enum.Enum):
    """What a regression test asserts about the counterexample's property."""

    HOLDS = "holds"
    VIOLATED = "violated"


@dataclass(frozen=True)
class Replay:
    """The outcome of re-running a counterexample.

    Attributes
    ----------
    counterexample : Counterexample
    controller : ControllerSpec
        The controller that was run.
    margin : float
        The property's margin now (negative = violated; NaN when it did not
        apply or the controller faulted).
    violated : bool
        Whether the property is violated again.
    error : str or None
        The controller's exception when it raised or returned garbage.
    """

    counterexample: Counterexample
    controller: ControllerSpec
    margin: float
    violated: bool
    error: str | None = None

    def describe(self) -> str:
        """One line: the property, the margins then and now, the controller."""
        cex = self.counterexample
        now = f"error: {self.error}" if self.error else f"margin now {self.margin:.6g}"
        return (f"{cex.property} on {cex.scenario.name!r} ({cex.scenario.n_agents} agents, "
                f"{cex.steps or cex.scenario.params.max_steps} steps) with {self.controller.label}: "
                f"{'violated' if self.violated else 'holds'} (recorded margin {cex.margin:.6g}, {now})")


def replay(counterexample: str | Path | Counterexample, controller: str | ControllerSpec | None = None) -> Replay:
    """Re-run ``counterexample`` (a file or a loaded one) for its steps and seed.

    Parameters
    ----------
    counterexample : path or Counterexample
    controller : str or ControllerSpec, optional
        A built-in name or ``module:factory``; by default the controller
        recorded in the file.

    Raises
    ------
    FalsifyError
        When the file is unreadable or invalid, or the controller unknown.
    """
    cex = counterexample if isinstance(counterexample, Counterexample) else Counterexample.load(counterexample)
    spec = cex.controller if controller is None else (
        controller if isinstance(controller, ControllerSpec) else ControllerSpec(controller))
    ids = [] if cex.property == FAULT else [cex.property]
    run = evaluate(cex.scenario, spec, property_ids=ids, steps=cex.steps, seed=cex.seed)
    return Replay(cex, spec, run.margins.get(cex.property, math.nan), cex.property in run.violated, run.error)


def regression_test(path: str | Path, *, controller: str | ControllerSpec | None = None,
                    expect: Expect | str = Expect.HOLDS) -> Callable[[], None]:
    """A test function re-running the counterexample at ``path``.

    Parameters
    ----------
    path : path
        A ``counterexample/1`` file; a relative path is taken from the
        current directory when the test runs.
    controller : str or ControllerSpec, optional
        The controller under test (default: the file's).
    expect : Expect or {"holds", "violated"}
        ``holds``: the test fails while the property is still violated;
        ``violated``: the test fails once it holds.

    Returns
    -------
    callable
        ``test_<file stem>()``, for pytest to collect when bound to a
        module-level name starting with ``test``.
    """
    expected = Expect(expect)
    path = Path(path)

    def test() -> None:
        outcome = replay(path, controller)
        if outcome.violated != (expected is Expect.VIOLATED):
            raise AssertionError(f"{path.name}: expected the property to be {expected.value}: {outcome.describe()}")

    test.__name__ = "test_" + re.sub(r"\W", "_", path.stem)
    test.__qualname__ = test.__name__
    test.__doc__ = f"{path.name} ({expected.value} expected)"
    return test


def counterexample_files(directory: str | Path) -> list[Path]:
    """The counterexample files of ``directory`` (e.g. a campaign's
    ``counterexamples/``), sorted: for ``pytest.mark.parametrize``.

    Raises
    ------
    FalsifyError
        When ``directory`` holds none.
    """
    files = sorted(Path(directory).glob("*.json"))
    if not files:
        raise FalsifyError(f"{directory}: no counterexample files (*.json)")
    return files
