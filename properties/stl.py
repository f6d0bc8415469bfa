"""Requirements written in Signal Temporal Logic, checked like the built-in properties.

A requirement is a name and an STL formula over the signals of
:mod:`.signals` (``d_0_1``, ``dmin``, ``speed``, ...), with time bounds in
seconds: ``always (d_0_1 <= 1.5 and d_0_2 <= 1.5)``, ``eventually[0:60]
(goal_0 <= 0.05)``.  Its id is ``stl.<name>``.  Its margin and its search
robustness are the formula's quantitative robustness at t = 0 (Donze and
Maler's space robustness, in the formula's units), computed by RTAMT
(D. Nickovic and T. Yamaguchi, "RTAMT: Online Robustness Monitors from STL",
ATVA 2020) in discrete time over the trace's samples: negative exactly when
the trace violates the formula, the verdict's sign convention.

A requirements file holds one requirement per line, ``name := formula``;
blank lines and lines starting with ``#`` are ignored::

    # group 0 stays together
    group0-close := always (d_0_1 <= 1.5 and d_0_2 <= 1.5 and d_1_2 <= 1.5)
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import PropertyError
from .options import Options
from .signals import SignalError, is_signal_name, trace_signals
from .verdict import Semantics, Status, Verdict, Witness

__all__ = ["STL_PREFIX", "RequirementError", "Requirement", "parse_requirements", "load_requirements",
           "register_requirements"]

STL_PREFIX = "stl."
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")


class RequirementError(PropertyError):
    """A requirement that does not parse, names no signal, or a file that holds none."""


@contextlib.contextmanager
def _quiet():
    """RTAMT's parser prints a version notice on stdout and logs implicit declarations: neither is ours to show."""
    logger = logging.getLogger()
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        logger.setLevel(level)


def _rtamt():
    """The ``rtamt`` module; a :class:`RequirementError` where it is not installed."""
    try:
        import rtamt
    except ImportError as exc:  # rtamt supports Python < 3.13 (its parser runtime uses typing.io)
        raise RequirementError(f"STL requirements need the rtamt package, installed with the suite on Python < 3.13 "
                               f"({exc})") from None
    return rtamt


def _identifiers(formula: str) -> tuple[str, ...]:
    """The variables of ``formula``, as RTAMT's own lexer reads it (keywords and units excluded)."""
    _rtamt()
    from antlr4 import InputStream
    from rtamt.antlr.parser.stl.StlLexer import StlLexer

    with _quiet():
        tokens = StlLexer(InputStream(formula)).getAllTokens()
    return tuple(dict.fromkeys(t.text for t in tokens if t.type == StlLexer.Identifier))


def _monitor(formula: str, signals: Sequence[str], period: float):
    """A parsed RTAMT discrete-time monitor of ``formula`` over ``signals``, time in seconds."""
    spec = _rtamt().StlDiscreteTimeSpecification()
    for name in signals:
        spec.declare_var(name, "float")
    spec.spec = formula
    # an integer number of nanoseconds: RTAMT needs every time bound to be an exact multiple of the period
    spec.set_sampling_period(max(1, round(period * 1e9)), "ns", 0.1)
    with _quiet():
        spec.parse()
    return spec


@dataclass(frozen=True)
class Requirement:
    """An STL requirement: a :class:`~properties.registry.Property` with id ``stl.<name>``.

    Attributes
    ----------
    name : str
        Letters, digits, ``_`` and ``-``, starting with a letter.
    formula : str
        RTAMT's STL syntax over the signals of :mod:`properties.signals`.
    """

    name: str
    formula: str

    def __post_init__(self) -> None:
        if not _NAME.fullmatch(self.name):
            raise RequirementError(f"requirement name {self.name!r}: use letters, digits, '_' and '-', "
                                   "starting with a letter")
        signals = _identifiers(self.formula)
        unknown = [s for s in signals if not is_signal_name(s)]
        if unknown:
            raise RequirementError(f"requirement {self.name!r}: {', '.join(map(repr, unknown))} is no signal "
                                   "(x_i, y_i, theta_i, v_i, omega_i, goal_i, d_i_j, o_i_l, bottleneck_g, dmin, omin, "
                                   "speed, bottleneck; docs/properties.md)")
        try:
            _monitor(self.formula, signals, 0.1)
        except Exception as exc:  # RTAMT raises its own exception, or whatever its parser met
            raise RequirementError(f"requirement {self.name!r}: {exc}") from None

    @property
    def id(self) -> str:
        return STL_PREFIX + self.name

    @property
    def title(self) -> str:
        return self.formula

    source = "requirement (STL)"
    units = "stl"

    @property
    def signals(self) -> tuple[str, ...]:
        return _identifiers(self.formula)

    def robustness(self, trace) -> float:
        """The formula's robustness at t = 0 on ``trace``'s samples.

        Raises
        ------
        SignalError
            When the trace lacks a signal the formula reads.
        """
        signals = self.signals  # lexed once per check
        values = trace_signals(trace, signals)
        t = np.asarray(trace.t, float)
        period = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
        monitor = _monitor(self.formula, signals, period)
        data: dict[str, Any] = {"time": t.tolist()}
        data.update({name: v.tolist() for name, v in values.items()})
        with _quiet():
            result = monitor.evaluate(data)
        return float(result[0][1])

    def check(self, trace, options: Options | None = None) -> Verdict:
        try:
            value = self.robustness(trace)
        except SignalError as exc:
            return Verdict.not_applicable(self.id, str(exc), self.units)
        if math.isnan(value):
            return Verdict.not_applicable(self.id, f"{self.formula}: robustness undefined on this trace", self.units)
        t0 = float(trace.t[0])
        witness = Witness(step=0, t=t0, value=value, semantics=Semantics.SAMPLE,
                          note=f"robustness at t = {t0:g} s over the samples (RTAMT, discrete time)")
        details = {"formula": self.formula, "signals": list(self.signals)}
        if value < 0:
            return Verdict(self.id, Status.VIOLATED, value, f"violated: {self.formula} (robustness {value:.6g})",
                           witness, witness, self.units, 1, details)
        return Verdict(self.id, Status.HOLDS, value, f"holds: {self.formula} (robustness {value:.6g})", witness,
                       witness, self.units, 0, details)

    def __call__(self, trace, options: Options | None = None) -> Verdict:
        return self.check(trace, options)


def parse_requirements(text: str, origin: str = "requirements") -> tuple[Requirement, ...]:
    """The requirements of a file's text (module docstring).

    Raises
    ------
    RequirementError
        Naming ``origin`` and the line, for a line that is no ``name := formula``,
        a formula that does not parse, a repeated name, or a text with none.
    """
    found: dict[str, Requirement] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        name, sep, formula = line.partition(":=")
        if not sep or not formula.strip():
            raise RequirementError(f"{origin}, line {number}: expected 'name := formula', got {line!r}")
        try:
            requirement = Requirement(name.strip(), formula.strip())
        except RequirementError as exc:
            raise RequirementError(f"{origin}, line {number}: {exc}") from None
        if requirement.name in found:
            raise RequirementError(f"{origin}, line {number}: requirement {requirement.name!r} is defined twice")
        found[requirement.name] = requirement
    if not found:
        raise RequirementError(f"{origin}: no requirement (lines 'name := formula')")
    return tuple(found.values())


def load_requirements(path: str | Path) -> tuple[Requirement, ...]:
    """:func:`parse_requirements` of a file; a file that cannot be read is a :class:`RequirementError`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RequirementError(f"cannot read the requirements file {str(path)!r}: {exc}") from None
    return parse_requirements(text, str(path))


def register_requirements(requirements: Sequence[Requirement]) -> tuple[str, ...]:
    """Register each requirement as a property (again: a repeated registration of the same formula is a no-op).

    Returns
    -------
    tuple of str
        Their ids, in order.

    Raises
    ------
    RequirementError
        When an id is registered with another formula.
    """
    from .registry import PROPERTIES, register_property

    for requirement in requirements:
        known = PROPERTIES.get(requirement.id)
        if known is None:
            register_property(requirement)
        elif known != requirement:
            raise RequirementError(f"property {requirement.id!r} is already registered with another definition")
    return tuple(r.id for r in requirements)
