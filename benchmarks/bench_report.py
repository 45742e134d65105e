"""The Markdown report of benchmarks/bench.py (and the PASS/MISS verdicts on the targets)."""

from __future__ import annotations


from bench_common import fmt_t, fmt_x, KERNELS, REF_EVENT_TOL, REF_REL_TOL, T_KERNEL_CALL, T_S2_STROKE, T_S6_KEPT_VS_LB, T_S6_LEAN_VS_LB, T_S6_VS_LB, T_S6_VS_REF, T_SWEEP_1000, T_SWEEP_RATE, table

# ----------------------------------------------------------------------------------------------
# Report
# ----------------------------------------------------------------------------------------------


def verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("PASS" if ok else "MISS")


def build_report(meta: dict, kern: dict, strokes: dict, refcmp: dict, sweep: dict, ref_note: str | None):
    L = []  # markdown lines
    m = meta["machine"]
    L.append("# vangogh-codegen benchmarks")
    L.append("")
    L.append(f"- command: `{meta['command']}` (mode {meta['mode']}), {meta['date']}, total {meta['total_s']:.0f} s")
    L.append(f"- machine: {m['cpu']}; {m['logical_cores']} logical cores ({m['usable_cores']} usable); "
             f"{m['implementation']} {m['python']}; numpy {m['numpy']}; {m['platform']}")
    la, lb = m["loadavg_start"], m.get("loadavg_end", [float("nan")] * 3)
    L.append(f"- load average at start {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}, at end {lb[0]:.2f} {lb[1]:.2f} {lb[2]:.2f}")
    if max(la[0], lb[0]) > 0.5:
        L.append(f"- CAVEAT: the machine was busy (load {max(la[0], lb[0]):.2f} on {m['usable_cores']} cores): "
                 "absolute times are inflated; the ratios, measured side by side, are more trustworthy.")
    L.append("- every time is a median over interleaved rounds; min and IQR (q75 - q25) show the spread.")
    L.append("")

    # 1 ---------------------------------------------------------------------------------------
    L.append("## 1. One kernel call (2-link centre_of_mass arm)")
    L.append("")
    rows = []
    for kernel in KERNELS:
        cs = [c for c in kern["cases"] if c["kernel"] == kernel]
        base = next((c["per_call_s"]["median"] for c in cs
                     if c["backend"] == "c" and c["how"] == "load_dynamics"), None)
        for c in cs:
            s = c["per_call_s"]
            rows.append([kernel, c["backend"], c["how"], fmt_t(s["median"]), fmt_t(s["min"]), fmt_t(s["iqr"]),
                         fmt_x(s["median"] / base) if base else "-", c["note"]])
        lp = kern["loops"].get(kernel)
        if lp and lp["per_call_s"]:
            s = lp["per_call_s"]
            rows.append([kernel, "c", f"C loop, N = {lp['n']:.0e}", fmt_t(s["median"]), fmt_t(s["min"]),
                         fmt_t(s["iqr"]), fmt_x(s["median"] / base) if base else "-",
                         "varying inputs, timed around one call"])
    L.append(table(["kernel", "backend", "how", "median", "min", "IQR", "vs C loader", "note"], rows))
    diffs = kern["max_abs_diff_between_backends"]
    L.append("")
    L.append("Backends agree: max |difference| " + ", ".join(f"{k} {v:.1e}" for k, v in diffs.items() if v is not None)
             + ". Python-side calls use fixed inputs, timed in a plain for loop whose own cost ("
             + fmt_t(kern["loop_overhead_per_call_s"]["median"]) + " per iteration, a no-op call) is included; "
             "'vs C loader' = time / the C backend's load_dynamics call.")
    L.append("")

    # 2 + 4 -----------------------------------------------------------------------------------
    L.append("## 2. Strokes (simulate vs the bare compiled run) and 4. the lower bound")
    L.append("")
    lbd = strokes["lower_bound"]
    lb_per = lbd["per_sim_s"]["median"]
    rows = []
    for name, d in strokes["presets"].items():
        for how, key in (("simulate()", "simulate"), ("simulate(series=False) (outputs only)", "lean"),
                         ("run_raw() (bare C run)", "run_raw")):
            s, sp = d[f"{key}_s"], d[f"{key}_per_sim_s"]
            if s is None:
                continue
            rows.append([name, how, fmt_t(s["median"]), fmt_t(s["min"]), fmt_t(s["iqr"]),
                         f"{d['simulated_s']:.2f} s", fmt_t(sp["median"]), fmt_x(sp["median"] / lb_per)])
        if d["reference_s"]:
            s = d["reference_s"]
            rows.append([name, "reference (solve_ivp)", fmt_t(s["median"]), fmt_t(s["min"]), fmt_t(s["iqr"]),
                         f"{d['simulated_s']:.2f} s", fmt_t(s["median"] / d["simulated_s"]),
                         fmt_x(s["median"] / d["simulated_s"] / lb_per)])
    s = lbd["run_s"]
    rows.append(["s6 sim. time", "RK4 1 ms free arm in C (lower bound)", fmt_t(s["median"]), fmt_t(s["min"]),
                 fmt_t(s["iqr"]), f"{lbd['simulated_s']:.2f} s", fmt_t(lb_per), "1x"])
    sb = strokes.get("sympy_bound", {})
    if sb.get("run_s"):
        s = sb["run_s"]
        rows.append(["s6 sim. time", "(context) RK4 over SymPy's own C", fmt_t(s["median"]), fmt_t(s["min"]),
                     fmt_t(s["iqr"]), f"{lbd['simulated_s']:.2f} s", fmt_t(sb["per_sim_s"]["median"]),
                     fmt_x(sb["per_sim_s"]["median"] / lb_per)])
    L.append(table(["stroke", "how", "median", "min", "IQR", "simulated", "per sim. s", "vs lower bound"], rows))
    L.append("")
    for name, d in strokes["presets"].items():
        st = d["solver"]
        L.append(f"- {name}: status {d['status']}, {st.get('steps')} steps ({st.get('rejected')} rejected), "
                 f"{st.get('flow_evals')} flow evaluations, {d['samples']} samples; reference runs: "
                 f"{d['reference_s']['n'] if d['reference_s'] else 0}"
                 + (f" (its integration alone: {fmt_t(d['reference_integration_s']['median'])})"
                    if d["reference_integration_s"] else ""))
    L.append(f"- lower bound: {lbd['method']}, tau = {lbd['tau'][0]:g}, {lbd['tau'][1]:g} N m minus "
             f"{lbd['d']:g} dq; {lbd['steps']} steps = {lbd['fd_evals']} evaluations, "
             f"{fmt_t(lbd['per_fd_eval_s']['median'])} per evaluation.")
    if sb.get("run_s"):
        s6p = strokes["presets"].get("s6-quality-control", {}).get("simulate_per_sim_s")
        L.append(f"- (context) {sb['method']}: {fmt_t(sb['per_fd_eval_s']['median'])} per evaluation, "
                 f"{fmt_t(sb['per_sim_s']['median'])} per simulated second (same ddq as the generated kernel "
                 f"to {sb['rel_difference_to_generated']:.0e})"
                 + (f"; s6 simulate() is {fmt_x(s6p['median'] / sb['per_sim_s']['median'])} of it" if s6p else "")
                 + ". The target is judged against the generated kernel above.")
    elif sb.get("error"):
        L.append(f"- (context) the RK4 over SymPy's own C could not be measured: {sb['error']}")
    L.append("")
    L.append(f"### Where the s6 stroke's time goes (steps of simulate(), timed one by one; "
             f"{strokes['s6_breakdown_samples']} samples)")
    L.append("")
    bd = {k: v for k, v in strokes["s6_breakdown"].items() if v is not None}
    in_sim = lambda k: "not in simulate" not in k and not k.startswith("(info)")  # noqa: E731
    total = sum(v["median"] for k, v in bd.items() if in_sim(k))
    rows = [[k, fmt_t(v["median"]), fmt_t(v["min"]), fmt_t(v["iqr"]),
             f"{100 * v['median'] / total:.0f} %" if in_sim(k) else "-"] for k, v in bd.items() if in_sim(k)]
    rows.append(["sum of the steps above", fmt_t(total), "", "", "100 %"])
    rows += [[k, fmt_t(v["median"]), fmt_t(v["min"]), fmt_t(v["iqr"]), "-"] for k, v in bd.items() if not in_sim(k)]
    L.append(table(["step", "median", "min", "IQR", "share"], rows))
    L.append("")

    # 3 ---------------------------------------------------------------------------------------
    L.append("## 3. Reference (benchmarks/reference/reference_sim.py) vs runtime")
    L.append("")
    if ref_note:
        L.append(f"reference: NOT AVAILABLE: {ref_note}")
        L.append("")
    for name, c in refcmp.items():
        if c.get("error") and not c["rows"]:
            L.append(f"- {name}: reference NOT USABLE: {c['error']}")
            continue
        L.append(f"- {name}: outputs {'AGREE' if c['ok'] else 'DISAGREE'} (tolerance {100 * REF_REL_TOL:g} % on "
                 f"the outputs table, {REF_EVENT_TOL:g} s on event times)"
                 + (f"; {c['error']}" if c.get("error") else ""))
        L.append("")
        rows = []
        for r in c["rows"]:
            if "max_abs_dt_s" in r:
                rows.append([r["quantity"], str(r["runtime"]), str(r["reference"]),
                             "same sequence" if r["same_sequence"] else "DIFFERENT sequence",
                             (f"max |dt| {r['max_abs_dt_s']:.1e} s" if r["max_abs_dt_s"] is not None else "")
                             + (f"{'; ' if r['max_abs_dt_s'] is not None else ''}first difference "
                                f"{r['first_difference']}" if r.get("first_difference") else ""),
                             "ok" if r["ok"] else "DISAGREE"])
                continue
            f = lambda v: f"{v:.6g}" if isinstance(v, float) else str(v)  # noqa: E731
            rows.append([r["quantity"], f(r["runtime"]), f(r["reference"]),
                         f"{100 * r['rel_diff']:.4f} %" if r["rel_diff"] is not None else "", "",
                         "ok" if r["ok"] else "DISAGREE"])
        L.append(table(["quantity", "runtime", "reference", "rel. diff", "", "verdict"], rows))
        L.append("")
    L.append("(paint_quality_cv: both compute it over 1 cm stretches of the stroke (MODEL.md 3), each in its own code.)")
    L.append("")

    # 5 ---------------------------------------------------------------------------------------
    L.append("## 5. Sweep throughput")
    L.append("")
    sl = sweep["serial_loop"]
    L.append(f"- baseline, a serial Python loop over simulate(scenario.with_overrides(...)) (not run_sweep): "
             f"{sl['strokes']} strokes in {sl['wall_s']:.2f} s = {sl['strokes_per_s']:.1f} strokes/s "
             f"(1000 strokes ~ {1000 / sl['strokes_per_s']:.1f} s)")
    if not sweep["available"]:
        L.append(f"- sweep: not available ({sweep.get('reason', '')})")
    else:
        rows = []
        for w, r in sweep["runs"].items():
            if "error" in r:
                rows.append([str(w), "-", "-", "-", "-", f"run_sweep raised {r['error']}"])
                continue
            rows.append([str(w), ", ".join(f"{n}: {t:.2f} s" for n, t in sorted(r["walls"].items())),
                         f"{r['startup_s']:.2f} s", f"{1e3 * r['per_stroke_s']:.1f} ms",
                         f"{r['strokes_per_s']:.1f}",
                         f"{r['extrapolated_1000_s']:.1f} s" + (" (measured)" if r["measured_1000"] else
                                                                 f" (fitted; naive {r['naive_1000_s']:.1f} s)"
                                                                 if r["fitted"] else
                                                                 " (naive: start-up not separable, noisy)")])
        L.append("")
        L.append(table(["workers", "strokes: wall", "start-up (fit)", "per stroke (fit)", "strokes/s",
                        "1000 strokes"], rows))
        L.append("")
    big = sweep.get("big")
    if big:
        L.append(f"- large sweep, 2 workers: {big['strokes']} strokes in {big['wall_s']:.2f} s = "
                 f"{big['strokes_per_s']:.0f} strokes/s (start-up included; {big['failed']} failed)")
    L.append(f"- base {sweep['base']}, varying {sweep['varied']}; every wall time includes the pool's start-up "
             "(spawned workers import numpy and the package); '1000 strokes' = start-up + 1000 x the per-stroke "
             "cost, both fitted from the two sizes (or measured with --full).")
    L.append("")

    # targets -----------------------------------------------------------------------------------
    targets = []
    for kernel in KERNELS:
        c = next((c for c in kern["cases"] if c["kernel"] == kernel and c["backend"] == "c"
                  and c["how"] == "load_dynamics"), None)
        v = c["per_call_s"]["median"] if c else None
        targets.append(dict(name=f"C kernel call from Python ({kernel})", measured=fmt_t(v), target="< 2 us",
                            ok=None if v is None else v < T_KERNEL_CALL))
    s2 = strokes["presets"]["s2"]["simulate_s"]["median"]
    targets.append(dict(name="s2 stroke (simulate)", measured=fmt_t(s2), target="< 50 ms", ok=s2 < T_S2_STROKE))
    d6 = strokes["presets"]["s6-quality-control"]
    s6 = d6["simulate_s"]["median"]
    ref6 = d6["reference_s"]["median"] if d6["reference_s"] else None
    targets.append(dict(name="s6 stroke vs reference",
                        measured=(fmt_x(ref6 / s6) + " faster") if ref6 else "no reference", target=">= 50x faster",
                        ok=None if ref6 is None else ref6 / s6 >= T_S6_VS_REF))
    r6 = d6["simulate_per_sim_s"]["median"] / lb_per
    targets.append(dict(name="s6 stroke per sim. s vs RK4 lower bound",
                        measured=f"{fmt_x(r6)} ({fmt_t(d6['simulate_per_sim_s']['median'])} vs {fmt_t(lb_per)})",
                        target="<= 3x", ok=r6 <= T_S6_VS_LB))
    r6k = d6["simulate_per_sim_s"]["median"] / lb_per
    targets.append(dict(name="issue 17: s6 simulate() (series kept) per sim. s vs RK4 bound",
                        measured=fmt_x(r6k), target="<= 2.0x", ok=r6k <= T_S6_KEPT_VS_LB))
    if d6.get("lean_per_sim_s"):
        r6l = d6["lean_per_sim_s"]["median"] / lb_per
        targets.append(dict(name="issue 17: s6 outputs only per sim. s vs RK4 bound",
                            measured=f"{fmt_x(r6l)} ({fmt_t(d6['lean_per_sim_s']['median'])})", target="<= 1.5x",
                            ok=r6l <= T_S6_LEAN_VS_LB))
    big = sweep.get("big") if sweep["available"] else None
    if big:
        targets.append(dict(name=f"issue 17: {big['strokes']}-stroke s6 sweep, 2 workers",
                            measured=f"{big['strokes_per_s']:.0f} strokes/s", target=">= 2000 strokes/s",
                            ok=big["strokes_per_s"] >= T_SWEEP_RATE))
    w2 = sweep["runs"].get(2) if sweep["available"] else None
    if w2 and "extrapolated_1000_s" in w2:
        how = "measured" if w2["measured_1000"] else ("extrapolated" if w2["fitted"] else "extrapolated, naive")
        targets.append(dict(name="1000-stroke sweep, 2 workers", measured=f"{w2['extrapolated_1000_s']:.1f} s ({how})",
                            target="< 10 s", ok=w2["extrapolated_1000_s"] < T_SWEEP_1000))
    elif w2 and "error" in w2:
        targets.append(dict(name="1000-stroke sweep, 2 workers", measured=f"run_sweep raised {w2['error']}",
                            target="< 10 s", ok=None))
    else:
        targets.append(dict(name="1000-stroke sweep, 2 workers", measured="sweep: not available", target="< 10 s",
                            ok=None))
    agree = [c["ok"] for c in refcmp.values()]
    targets.append(dict(name="check: reference agrees (0.5 %, events 1e-6 s)",
                        measured=", ".join(f"{n}: {'agrees' if c['ok'] else 'NO' if c['rows'] else 'n/a'}"
                                           for n, c in refcmp.items()),
                        target="all agree", ok=all(agree) if any(c["rows"] for c in refcmp.values()) else None))
    L.append("## Targets")
    L.append("")
    L.append(table(["target", "measured", "limit", "verdict"],
                   [[t["name"], t["measured"], t["target"], verdict(t["ok"])] for t in targets]))
    L.append("")
    L.append("Setup (first calls, builds): " + ", ".join(
        f"{k} {v:.2f}" if isinstance(v, float) else f"{k} {v}" for k, v in meta["setup"].items()))
    return "\n".join(L) + "\n", targets
