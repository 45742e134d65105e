"""Sections 2 and 4 of benchmarks/bench.py: the strokes, the s6 breakdown, the RK4 lower bound
(and the timed runs of section 3's reference)."""

from __future__ import annotations

import ctypes
import gc
import math
import traceback
import warnings

import numpy as np

from bench_common import err_text, pc, PRESETS, progress, RK4_H, stats, timed
from bench_kernels import bench_library, sympy_fd_library
from bench_reference import run_reference_once

# ----------------------------------------------------------------------------------------------
# Sections 2 and 4: strokes, the s6 breakdown, the RK4 lower bound (and section 3's reference runs)
# ----------------------------------------------------------------------------------------------


def stroke_setup(name: str):
    from vangogh_codegen import Scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = Scenario.preset(name)
    return sc, np.asarray(sc.hybrid_parameters(), float), np.asarray(sc.initial_state(), float)


def run_raw_kwargs(sc) -> dict:
    from vangogh_codegen.runtime.simulate import run_raw_options

    return run_raw_options(sc)  # exactly what simulate() passes to run_raw


class _TimedRun:
    """Stands in for a system's compiled run wrapper for one call, timing just the C call."""

    def __init__(self, fn):
        self.fn, self.argtypes, self.restype, self.last = fn, fn.argtypes, fn.restype, None

    def __call__(self, *args):
        t0 = pc()
        status = self.fn(*args)
        self.last = pc() - t0
        return status


def breakdown_once(sc) -> dict:
    """The steps of ``simulate(sc)`` timed one by one, through the runtime's own functions (so the
    breakdown follows whatever simulate.py / hybrid_ctypes.py do today): preparing P and y0,
    ``run_raw``, ``_result``. Inside ``run_raw`` the compiled call itself is timed by putting a timing
    shim in front of it (in this process, for this one call), so ``run_raw`` splits exactly into the
    C run and its Python side (options, buffers, collect)."""
    from vangogh_codegen.runtime import simulate as S

    kw = run_raw_kwargs(sc)
    sysm = S.painting_system(sc.model)  # the cached dict run_raw itself looks up
    real = sysm.run
    shim = _TimedRun(real)
    gc_on = gc.isenabled()
    gc.disable()
    try:
        t0 = pc()
        P = np.ascontiguousarray(sc.hybrid_parameters(), dtype=float)
        y0 = np.ascontiguousarray(sc.initial_state(), dtype=float)
        t1 = pc()
        sysm.run = shim
        try:
            raw = S.run_raw(sc.model, P, y0, **kw)
        finally:
            sysm.run = real
        t2 = pc()
        res = S._result(sc, sysm, P, raw, t2 - t1)
        t3 = pc()
        res.outputs  # noqa: B018 - lazy; not part of simulate(), measured separately
        t4 = pc()
    finally:
        if gc_on:
            gc.enable()
    c_run = shim.last  # None if run_raw no longer calls sysm.run
    return {"prepare P, y0 (Scenario)": t1 - t0,
            "run_raw: the C run (integrator + kernels)": c_run,
            "run_raw: Python side (options, buffers, collect)": None if c_run is None else t2 - t1 - c_run,
            "_result (series, events, SimulationResult)": t3 - t2,
            "outputs table (lazy, not in simulate)": t4 - t3, "_samples": int(raw.n_samples)}


def diagnostics_setup(sc) -> dict:
    """Extra timings of the s6 run that are not steps of simulate(): the C run on output buffers that
    were already written once (no first-touch page faults), and run_raw with a 10x coarser dt_out
    (what recording the samples costs)."""
    from vangogh_codegen.runtime import hybrid_ctypes as hc
    from vangogh_codegen.runtime import simulate as S

    dp = ctypes.POINTER(ctypes.c_double)
    sysm = S.painting_system(sc.model)
    kw = run_raw_kwargs(sc)
    P = np.ascontiguousarray(sc.hybrid_parameters(), dtype=float)
    y0 = np.ascontiguousarray(sc.initial_state(), dtype=float)
    cap_events = 2000
    cap = int(math.ceil(kw["t_max"] / kw["dt_out"])) + 2 * cap_events + 16
    opt = hc.make_options(dict(t_max=kw["t_max"], rtol=kw["rtol"], atol=kw["atol"], h_max=kw["h_max"],
                               dt_out=kw["dt_out"], event_tol=kw["event_tol"], max_steps=2_000_000))
    buf = hc.allocate_output(len(sysm.layout.states), len(sysm.layout.observables), cap, cap_events)
    args = (0.0, y0.ctypes.data_as(dp), 0, P.ctypes.data_as(dp), ctypes.byref(opt), ctypes.byref(buf.out))
    sysm.run(*args)  # touch the buffers
    kw10 = dict(kw, dt_out=10 * kw["dt_out"])

    def warm():
        return sysm.run(*args), buf, P, y0  # keep the buffers alive

    def coarse():
        return S.run_raw(sc.model, P, y0, **kw10)

    return {"(info) C run again on already-written buffers": warm,
            f"(info) run_raw with dt_out = {1e3 * kw10['dt_out']:g} ms (10x fewer samples)": coarse}


def run_strokes(cfg: dict, setup: dict, ref_mod) -> dict:
    from vangogh_codegen import simulate
    from vangogh_codegen.runtime.simulate import run_raw

    progress("strokes: warm-up")
    data = {}
    for name in PRESETS:
        sc, P, y0 = stroke_setup(name)
        t0 = pc()
        res = simulate(sc, check=False)
        setup[f"first simulate({name}) (s)"] = pc() - t0
        raw = run_raw(sc.model, P, y0, **run_raw_kwargs(sc))
        t_sim = float(res.series["t"][-1]) if len(res.series) else float("nan")
        try:  # outputs only (issue 17); a checkout without it has no such row
            simulate(sc, check=False, series=False)
            lean = []
        except TypeError:
            lean = None
        data[name] = dict(sc=sc, P=P, y0=y0, result=res, t_sim=t_sim, simulate=[], run_raw=[], lean=lean,
                          ref=[], ref_internal=[], ref_result=None, ref_error=None,
                          stats=dict(res.stats), status=res.status, raw_samples=int(raw.n_samples))
    s6 = data["s6-quality-control"]
    parts: dict[str, list] = {}
    breakdown_once(s6["sc"])  # warm-up
    diag = diagnostics_setup(s6["sc"])
    # lower bound: RK4 at 1 ms for the simulated time of the s6 stroke
    lib, _ = bench_library()
    dp = ctypes.POINTER(ctypes.c_double)
    Pd = dict(zip(s6["sc"].hybrid_parameter_dict(), s6["P"]))
    p_arm = np.ascontiguousarray(s6["P"][:7])
    y4 = np.ascontiguousarray(s6["y0"][:4])
    y_end = np.zeros(4)
    n_steps = int(round(s6["t_sim"] / RK4_H))
    rk4 = lib.vgb_rk4_free_arm
    rk4_args = (y4.ctypes.data_as(dp), p_arm.ctypes.data_as(dp), float(Pd["tau1"]), float(Pd["tau2"]),
                float(Pd["d"]), RK4_H, n_steps, y_end.ctypes.data_as(dp))
    rk4(*rk4_args)
    rk4_samples = []
    # the issue's own estimate of the bound, for context: the same RK4 over SymPy's C printer
    sym = dict(samples=[], error=None, agree=None)
    if ref_mod is None:
        sym["error"] = "no reference module (its SymPy derivation is the input)"
    else:
        try:
            slib, fd_addr = sympy_fd_library(ref_mod)
            yq, out_a, out_b = np.ascontiguousarray(y4 + [0.1, 0.2, 0.3, -0.4]), np.zeros(2), np.zeros(2)
            tau_t = np.array([1.0, -0.5])
            slib.vgb_sympy_fd(yq.ctypes.data_as(dp), yq[2:].ctypes.data_as(dp), tau_t.ctypes.data_as(dp),
                              p_arm.ctypes.data_as(dp), out_a.ctypes.data_as(dp))
            slib.com2_forward_dynamics(yq.ctypes.data_as(dp), yq[2:].ctypes.data_as(dp), tau_t.ctypes.data_as(dp),
                                       p_arm.ctypes.data_as(dp), out_b.ctypes.data_as(dp))
            sym["agree"] = float(np.max(np.abs(out_a - out_b)) / max(1.0, float(np.max(np.abs(out_b)))))
            sym_rk4 = slib.vgb_rk4_free_arm_with
            sym_args = (fd_addr, *rk4_args)
            sym_rk4(*sym_args)
        except Exception as exc:
            sym["error"] = err_text(exc)

    R = cfg["stroke_rounds"]
    n_ref = cfg["ref_rounds"] if ref_mod is not None else 0
    ref_rounds = {int(i * R / n_ref) for i in range(n_ref)} if n_ref else set()
    progress(f"strokes: {R} interleaved rounds (simulate, run_raw, s6 breakdown, RK4 bound)"
             + (f"; the reference runs in rounds {sorted(ref_rounds)} (slow)" if ref_rounds else ""))
    for r in range(R):
        for name, d in data.items():
            t, _ = timed(lambda: simulate(d["sc"], check=False))
            d["simulate"].append(t)
            t, _ = timed(lambda: run_raw(d["sc"].model, d["P"], d["y0"], **run_raw_kwargs(d["sc"])))
            d["run_raw"].append(t)
            if d["lean"] is not None:
                d["lean"].append(timed(lambda: simulate(d["sc"], check=False, series=False))[0])
        for k, v in breakdown_once(s6["sc"]).items():
            parts.setdefault(k, []).append(v)
        for k, fn in diag.items():
            parts.setdefault(k, []).append(timed(fn)[0])
        for _ in range(cfg["lb_reps"]):
            rk4_samples.append(timed(rk4, *rk4_args)[0])
            if sym["error"] is None:
                sym["samples"].append(timed(sym_rk4, *sym_args)[0])
        if r in ref_rounds:
            for name, d in data.items():
                if d["ref_error"] is not None and d["ref_result"] is None:
                    continue
                progress(f"reference: {name} (round {r + 1}/{R})")
                try:
                    t, res = run_reference_once(ref_mod, d["sc"], d["P"], d["y0"])
                except Exception as exc:
                    d["ref_error"] = f"simulate_reference raised {err_text(exc)}"
                    d["ref_traceback"] = traceback.format_exc(limit=3)
                    continue
                d["ref"].append(t)
                if isinstance(res, dict) and "wall_s" in res:
                    d["ref_internal"].append(float(res["wall_s"]))
                if d["ref_result"] is None:
                    d["ref_result"] = res
        gc.collect()
    samples = parts.pop("_samples")
    out = dict(presets={}, s6_breakdown={k: stats(v) for k, v in parts.items()},
               s6_breakdown_samples=samples[-1] if samples else None)
    for name, d in data.items():
        out["presets"][name] = dict(
            simulated_s=d["t_sim"], status=d["status"], solver=d["stats"], samples=d["raw_samples"],
            simulate_s=stats(d["simulate"]), run_raw_s=stats(d["run_raw"]),
            simulate_per_sim_s=stats([t / d["t_sim"] for t in d["simulate"]]),
            lean_s=stats(d["lean"]) if d["lean"] else None,
            lean_per_sim_s=stats([t / d["t_sim"] for t in d["lean"]]) if d["lean"] else None,
            run_raw_per_sim_s=stats([t / d["t_sim"] for t in d["run_raw"]]),
            reference_s=stats(d["ref"]), reference_integration_s=stats(d["ref_internal"]),
            reference_error=d["ref_error"])
    out["lower_bound"] = dict(method=f"RK4, h = {RK4_H * 1e3:g} ms, free arm (no contact), com2_forward_dynamics",
                              simulated_s=n_steps * RK4_H, steps=n_steps, fd_evals=4 * n_steps,
                              tau=(float(Pd["tau1"]), float(Pd["tau2"])), d=float(Pd["d"]),
                              run_s=stats(rk4_samples),
                              per_sim_s=stats([t / (n_steps * RK4_H) for t in rk4_samples]),
                              per_fd_eval_s=stats([t / (4 * n_steps) for t in rk4_samples]))
    out["sympy_bound"] = dict(
        method="the same RK4 over SymPy's own C (cse + ccode) of M^-1 (tau - c - g) from the reference's "
               "textbook derivation (the issue's estimate of the bound)",
        error=sym["error"], rel_difference_to_generated=sym["agree"], run_s=stats(sym["samples"]),
        per_sim_s=stats([t / (n_steps * RK4_H) for t in sym["samples"]]),
        per_fd_eval_s=stats([t / (4 * n_steps) for t in sym["samples"]]))
    out["_data"] = data  # for section 3 (not written to JSON)
    return out
