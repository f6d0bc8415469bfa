"""Input bounds (3j) and the dynamics the between-samples checks assume.

* ``input-bounds``: ``|v| <= v_max`` and ``|omega| <= omega_max`` on every
  row of ``states.csv`` but the last (A10).
* ``dynamics.consistency``: each recorded pose is where the previous pose's
  held-input arc ends (A1).  The between-samples verdicts of safety and
  connectivity follow these arcs; a trace that violates this (a robot's
  measured poses, an implementation with another integrator) is still
  checked, but its between-samples semantics are those of the held inputs.
"""

from __future__ import annotations

import numpy as np

from .arcs import arc_poses
from .options import Options
from .tracedata import periods
from .verdict import Semantics, Status, Verdict, Witness

__all__ = ["check_input_bounds", "check_dynamics"]


def check_input_bounds(trace, options: Options | None = None) -> Verdict:
    """``input-bounds``: the held controls respect the input box (3j).

    Returns
    -------
    Verdict
        Margin (dimensionless) = the smallest relative slack
        ``min(1 - |v| / v_max, 1 - |omega| / omega_max)`` over all rows;
        VIOLATED when it is below ``-input_tolerance``; a slack within the
        tolerance of 0 is reported as 0.  The witness is the first row out
        of bounds.
    """
    opts = Options.from_mapping(options)
    pid = "input-bounds"
    p = trace.scenario.params
    if trace.n_steps == 0:
        return Verdict.not_applicable(pid, "the trace has no control period", "1")
    c = trace.controls
    slack_v = 1.0 - np.abs(c[..., 0]) / p.v_max
    slack_w = 1.0 - np.abs(c[..., 1]) / p.omega_max
    slack = np.minimum(slack_v, slack_w)
    worst = np.unravel_index(int(np.argmin(slack)), slack.shape)
    raw = float(slack[worst])
    bad = slack < -opts.input_tolerance
    t = np.asarray(trace.t, float)

    def witness(k: int, a: int, note_prefix: str) -> Witness:
        which = "v" if slack_v[k, a] <= slack_w[k, a] else "omega"
        value = float(c[k, a, 0] if which == "v" else c[k, a, 1])
        bound = p.v_max if which == "v" else p.omega_max
        return Witness(step=k, t=float(t[k]), agents=(a,), value=value, semantics=Semantics.SAMPLE,
                       note=f"{note_prefix}{which} = {value:.6g} (bound {bound:g})")

    worst_w = witness(int(worst[0]), int(worst[1]), "tightest: ")
    details = {"v_max": p.v_max, "omega_max": p.omega_max, "max_abs_v": float(np.abs(c[..., 0]).max()),
               "max_abs_omega": float(np.abs(c[..., 1]).max())}
    if bad.any():
        k, a = np.argwhere(bad)[0]
        w = witness(int(k), int(a), "out of bounds: ")
        msg = f"{int(bad.sum())} controls out of the input box; first at step {k}, agent {a}: {w.note.split(': ', 1)[1]}"
        return Verdict(pid, Status.VIOLATED, raw, msg, w, worst_w, "1", int(bad.sum()), details)
    return Verdict(pid, Status.HOLDS, max(raw, 0.0), f"all controls within |v| <= {p.v_max:g} m/s, "
                                                     f"|omega| <= {p.omega_max:g} rad/s", worst_w, worst_w, "1", 0, details)


def check_dynamics(trace, options: Options | None = None) -> Verdict:
    """``dynamics.consistency``: ``||arc(x_k, u_k, t_{k+1} - t_k) - x_{k+1}||``
    (position, m; and heading, rad, wrapped) at most ``arc_tolerance``.

    Margin = ``arc_tolerance`` minus the largest mismatch (m or rad).
    """
    opts = Options.from_mapping(options)
    pid = "dynamics.consistency"
    if trace.n_steps == 0:
        return Verdict.not_applicable(pid, "the trace has no control period", "m")
    w = periods(trace)
    end = arc_poses(trace.poses[:-1], trace.controls, w[:, None])
    nxt = trace.poses[1:]
    pos_err = np.linalg.norm(end[..., :2] - nxt[..., :2], axis=-1)
    head_err = np.abs((end[..., 2] - nxt[..., 2] + np.pi) % (2 * np.pi) - np.pi)
    err = np.maximum(pos_err, head_err)
    worst = np.unravel_index(int(np.argmax(err)), err.shape)
    margin = opts.arc_tolerance - float(err[worst])
    t = np.asarray(trace.t, float)
    bad = err > opts.arc_tolerance

    def witness(k: int, a: int) -> Witness:
        # the sample whose pose is off: step k + 1 at t_{k+1} (the arc is period k's)
        return Witness(step=k + 1, t=float(t[k + 1]), agents=(a,), value=float(err[k, a]), semantics=Semantics.SAMPLE,
                       note=f"pose at step {k + 1} is {pos_err[k, a]:.3g} m / {head_err[k, a]:.3g} rad off the arc of step {k}")

    details = {"max_position_error_m": float(pos_err.max()), "max_heading_error_rad": float(head_err.max()),
               "tolerance": opts.arc_tolerance}
    if bad.any():
        k, a = np.argwhere(bad)[0]
        msg = (f"{int(bad.sum())} recorded poses are off the held-input arc (worst {err[worst]:.3g}); between-samples "
               f"checks follow the arcs from each sample")
        return Verdict(pid, Status.VIOLATED, margin, msg, witness(int(k), int(a)), witness(int(worst[0]), int(worst[1])),
                       "m", int(bad.sum()), details)
    return Verdict(pid, Status.HOLDS, margin, f"every pose is the end of the previous held-input arc (to {err[worst]:.3g})",
                   witness(int(worst[0]), int(worst[1])), None, "m", 0, details)
