"""The tilted brush's share of benchmarks/bench.py (issue 15.1, "Speed"): the s8-tilted-brush stroke per
simulated second beside a fixed-step RK4 loop in C over its own generated forward dynamics
(com3_forward_dynamics, 1 ms steps, the free 3-link arm under its constant torques and damping, no
contact model), side by side; the target is the stroke within 3x of that loop.

Also runs alone: ``python benchmarks/bench_tilted.py [--rounds N]``.
"""

from __future__ import annotations

import sys

from bench_common import RK4_H, pc, progress, stats, timed
from bench_kernels import bench_library
from bench_models import rk4_bound

PRESET = "s8-tilted-brush"
#: the stroke per simulated second at most this many times the RK4 loop over com3_forward_dynamics
T_S8_VS_LB = 3.0


def run_tilted(rounds: int = 10, lb_reps: int = 5) -> dict:
    """Interleaved timings of simulate(s8) (series kept and outputs only) and of the RK4 loop over the
    same simulated time; per simulated second, with the ratio to the loop's median."""
    from vangogh_codegen import Scenario, simulate

    progress(f"tilted brush: {PRESET} against RK4 over com3_forward_dynamics")
    sc = Scenario.preset(PRESET)
    res = simulate(sc, check=False)  # warm-up (compiles once)
    t_sim = float(res.series["t"][-1])
    bound = rk4_bound(sc, bench_library()[0], t_sim)
    kept, lean, lb = [], [], []
    for _ in range(rounds):
        kept.append(timed(lambda: simulate(sc, check=False))[0])
        lean.append(timed(lambda: simulate(sc, check=False, series=False))[0])
        for _ in range(lb_reps):
            lb.append(timed(bound["run"])[0])
    per = {k: stats([t / t_sim for t in v]) for k, v in (("kept", kept), ("lean", lean), ("rk4", lb))}
    ratio = {k: per[k]["median"] / per["rk4"]["median"] for k in ("kept", "lean")}
    return dict(preset=PRESET, status=res.status, t_sim=t_sim, steps=res.stats["steps"], rk4_steps=bound["steps"],
                damped=bound["damped"], per_sim_s=per, ratio=ratio, target=T_S8_VS_LB, flow_evals=res.stats["flow_evals"])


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
