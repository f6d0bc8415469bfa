#!/usr/bin/env python3
"""The CBF-QP baseline as an external candidate speaking ``step-protocol/1``.

Standard library only: it does not import the suite.  It reads one JSON
object a line on standard input (the scenario once, then the state of every
step), and answers one JSON object a line on standard output (``ready``,
then one ``decision`` per step); docs/gate.md describes the messages.

Each agent solves QP (3) of the paper without the planner and the auction
(docs/formalization.md, "QP (3)"): barriers (3b)-(3g) with one free slack
alpha each, Lyapunov rows (3h)-(3i) with one free slack delta each, the
input box (3j), neighbours taken as standing still (A11, ``zero``), every
same-group neighbour within R_s under connectivity constraints (A12), and the
heading rows (3c), (3e) only for obstacles and neighbours within 0.5 m (A38:
the suite's default reading ``heading_scope=radius``).
Every slack appears in one row only, so eliminating it leaves a smooth,
strongly convex, piecewise-quadratic function of u = (v, omega),

    f(u) = 1/2 (u - u_prev)^T W (u - u_prev) + sum_r k_r/2 max(0, c_r - a_r . u)^2,

with k_r = w_r / B_r^2 and c_r = b_r - B_r xbar_r (xbar_r the slack's value
when its row does not bind).  Its minimum over the box is found exactly: a
generalized Newton method on the whole plane, and, when that minimizer
leaves the box, exact searches along the four edges of the box.

Planted faults for the gate's tests (``--fault KIND:STEP``): ``sign-flip``
(agent 0 drives backwards), ``hang``, ``crash`` (exit code 3), ``exit``
(exit code 0 without answering), ``garbage`` (a line that is not JSON) and
``nan`` (a NaN steering input).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

PROTOCOL = "step-protocol/1"
FAULTS = ("sign-flip", "hang", "crash", "exit", "garbage", "nan")
HEADING_RADIUS = 0.5  # m: heading rows (3c), (3e) only within it (A38, reading heading_scope=radius)


def wrap(angle: float) -> float:
    """An angle wrapped to [-pi, pi) (A15)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def heading_error(pose, target) -> tuple[float, float, float]:
    """eps = wrap(theta - atan2(q)) and g = perp(q) / |q|^2 for q = target - p (zeros when q = 0)."""
    qx, qy = target[0] - pose[0], target[1] - pose[1]
    q2 = qx * qx + qy * qy
    if q2 == 0.0:
        return 0.0, 0.0, 0.0
    return wrap(pose[2] - math.atan2(qy, qx)), qy / q2, -qx / q2


def closest_feature(obstacle: dict, p) -> tuple[tuple[float, float], float]:
    """The obstacle's point closest to p, and the distance from p to the centre
    of curvature of its boundary there (inf on a flat face)."""
    kind = obstacle["kind"]
    if kind == "circle":
        (cx, cy), r = obstacle["center"], obstacle["radius"]
        dx, dy = p[0] - cx, p[1] - cy
        dist = math.hypot(dx, dy)
        scale = r / dist if dist > r else 1.0
        return (cx + dx * scale, cy + dy * scale), dist
    if kind == "box":
        (x0, y0), (x1, y1) = obstacle["min"], obstacle["max"]
        q = (min(max(p[0], x0), x1), min(max(p[1], y0), y1))
        corner = (p[0] < x0 or p[0] > x1) and (p[1] < y0 or p[1] > y1)
        return q, math.hypot(p[0] - q[0], p[1] - q[1]) if corner else math.inf
    return _polygon_feature(obstacle["vertices"], p)


def _polygon_feature(vertices, p) -> tuple[tuple[float, float], float]:
    n = len(vertices)
    area = sum(vertices[k][0] * vertices[(k + 1) % n][1] - vertices[(k + 1) % n][0] * vertices[k][1] for k in range(n))
    best, best_d2, inside = None, math.inf, True
    for k in range(n):
        (ax, ay), (bx, by) = vertices[k], vertices[(k + 1) % n]
        ex, ey = bx - ax, by - ay
        rx, ry = p[0] - ax, p[1] - ay
        t = min(max((rx * ex + ry * ey) / (ex * ex + ey * ey), 0.0), 1.0)
        proj = (ax + t * ex, ay + t * ey)
        d2 = (p[0] - proj[0]) ** 2 + (p[1] - proj[1]) ** 2
        if d2 < best_d2:
            best, best_d2 = proj, d2
        inside = inside and math.copysign(1.0, area) * (ex * ry - ey * rx) >= 0
    if inside:
        return (p[0], p[1]), math.inf
    scale = max(1.0, max(abs(c) for v in vertices for c in v))
    at_vertex = any(math.hypot(best[0] - v[0], best[1] - v[1]) <= 1e-12 * scale for v in vertices)
    dist = math.sqrt(best_d2)
    return best, dist if at_vertex and dist > 0 else math.inf


class Row:
    """One row of QP (3) with its slack eliminated: the penalty k/2 max(0, c - a . u)^2."""

    def __init__(self, av: float, aw: float, barrier: float, rhs: float, weight: float, slack_free: float) -> None:
        self.av, self.aw = av, aw
        self.c = rhs - barrier * slack_free
        self.k = weight / (barrier * barrier)

    def gap(self, v: float, w: float) -> float:
        return self.c - self.av * v - self.aw * w


class Program:
    """Agent i's QP (3): soft rows a . u + B x >= b (slack x eliminated) and hard
    half-planes n . u >= b (the input box, and rows whose barrier B is zero)."""

    def __init__(self, box: tuple[float, float, float]) -> None:
        v_min, v_max, w_max = box
        self.soft: list[Row] = []
        self.hard = [((1.0, 0.0), v_min), ((-1.0, 0.0), -v_max), ((0.0, 1.0), -w_max), ((0.0, -1.0), -w_max)]

    def row(self, av: float, aw: float, barrier: float, rhs: float, weight: float, slack_free: float) -> None:
        # A barrier at (or within rounding of) zero gives a penalty weight
        # w / B^2 beyond double precision: its row is hard, the slack at its
        # free value (exact up to |B| times the row's multiplier).
        if abs(barrier) <= 1e-9 * max(abs(av), abs(aw)):
            self.hard.append(((av, aw), rhs - barrier * slack_free))
        else:
            self.soft.append(Row(av, aw, barrier, rhs, weight, slack_free))


class Objective:
    """f(u) above, with its gradient, Hessian and exact minimum along a line."""

    def __init__(self, rows: list[Row], u0: tuple[float, float], weights: tuple[float, float]) -> None:
        self.rows, self.u0, self.W = rows, u0, weights

    def value(self, u) -> float:
        dv, dw = u[0] - self.u0[0], u[1] - self.u0[1]
        return 0.5 * (self.W[0] * dv * dv + self.W[1] * dw * dw) + sum(
            0.5 * r.k * max(0.0, r.gap(*u)) ** 2 for r in self.rows)

    def active(self, u) -> tuple[bool, ...]:
        return tuple(r.gap(*u) > 0 for r in self.rows)

    def newton_direction(self, u) -> tuple[float, float]:
        """-H^-1 grad f at u, H = W + sum over binding rows of k a a^T."""
        gv, gw = self.W[0] * (u[0] - self.u0[0]), self.W[1] * (u[1] - self.u0[1])
        hvv, hvw, hww = self.W[0], 0.0, self.W[1]
        on = [r for r in self.rows if r.gap(*u) > 0]
        for r in on:
            s = r.gap(*u)
            gv, gw = gv - r.k * s * r.av, gw - r.k * s * r.aw
            hvv, hvw, hww = hvv + r.k * r.av * r.av, hvw + r.k * r.av * r.aw, hww + r.k * r.aw * r.aw
        # det H by Cauchy-Binet, a sum of non-negative terms: hvv hww - hvw^2
        # cancels to zero when one row's k is ~1e16 times the others.
        det = self.W[0] * self.W[1] + sum(r.k * (self.W[0] * r.aw ** 2 + self.W[1] * r.av ** 2) for r in on)
        det += sum(r.k * q.k * (r.av * q.aw - r.aw * q.av) ** 2 for n, r in enumerate(on) for q in on[n + 1:])
        return -(hww * gv - hvw * gw) / det, -(hvv * gw - hvw * gv) / det

    def line_min(self, p, d, t0: float, t1: float) -> float:
        """Exact minimizer of f(p + t d) over [t0, t1]: f' is continuous,
        piecewise linear and non-decreasing between the rows' breakpoints."""
        ad = [r.av * d[0] + r.aw * d[1] for r in self.rows]
        ap = [r.gap(*p) for r in self.rows]
        base = self.W[0] * d[0] * (p[0] - self.u0[0]) + self.W[1] * d[1] * (p[1] - self.u0[1])
        dwd = self.W[0] * d[0] ** 2 + self.W[1] * d[1] ** 2
        cuts = sorted({s / a for s, a in zip(ap, ad) if a != 0 and t0 < s / a < t1})
        for lo, hi in zip([t0, *cuts], [*cuts, t1]):
            mid = _midpoint(lo, hi)
            on = [s - mid * a > 0 for s, a in zip(ap, ad)]
            slope = dwd + sum(r.k * a * a for r, a, o in zip(self.rows, ad, on) if o)
            offset = base - sum(r.k * s * a for r, s, a, o in zip(self.rows, ap, ad, on) if o)
            at_hi = offset + hi * slope if math.isfinite(hi) else (math.inf if slope > 0 else offset)
            if at_hi >= 0:
                at_lo = offset + lo * slope if math.isfinite(lo) else (-math.inf if slope > 0 else offset)
                if at_lo >= 0:
                    return lo
                return -offset / slope if slope > 0 else lo
        return t1


def _midpoint(lo: float, hi: float) -> float:
    if math.isfinite(lo) and math.isfinite(hi):
        return 0.5 * (lo + hi)
    if math.isfinite(hi):
        return hi - 1.0
    return lo + 1.0 if math.isfinite(lo) else 0.0


def newton(f: Objective) -> tuple[float, float]:
    """The minimizer of f on the whole plane (generalized Newton, exact line searches)."""
    u = f.u0
    for _ in range(100):
        d = f.newton_direction(u)
        if d == (0.0, 0.0):
            break
        full = (u[0] + d[0], u[1] + d[1])
        if f.active(full) == f.active(u):
            return full                  # the minimizer of the current quadratic piece
        t = f.line_min(u, d, 0.0, math.inf)
        moved = (u[0] + t * d[0], u[1] + t * d[1])
        if moved == u:
            break
        u = moved
    return u


def feasible(u, lines, tol: float = 1e-9) -> bool:
    return all(n[0] * u[0] + n[1] * u[1] >= b - tol * max(1.0, abs(b)) for n, b in lines)


def segment(n, b: float, lines, skip: int, tol: float = 1e-9):
    """The part of the line n . u = b inside every other half-plane, as (p, d, t0, t1), or None."""
    nn = n[0] * n[0] + n[1] * n[1]
    if nn == 0.0:
        return None
    p, d = (n[0] * b / nn, n[1] * b / nn), (-n[1], n[0])
    t0, t1 = -math.inf, math.inf
    for h, (m, c) in enumerate(lines):
        if h == skip:
            continue
        md, rhs = m[0] * d[0] + m[1] * d[1], c - (m[0] * p[0] + m[1] * p[1])   # need t md >= rhs
        if abs(md) <= 1e-15 * max(1.0, abs(m[0]), abs(m[1])):
            if rhs > tol * max(1.0, abs(c)):
                return None
        elif md > 0:
            t0 = max(t0, rhs / md)
        else:
            t1 = min(t1, rhs / md)
    return None if t0 > t1 + tol else (p, d, t0, max(t0, t1))


def minimize(f: Objective, lines: list) -> tuple[float, float] | None:
    """The minimizer of f over the polygon of half-planes n . u >= b (the input
    box (3j) and the hard rows), or None when the polygon is empty."""
    u = newton(f)
    if feasible(u, lines):
        return u
    # Convex f with its minimizer outside the polygon: the polygon's minimizer is on an edge.
    best = None
    for k, (n, b) in enumerate(lines):
        seg = segment(n, b, lines, k)
        if seg is None:
            continue
        p, d, t0, t1 = seg
        t = f.line_min(p, d, t0, t1)
        point = (p[0] + t * d[0], p[1] + t * d[1])
        if math.isfinite(t) and feasible(point, lines, 1e-6) and (best is None or f.value(point) < f.value(best)):
            best = point
    return best


class CBFQP:
    """QP (3) per agent toward the terminal goals (the CBF-QP baseline)."""

    def __init__(self, scenario: dict) -> None:
        params = scenario.get("params", {})
        gains = params.get("gains", {})

        def gain(name: str, default: float) -> float:
            return float(gains.get(name, default))

        if math.isfinite(gain("alpha_min", -math.inf)) or math.isfinite(gain("alpha_max", math.inf)):
            raise ValueError("bounded alphas (gains alpha_min, alpha_max) are not supported by this example")
        self.agents = scenario["agents"]
        self.obstacles = scenario.get("obstacles", [])
        self.radius = float(params.get("sensing_radius", 1.7))
        self.d_m = float(params.get("safety_distance", 0.1))
        v_max = float(params.get("v_max", 0.3))
        self.box = (gain("v_min", -v_max), v_max, float(params.get("omega_max", 2.0)))
        self.connect_radius = gain("connect_radius", self.radius)
        self.lambdas = (gain("lambda_p", 1.0), gain("lambda_theta", 1.0))
        self.thresholds = (gain("theta_threshold", math.pi / 6), gain("theta_goal_threshold", 0.05),
                           gain("theta_connect_threshold", 2 * math.pi))
        self.weights = (gain("weight_v", 1.0), gain("weight_omega", 1.0))
        self.w_alpha, self.w_delta = gain("weight_alpha", 1.0), gain("weight_delta", 1.0)
        self.u_prev = [(0.0, 0.0)] * len(self.agents)

    def step(self, poses: list, step: int) -> tuple[list[tuple[float, float]], list[str]]:
        """Every agent's (v, omega) and QP status at one step."""
        if step == 0:
            self.u_prev = [(0.0, 0.0)] * len(self.agents)
        controls, status = [], []
        for i in range(len(poses)):
            program = self.program(i, poses)
            u = minimize(Objective(program.soft, self.u_prev[i], self.weights), program.hard)
            controls.append((0.0, 0.0) if u is None else u)     # A13: an infeasible QP stops the agent
            status.append("infeasible" if u is None else "optimal")
        self.u_prev = controls
        return controls, status

    def program(self, i: int, poses: list) -> Program:
        """QP (3) of agent i: rows (3b)-(3i), each as (a_v, a_omega, B, b, slack weight, free slack)."""
        pose = poses[i]
        ex, ey = math.cos(pose[2]), math.sin(pose[2])
        thr, goal_thr, conn_thr = self.thresholds
        alpha = 1.0 / self.w_alpha           # free value of alpha: weight w_alpha, F entry -1 (A7, A9)
        program = Program(self.box)
        for obstacle in self.obstacles:
            (ox, oy), rho = closest_feature(obstacle, pose)
            dx, dy = pose[0] - ox, pose[1] - oy
            if math.sqrt(dx * dx + dy * dy) > self.radius:       # M_i: obstacles within R_s (A12)
                continue
            program.row(dx * ex + dy * ey, 0.0, 0.5 * (dx * dx + dy * dy) - 0.5 * self.d_m ** 2, 0.0,
                        self.w_alpha, alpha)                                            # (3b)
            norm_q = math.hypot(dx, dy)
            eps = wrap(pose[2] - math.atan2(-dy, -dx)) if norm_q > 0 else 0.0
            gx, gy = (-dy / (norm_q * rho), dx / (norm_q * rho)) if norm_q > 0 and math.isfinite(rho) else (0.0, 0.0)
            if norm_q <= HEADING_RADIUS:                         # (3c) within the heading radius (A38)
                program.row(-eps * (gx * ex + gy * ey), eps, 0.5 * eps * eps - 0.5 * thr * thr, 0.0,
                            self.w_alpha, alpha)
        group = self.agents[i].get("group", 0)
        for j, other in enumerate(poses):
            dx, dy = pose[0] - other[0], pose[1] - other[1]
            # N_i: agents within R_s, compared squared: an agent held at exactly
            # R_s by (3f) is in or out by the last bit, the same bit as the reference's
            if j == i or dx * dx + dy * dy > self.radius * self.radius:
                continue
            d_e = dx * ex + dy * ey
            eps, gx, gy = heading_error(pose, other)
            g_e = gx * ex + gy * ey
            program.row(d_e, 0.0, 0.5 * (dx * dx + dy * dy) - 2.0 * self.d_m ** 2, 0.0, self.w_alpha, alpha)
            if math.hypot(dx, dy) <= HEADING_RADIUS:             # (3e) within the heading radius (A38)
                program.row(-eps * g_e, eps, 0.5 * eps * eps - 0.5 * thr * thr, 0.0, self.w_alpha, alpha)
            if self.agents[j].get("group", 0) == group:                                      # (3f), (3g)
                program.row(-d_e, 0.0, 0.5 * self.connect_radius ** 2 - 0.5 * (dx * dx + dy * dy), 0.0,
                            self.w_alpha, alpha)
                program.row(eps * g_e, -eps, 0.5 * conn_thr ** 2 - 0.5 * eps * eps, 0.0, self.w_alpha, alpha)
        goal = self.agents[i]["goal"]
        dx, dy = pose[0] - goal[0], pose[1] - goal[1]
        eps, gx, gy = heading_error(pose, goal)
        delta = -1.0 / self.w_delta          # free value of delta: weight w_delta, F entry +1 (A8b)
        # (3h), (3i) written as  -dV/dt + delta >= lambda V:  slack coefficient 1
        program.row(-(dx * ex + dy * ey), 0.0, 1.0, self.lambdas[0] * 0.5 * (dx * dx + dy * dy),
                    self.w_delta, delta)
        program.row(eps * (gx * ex + gy * ey), -eps, 1.0,
                    self.lambdas[1] * (0.5 * eps * eps - 0.5 * goal_thr * goal_thr), self.w_delta, delta)
        return program


def send(message: dict) -> None:
    print(json.dumps(message), flush=True)  # one line, flushed: the gate waits for it


def planted(faults: dict[str, int], step: int, controls: list) -> list:
    """Apply the fault planted at ``step`` (if any) to the answer."""
    kind = next((k for k, s in faults.items() if s == step), None)
    if kind == "hang":
        time.sleep(3600)
    elif kind == "crash":
        sys.stderr.write(f"planted crash at step {step}\n")
        sys.exit(3)
    elif kind == "exit":
        sys.exit(0)
    elif kind == "garbage":
        print("this is not JSON", flush=True)
    elif kind == "sign-flip":
        controls = [(-controls[0][0], controls[0][1]), *controls[1:]]
    elif kind == "nan":
        controls = [(controls[0][0], math.nan), *controls[1:]]
    return controls


def serve(faults: dict[str, int]) -> int:
    controller = None
    for line in sys.stdin:
        if not line.strip():
            continue
        message = json.loads(line)
        if message.get("type") == "scenario":
            if message.get("schema") != PROTOCOL:
                send({"type": "error", "message": f"expected schema {PROTOCOL!r}, got {message.get('schema')!r}"})
                return 2
            try:
                controller = CBFQP(message["scenario"])
            except ValueError as exc:
                send({"type": "error", "message": str(exc)})
                return 2
            send({"schema": PROTOCOL, "type": "ready", "name": "cbfqp-python"})
        elif message.get("type") == "step":
            step = message["step"]
            controls, status = controller.step(message["poses"], step)
            controls = planted(faults, step, controls)
            send({"type": "decision", "step": step, "controls": [list(u) for u in controls],
                  "goals": [a["goal"] for a in controller.agents], "qp_status": status})
        elif message.get("type") == "end":
            break
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fault", action="append", default=[], metavar="KIND:STEP",
                        help=f"plant a fault at a step ({', '.join(FAULTS)})")
    args = parser.parse_args(argv)
    faults = {}
    for spec in args.fault:
        kind, _, step = spec.partition(":")
        if kind not in FAULTS or not step.isdigit():
            parser.error(f"--fault {spec!r}: expected KIND:STEP with KIND one of {', '.join(FAULTS)}")
        faults[kind] = int(step)
    return serve(faults)


if __name__ == "__main__":
    sys.exit(main())
