"""Plan, replay, compare: what ``vangogh optimize`` does (docs/OPTIMAL.md).

``optimize_stroke(scenario)`` simulates the scenario with its own loops (the PID stroke: the warm start
and the comparison), plans the most uniform stroke from it (``problem``), replays the plan in the
compiled hybrid simulation (``replay``) and measures both runs the same way (``share_within``).
"""

from __future__ import annotations

import csv
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..results import csv_column_name
from ..runtime.simulate import simulate
from ..units import from_si
from .problem import PLAN_STATES, OcpOptions, Problem, Solution, SolveFailed
from .replay import INPUTS, ReplayOptions, dense_plan, plan_check, replay, share_within

#: the bands (relative) the summary measures phi in
BANDS = (0.002, 0.005, 0.01, 0.05)
#: the optimal trajectory's file (``--out``) and the figure beside it
TRAJECTORY_CSV = "optimal_trajectory.csv"
PHI_FIGURE = "fig_phi_optimal.png"


@dataclass
class OptimalRun:
    problem: Problem
    solution: Solution
    replayed: object  # SimulationResult of the compiled replay
    pid: object  # SimulationResult of the scenario with its own loops (the warm start)
    replay_options: ReplayOptions
    total_time_s: float

    @property
    def phi_d(self) -> float:
        return self.problem.phi_d

    def shares(self, result) -> dict[str, float]:
        """The share of the stroke's length with phi within each of BANDS of the plan's setpoint."""
        return {f"{100 * b:g}%": share_within(result, b, self.phi_d) for b in BANDS}

    def summary(self) -> dict:
        """The solver's report and both runs' phi shares (the JSON's additions to simulate's keys)."""
        s = self.solution
        return {
            "solver_status": s.status,
            "iterations": s.iterations,
            "solve_time_s": s.solve_time_s,
            "phase_durations_s": [float(v) for v in s.durations],
            "phi_setpoint_ml_cm": from_si(self.phi_d, "mL/cm"),
            "phi_share_within": self.shares(self.replayed),
            "pid_phi_share_within": self.shares(self.pid),
            "tau_abs_max_nm": [float(np.abs(self.replayed.series[n]).max()) for n in ("tau1", "tau2")],
            "feedback": self.replay_options.feedback,
        }

    def write_trajectory(self, path: Path) -> None:
        """The plan, densely (``dense_plan``): t, phase, the plan's states, the torques (SI)."""
        t, x, u, k, _ = dense_plan(self.problem, self.solution)
        modes = [ph.mode for ph in self.solution.phases]
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow([csv_column_name(n) for n in ("t", "phase", *PLAN_STATES, *INPUTS)])
            for i in range(len(t)):
                w.writerow([f"{t[i]:.9g}", modes[k[i]], *(f"{v:.12g}" for v in x[i]), *(f"{v:.9g}" for v in u[i])])

    def write_figure(self, path: Path) -> None:
        from ..report.optimal import phi_along_stroke_figure
        from ..report.plots import save_figure

        fig = phi_along_stroke_figure({"optimal (replayed)": self.replayed, "PID loops (scenario)": self.pid},
                                      self.phi_d)
        save_figure(fig, path)


#: a plan whose own dense integration holds phi within 1 % over less than this share is solved again
#: through a relaxed torque limit (RELAX_TAU times the limit), then the real one from there
PLAN_SHARE_MIN = 0.98
RELAX_TAU = 1.6


def _continued(problem: Problem, pid, first: Solution) -> Solution:
    """IPOPT's optimum from the PID warm start can be a poor local one (s6 with brush.k1 = 0.6: 95 %
    within 1 %, a 0.05 s spring phase); a continuation through a relaxed torque limit finds the uniform
    stroke (99.9 %, within the real limit). The better plan by ``plan_check`` is kept, with the passes'
    iterations and solve times summed."""
    if plan_check(problem, first)["share_1pct"] >= PLAN_SHARE_MIN:
        return first
    # the relaxed limit is the model's own (its flow clips the torques there), not only the plan's bound
    L = problem.layout
    keys = {p.key: float(problem.P[L.parameter(p.name)]) * RELAX_TAU
            for p in L.parameters if p.name.startswith("tau_max")}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # beyond the thesis's 1-5 N m on purpose
        loose = Problem(problem.scenario.with_overrides(keys), problem.options)
    try:
        relaxed = loose.solve(pid)
        second = problem.solve(pid, guess=relaxed)
    except SolveFailed:
        return first
    best = max((first, second), key=lambda s: plan_check(problem, s)["share_1pct"])
    best.iterations = first.iterations + relaxed.iterations + second.iterations
    best.solve_time_s = first.solve_time_s + relaxed.solve_time_s + second.solve_time_s
    best.stats = {**best.stats, "passes": 3}
    return best


def optimize_stroke(scenario, options: OcpOptions | None = None, replay_options: ReplayOptions | None = None,
                    ) -> OptimalRun:
    """Plan (raises ``SolveFailed`` with the solver's last iterate, ``OptimalError`` for a bad option),
    then replay; the replayed result is returned whatever its status (the caller judges it)."""
    t0 = time.perf_counter()
    ro = (replay_options or ReplayOptions()).checked()
    problem = Problem(scenario, options)
    pid = simulate(scenario, check=False)
    solution = problem.solve(pid)
    solution = _continued(problem, pid, solution)
    replayed = replay(problem, solution, ro)
    return OptimalRun(problem, solution, replayed, pid, ro, time.perf_counter() - t0)
