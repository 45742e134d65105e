"""Section 6 of benchmarks/bench.py: the optimal stroke (issue 14.1): the s6 plan's IPOPT solve time
(wall and CPU), its iterations, and the replayed stroke's phi share within 1 % (the target: >= 98 %,
the solve in seconds, not minutes)."""

from __future__ import annotations

import time

from bench_common import err_text, fmt_t, pc, progress, table
from bench_report import verdict

#: the target (CPU s of the whole plan: PID run, solve, replay): "seconds, not minutes". CPU time, not
#: wall: on the shared 2-core machine the wall time is the load's (14 s of CPU took 56-102 s of wall)
T_OPTIMAL_SOLVE = 60.0


def run_optimal_section(cfg: dict) -> dict:
    try:
        from vangogh_codegen import Scenario
        from vangogh_codegen.optimal.replay import share_within
        from vangogh_codegen.optimal.run import optimize_stroke
    except ImportError as exc:
        return dict(available=False, reason=err_text(exc))
    rounds = 1 if cfg.get("stroke_rounds", 1) <= 20 else 3
    sc = Scenario.preset("s6-quality-control")
    walls, cpus, out = [], [], dict(available=True, preset=sc.name)
    for _ in range(rounds):
        progress("optimal: the s6 plan (IPOPT) and its replay")
        c0, t0 = time.process_time(), pc()
        try:
            run = optimize_stroke(sc)
        except Exception as exc:
            return dict(available=False, reason=err_text(exc))
        out["total_s"] = pc() - t0
        walls.append(run.solution.solve_time_s)
        cpus.append(time.process_time() - c0)
        out.update(iterations=run.solution.iterations, status=run.solution.status,
                   share_1pct=share_within(run.replayed, 0.01, run.phi_d),
                   pid_share_1pct=share_within(run.pid, 0.01, run.phi_d))
    out.update(solve_wall_s=min(walls), optimize_cpu_s=min(cpus))
    return out


def optimal_markdown(res: dict) -> tuple[str, dict]:
    """The section's lines and its target row."""
    L = ["## 6. Optimal stroke (issue 14.1): `optimize_stroke(s6)`", ""]
    if not res.get("available"):
        L.append(f"- not available: {res.get('reason', '')}")
        return "\n".join(L) + "\n", dict(name="optimal s6 solve (IPOPT)", measured="n/a", target="< 60 s", ok=None)
    L.append(table(["case", "IPOPT solve (wall)", "plan + replay + PID run (CPU)", "iterations", "status",
                    "phi within 1 % (replay)", "(PID loop)"],
                   [[res["preset"], fmt_t(res["solve_wall_s"]), fmt_t(res["optimize_cpu_s"]), str(res["iterations"]),
                     res["status"], f"{100 * res['share_1pct']:.2f} %", f"{100 * res['pid_share_1pct']:.2f} %"]]))
    L.append("")
    ok = res["optimize_cpu_s"] < T_OPTIMAL_SOLVE and res["share_1pct"] >= 0.98
    L.append(f"- target: the plan under {T_OPTIMAL_SOLVE:g} s of CPU and phi within 1 % over >= 98 % of the "
             f"replayed stroke: {verdict(ok)}")
    L.append("")
    return "\n".join(L) + "\n", dict(name="optimal s6: plan (CPU); replayed phi within 1 % over >= 98 %",
                                     measured=f"{fmt_t(res['optimize_cpu_s'])} CPU; {100 * res['share_1pct']:.2f} %",
                                     target="< 60 s CPU; >= 98 %", ok=ok)
