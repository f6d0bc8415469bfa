"""The reference's QP (3) injected into ``continuity`` (falsify.continuity_qp)."""

from __future__ import annotations

import numpy as np

import falsify  # noqa: F401 - importing the package registers the property with the reference's QP
import properties
import reference
from falsify.continuity_qp import REFERENCE_QP, continuity
from properties.continuity import Continuity


def test_the_registered_property_rebuilds_the_references_qps():
    registered = properties.get_property("continuity")
    assert isinstance(registered, Continuity) and registered.qp is REFERENCE_QP
    assert properties.property_ids().count("continuity") == 1


def test_the_registered_property_and_continuity_give_one_verdict():
    s = reference.Scenario("pair", reference.Params(max_steps=4), (
        reference.Agent((0.0, 0.0, 0.0), (2.0, 0.0), 0), reference.Agent((0.0, 0.6, 0.0), (2.0, 0.6), 0)))
    trace = reference.simulate(s, reference.make_controller("cbfqp", s, solver="daqp"), steps=3)
    options = properties.Options(continuity_points=((1, 0),), continuity_random_directions=0)
    solver = reference.make_solver("daqp")
    by_registry = properties.check_trace(trace, ["continuity"], options.replace(qp_solver=solver))[0]
    direct = continuity(solver).check(trace, options)
    assert by_registry.status is direct.status is properties.Status.HOLDS
    assert by_registry.margin == direct.margin and by_registry.details == direct.details
    assert direct.details["max_reproduction_error"] < 1e-9          # the rebuilt QP is the controller's
    bare = Continuity(solver).check(trace, options)
    assert bare.status is properties.Status.NOT_APPLICABLE and "no QP problem builder" in bare.message
    assert np.isnan(bare.margin)
