"""Section 8 of benchmarks/bench.py: the painting models beyond the thesis's arm, each stroke side by side
with its lower bound, a fixed-step RK4 loop in C (benchmarks/c/bench_kernels.c vgb_rk4_free_arm_n, h =
1 ms) over that model's own generated forward dynamics (the free arm: constant torques minus damping,
no contact), per simulated second (issue 15: within 3x)."""

from __future__ import annotations

import ctypes

import numpy as np

from bench_common import RK4_H, err_text, fmt_t, fmt_x, progress, stats, table, timed

#: preset -> the arm kernels' token of its arm (naming.kind_arm of its kind): the new models' strokes
MODEL_PRESETS = ("s8-tilted-brush", "s9-two-axis-curve")
#: the target: a stroke per simulated second at most this many times its RK4 lower bound
T_MODEL_VS_LB = 3.0


def rk4_bound(sc, lib, t_sim: float) -> dict:
    """The RK4 lower bound of ``sc``'s stroke: ``run()`` is ``t_sim`` of 1 ms RK4 steps in C
    (``vgb_rk4_free_arm_n`` of ``lib``, benchmarks/bench_kernels.c) over its arm's generated forward
    dynamics under the constant torques minus the joint damping; undamped (``damped`` False) where the
    damping makes 1 ms RK4 end in NaN (the light wrist), whose evaluations cost the same (n products)."""
    from vangogh_codegen.model import naming
    from vangogh_codegen.runtime.library import c_library

    dp = ctypes.POINTER(ctypes.c_double)
    fn = lib.vgb_rk4_free_arm_n
    fn.argtypes = [ctypes.c_void_p, ctypes.c_int, dp, dp, dp, ctypes.c_double, ctypes.c_double, ctypes.c_long, dp]
    fn.restype = ctypes.c_long
    fd_name = naming.arm_kernel(sc.model, naming.kind_arm(sc.kind), "forward_dynamics")
    fd = ctypes.cast(getattr(c_library(), fd_name), ctypes.c_void_p).value
    n = sc.layout.links
    y0 = np.ascontiguousarray(sc.initial_state()[: 2 * n])
    p = np.ascontiguousarray(sc.arm_parameters())
    P = sc.hybrid_parameter_dict()
    tau = np.ascontiguousarray([P[f"tau{i}"] for i in (range(3) if sc.kind == naming.SPATIAL
                                                        else range(1, n + 1))], dtype=float)
    y_end = np.empty(2 * n)
    steps = int(round(t_sim / RK4_H))

    def args(d: float) -> tuple:
        return (fd, n, y0.ctypes.data_as(dp), p.ctypes.data_as(dp), tau.ctypes.data_as(dp), d, RK4_H, steps,
                y_end.ctypes.data_as(dp))

    for d in (float(P["d"]), 0.0):
        fn(*args(d))
        if np.all(np.isfinite(y_end)):
            a = args(d)
            return dict(run=lambda: fn(*a), steps=steps, damped=d == P["d"], forward_dynamics=fd_name,
                        keep=(y0, p, tau, y_end))
    raise RuntimeError(f"the RK4 loop over {fd_name} does not stay finite even undamped")


def run_models(cfg: dict, lib) -> dict:
    """For each preset of MODEL_PRESETS: the stroke's C run per simulated second (simulate with outputs
    only, the run's own wall time) and the RK4 bound over its arm's forward dynamics, interleaved."""
    from vangogh_codegen import Scenario, simulate

    out = {}
    for name in MODEL_PRESETS:
        progress(f"model stroke {name}")
        try:
            sc = Scenario.preset(name)
            first = simulate(sc, check=False)
            t_sim = float(first.series["t"][-1])
            lb = rk4_bound(sc, lib, t_sim)
            fd_name, damped, steps = lb["forward_dynamics"], lb["damped"], lb["steps"]
            stroke, bound = [], []
            for _ in range(cfg["stroke_rounds"]):
                r = simulate(sc, series=False, check=False)
                stroke.append(r.stats["wall_time_s"] / t_sim)
                for _ in range(cfg["lb_reps"]):
                    bound.append(timed(lb["run"])[0] / (steps * RK4_H))
            s, b = stats(stroke), stats(bound)
            out[name] = dict(kind=sc.kind, forward_dynamics=fd_name, sim_time_s=t_sim, status=first.status,
                             damped=damped, stroke_per_sim_s=s, rk4_per_sim_s=b, ratio=s["median"] / b["median"])
        except Exception as exc:  # a model that cannot be measured is a row with its reason
            out[name] = dict(error=err_text(exc))
    return out


def models_report(models: dict) -> tuple[str, list[dict]]:
    """The section's Markdown and its targets."""
    rows, targets = [], []
    for name, m in models.items():
        if "error" in m:
            rows.append([name, "-", "-", "-", "-", m["error"]])
            continue
        rows.append([name, m["kind"], fmt_t(m["stroke_per_sim_s"]["median"]), fmt_t(m["rk4_per_sim_s"]["median"]),
                     fmt_x(m["ratio"]), f"{m['status']}, {m['sim_time_s']:.2f} s simulated"
                     + ("" if m["damped"] else "; RK4 undamped (unstable at 1 ms with the damping)")])
        targets.append(dict(name=f"issue 15: {name} stroke per sim. s vs RK4 over {m['forward_dynamics']}",
                            measured=fmt_x(m["ratio"]), target=f"<= {T_MODEL_VS_LB:g}x",
                            ok=bool(m["ratio"] <= T_MODEL_VS_LB)))
    md = ["## 8. The new models' strokes vs their RK4 lower bounds (per simulated second)", "",
          table(["preset", "arm kind", "stroke (C run)", "RK4 1 ms free arm", "ratio", "run"], rows), ""]
    md += [f"- {t['name']}: {t['measured']} (target {t['target']}): {'PASS' if t['ok'] else 'MISS'}" for t in targets]
    md.append("")
    return "\n".join(md), targets


__all__ = ["MODEL_PRESETS", "T_MODEL_VS_LB", "models_report", "rk4_bound", "run_models"]
