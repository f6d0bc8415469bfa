"""Local-QP plug-ins (``MODULE:FACTORY``) that fail the ``differential.qp``
check in one named way each; run in the gate's child process."""

from __future__ import annotations

import dataclasses

import numpy as np

import reference
from reference.qp import SolveStatus


class _Exact:
    def __init__(self) -> None:
        self.inner = reference.make_solver("daqp")


class _AlwaysInfeasible(_Exact):
    """Reports every problem infeasible."""

    def solve(self, problem):
        s = self.inner.solve(problem)
        return dataclasses.replace(s, status=SolveStatus.INFEASIBLE, u=np.zeros(2), z=None)


class _BadMultiplierVariable(_Exact):
    """DAQP's u, with the first obstacle-position alpha of z moved by 10: the
    control is right, the solution it comes with is not optimal."""

    def solve(self, problem):
        s = self.inner.solve(problem)
        if not s.status.ok or s.z is None or problem.layout.m == 0:
            return s
        z = np.array(s.z, copy=True)
        z[problem.layout.block("alpha_obs_p").start] += 10.0
        return dataclasses.replace(s, z=z)


def always_infeasible():
    return _AlwaysInfeasible()


def bad_multiplier_variable():
    return _BadMultiplierVariable()


def missing_factory():
    raise RuntimeError("this solver cannot be built")


class _TurnRateOff(_Exact):
    """DAQP's answer with the turn rate 0.01 rad/s higher: the speed is right, the control is not."""

    def solve(self, problem):
        s = self.inner.solve(problem)
        return dataclasses.replace(s, u=s.u + np.array([0.0, 0.01])) if s.status.ok else s


class _Hangs:
    def solve(self, problem):
        import time

        time.sleep(3600)


def turn_rate_off():
    return _TurnRateOff()


def hangs():
    return _Hangs()


def exact():
    """The exact arbiter itself: right on every problem."""
    return reference.make_solver("daqp")


class _TurnRateOffInZ(_Exact):
    """DAQP's answer with the turn rate 0.01 rad/s higher in u and in z alike: not the optimum."""

    def solve(self, problem):
        s = self.inner.solve(problem)
        if not s.status.ok or s.z is None:
            return s
        z = np.array(s.z, copy=True)
        z[1] += 0.01
        return dataclasses.replace(s, u=z[:2].copy(), z=z)


def turn_rate_off_in_z():
    return _TurnRateOffInZ()
