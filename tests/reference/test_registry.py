"""Controllers and solvers by name: temporary registrations leave the registry as they found it."""

from __future__ import annotations

import pytest

import reference
from reference import ControllerError


class _Stand:
    def __init__(self, scenario, **_options):
        self.scenario = scenario


def test_a_temporary_solver_is_there_for_the_block_only():
    before = reference.solver_names()
    with reference.registered_solver("test-solver", dict) as name:
        assert name == "test-solver" and reference.solver_names() == (*before, "test-solver")
        assert reference.make_solver("test-solver") == {}
    assert reference.solver_names() == before
    with pytest.raises(ControllerError, match="unknown solver 'test-solver'"):
        reference.make_solver("test-solver")


def test_a_temporary_solver_replaces_a_built_in_one_and_gives_it_back_even_on_error():
    before = reference.solver_names()
    built_in = type(reference.make_solver("daqp"))
    with pytest.raises(RuntimeError), reference.registered_solver("daqp", dict):
        assert reference.make_solver("daqp") == {} and reference.solver_names() == before
        raise RuntimeError("the block fails")
    assert reference.solver_names() == before and type(reference.make_solver("daqp")) is built_in


def test_a_temporary_controller_is_there_for_the_block_only():
    before = reference.controller_names()
    s = reference.builtin_scenario(reference.builtin_names()[0])
    with reference.registered_controller("test-stand", _Stand, uses_solver=False) as name:
        assert reference.controller_names() == (*before, name)
        assert not reference.uses_solver(name) and reference.make_controller(name, s).scenario is s
        reference.register_controller("test-inner", _Stand, uses_solver=True)   # what else the block registers goes too
    assert reference.controller_names() == before
    with pytest.raises(ControllerError, match="unknown controller 'test-stand'"):
        reference.make_controller("test-stand", s)


def test_nothing_registered_by_default_changes():
    assert reference.controller_names() == ("nominal", "cbfqp", "hierarchical", "mpc")
    assert reference.solver_names() == ("cvxpy", "osqp", "osqp-numpy", "daqp", "exact")
