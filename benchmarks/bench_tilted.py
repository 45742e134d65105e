"""The tilted brush's share of benchmarks/bench.py (issue 15.1, "Speed"): the s8-tilted-brush stroke per
simulated second beside a fixed-step RK4 loop in C over its own generated forward dynamics
(com3_forward_dynamics, 1 ms steps, the free 3-link arm under its constant torques and damping, no
contact model), side by side; the target is the stroke within 3x of that loop.

Also runs alone: ``python benchmarks/bench_tilted.py [--rounds N]``.
"""

from __future__ import annotations

import ctypes
import sys

import numpy as np

from bench_common import HERE, RK4_H, pc, progress, stats, timed

PRESET = "s8-tilted-brush"
BENCH_TILTED_C = HERE / "c" / "bench_tilted.c"
#: the stroke per simulated second at most this many times the RK4 loop over com3_forward_dynamics
T_S8_VS_LB = 3.0


def tilted_library():
    from vangogh_codegen.paths import generated_dir
    from vangogh_codegen.runtime.build import build_shared_library

    path = build_shared_library("vangogh_bench_tilted", [BENCH_TILTED_C, generated_dir() / "c" / "vangogh_com3.c"])
    lib = ctypes.CDLL(str(path))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.vgb_rk4_free_arm3.argtypes = [dp, dp, dp, ctypes.c_double, ctypes.c_double, ctypes.c_long, dp]
    lib.vgb_rk4_free_arm3.restype = ctypes.c_long
    return lib


def run_tilted(rounds: int = 10, lb_reps: int = 5) -> dict:
    """Interleaved timings of simulate(s8) (series kept and outputs only) and of the RK4 loop over the
    same simulated time; per simulated second, with the ratio to the loop's median."""
    from vangogh_codegen import Scenario, simulate

    progress(f"tilted brush: {PRESET} against RK4 over com3_forward_dynamics")
    sc = Scenario.preset(PRESET)
    res = simulate(sc, check=False)  # warm-up (compiles once)
    t_sim = float(res.series["t"][-1])
    L, P = sc.layout, sc.hybrid_parameters()
    y0 = sc.initial_state()
    dp = ctypes.POINTER(ctypes.c_double)
    lib = tilted_library()
    p_arm = np.ascontiguousarray(P[: L.n_arm_parameters])
    y6 = np.ascontiguousarray(y0[:6])
    tau0 = np.ascontiguousarray([P[L.parameter(f"tau{i}")] for i in (1, 2, 3)])
    y_end = np.zeros(6)
    n_steps = int(round(t_sim / RK4_H))
    d = float(P[L.parameter("d")])

    def rk4_args(d):
        return (y6.ctypes.data_as(dp), p_arm.ctypes.data_as(dp), tau0.ctypes.data_as(dp), d, RK4_H, n_steps,
                y_end.ctypes.data_as(dp))

    args = rk4_args(d)
    lib.vgb_rk4_free_arm3(*args)
    # the joint damping on the 0.1 kg wrist is a pole near -1e4 1/s: fixed-step RK4 at 1 ms is unstable
    # there (the loop ends in NaN, and then times NaN arithmetic); the bound is then taken on the undamped
    # arm, whose evaluations cost the same (the damping is three products in tau)
    damped = bool(np.all(np.isfinite(y_end)))
    if not damped:
        args = rk4_args(0.0)
        lib.vgb_rk4_free_arm3(*args)
        if not np.all(np.isfinite(y_end)):
            raise RuntimeError("the RK4 loop over com3_forward_dynamics does not stay finite even undamped")
    kept, lean, lb = [], [], []
    for _ in range(rounds):
        kept.append(timed(lambda: simulate(sc, check=False))[0])
        lean.append(timed(lambda: simulate(sc, check=False, series=False))[0])
        for _ in range(lb_reps):
            lb.append(timed(lib.vgb_rk4_free_arm3, *args)[0])
    per = {k: stats([t / t_sim for t in v]) for k, v in (("kept", kept), ("lean", lean), ("rk4", lb))}
    ratio = {k: per[k]["median"] / per["rk4"]["median"] for k in ("kept", "lean")}
    return dict(preset=PRESET, status=res.status, t_sim=t_sim, steps=res.stats["steps"], rk4_steps=n_steps, damped=damped,
                per_sim_s=per, ratio=ratio, target=T_S8_VS_LB, flow_evals=res.stats["flow_evals"])


def tilted_markdown(r: dict) -> list[str]:
    """The section's lines (a table side by side and the target)."""
    if "error" in r:
        return ["## Tilted brush (issue 15.1)", "", f"not measured: {r['error']}", ""]
    per, ratio = r["per_sim_s"], r["ratio"]

    def ms(x):
        return f"{1e3 * x:.3f} ms"

    verdict = "PASS" if ratio["kept"] <= r["target"] else "MISS"
    return [
        "## Tilted brush (issue 15.1): s8 against RK4 over its own forward dynamics", "",
        f"`{r['preset']}` ({r['status']}, {r['t_sim']:.3f} s simulated, {r['steps']} adaptive steps, "
        f"{r['flow_evals']} flow evaluations) and fixed-step RK4 at {RK4_H * 1e3:g} ms over "
        f"`com3_forward_dynamics` ({r['rk4_steps']} steps, the free arm, no contact model"
        + ("" if r.get("damped", True) else "; undamped: with the joint damping on the light wrist, 1 ms RK4 is "
           "unstable and ends in NaN") + "), per simulated second:",
        "",
        "| run | median | min | vs RK4 |", "|---|---|---|---|",
        f"| simulate() (series kept) | {ms(per['kept']['median'])} | {ms(per['kept']['min'])} | {ratio['kept']:.2f}x |",
        f"| simulate(series=False) | {ms(per['lean']['median'])} | {ms(per['lean']['min'])} | {ratio['lean']:.2f}x |",
        f"| RK4 1 ms, com3_forward_dynamics | {ms(per['rk4']['median'])} | {ms(per['rk4']['min'])} | 1 |",
        "",
        f"target: the stroke within {r['target']:g}x of the RK4 loop: {verdict} ({ratio['kept']:.2f}x)", "",
    ]


def tilted_target(r: dict) -> dict:
    """The row of bench.py's targets table."""
    if "error" in r:
        return dict(name="issue 15.1: s8 stroke per sim. s vs RK4 over com3_forward_dynamics",
                    measured=f"not measured: {r['error']}", target=f"<= {T_S8_VS_LB:g}x", ok=None)
    return dict(name="issue 15.1: s8 stroke per sim. s vs RK4 over com3_forward_dynamics",
                measured=f"{r['ratio']['kept']:.2f}x", target=f"<= {T_S8_VS_LB:g}x",
                ok=r["ratio"]["kept"] <= T_S8_VS_LB)


def run_tilted_safely(cfg: dict) -> dict:
    """:func:`run_tilted` with bench.py's rounds; a failure is a row saying so, not a crash."""
    try:
        return run_tilted(max(3, cfg["stroke_rounds"] // 2), cfg["lb_reps"])
    except Exception as exc:  # noqa: BLE001 (a benchmark section reports, never stops the others)
        from bench_common import err_text

        return dict(error=err_text(exc))


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=10)
    args = ap.parse_args(argv)
    t0 = pc()
    print("\n".join(tilted_markdown(run_tilted(args.rounds))))
    progress(f"done in {pc() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
