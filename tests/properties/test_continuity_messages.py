"""The exact words of ``continuity``: a solver that is not a solver, the three NOT_APPLICABLE verdicts, the
points outside the trace, and a holding verdict with nothing excluded."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from falsify.continuity_qp import REFERENCE_QP, continuity
from properties import Continuity, OptionError, Options, PropertyError, Status
from properties.continuity import ProbeQP, solver_function
from reference.qp import LocalSolution, SolveStatus

from .builders import scenario, still, trace


def resting(n_steps=3):
    return trace(scenario([(4.0, 3.0, 0.0), (5.0, 3.0, 0.0)], goals=[(9, 3), (9, 4)]), still(n_steps, 2))


def constant(problem):
    return LocalSolution(u=np.array([0.5, 0.0]), status=SolveStatus.OPTIMAL)


@pytest.mark.parametrize("solver, name", [(42, "int"), (None, "NoneType"), ("daqp", "str")])
def test_a_solver_that_cannot_solve_is_refused_by_its_type(solver, name):
    with pytest.raises(OptionError) as e:
        solver_function(solver)
    assert str(e.value) == f"qp_solver: expected solve(problem) or an object with .solve, got {name}"


def test_not_applicable_verdicts_name_the_property_and_what_is_missing():
    s = scenario([(4.0, 3.0, 0.0), (5.0, 3.0, 0.0)], goals=[(9, 3), (9, 4)])
    recorded = dataclasses.replace(resting(), summary={"readings": {"heading_scope": "all"}})
    verdicts = {
        "no QP solver given (falsify check --solver NAME)": Continuity().check(resting()),
        "the trace has no control period": continuity(constant).check(trace(s, poses=np.array([s.starts]))),
        "no probe completed (2 base solves failed)": continuity(
            lambda p: LocalSolution(u=np.zeros(2), status=SolveStatus.ERROR)).check(
                resting(), Options(continuity_points=((0, 1), (2, 0)))),
        "no QP problem builder given (the caller injects one: ProbeQP.problems)": Continuity(constant).check(resting()),
        "the trace records heading_scope='all' and no reader of it was given (ProbeQP.heading_scope, or option "
        "heading_scope)": Continuity(constant, qp=ProbeQP(problems=REFERENCE_QP.problems)).check(recorded),
    }
    for message, v in verdicts.items():
        assert v.status is Status.NOT_APPLICABLE and math.isnan(v.margin)
        assert (v.property_id, v.message, v.units, v.witness) == ("continuity", message, "1", None)


@pytest.mark.parametrize("point", [(3, 0), (0, 2), (-1, 1), (1, -1)])
def test_a_point_outside_the_trace_is_refused_with_the_ranges(point):
    """Three periods (steps 0..2) and two agents (0..1): the first step and agent past either end are refused."""
    with pytest.raises(OptionError) as e:
        continuity(constant).check(resting(), Options(continuity_points=((0, 0), point)))
    assert str(e.value) == (f"option continuity_points: ({point[0]}, {point[1]}) is not a (step 0..2, agent 0..1) "
                            f"pair")


def test_the_last_step_and_agent_are_inside_the_trace():
    v = continuity(constant).check(resting(), Options(continuity_points=((2, 1),), continuity_random_directions=0))
    assert v.status is Status.HOLDS and v.details["points"] == 1


def test_a_holding_verdict_without_exclusions_says_no_more_than_the_probes():
    v = continuity(constant).check(resting(), Options(continuity_points=((1, 0),), continuity_random_directions=0))
    assert v.status is Status.HOLDS and v.margin == 1.0
    assert v.message == "no jump in 6 probes at 1 (step, agent) points (largest change/threshold 0)"


def test_the_problem_builder_alone_probes_a_trace_that_records_no_heading_scope():
    bare = Continuity(constant, qp=ProbeQP(problems=REFERENCE_QP.problems))
    v = bare.check(resting(), Options(continuity_points=((1, 0),), continuity_random_directions=0))
    assert v.status is Status.HOLDS
    assert v == continuity(constant).check(resting(), Options(continuity_points=((1, 0),), continuity_random_directions=0))


def test_without_a_problem_builder_the_factory_is_refused():
    with pytest.raises(PropertyError, match="no QP problem builder"):
        Continuity().problem_factory(resting(), Options(), 0)
