"""Counterexample files (``counterexample/1``): everything needed to replay.

One JSON file holds the scenario, the controller with its solver and
options, the number of steps, the seed, the violated property with its
margin and witness, how it was found (engine, family), the tool versions,
and its label, decided by step-wise conformance of the violating trajectory
to the cvxpy reference (``falsify.conformance``):

``confirmed``
    the trajectory conforms to the reference step by step, up to near-ties:
    it is an execution of the controller as specified, so the violation is
    a counterexample to the controller (or, for the known-unsafe baselines,
    to them);
``divergence``
    some step does not conform (the file names it): a defect of the build
    that produced the trajectory;
``inconclusive``
    conformance ran out of branches to follow before it could decide;
``unchecked``
    a plug-in controller with no reference counterpart.

The reference's own closed-loop re-run is kept as extra information: it
also violates the property, or it follows another branch.
"""

from __future__ import annotations

import enum
import hashlib
import json
import math
import platform
from dataclasses import dataclass, field, replace
from importlib import metadata
from pathlib import Path
from typing import Any, Mapping

import reference
from reference import schemas
from reference.json_numbers import json_number, number_from_json
from reference.atomic import write_json_atomic

from ..controllers import ControllerSpec
from ..errors import FalsifyError
from ..evaluate import Evaluation, evaluate

__all__ = ["SCHEMA", "Label", "Counterexample", "tool_versions", "confirm", "REFERENCE_SOLVER", "ConfirmPart",
           "CONFIRM_PARTS", "needs_reference", "conformance_part", "closed_loop_part", "with_reference"]

SCHEMA = schemas.COUNTEREXAMPLE
REFERENCE_SOLVER = "cvxpy"


class Label(enum.Enum):
    CONFIRMED = "confirmed"
    DIVERGENCE = "divergence"
    INCONCLUSIVE = "inconclusive"
    UNCHECKED = "unchecked"


def tool_versions() -> dict[str, str]:
    """Versions of the suite and of every numerical dependency of a run."""
    out = {"suite": reference.__version__, "python": platform.python_version()}
    for dist in ("numpy", "scipy", "osqp", "cvxpy", "clarabel", "daqp", "hypothesis", "shapely", "networkx", "casadi"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    return out


@dataclass(frozen=True, eq=False)
class Counterexample:
    """A replayable violation of one property.

    Attributes
    ----------
    property : str
    margin : float
        The property's margin on this run (negative).
    witness : dict
        JSON witness of the verdict (step, t, agents, obstacle, semantics, ...).
    scenario : reference.Scenario
    controller : ControllerSpec
    steps : int or None
        Simulation length (None = the scenario's ``max_steps``).
    seed : int
    family : str
        Scenario family the search drew it from.
    engine : str
        ``hypothesis`` or ``optimizer`` (or ``corpus`` for hand-made cases).
    label : Label
    reference : dict or None
        The reference run's margin and verdict for this property.
    versions : dict
    violated : tuple of str
        Every property this run violates (the file is about ``property``).
    assessment : dict or None
        What the counterexample refutes (``falsify assess``: sturdiness,
        sampling, theorem premises, readings, and the resulting standing).
    requirement : str or None
        The STL formula of a user's requirement (``property`` ``stl.NAME``),
        so that the file replays where the requirement is not registered.
    """

    property: str
    margin: float
    witness: Mapping[str, Any]
    scenario: reference.Scenario
    controller: ControllerSpec
    steps: int | None = None
    seed: int = 0
    family: str = ""
    engine: str = ""
    label: Label = Label.UNCHECKED
    reference: Mapping[str, Any] | None = None
    versions: Mapping[str, str] = field(default_factory=tool_versions)
    violated: tuple[str, ...] = ()
    assessment: Mapping[str, Any] | None = None
    requirement: str | None = None

    @property
    def key(self) -> str:
        """Content hash of what determines the run (scenario, controller, steps)."""
        blob = json.dumps([self.scenario.to_json(), self.controller.to_json(), self.steps, self.property], sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:12]

    @property
    def filename(self) -> str:
        return f"{self.property}-{self.key}.json"

    @property
    def semantics(self) -> str | None:
        return self.witness.get("semantics")

    def to_json(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "property": self.property,
            "margin": json_number(self.margin),
            "step": self.witness.get("step"),
            "agents": list(self.witness.get("agents", [])),
            "witness": dict(self.witness),
            "violated": list(self.violated),
            "label": self.label.value,
            "reference": None if self.reference is None else dict(self.reference),
            "controller": self.controller.to_json(),
            "steps": self.steps,
            "seed": self.seed,
            "family": self.family,
            "engine": self.engine,
            "versions": dict(self.versions),
            "assessment": None if self.assessment is None else dict(self.assessment),
            "requirement": self.requirement,
            "scenario": self.scenario.to_json(),
        }

    def save(self, directory: str | Path) -> Path:
        """Write atomically as ``directory/<property>-<key>.json``."""
        path = Path(directory) / self.filename
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(path, self.to_json())
        return path

    @classmethod
    def from_json(cls, data: Any, source: str = "counterexample") -> "Counterexample":
        if not isinstance(data, Mapping):
            raise FalsifyError(f"{source}: expected a JSON object")
        if data.get("schema") != SCHEMA:
            raise FalsifyError(f"{source}: schema: expected {SCHEMA!r}, got {data.get('schema')!r}")
        for name in ("property", "margin", "scenario", "controller"):
            if name not in data:
                raise FalsifyError(f"{source}: {name}: missing")
        if not isinstance(data["property"], str):
            raise FalsifyError(f"{source}: property: expected a string")
        margin = data["margin"]
        if isinstance(margin, str):
            margin = number_from_json(margin)
        if isinstance(margin, bool) or not isinstance(margin, (int, float)):
            raise FalsifyError(f"{source}: margin: expected a number, got {margin!r}")
        steps = data.get("steps")
        if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1):
            raise FalsifyError(f"{source}: steps: expected a positive integer or null, got {steps!r}")
        seed = data.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise FalsifyError(f"{source}: seed: expected an integer, got {seed!r}")
        try:
            label = Label(data.get("label", "unchecked"))
        except ValueError:
            raise FalsifyError(f"{source}: label: expected one of {[l.value for l in Label]}, got {data.get('label')!r}") from None
        try:
            scenario = reference.scenario_from_json(data["scenario"])
        except reference.ScenarioError as exc:
            raise FalsifyError(f"{source}: scenario.{exc}") from None
        witness = data.get("witness") or {}
        if not isinstance(witness, Mapping):
            raise FalsifyError(f"{source}: witness: expected an object")
        assessment = data.get("assessment")
        if assessment is not None and not isinstance(assessment, Mapping):
            raise FalsifyError(f"{source}: assessment: expected an object or null")
        requirement = data.get("requirement")
        if requirement is not None:
            _register_requirement(data["property"], requirement, source)
        return cls(
            property=data["property"], margin=float(margin), witness=dict(witness), scenario=scenario,
            controller=ControllerSpec.from_json(data["controller"], f"{source}: controller"),
            steps=steps, seed=seed, family=str(data.get("family", "")), engine=str(data.get("engine", "")),
            label=label, reference=data.get("reference"), versions=dict(data.get("versions") or {}),
            violated=tuple(data.get("violated") or ()), assessment=assessment, requirement=requirement,
        )

    @classmethod
    def load(cls, path: str | Path) -> "Counterexample":
        """Read a counterexample file.

        Raises
        ------
        FalsifyError
            Naming the file and the field when it is unreadable or invalid.
        """
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise FalsifyError(f"{path}: cannot read ({exc.strerror})") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise FalsifyError(f"{path}: not JSON ({exc})") from None
        return cls.from_json(data, str(path))

    @classmethod
    def from_evaluation(cls, property_id: str, scenario: reference.Scenario, spec: ControllerSpec, evaluation: Evaluation,
                        *, steps: int | None, seed: int, family: str, engine: str) -> "Counterexample":
        verdict = evaluation.verdict(property_id)
        witness = {} if verdict is None or verdict.witness is None else verdict.witness.to_json()
        if evaluation.error and property_id.startswith("controller."):
            witness.setdefault("note", evaluation.error)
        return cls(property=property_id, margin=evaluation.margins[property_id], witness=witness, scenario=scenario,
                   controller=spec, steps=steps, seed=seed, family=family, engine=engine, violated=evaluation.violated,
                   requirement=_formula(property_id))


def _formula(property_id: str) -> str | None:
    """The STL formula of a registered requirement ``stl.NAME``; None for another property."""
    from properties.stl import STL_PREFIX

    if not property_id.startswith(STL_PREFIX):
        return None
    import properties

    return properties.get_property(property_id).formula


def _register_requirement(property_id: Any, formula: Any, source: str) -> None:
    """Register the requirement a counterexample file carries (its property must be ``stl.NAME``)."""
    from properties.stl import STL_PREFIX, Requirement, RequirementError, register_requirements

    if not isinstance(formula, str) or not str(property_id).startswith(STL_PREFIX):
        raise FalsifyError(f"{source}: requirement: expected the STL formula of a property stl.NAME, got {formula!r}")
    try:
        register_requirements([Requirement(str(property_id)[len(STL_PREFIX):], formula)])
    except RequirementError as exc:
        raise FalsifyError(f"{source}: requirement: {exc}") from None


# properties judged on the whole run: conformance must cover every step
_WHOLE_RUN = ("goal-reaching", "no-deadlock")


def _checked_steps(cex: Counterexample) -> int | None:
    """How much of the violating trajectory conformance must cover: up to the
    witness step (the violation happened there), or all of it."""
    step = cex.witness.get("step")
    if cex.property in _WHOLE_RUN or cex.property.startswith("controller.") or not isinstance(step, int):
        return None
    return step + 1


class ConfirmPart(enum.Enum):
    """The two independent runs of a confirmation (:func:`confirm`)."""

    CONFORMANCE = "conformance"
    """The controller re-run, its trajectory checked step by step against the reference: the label."""
    CLOSED_LOOP = "closed-loop"
    """The reference's own closed loop, re-run as information."""


def needs_reference(cex: Counterexample) -> bool:
    """Whether confirming ``cex`` runs anything: not for a plug-in controller or solver (``unchecked``)."""
    spec = cex.controller
    return not (spec.is_plugin or (spec.solver is not None and ":" in spec.solver))


def _reference_spec(spec: ControllerSpec) -> ControllerSpec:
    """The same controller with the cvxpy reference solver (a controller without a QP is its own reference)."""
    return spec.with_solver(REFERENCE_SOLVER) if spec.uses_solver else spec


def _watched(cex: Counterexample) -> list[str]:
    """The property a re-run checks (none for a controller fault, which the run itself shows)."""
    return [cex.property] if not cex.property.startswith("controller.") else []


def conformance_part(cex_json: Mapping[str, Any]) -> dict[str, Any]:
    """The first part of :func:`confirm`, on a counterexample's JSON: its label.

    The run is repeated (deterministically) to get its trajectory, which is
    checked step by step against the reference up to the violation's step.

    Returns
    -------
    dict
        ``{"reproduced": false}`` when the run no longer violates the property,
        else ``reproduced``, ``label``, the reference ``solver`` and the
        ``conformance`` report.
    """
    from ..conformance import ConformanceStatus, check_conformance

    cex = Counterexample.from_json(cex_json)
    pid = _watched(cex)
    run = evaluate(cex.scenario, cex.controller, property_ids=pid, steps=cex.steps, seed=cex.seed, keep_trace=True)
    if pid and cex.property not in run.violated:
        return {"reproduced": False}  # nothing to label: a fixed defect
    ref_spec = _reference_spec(cex.controller)
    if run.trace is None:
        return {"reproduced": True, "label": Label.INCONCLUSIVE.value, "solver": ref_spec.solver,
                "conformance": {"status": "inconclusive", "summary": f"the run did not complete: {run.error}"}}
    report = check_conformance(run.trace, ref_spec, steps=_checked_steps(cex))
    label = {ConformanceStatus.CONFORMS: Label.CONFIRMED, ConformanceStatus.NONCONFORMING: Label.DIVERGENCE,
             ConformanceStatus.INCONCLUSIVE: Label.INCONCLUSIVE}[report.status]
    return {"reproduced": True, "label": label.value, "solver": ref_spec.solver, "conformance": report.to_json()}


def closed_loop_part(cex_json: Mapping[str, Any]) -> dict[str, Any]:
    """The second part of :func:`confirm`, on a counterexample's JSON: the
    reference's own closed loop, its ``margin``, whether it ``violated`` the
    property, and its ``error``."""
    cex = Counterexample.from_json(cex_json)
    own = evaluate(cex.scenario, _reference_spec(cex.controller), property_ids=_watched(cex), steps=cex.steps,
                   seed=cex.seed)
    return {"margin": json_number(own.margins.get(cex.property, math.nan)), "violated": cex.property in own.violated,
            "error": own.error}


CONFIRM_PARTS = {ConfirmPart.CONFORMANCE: conformance_part, ConfirmPart.CLOSED_LOOP: closed_loop_part}


def with_reference(cex: Counterexample, conformance: Mapping[str, Any],
                   closed_loop: Mapping[str, Any] | None = None) -> Counterexample:
    """``cex`` labelled by the answers of the parts of :func:`confirm`.

    Parameters
    ----------
    conformance : mapping
        What :func:`conformance_part` returned.
    closed_loop : mapping, optional
        What :func:`closed_loop_part` returned; ignored when the run was not reproduced.
    """
    if not conformance["reproduced"]:
        return replace(cex, reference={**dict(cex.reference or {}), "reproduced": False})
    record: dict[str, Any] = {"solver": conformance["solver"], "conformance": conformance["conformance"]}
    if closed_loop is not None:
        record.update(closed_loop)
    return replace(cex, label=Label(conformance["label"]), reference=record)


def confirm(cex: Counterexample, *, closed_loop: bool = True) -> Counterexample:
    """Label ``cex`` by step-wise conformance to the cvxpy reference (module docstring).

    The composition of :func:`conformance_part` and, with ``closed_loop``
    (and only if the run still violates the property), :func:`closed_loop_part`;
    a campaign's process pool runs the two as tasks of their own.  A
    built-in controller without a QP is its own reference; a plug-in is
    ``unchecked``, with no run.
    """
    if not needs_reference(cex):
        return replace(cex, label=Label.UNCHECKED, reference=None)
    data = cex.to_json()  # what a pool worker gets, so that both ways run the same
    checked = conformance_part(data)
    own = closed_loop_part(data) if closed_loop and checked["reproduced"] else None
    return with_reference(cex, checked, own)
