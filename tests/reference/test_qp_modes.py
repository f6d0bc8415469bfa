"""The QP's modes and statuses are enums equal to the strings and codes the files and OSQP use."""

from __future__ import annotations

import json

import numpy as np
import pytest

import reference
from reference.cbfqp import CBFQPController
from reference.errors import ControllerError
from reference.hierarchical_options import HierarchicalOptions
from reference.qp import FALLBACKS, NEIGHBOUR_VELOCITIES, Fallback, NeighbourVelocity
from reference.qp.osqp_recovery import Recovery, RecoveryOutcome
from reference.qp.osqp_settings import OSQPStatus


def test_the_modes_equal_their_strings():
    assert FALLBACKS == ("stop", "previous") and NEIGHBOUR_VELOCITIES == ("previous", "zero")
    assert Fallback.PREVIOUS == "previous" and NeighbourVelocity.ZERO == "zero"
    assert json.dumps({"f": Fallback.STOP, "n": NeighbourVelocity.PREVIOUS}) == '{"f": "stop", "n": "previous"}'
    assert f"{Fallback.STOP}" == "stop"


def test_the_controllers_hold_the_modes_as_enums():
    params = reference.Params()
    opts = HierarchicalOptions.build(params, fallback="previous", neighbour_velocity="previous")
    assert opts.fallback is Fallback.PREVIOUS and opts.neighbour_velocity is NeighbourVelocity.PREVIOUS
    default = HierarchicalOptions.build(params)
    assert default.fallback is Fallback.STOP and default.neighbour_velocity is NeighbourVelocity.ZERO
    with pytest.raises(ControllerError, match=r"fallback must be one of \('stop', 'previous'\), got 'hold'"):
        HierarchicalOptions.build(params, fallback="hold")
    scenario = reference.builtin_scenario("crossing")
    cbf = CBFQPController(scenario, solver="daqp", fallback="previous", neighbour_velocity="previous")
    assert cbf.fallback is Fallback.PREVIOUS and cbf.neighbour_velocity is NeighbourVelocity.PREVIOUS
    with pytest.raises(ControllerError, match="neighbour_velocity: expected one of"):
        CBFQPController(scenario, solver="daqp", neighbour_velocity="measured")


def test_the_osqp_codes_are_osqps_own():
    osqp = pytest.importorskip("osqp")
    for status in OSQPStatus:
        if status is not OSQPStatus.NOT_CALLED:
            assert int(getattr(osqp.SolverStatus, f"OSQP_{status.name}")) == status


def test_a_recovery_names_its_outcome():
    z, y = np.zeros(3), np.ones(2)
    found = Recovery.of((z, y, "daqp", None))
    assert found.outcome is RecoveryOutcome.FOUND and found.how == "daqp" and found.z is z and found.held is None
    assert Recovery.of(None).outcome is RecoveryOutcome.FAILED
    assert RecoveryOutcome("infeasible") is RecoveryOutcome.INFEASIBLE
