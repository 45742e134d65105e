"""The most uniform stroke as a multiple-phase optimal control problem (issue 14.1, docs/OPTIMAL.md).

The mode sequence is fixed: approach -> spring -> snubber -> hard point -> dry brush. Each phase is a
stretch of one mode of the painting automaton, integrated by the generated CasADi flow of that mode
(``runtime.dynamics.painting_functions``: the SX Functions ``(y, p) -> out`` of generated/kernels.json)
over ``N`` shooting intervals of length ``T / N``, ``T`` the phase's duration, a decision variable. The
decision torques are the P entries ``tau1``, ``tau2`` (the loops of the scenario are switched off in P:
the plan is the whole input), one value per shooting node, linear in between (what the replay's input
table interpolates). A phase ends where its guard (the guard kernel's entry of its transition) is 0,
and the next starts at that state through the transition's reset (first touch, the impact projection
onto the hard point). Every other guard of the mode stays < 0 at the nodes of its phase (no lost contact,
the deformation never past the hard point, no singular or colliding arm); lambda >= 0 on the hard point;
``|tau| <= (1 - margin) tau_max`` at every node. The objective: phi's squared relative deviation from its
setpoint (``control.quality.phi_ml_cm``) integrated over the stroke's length, plus the torque rate's
square integrated over time; options: a target stroke length, or the shortest time.

Solved by IPOPT (shipped with CasADi) through ``casadi.Opti``, warm-started from a simulated PID
stroke of the same scenario (its events give the phase durations, its samples the states and torques).
Nothing here imports SymPy: only the generated functions.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..model.layout import painting_layout
from ..model.naming import DEFAULT_KIND
from ..runtime.dynamics import painting_functions
from ..runtime.index import painting_entry


@dataclass(frozen=True)
class Phase:
    """One phase of the fixed mode sequence: its mode, the index of the mode's guard that ends it
    (the automaton's transition out of it), and the reset of that transition (None: no reset)."""

    mode: str
    guard: int
    reset: str | None


#: THE mode sequence of the plan (checked against the automaton's guard targets and resets in
#: tests/test_optimal.py): first touch (reset contact), the snubber engages, the hard point (the impact
#: projection), the brush dry (reset dry)
PHASES: tuple[Phase, ...] = (
    Phase("approach", 0, "contact"),
    Phase("spring", 1, None),
    Phase("snubber", 1, "impact"),
    Phase("hard", 1, "dry"),
)
#: the states the plan decides (the others do not act on the arm with the loops off): the arm's, the
#: paint volume and the stroke length
PLAN_STATES = ("q1", "q2", "dq1", "dq2", "V", "s_len")
#: the scenario keys that switch the loops off, the approach controller's too (the plan replaces them)
LOOPS_OFF = {k: False for k in painting_layout().loop_switch_keys}
OBJECTIVES = ("uniform", "shortest")
#: the fewest shooting intervals of a phase cut from the warm start (a short warm phase may grow: its
#: duration is bounded by twice its intervals' steps)
MIN_INTERVALS = 10
#: the least painting speed along the stroke (m/s; above the phi floor VY_FLOOR of the model)
VY_MIN = 2e-3


class OptimalError(Exception):
    """A plan that cannot be made: a bad option, a warm start off the mode sequence (one line)."""


class WarmStartError(OptimalError):
    """The warm-start run does not follow the plan's mode sequence (a run, not an option: exit 1)."""


class SolveFailed(OptimalError):
    """IPOPT did not converge; ``solution`` holds its last iterate."""

    def __init__(self, message: str, solution: "Solution"):
        super().__init__(message)
        self.solution = solution


@dataclass(frozen=True)
class OcpOptions:
    """The plan's settings (docs/OPTIMAL.md, Options)."""

    intervals: tuple[int, ...] | None = None  # shooting intervals per phase (PHASES order); None: from step_ms
    substeps: int = 2  # RK4 steps per shooting interval
    step_ms: float = 10.0  # the RK4 step (ms) the warm start's phase durations are cut into (intervals None)
    objective: str = "uniform"  # "uniform": phi's deviation + torque rate; "shortest": + the time
    length_cm: float | None = None  # a target stroke length (cm), None: free
    rate_weight: float = 1e-6  # weight of the torque rate (1/(N m/s)^2, per second)
    time_weight: float = 1e-3  # weight of the total time with objective "shortest" (1/s)
    tau_margin: float = 0.02  # the torques stay within (1 - tau_margin) tau_max
    land_min_mm_s: float = 1.0  # the deformation rate at the hard point's impact is at least this
    max_iter: int = 500
    tol: float = 1e-8

    def checked(self) -> "OcpOptions":
        def bad(name, value, want):
            raise OptimalError(f"optimize: {name} = {value!r} is out of range ({want})")

        if not (math.isfinite(self.step_ms) and 0.5 <= self.step_ms <= 20):
            bad("step_ms", self.step_ms, "[0.5, 20] ms: the flows' fastest rate is about 100/s, RK4's stable "
                "step about 28 ms")
        if self.intervals is not None and (len(self.intervals) != len(PHASES)
                                           or any(not isinstance(n, int) or n < 2 for n in self.intervals)):
            bad("intervals", self.intervals, f"{len(PHASES)} integers >= 2, one per phase")
        if not isinstance(self.substeps, int) or not 1 <= self.substeps <= 20:
            bad("substeps", self.substeps, "an integer in [1, 20]")
        if self.objective not in OBJECTIVES:
            bad("objective", self.objective, " or ".join(OBJECTIVES))
        if self.length_cm is not None and not (math.isfinite(self.length_cm) and self.length_cm > 0):
            bad("length_cm", self.length_cm, "> 0 cm")
        for name in ("rate_weight", "time_weight", "land_min_mm_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                bad(name, v, ">= 0")
        if not 0 <= self.tau_margin < 1:
            bad("tau_margin", self.tau_margin, "[0, 1)")
        if not isinstance(self.max_iter, int) or self.max_iter < 1:
            bad("max_iter", self.max_iter, "an integer >= 1")
        if not (self.tol > 0):
            bad("tol", self.tol, "> 0")
        return self


@dataclass
class Solution:
    """The plan: per phase its node times, states (PLAN_STATES rows) and torques; the solver's report."""

    phases: tuple[Phase, ...]
    t: list[np.ndarray]  # node times per phase (absolute, s)
    x: list[np.ndarray]  # (len(PLAN_STATES), N + 1) per phase, SI
    u: list[np.ndarray]  # (2, N + 1) per phase (tau1, tau2 at the nodes), N m
    durations: np.ndarray
    status: str
    success: bool
    iterations: int
    solve_time_s: float
    objective: float
    message: str = ""
    stats: dict = field(default_factory=dict)

    def knots(self) -> tuple[np.ndarray, np.ndarray]:
        """The torque schedule as (t, u (n, 2)), the phases' shared nodes once."""
        t = np.concatenate([self.t[0]] + [ti[1:] for ti in self.t[1:]])
        u = np.concatenate([self.u[0].T] + [ui[:, 1:].T for ui in self.u[1:]])
        return t, u

    def states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, x (n, len(PLAN_STATES)), phase index) at every node, a switch's node in both phases."""
        t = np.concatenate(self.t)
        x = np.concatenate([xi.T for xi in self.x])
        k = np.concatenate([np.full(len(ti), i) for i, ti in enumerate(self.t)])
        return t, x, k


class Problem:
    """The plan of one scenario: its parameter vector with the loops off, the generated functions, the
    multiple-shooting NLP (built by :meth:`solve`)."""

    def __init__(self, scenario, options: OcpOptions | None = None):
        self.options = (options or OcpOptions()).checked()
        if scenario.kind != DEFAULT_KIND:
            raise OptimalError(f"optimize: the plan is written for the {DEFAULT_KIND} arm (its states "
                               f"{', '.join(PLAN_STATES)}), not arm.kind = {scenario.kind!r}")
        self.scenario = scenario.with_overrides(LOOPS_OFF)
        self.layout = L = scenario.layout
        self.fns = painting_functions(scenario.model, scenario.kind)
        self.P = np.asarray(self.scenario.hybrid_parameters(), dtype=float)
        self.y0 = np.asarray(self.scenario.initial_state(), dtype=float)
        self.ix = [L.state(n) for n in PLAN_STATES]
        self.itau = [L.parameter("tau1"), L.parameter("tau2")]
        self.tau_max = np.array([self.P[L.parameter("tau_max1")], self.P[L.parameter("tau_max2")]])
        # the setpoint: the scenario's quality setpoint, or with a target length the uniform stroke of
        # that length (the brush's paint spread over it)
        V_max = float(self.P[L.parameter("V_max")])
        o = self.options
        self.phi_d = (V_max / (o.length_cm * 1e-2) if o.length_cm is not None
                      else float(self.P[L.parameter("q_phi")]))
        if o.length_cm is not None:
            reach = self.reach_cm()
            if o.length_cm > reach:
                raise OptimalError(f"optimize: length_cm = {o.length_cm:g} cm is out of reach: a stroke on the "
                                   f"hard point (x = {self.x_hard():.3f} m) is at most {reach:.1f} cm long "
                                   "(the arm's reach L1 + L2)")
        self.scale = np.array([1.0, 1.0, 1.0, 1.0, self.P[L.parameter("V_max")], 0.1])
        self._interval = {ph.mode: self._interval_function(ph.mode) for ph in PHASES}

    def x_hard(self) -> float:
        L = self.layout
        return float(self.P[L.parameter("x_c")] - self.P[L.parameter("h")])

    def reach_cm(self) -> float:
        """The longest stroke the arm can paint on the hard point: the chord of its reach circle."""
        L = self.layout
        R = sum(float(self.P[L.parameter(f"L{i}")]) for i in range(1, L.links + 1))
        return 2 * math.sqrt(max(R**2 - self.x_hard() ** 2, 0.0)) / 1e-2

    # -- the generated functions on the plan's states --------------------------------------------------
    def full_state(self, x):
        """The automaton's state from the plan's (the others at their initial values, inert)."""
        parts = [self.y0[i] for i in range(len(self.y0))]
        for j, i in enumerate(self.ix):
            parts[i] = x[j]
        return ca.vertcat(*parts)

    def full_parameters(self, u):
        parts = [self.P[i] for i in range(len(self.P))]
        for j, i in enumerate(self.itau):
            parts[i] = u[j]
        return ca.vertcat(*parts)

    def fn(self, what: str, mode: str | None, x, u):
        """A generated function of the plan's state and torques: ``what`` = flow, guards, observe, ..."""
        return self.fns[self.layout.kernel(what, mode)](self.full_state(x), self.full_parameters(u))

    def reduced(self, y):
        return ca.vertcat(*[y[i] for i in self.ix])

    def observable(self, mode: str, name: str, x, u):
        return self.fn("observe", mode, x, u)[self.layout.observable(name)]

    def _node_functions(self, ph: Phase) -> tuple[ca.Function, ca.Function]:
        """At a node of phase ``ph``: the values that must be <= 0 (every guard of its mode, -lambda on
        the hard point); at its last node the same with its switching guard first (scaled), which = 0."""
        x, u = ca.SX.sym("x", len(PLAN_STATES)), ca.SX.sym("u", 2)
        g = self.fn("guards", ph.mode, x, u)
        mode = self.layout.modes[self.layout.mode(ph.mode)]
        lam = [-self.observable(ph.mode, "lambda_", x, u)] if mode.hard else []
        docs = [f"guard '{d}' < 0" for d in painting_entry(self.scenario.model, self.scenario.kind)["guards"][ph.mode]]
        extra = ["lambda >= 0"] if mode.hard else []
        if mode.contact:  # the stroke goes one way (the warm start's), at least VY_MIN: phi is smooth
            lam.append(VY_MIN - self.direction * self.observable(ph.mode, "dy", x, u))
            extra.append(f"|v_y| >= {VY_MIN * 1e3:g} mm/s one way")
        others = ca.vertcat(g[: ph.guard], g[ph.guard + 1 :], *lam)
        self._names[ph.mode] = ([*docs, *extra], [*docs[: ph.guard], *docs[ph.guard + 1 :], *extra],
                                docs[ph.guard].removesuffix(" < 0"))
        return (ca.Function(f"side_{ph.mode}", [x, u], [ca.vertcat(g, *lam)]),
                ca.Function(f"switch_{ph.mode}", [x, u], [ca.vertcat(g[ph.guard] / self._guard_scale(ph), others)]))

    def _interval_function(self, mode: str) -> ca.Function:
        """One shooting interval: RK4 substeps with the torques linear from u0 to u1; also the integral
        of phi's squared relative deviation over the length (contact modes) and the hard point's
        projection after every step (as the compiled integrator does)."""
        nx = len(PLAN_STATES)
        x0, u0, u1, h = ca.SX.sym("x", nx), ca.SX.sym("u0", 2), ca.SX.sym("u1", 2), ca.SX.sym("h")
        contact = self.layout.modes[self.layout.mode(mode)].contact
        hard = self.layout.modes[self.layout.mode(mode)].hard

        def rhs(x, u):
            dx = self.reduced(self.fn("flow", mode, x, u))
            if not contact:
                return dx, 0
            obs = self.fn("observe", mode, x, u)
            e = obs[self.layout.observable("phi")] / self.phi_d - 1
            return dx, e**2 * ca.fabs(obs[self.layout.observable("dy")])

        m = self.options.substeps
        hs = h / m
        x, cost = x0, 0
        for k in range(m):
            ua = u0 + (u1 - u0) * (k / m)
            um = u0 + (u1 - u0) * ((k + 0.5) / m)
            ub = u0 + (u1 - u0) * ((k + 1) / m)
            k1, c1 = rhs(x, ua)
            k2, c2 = rhs(x + hs / 2 * k1, um)
            k3, c3 = rhs(x + hs / 2 * k2, um)
            k4, c4 = rhs(x + hs * k3, ub)
            x = x + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            cost = cost + hs / 6 * (c1 + 2 * c2 + 2 * c3 + c4)
            if hard:
                x = self.reduced(self.fn("project", mode, x, ub))
        return ca.Function(f"interval_{mode}", [x0, u0, u1, h], [x, cost])

    # -- the warm start ----------------------------------------------------------------------------------
    def warm_start(self, result) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray, tuple[int, ...]]:
        """States, torques and durations per phase from a simulated stroke (its events must follow
        PHASES): the samples interpolated at uniformly spaced nodes within each phase; the intervals per
        phase (the options', or the warm durations cut into ``substeps * step_ms``)."""
        s = result.series
        names = [e.phase for e in result.events]
        want = [ph.mode for ph in PHASES] + ["dry"]
        if names[: len(want)] != want or len(names) != len(want):
            raise WarmStartError(f"optimize: the warm-start run ({result.scenario_name}) goes "
                               f"{' -> '.join(names)}, not {' -> '.join(want)}: the plan's mode sequence "
                               "needs a stroke that reaches the hard point and ends dry (raise the torques "
                               "robot.tau1/tau2 or the deformation rate)")
        bounds = [e.t for e in result.events]
        o = self.options
        per = o.substeps * o.step_ms * 1e-3
        intervals = o.intervals or tuple(max(MIN_INTERVALS, math.ceil(T / per)) for T in np.diff(bounds))
        xs, us = [], []
        for k, ph in enumerate(PHASES):
            n = intervals[k]
            t = np.linspace(bounds[k], bounds[k + 1], n + 1)
            sel = s["phase"] == self.layout.mode(ph.mode)
            ts = s["t"][sel]
            xs.append(np.array([np.interp(t, ts, s[name][sel]) for name in PLAN_STATES]))
            us.append(np.array([np.interp(t, ts, s[name][sel]) for name in ("tau1", "tau2")]))
        return xs, us, np.diff(bounds), intervals

    # -- the NLP -----------------------------------------------------------------------------------------
    def solve(self, warm, guess: Solution | None = None) -> Solution:
        """Build and solve the NLP from the warm start ``warm`` (a SimulationResult following PHASES), or
        from an earlier plan ``guess`` (its nodes and durations; ``run.optimize_stroke``'s continuation)."""
        o = self.options
        xw, uw, Tw, intervals = self.warm_start(warm)
        if guess is not None:
            xw, uw, Tw = guess.x, guess.u, np.asarray(guess.durations)
            intervals = tuple(x.shape[1] - 1 for x in guess.x)
        contact = warm.series["phase"] > 0
        self.direction = 1.0 if np.median(warm.series["dy"][contact]) >= 0 else -1.0
        self._names: dict[str, tuple] = {}
        self._node = {ph.mode: self._node_functions(ph) for ph in PHASES}
        length_w = float(warm.series["s_len"][-1])
        opti = ca.Opti()
        rows = _Rows(opti)
        sc = ca.DM(self.scale)
        nx = len(PLAN_STATES)
        X, U, T = [], [], opti.variable(len(PHASES))
        cost_phi, cost_rate = 0, 0
        umax = ca.DM((1 - o.tau_margin) * self.tau_max)
        for k, ph in enumerate(PHASES):
            n = intervals[k]
            Z = opti.variable(nx, n + 1)  # scaled states
            Xk = ca.repmat(sc, 1, n + 1) * Z
            Uk = opti.variable(2, n + 1) if k == 0 else ca.horzcat(U[-1][:, -1], opti.variable(2, n))
            X.append(Xk)
            U.append(Uk)
            h = T[k] / n
            xn, c = self._interval[ph.mode].map(n)(Xk[:, :-1], Uk[:, :-1], Uk[:, 1:], h)
            rows.add(ca.vec((Xk[:, 1:] - xn) / ca.repmat(sc, 1, n)) == 0, lambda r, m=ph.mode, n=n:
                     f"phase {m}: continuity of {PLAN_STATES[r % nx]} over interval {r // nx + 1} of {n}")
            cost_phi += ca.sum2(c)
            du = (Uk[:, 1:] - Uk[:, :-1]) / h
            cost_rate += ca.sum1(ca.sum2(du**2)) * h
            rows.add(opti.bounded(-ca.repmat(umax, 1, n + 1), Uk, ca.repmat(umax, 1, n + 1)),
                     lambda r, m=ph.mode: f"phase {m}: |tau{r % 2 + 1}| within its limit at node {r // 2}")
            # every guard of the mode on its side at the nodes (its own switch: 0 at the last node),
            # lambda >= 0 on the hard point
            side, switch = self._node[ph.mode]
            at_nodes, at_end, end = self._names[ph.mode]
            rows.add(ca.vec(side.map(n)(Xk[:, :-1], Uk[:, :-1])) <= 0, lambda r, m=ph.mode, a=at_nodes:
                     f"phase {m}: {a[r % len(a)]} at node {r // len(a)}")
            rows.add(switch(Xk[:, -1], Uk[:, -1])[1:] <= 0, lambda r, m=ph.mode, a=at_end: f"phase {m}: {a[r]} at its end")
            rows.add(switch(Xk[:, -1], Uk[:, -1])[0] == 0, lambda r, m=ph.mode, e=end: f"phase {m}: its switch {e} at its end")
            # at most twice the step: RK4 stays stable on the flows' fastest rate (about 100/s)
            T_max = 2 * n * o.substeps * o.step_ms * 1e-3
            rows.add(opti.bounded(1e-2, T[k], T_max),
                     lambda r, m=ph.mode, T_max=T_max: f"phase {m}: its duration within [0.01, {T_max:.3g}] s")
            opti.set_initial(Z, xw[k] / self.scale[:, None])
            opti.set_initial(Uk if k == 0 else Uk[:, 1:], uw[k] if k == 0 else uw[k][:, 1:])
        opti.set_initial(T, Tw)
        rows.add((X[0][:, 0] - ca.DM(self.y0[self.ix])) / sc == 0, lambda r: f"the start state {PLAN_STATES[r]}")
        for k in range(len(PHASES) - 1):  # a phase starts where the previous one switched, reset
            ph, xe, ue = PHASES[k], X[k][:, -1], U[k][:, -1]
            y = self.full_state(xe)
            if ph.reset:
                y = self.fns[self.layout.kernel("reset", ph.reset)](y, self.full_parameters(ue))
            switch = f"{ph.mode} -> {PHASES[k + 1].mode}"
            rows.add((X[k + 1][:, 0] - self.reduced(y)) / sc == 0,
                     lambda r, sw=switch, rs=ph.reset: f"{sw}: {PLAN_STATES[r]} after the reset {rs or '(none)'}")
            # the guard crosses from < 0: it is rising there
            dg = self._guard_rate(ph, xe, ue)
            rows.add(dg >= (o.land_min_mm_s * 1e-3 if ph.mode == "snubber" else 0),
                     lambda r, sw=switch: f"{sw}: the guard rising at the switch")
        length = X[-1][PLAN_STATES.index("s_len"), -1]
        if o.length_cm is not None:
            rows.add(length == o.length_cm * 1e-2, lambda r: f"the stroke length {o.length_cm:g} cm")
        J = cost_phi / length_w + o.rate_weight * cost_rate
        if o.objective == "shortest":
            J += o.time_weight * ca.sum1(T)
        opti.minimize(J)
        # the mapped interval Functions stay MX (expand=True would inline the whole NLP into SX: 20 s of
        # set-up for 3 s less per solve); IPOPT's exact Hessian (limited-memory does not converge in 500)
        opti.solver("ipopt", {"print_time": False},
                    {"print_level": 0, "sb": "yes", "max_iter": o.max_iter, "tol": o.tol,
                     "acceptable_tol": 1e-6, "acceptable_iter": 5})
        t0 = time.perf_counter()
        try:
            sol = opti.solve()
            value, ok = sol.value, True
        except RuntimeError:
            value, ok = opti.debug.value, False
        wall = time.perf_counter() - t0
        stats = opti.stats()
        status = str(stats.get("return_status", "unknown"))
        Tv = np.atleast_1d(value(T))
        t_nodes, start = [], 0.0
        for k, n in enumerate(intervals):
            t_nodes.append(start + np.linspace(0, Tv[k], n + 1))
            start += Tv[k]
        solution = Solution(
            phases=PHASES, t=t_nodes, x=[np.atleast_2d(value(Xk)) for Xk in X],
            u=[np.atleast_2d(value(Uk)) for Uk in U], durations=Tv, status=status,
            success=ok and bool(stats.get("success", False)), iterations=int(stats.get("iter_count", -1)),
            solve_time_s=wall, objective=float(value(J)), stats=dict(stats))
        if not solution.success:
            solution.message = self._failure(opti, rows, value, stats, status)
            raise SolveFailed(solution.message, solution)
        return solution

    def _guard_scale(self, ph: Phase) -> float:
        """The size of the switching guard's value (m for the deformation, m^3 for the paint)."""
        return float(self.P[self.layout.parameter("V_max")]) if ph.mode == "hard" else 1e-2

    def _guard_rate(self, ph: Phase, x, u):
        """d(guard)/dt along the flow at the switch (scaled like the guard: m/s for the deformation)."""
        xs = ca.SX.sym("x", len(PLAN_STATES))
        us = ca.SX.sym("u", 2)
        g = self.fn("guards", ph.mode, xs, us)[ph.guard]
        dg = ca.jtimes(g, xs, self.reduced(self.fn("flow", ph.mode, xs, us)))
        f = ca.Function("dg", [xs, us], [dg / (self._guard_scale(ph) / 1e-2)])
        return f(x, u)

    @staticmethod
    def _failure(opti, rows, value, stats, status) -> str:
        """One line: the status, the iteration, the constraint violated most (its description)."""
        g = np.atleast_1d(np.asarray(value(opti.g), dtype=float)).ravel()
        lo = np.atleast_1d(np.asarray(value(opti.lbg), dtype=float)).ravel()
        hi = np.atleast_1d(np.asarray(value(opti.ubg), dtype=float)).ravel()
        viol = np.maximum(np.maximum(lo - g, g - hi), 0)
        i = int(np.argmax(viol)) if viol.size else 0
        where = ""
        if viol.size:
            where = f"; the constraint violated most: {rows.describe(i)} (by {viol[i]:.3g})"
        return (f"optimize: IPOPT stopped with status {status} after {stats.get('iter_count', '?')} "
                f"iterations{where}")


class _Rows:
    """The NLP's constraints as blocks of rows, each with a description of its rows (for the message
    naming the constraint violated most)."""

    def __init__(self, opti):
        self.opti, self.blocks = opti, []

    def add(self, constraint, label) -> None:
        start = self.opti.ng
        self.opti.subject_to(constraint)
        self.blocks.append((start, self.opti.ng - start, label))

    def describe(self, i: int) -> str:
        for start, n, label in self.blocks:
            if start <= i < start + n:
                return label(i - start)
        return f"row {i}"


def optimize(scenario, options: OcpOptions | None = None, warm=None) -> Solution:
    """Plan the most uniform stroke of ``scenario``, warm-started from ``warm`` (a simulated stroke
    following PHASES; default: ``simulate(scenario)``, its PID loops on)."""
    problem = Problem(scenario, options)
    if warm is None:
        from ..runtime.simulate import simulate

        warm = simulate(scenario, check=False)
    return problem.solve(warm)


__all__ = ["PHASES", "PLAN_STATES", "LOOPS_OFF", "OcpOptions", "Problem", "Solution", "OptimalError",
           "WarmStartError", "SolveFailed", "optimize"]
