"""The plan replayed in the compiled hybrid simulation (the judge; docs/OPTIMAL.md, Replay).

The optimal torques drive the compiled run as a feedforward through the runtime's sampled-input hook
(``runtime.inputs.InputTable`` on the P entries ``tau1``, ``tau2``, the scenario's loops off as in the
plan), linear between knots every ``dt_ms``; with ``feedback`` a joint-space PD around the plan's
states, ``u = u_ff(t) + Kp (q_ref(t) - q) + Kd (dq_ref(t) - dq)``, catches what the plan's RK4 and the
located events of the compiled run do differently. The plan's states between its nodes come from
:func:`dense_plan`, the same RK4 over the same generated flows in finer steps (also this module's
independent check of the plan: :func:`plan_check`).

``share_within(result, band)``: the share of the stroke's length over which phi is within ``band`` of
its setpoint (the target's measure: 1 % over >= 98 %; the PID quality loop's, 5 % over 98 %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..results.series import phi_share_within
from ..runtime.inputs import InputTable
from ..runtime.simulate import simulate
from .problem import PLAN_STATES, OptimalError, Problem, Solution

#: the states the tracking feedback acts on (the arm's), and the parameters the schedule writes
TRACKED = ("q1", "q2", "dq1", "dq2")
INPUTS = ("tau1", "tau2")


@dataclass(frozen=True)
class ReplayOptions:
    feedback: bool = True  # the joint-space PD around the plan (False: the feedforward alone)
    kp: float = 200.0  # N m/rad
    kd: float = 10.0  # N m s/rad
    dt_ms: float = 1.0  # knots of the schedule
    period_ms: float = 1.0  # the hook's period (zero-order hold of the torques in between)

    def checked(self) -> "ReplayOptions":
        for name in ("kp", "kd"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise OptimalError(f"optimize: {name} = {v!r} is out of range (>= 0)")
        for name in ("dt_ms", "period_ms"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.1 <= v <= 20):
                raise OptimalError(f"optimize: {name} = {v!r} is out of range ([0.1, 20] ms)")
        return self


def dense_plan(problem: Problem, solution: Solution, per_interval: int = 8):
    """The plan between its nodes: each shooting interval integrated again from its node by RK4 in
    ``per_interval * substeps`` steps over the same flows (torques linear in between, the hard point's
    projection after each step). Returns (t, x (n, len(PLAN_STATES)), u (n, 2), phase index (n,)) and
    the largest gap between an interval's end and the next node, relative to the states' scales (the
    plan's own consistency)."""
    m = per_interval * problem.options.substeps
    ts, xs, us, ks, gap = [], [], [], [], 0.0
    for k, ph in enumerate(solution.phases):
        t, X, U = solution.t[k], solution.x[k], solution.u[k]
        n = len(t) - 1
        f = _step_function(problem, ph.mode).map(n)
        h = np.diff(t)[None, :] / m
        x = X[:, :-1]
        rows_t, rows_x, rows_u = [], [], []
        for i in range(m):
            ua = U[:, :-1] + (U[:, 1:] - U[:, :-1]) * (i / m)
            ub = U[:, :-1] + (U[:, 1:] - U[:, :-1]) * ((i + 1) / m)
            rows_t.append(t[:-1] + i * h[0])
            rows_x.append(x.T)
            rows_u.append(ua.T)
            x = np.asarray(f(x, ua, ub, h))
        gap = max(gap, float(np.max(np.abs(x - X[:, 1:]) / problem.scale[:, None])))
        # interval-major order: interval j's m steps, then interval j + 1's
        ts.append(np.stack(rows_t, 1).ravel())
        xs.append(np.stack(rows_x, 1).reshape(-1, len(PLAN_STATES)))
        us.append(np.stack(rows_u, 1).reshape(-1, 2))
        ks.append(np.full(n * m, k))
        ts.append(t[-1:])
        xs.append(X[:, -1:].T)
        us.append(U[:, -1:].T)
        ks.append(np.array([k]))
    return np.concatenate(ts), np.concatenate(xs), np.concatenate(us), np.concatenate(ks), gap


def _step_function(problem: Problem, mode: str) -> ca.Function:
    """One RK4 step (torques linear from ua to ub) of the plan's states in ``mode`` (and its projection)."""
    x, ua, ub, h = ca.SX.sym("x", len(PLAN_STATES)), ca.SX.sym("ua", 2), ca.SX.sym("ub", 2), ca.SX.sym("h")
    um = (ua + ub) / 2

    def f(xx, u):
        return problem.reduced(problem.fn("flow", mode, xx, u))

    k1 = f(x, ua)
    k2 = f(x + h / 2 * k1, um)
    k3 = f(x + h / 2 * k2, um)
    k4 = f(x + h * k3, ub)
    xn = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    if problem.layout.modes[problem.layout.mode(mode)].hard:
        xn = problem.reduced(problem.fn("project", mode, xn, ub))
    return ca.Function("step", [x, ua, ub, h], [xn])


def input_table(problem: Problem, solution: Solution, options: ReplayOptions | None = None) -> InputTable:
    """The plan as the compiled run's input schedule (knots every dt_ms from 0 to the plan's end)."""
    o = (options or ReplayOptions()).checked()
    t, x, u, _, _ = dense_plan(problem, solution)
    # a switch's node is in both phases (before and after its reset): keep the last, np.interp takes
    # the first of equal abscissae, so shift the earlier one a hair back
    t = t.copy()
    same = np.flatnonzero(np.diff(t) <= 0)
    t[same] -= 1e-12
    dt = o.dt_ms * 1e-3
    knots = np.arange(0.0, t[-1] + dt, dt)
    u_ff = np.column_stack([np.interp(knots, t, u[:, j]) for j in range(2)])
    if not o.feedback:
        return InputTable(inputs=INPUTS, u=u_ff, dt=dt, period=o.period_ms * 1e-3)
    cols = [PLAN_STATES.index(n) for n in TRACKED]
    x_ref = np.column_stack([np.interp(knots, t, x[:, c]) for c in cols])
    n = len(TRACKED) // 2
    K = np.zeros((len(knots), 2, len(TRACKED)))
    for j in range(2):
        K[:, j, j], K[:, j, n + j] = o.kp, o.kd
    return InputTable(inputs=INPUTS, u=u_ff, dt=dt, states=TRACKED, x_ref=x_ref, K=K, period=o.period_ms * 1e-3)


def replay(problem: Problem, solution: Solution, options: ReplayOptions | None = None, *, check: bool = False):
    """The compiled run of the plan's scenario (loops off) driven by the plan (``input_table``)."""
    return simulate(problem.scenario, inputs=input_table(problem, solution, options), check=check)


def share_within(result, band: float, phi_d: float | None = None) -> float:
    """The share of the stroke's length (the contact samples' s_len steps) with ``|phi / phi_d - 1| < band``;
    phi_d defaults to the run's quality setpoint (``control.quality.phi_ml_cm``)."""
    return phi_share_within(result.series, result.params["q_phi"] if phi_d is None else phi_d, band)


def plan_check(problem: Problem, solution: Solution) -> dict:
    """The plan by this module's own fixed-step integration (finer RK4 over the same flows): the share
    of its length with phi within 1 %, phi's largest relative deviation, the largest relative state gap
    at the nodes."""
    t, x, u, k, gap = dense_plan(problem, solution)
    L = problem.layout
    isl = PLAN_STATES.index("s_len")
    phis, dss = [], []
    for kk, ph in enumerate(solution.phases):
        if not L.modes[L.mode(ph.mode)].contact:
            continue
        sel = np.flatnonzero(k == kk)[:-1]
        xs, us = ca.SX.sym("x", len(PLAN_STATES)), ca.SX.sym("u", 2)
        f = ca.Function("phi", [xs, us], [problem.observable(ph.mode, "phi", xs, us)]).map(len(sel))
        phis.append(np.asarray(f(x[sel].T, u[sel].T)).ravel())
        dss.append(np.abs(x[sel + 1, isl] - x[sel, isl]))
    phi, ds = np.concatenate(phis), np.concatenate(dss)
    err = np.abs(phi / problem.phi_d - 1)
    return dict(gap=gap, share_1pct=float(ds[err < 0.01].sum() / ds.sum()), max_err=float(err.max()))
