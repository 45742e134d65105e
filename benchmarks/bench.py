#!/usr/bin/env python
"""vangogh-codegen benchmarks: times and ratios measured side by side in one run.

    .venv/bin/python benchmarks/bench.py            # default (~1 min idle, well under 3 min loaded)
    .venv/bin/python benchmarks/bench.py --quick    # smoke test (< ~60 s on a loaded 2-core machine)
    .venv/bin/python benchmarks/bench.py --full     # more repeats, the 1000-stroke sweep measured

Sections (all measured in this one process, interleaved round by round so that a noisy machine
inflates every case alike; every figure is a median over rounds, with min and IQR):

1. one kernel call from Python per backend (SymPy lambdify, CasADi Function, C through the
   project's loader) for mass_matrix and forward_dynamics of the 2-link centre_of_mass arm, and the
   same kernels called N = 1e6 times in a C loop (benchmarks/c/bench_kernels.c), in ns per call;
2. the s2 and s6-quality-control strokes through ``vangogh_codegen.simulate`` and through the bare
   compiled run ``run_raw``, plus a breakdown of the s6 stroke (C run vs Python result building);
3. the independent reference (benchmarks/reference/reference_sim.py) on the same presets, and the
   agreement of its outputs table (0.5 %) and event times (1e-6 s) with the runtime's;
4. a lower bound: fixed-step RK4 in C over com2_forward_dynamics (tau = constant torques minus joint
   damping, no contact model) at h = 1 ms for the simulated time of the s6 stroke; for context the
   same RK4 over SymPy's own C printer output of the reference's textbook derivation (not judged);
5. sweep throughput with 1 and 2 workers (``vangogh_codegen.sweep.run_sweep``, if importable).

Targets are printed as PASS/MISS next to the measurements; nothing here asserts on a time.
The report is printed and written to benchmarks/results/latest.md and latest.json.
Only the standard library, NumPy, the project and (for the reference) SciPy/SymPy are used.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import importlib
import json
import math
import os
import platform
import sys
import time
import traceback
import warnings
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
if str(REPO) not in sys.path:  # run as a script from anywhere, installed or not
    sys.path.insert(0, str(REPO))

RESULTS_DIR = HERE / "results"
BENCH_C = HERE / "c" / "bench_kernels.c"
REFERENCE_DIR = HERE / "reference"

MODEL = "centre_of_mass"
PRESETS = ("s2", "s6-quality-control")
KERNELS = ("mass_matrix", "forward_dynamics")
LOOP_N = 1_000_000
RK4_H = 1e-3

#: relative tolerance on the outputs table, absolute tolerance on event times (section 3)
REF_REL_TOL = 5e-3
REF_EVENT_TOL = 1e-6

# targets (printed as PASS/MISS; never asserted)
T_KERNEL_CALL = 2e-6  # s, C backend call from Python
T_S2_STROKE = 50e-3  # s, s2 stroke through simulate
T_S6_VS_REF = 50.0  # s6 at least this many times faster than the reference
T_S6_VS_LB = 3.0  # s6 per simulated second at most this many times the RK4 lower bound
T_SWEEP_1000 = 10.0  # s, 1000 strokes with 2 workers
T_S6_KEPT_VS_LB = 2.0  # issue 17: s6 through simulate() (series kept) per simulated second vs the bound
T_S6_LEAN_VS_LB = 1.5  # issue 17: s6 outputs only (simulate(..., series=False)) vs the bound
T_SWEEP_RATE = 2000.0  # issue 17: strokes per second, 10,000 s6 strokes on 2 workers

CONFIGS = {
    # kernel_rounds: rounds over all kernel cases; kernel_batch_s: time per timed batch of calls;
    # loop_rounds: C-loop timings (N = 1e6 each); stroke_rounds: rounds over the stroke cases;
    # ref_rounds: reference runs per preset; sweep_n: strokes per sweep measurement (1 / 2 workers)
    # sweep_n: (small, large) stroke counts per worker count; start-up and per-stroke cost are fitted
    # lb_reps: RK4 lower-bound runs per stroke round (each only a few ms: many, for a robust median)
    # Short batches and many rounds: on a shared machine a preempted batch is an outlier, not the median.
    # big_sweep: strokes of the large 2-worker sweep (issue 17: 10,000; fewer in --quick)
    "quick": dict(kernel_rounds=12, kernel_batch_s=0.002, loop_rounds=5, stroke_rounds=6, lb_reps=4,
                  ref_rounds=1, sweep_n={1: (6, 24), 2: (6, 24)}, big_sweep=2000),
    "default": dict(kernel_rounds=40, kernel_batch_s=0.002, loop_rounds=15, stroke_rounds=20, lb_reps=5,
                    ref_rounds=3, sweep_n={1: (10, 50), 2: (10, 60)}, big_sweep=10000),
    "full": dict(kernel_rounds=100, kernel_batch_s=0.002, loop_rounds=30, stroke_rounds=50, lb_reps=5,
                 ref_rounds=5, sweep_n={1: (20, 200), 2: (20, 1000)}, big_sweep=10000),
}

pc = time.perf_counter


# ----------------------------------------------------------------------------------------------
# Small helpers: statistics, formatting, progress
# ----------------------------------------------------------------------------------------------


def progress(msg: str) -> None:
    print(f"[bench {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def stats(samples) -> dict | None:
    a = np.asarray([s for s in samples if s is not None and math.isfinite(s)], dtype=float)
    if a.size == 0:
        return None
    q25, med, q75 = np.percentile(a, [25, 50, 75])
    return dict(n=int(a.size), min=float(a.min()), median=float(med), q25=float(q25), q75=float(q75),
                iqr=float(q75 - q25), max=float(a.max()))


def fmt_t(s: float | None) -> str:
    if s is None or not math.isfinite(s):
        return "-"
    a = abs(s)
    if a < 1e-6:
        return f"{s * 1e9:.1f} ns"
    if a < 1e-3:
        return f"{s * 1e6:.2f} us"
    if a < 1.0:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


def fmt_x(r: float | None) -> str:
    if r is None or not math.isfinite(r):
        return "-"
    return f"{r:.3g}x" if r < 100 else f"{r:.0f}x"


def table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table padded so it also reads as plain text."""
    cols = list(zip(header, *rows))
    w = [max(len(str(c)) for c in col) for col in cols]
    line = lambda cells: "| " + " | ".join(str(c).ljust(n) for c, n in zip(cells, w)) + " |"  # noqa: E731
    return "\n".join([line(header), "|" + "|".join("-" * (n + 2) for n in w) + "|", *map(line, rows)])


def timed(fn, *args):
    """(seconds, value) of one call with the garbage collector off, as timeit does."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = pc()
        value = fn(*args)
        return pc() - t0, value
    finally:
        if enabled:
            gc.enable()


def err_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}"


# ----------------------------------------------------------------------------------------------
# Machine
# ----------------------------------------------------------------------------------------------


def machine_info() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count()
    try:
        load = os.getloadavg()
    except OSError:  # pragma: no cover
        load = (float("nan"),) * 3
    return dict(cpu=cpu, logical_cores=os.cpu_count(), usable_cores=usable,
                python=platform.python_version(), implementation=platform.python_implementation(),
                numpy=np.__version__, platform=platform.platform(), loadavg_start=list(load))


# ----------------------------------------------------------------------------------------------
# Section 1: kernel calls
# ----------------------------------------------------------------------------------------------


def bench_library():
    """benchmarks/c/bench_kernels.c + generated/c/vangogh_com2.c through build_shared_library."""
    from vangogh_codegen.paths import generated_dir
    from vangogh_codegen.runtime.build import build_shared_library

    path = build_shared_library("vangogh_bench", [BENCH_C, generated_dir() / "c" / "vangogh_com2.c"])
    lib = ctypes.CDLL(str(path))
    dp = ctypes.POINTER(ctypes.c_double)
    for name in ("vgb_mass_matrix_loop", "vgb_forward_dynamics_loop"):
        fn = getattr(lib, name)
        fn.argtypes, fn.restype = [ctypes.c_long, dp], ctypes.c_double
    lib.vgb_rk4_free_arm.argtypes = [dp, dp, ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                     ctypes.c_double, ctypes.c_long, dp]
    lib.vgb_rk4_free_arm.restype = ctypes.c_long
    return lib, path


def sympy_fd_library(ref_mod):
    """The lower bound as the issue estimated it (0.28 ms per simulated second): RK4 over SymPy's own
    C printer output (cse + ccode) of ddq = M^-1 (tau - c - g) from the reference's textbook
    derivation, not this project's emitter. Returns (lib, fd address) or raises."""
    import tempfile

    import sympy as sp

    from vangogh_codegen.paths import generated_dir
    from vangogh_codegen.runtime.build import build_shared_library

    _, ex = ref_mod.arm_functions(MODEL)
    q1, q2, dq1, dq2 = sp.symbols("q1 q2 dq1 dq2", real=True)
    pars = sp.symbols("L1 L2 m1 m2 I1 I2 g0", positive=True)
    tau1, tau2 = sp.symbols("tau1 tau2", real=True)
    ddq = ex["M"].LUsolve(sp.Matrix([tau1, tau2]) - ex["c"] - ex["g"])
    temps, outs = sp.cse(list(ddq))
    lines = ["#include <math.h>",
             "void vgb_sympy_fd(const double *q, const double *dq, const double *tau, const double *p, double *out)",
             "{",
             "    const double q1 = q[0], q2 = q[1], dq1 = dq[0], dq2 = dq[1], tau1 = tau[0], tau2 = tau[1];",
             "    " + "; ".join(f"const double {s} = p[{i}]" for i, s in enumerate(pars)) + ";"]
    lines += [f"    const double {t} = {sp.ccode(e)};" for t, e in temps]
    lines += [f"    out[{i}] = {sp.ccode(e)};" for i, e in enumerate(outs)]
    lines += ["    (void)dq1; (void)dq2;", "}", ""]
    with tempfile.TemporaryDirectory(prefix="vangogh_bench_") as src_dir:  # the library is cached by content
        src = Path(src_dir) / "vgb_sympy_fd.c"
        src.write_text("\n".join(lines))
        path = build_shared_library("vangogh_bench_sympy",
                                    [BENCH_C, generated_dir() / "c" / "vangogh_com2.c", src],
                                    extra_flags=("-Wno-error", "-w"))
    lib = ctypes.CDLL(str(path))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.vgb_rk4_free_arm_with.argtypes = [ctypes.c_void_p, dp, dp, ctypes.c_double, ctypes.c_double,
                                          ctypes.c_double, ctypes.c_double, ctypes.c_long, dp]
    lib.vgb_rk4_free_arm_with.restype = ctypes.c_long
    for name in ("vgb_sympy_fd", "com2_forward_dynamics"):
        getattr(lib, name).argtypes = [dp] * 5
    return lib, ctypes.cast(lib.vgb_sympy_fd, ctypes.c_void_p).value


def lean_c_call(kernel: str):
    """A sketch (bench only) of a leaner Python -> C call for the 'c' backend: same cffi library,
    same ``_checked`` entry point and the same shape checks as the project's loader, no generic
    argument loop. Shows what a specialised wrapper could reach."""
    from vangogh_codegen.runtime.library import c_kernels_ffi

    ffi, lib = c_kernels_ffi()
    cfn = getattr(lib, f"com2_{kernel}_checked")
    fb, empty, nd, F8 = ffi.from_buffer, np.empty, np.ndarray, np.dtype(np.float64)
    s2, s7 = (2,), (7,)

    def slow(a, n):
        a = np.ascontiguousarray(a, dtype=np.float64)
        if a.shape != n:
            raise ValueError(f"{kernel}: argument must have shape {n}, got {a.shape}")
        return a

    if kernel == "mass_matrix":
        def call(q, p):
            if not (q.__class__ is nd and q.dtype is F8 and q.shape == s2):
                q = slow(q, s2)
            if not (p.__class__ is nd and p.dtype is F8 and p.shape == s7):
                p = slow(p, s7)
            out = empty((2, 2))
            if cfn(fb(q), fb(p), fb(out)):
                raise ValueError(f"{kernel}: non-finite input")
            return out
    else:
        def call(q, dq, tau, p):
            if not (q.__class__ is nd and q.dtype is F8 and q.shape == s2):
                q = slow(q, s2)
            if not (dq.__class__ is nd and dq.dtype is F8 and dq.shape == s2):
                dq = slow(dq, s2)
            if not (tau.__class__ is nd and tau.dtype is F8 and tau.shape == s2):
                tau = slow(tau, s2)
            if not (p.__class__ is nd and p.dtype is F8 and p.shape == s7):
                p = slow(p, s7)
            out = empty(2)
            if cfn(fb(q), fb(dq), fb(tau), fb(p), fb(out)):
                raise ValueError(f"{kernel}: non-finite input")
            return out
    return call


def _prebuilt(cfn, bufs):
    def call(*_ignored):
        return cfn(*bufs)
    return call


def kernel_cases(setup: dict) -> list[dict]:
    """Every Python-side kernel case: label, kernel, callable, arguments, reference output."""
    from vangogh_codegen import load_dynamics, quanser_parameters
    from vangogh_codegen.runtime import dynamics as dyn_mod
    from vangogh_codegen.runtime.library import c_kernels_ffi, casadi_function

    p = quanser_parameters()
    q, dq, tau = np.array([0.3, -0.5]), np.array([0.1, 0.2]), np.array([1.0, 0.5])
    args_of = {"mass_matrix": (q, p), "forward_dynamics": (q, dq, tau, p)}
    cases = []

    def add(kernel, backend, how, fn, note=""):
        cases.append(dict(kernel=kernel, backend=backend, how=how, fn=fn, args=args_of[kernel], note=note))

    for kernel in KERNELS:
        for backend in ("sympy", "casadi", "c"):
            t0 = pc()
            try:
                d = load_dynamics(MODEL, backend, 2)
                f = getattr(d, kernel)
                f(*args_of[kernel])
            except Exception as exc:  # a missing backend is reported, not fatal
                setup[f"{backend} {kernel}"] = f"unavailable: {err_text(exc)}"
                continue
            setup[f"first call load_dynamics({backend}).{kernel} (s)"] = pc() - t0
            if backend == "sympy":
                raw = dyn_mod._lambdified(MODEL, 2, kernel)
                add(kernel, "sympy", "lambdify, bare", raw)
            elif backend == "casadi":
                raw = casadi_function(f"com2_{kernel}")
                add(kernel, "casadi", "Function call, bare", raw)
            else:
                ffi, lib = c_kernels_ffi()
                cfn = getattr(lib, f"com2_{kernel}_checked")
                n_out = 4 if kernel == "mass_matrix" else 2
                bufs = [ffi.from_buffer(a) for a in args_of[kernel]] + [ffi.from_buffer(np.empty(n_out))]
                add(kernel, "c", "cffi call, prebuilt buffers", _prebuilt(cfn, bufs),
                    "floor of a Python -> C call")
                add(kernel, "c", "lean wrapper (bench sketch)", lean_c_call(kernel),
                    "specialised wrapper, same checks")
            add(kernel, backend, "load_dynamics", f, "the project's API" + (" [target]" if backend == "c" else ""))
    # consistency: every case of a kernel gives the same numbers
    for c in cases:
        if c["how"].startswith("cffi"):
            continue
        out = c["fn"](*c["args"])
        out = out.full() if hasattr(out, "full") else out
        c["check"] = np.asarray(out, dtype=float).reshape(-1)
    return cases


def call_loop(fn, args):
    """``run(n)``: n calls of ``fn(*args)`` in a plain for loop (arguments bound, nothing kept)."""
    if len(args) == 2:
        a, b = args

        def run(n):
            for _ in range(n):
                fn(a, b)
    elif len(args) == 4:
        a, b, c, d = args

        def run(n):
            for _ in range(n):
                fn(a, b, c, d)
    else:
        def run(n):
            for _ in range(n):
                fn(*args)
    return run


def calibrate(run, batch_s: float) -> int:
    n, t = 1, 0.0
    while n < 1_000_000:
        t, _ = timed(run, n)
        if t > batch_s / 4:
            break
        n *= 4
    return max(1, int(n * batch_s / max(t, 1e-9)))


def run_kernels(cfg: dict, setup: dict) -> dict:
    progress("kernel calls: setting up the backends (first SymPy call derives and lambdifies)")
    cases = kernel_cases(setup)
    checks = {}
    for kernel in KERNELS:
        vals = [c["check"] for c in cases if c["kernel"] == kernel and "check" in c]
        checks[kernel] = float(max(np.max(np.abs(v - vals[0])) for v in vals)) if vals else None
    for c in cases:
        c["run"] = call_loop(c["fn"], c["args"])
        c["n"] = calibrate(c["run"], cfg["kernel_batch_s"])
        c["samples"] = []
    # the timing loop's own cost per iteration (a call of a no-op function with the same arity)
    noop2 = call_loop(lambda a, b: None, (0, 0))
    n_noop = calibrate(noop2, cfg["kernel_batch_s"])
    noop_samples = []
    t0 = pc()
    lib, lib_path = bench_library()
    setup["bench C library (build or cache hit) (s)"] = pc() - t0
    from vangogh_codegen import quanser_parameters

    p = np.ascontiguousarray(quanser_parameters())
    p_ptr = p.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    loops = {k: dict(fn=getattr(lib, f"vgb_{k}_loop"), samples=[]) for k in KERNELS}
    for lp in loops.values():  # warm-up
        lp["fn"](1000, p_ptr)
    rounds = cfg["kernel_rounds"]
    loop_every = max(1, rounds // cfg["loop_rounds"])
    progress(f"kernel calls: {rounds} interleaved rounds over {len(cases)} cases + C loops (N = {LOOP_N:,})")
    for r in range(rounds):
        order = cases[r % len(cases):] + cases[: r % len(cases)]  # rotate: no fixed position bias
        for c in order:
            c["run"](max(10, c["n"] // 20))  # re-warm caches after the previous case
            t, _ = timed(c["run"], c["n"])
            c["samples"].append(t / c["n"])
        t, _ = timed(noop2, n_noop)
        noop_samples.append(t / n_noop)
        if r % loop_every == 0 and len(loops[KERNELS[0]]["samples"]) < cfg["loop_rounds"]:
            for lp in loops.values():
                t, _ = timed(lp["fn"], LOOP_N, p_ptr)
                lp["samples"].append(t / LOOP_N)
    out = dict(cases=[], loops={}, max_abs_diff_between_backends=checks, bench_library=str(lib_path),
               loop_overhead_per_call_s=stats(noop_samples))
    for c in cases:
        out["cases"].append(dict(kernel=c["kernel"], backend=c["backend"], how=c["how"], note=c["note"],
                                 calls_per_batch=c["n"], per_call_s=stats(c["samples"])))
    for k, lp in loops.items():
        out["loops"][k] = dict(n=LOOP_N, per_call_s=stats(lp["samples"]))
    return out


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


def load_reference():
    """(module, None) or (None, reason)."""
    try:
        if str(REFERENCE_DIR) not in sys.path:
            sys.path.insert(0, str(REFERENCE_DIR))
        mod = importlib.import_module("reference_sim")
        if not callable(getattr(mod, "simulate_reference", None)):
            return None, "benchmarks/reference/reference_sim.py has no simulate_reference()"
        return mod, None
    except Exception as exc:
        return None, f"cannot import benchmarks/reference/reference_sim.py ({err_text(exc)})"


def run_reference_once(ref, sc, P, y0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = pc()
        res = ref.simulate_reference(P.copy(), y0.copy(), t_max=sc.sim.t_max, link_model=sc.model)
        return pc() - t0, res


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


# ----------------------------------------------------------------------------------------------
# Section 3: agreement of the reference with the runtime
# ----------------------------------------------------------------------------------------------

OUTPUT_MAP = (  # runtime outputs key -> reference result key
    ("total_time_s", "total_time_s"),
    ("stroke_length_cm", "stroke_length_cm"),
    ("average_painting_speed_cm_s", "average_painting_speed_cm_s"),
    ("paint_area_cm2", "paint_area_cm2"),
    ("paint_consumption_cm2_per_mL", "paint_consumption_cm2_per_mL"),
    ("paint_quality_mL_per_cm", "paint_quality_mL_per_cm"),
    ("paint_quality_cv", "phi_cv"),
)


def _num(v):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def compare_reference(name: str, d: dict) -> dict:
    """Outputs table within REF_REL_TOL, statuses equal, the event sequences equal with times within
    REF_EVENT_TOL. Never raises: a problem is a row that says so."""
    res, ref = d["result"], d["ref_result"]
    rows, ok = [], True
    if ref is None:
        return dict(ok=False, rows=[], error=d["ref_error"] or "no reference run")
    try:
        outs = res.outputs
        for rk, fk in OUTPUT_MAP:
            a, b = _num(outs.get(rk)), _num(ref.get(fk) if isinstance(ref, dict) else None)
            if a is None and b is None:
                rows.append(dict(quantity=rk, runtime=None, reference=None, rel_diff=None, ok=True))
                continue
            if a is None or b is None:
                rows.append(dict(quantity=rk, runtime=a, reference=b, rel_diff=None, ok=False))
                ok = False
                continue
            rel = abs(a - b) / max(abs(b), 1e-300) if (a != b) else 0.0
            good = rel <= REF_REL_TOL
            ok &= good
            rows.append(dict(quantity=rk, runtime=a, reference=b, rel_diff=rel, ok=good))
        for key_rt, key_ref in (("status", "status"), ("reached_hard_point", "reached_hard_point")):
            a = res.status if key_rt == "status" else bool(outs.get("reached_hard_point"))
            b = ref.get(key_ref)
            good = a == b
            ok &= good
            rows.append(dict(quantity=key_rt, runtime=a, reference=b, rel_diff=None, ok=good))
        # event sequences: (t, from, to) with names on both sides; the runtime's start event skipped
        rt_ev = [(float(e.t), e.from_phase, e.phase) for e in res.events if not e.is_start]
        names = importlib.import_module("reference_sim").MODE_NAMES
        ref_ev = [(float(t), names.get(a, str(a)), b if isinstance(b, str) else names.get(b, str(b)))
                  for t, a, b in ref.get("events", [])]
        same_seq = [e[1:] for e in rt_ev] == [e[1:] for e in ref_ev]
        dt = max((abs(x[0] - y[0]) for x, y in zip(rt_ev, ref_ev)), default=0.0) if same_seq else None
        good = same_seq and dt is not None and dt <= REF_EVENT_TOL
        ok &= good
        first = None
        if not same_seq or not good:
            for i, (x, y) in enumerate(zip(rt_ev, ref_ev)):
                if x[1:] != y[1:] or abs(x[0] - y[0]) > REF_EVENT_TOL:
                    first = f"#{i}: runtime {x[1]}->{x[2]} at {x[0]:.9f} s, reference {y[1]}->{y[2]} at {y[0]:.9f} s"
                    break
            else:
                longer, who = (rt_ev, "runtime") if len(rt_ev) > len(ref_ev) else (ref_ev, "reference")
                i = min(len(rt_ev), len(ref_ev))
                first = f"#{i}: only the {who} has {longer[i][1]}->{longer[i][2]} at {longer[i][0]:.9f} s"
        rows.append(dict(quantity=f"events ({len(rt_ev)} runtime, {len(ref_ev)} reference)",
                         runtime=len(rt_ev), reference=len(ref_ev), max_abs_dt_s=dt, same_sequence=same_seq,
                         first_difference=first, ok=good))
        return dict(ok=bool(ok), rows=rows, error=None)
    except Exception as exc:
        return dict(ok=False, rows=rows, error=f"comparison failed: {err_text(exc)}")


# ----------------------------------------------------------------------------------------------
# Section 5: sweep
# ----------------------------------------------------------------------------------------------


def sweep_overrides(n: int) -> list[dict]:
    """n strokes of the s6 preset with canvas.eta spread over the range the thesis studied."""
    return [{"canvas.eta": round(0.15 + 0.35 * i / max(n - 1, 1), 6)} for i in range(n)]


def run_sweep_section(cfg: dict) -> dict:
    from vangogh_codegen import simulate

    sc, _, _ = stroke_setup("s6-quality-control")
    out = dict(available=False, base="s6-quality-control", varied="canvas.eta 0.15..0.5 mL/(mm s)", runs={})
    # baseline: a plain serial loop over simulate (what a sweep with 1 worker must beat)
    n_serial = cfg["sweep_n"][1][1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = pc()
        for o in sweep_overrides(n_serial):
            simulate(sc.with_overrides(o), check=False)
        t = pc() - t0
    out["serial_loop"] = dict(strokes=n_serial, wall_s=t, strokes_per_s=n_serial / t)
    from vangogh_codegen.sweep import run_sweep

    out["available"] = True
    for workers in (1, 2):
        walls, err, got = {}, None, {}
        for n in cfg["sweep_n"][workers]:
            progress(f"sweep: {n} strokes, workers = {workers}")
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    t0 = pc()
                    res = run_sweep(sc, sweep_overrides(n), workers=workers, progress=False)
                    walls[n] = pc() - t0
                got[n] = dict(rows=len(res), failed=res.n_failed)
            except Exception as exc:
                err = err_text(exc)
                break
        if err is not None:
            out["runs"][workers] = dict(error=err, walls=walls)
            continue
        (na, ta), (nb, tb) = sorted(walls.items())
        per = (tb - ta) / (nb - na) if nb > na else float("nan")
        fitted = per > 0
        if not fitted:  # noise swamped the difference: fall back to the plain ratio
            per, startup = tb / nb, 0.0
        else:
            startup = max(ta - na * per, 0.0)
        t1000 = tb if nb == 1000 else startup + 1000 * per
        if workers == 2:  # the issue-17 row: a large sweep, measured whole (start-up included)
            n_big = cfg["big_sweep"]
            progress(f"sweep: {n_big} strokes, workers = 2")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = pc()
                res = run_sweep(sc, sweep_overrides(n_big), workers=2, progress=False)
                t_big = pc() - t0
            out["big"] = dict(strokes=n_big, wall_s=t_big, strokes_per_s=n_big / t_big, failed=res.n_failed)
        out["runs"][workers] = dict(walls=walls, returned=got, startup_s=startup, per_stroke_s=per,
                                    strokes_per_s=1.0 / per, strokes=nb, wall_s=tb,
                                    naive_1000_s=tb * 1000 / nb, extrapolated_1000_s=t1000,
                                    measured_1000=nb == 1000, fitted=bool(fitted))
    return out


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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="few repeats: a smoke test (< ~60 s)")
    g.add_argument("--full", action="store_true", help="more repeats; the 1000-stroke sweep measured")
    ap.add_argument("--out", type=Path, default=RESULTS_DIR, help="where latest.md / latest.json go")
    args = ap.parse_args(argv)
    mode = "quick" if args.quick else ("full" if args.full else "default")
    cfg = CONFIGS[mode]
    t_start = pc()
    meta = dict(command=" ".join([sys.executable, *sys.argv]),
                mode=mode, date=datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
                machine=machine_info(), config={k: v for k, v in cfg.items()}, setup={})
    try:
        meta["command"] = " ".join([os.path.relpath(sys.executable), *sys.argv])
    except ValueError:
        pass
    progress(f"mode {mode}; machine {meta['machine']['cpu']}, load {meta['machine']['loadavg_start'][0]:.2f}")

    ref_mod, ref_note = load_reference()
    if ref_mod is not None:  # its own SymPy derivation, once, outside the timings
        t0 = pc()
        try:
            ref_mod.arm_functions(MODEL)
            meta["setup"]["reference SymPy derivation (s)"] = pc() - t0
        except Exception:
            pass
    kern = run_kernels(cfg, meta["setup"])
    strokes = run_strokes(cfg, meta["setup"], ref_mod)
    data = strokes.pop("_data")
    refcmp = {}
    for name, d in data.items():
        if ref_mod is None:
            refcmp[name] = dict(ok=False, rows=[], error=ref_note)
        else:
            refcmp[name] = compare_reference(name, d)
    progress("sweep")
    try:
        sweep = run_sweep_section(cfg)
    except Exception as exc:
        sweep = dict(available=False, reason=f"failed: {err_text(exc)}", runs={}, base="s6-quality-control",
                     varied="", serial_loop=dict(strokes=0, wall_s=float("nan"), strokes_per_s=float("nan")))
    try:
        meta["machine"]["loadavg_end"] = list(os.getloadavg())
    except OSError:
        meta["machine"]["loadavg_end"] = [float("nan")] * 3
    meta["total_s"] = pc() - t_start
    md, targets = build_report(meta, kern, strokes, refcmp, sweep, ref_note)
    print(md)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "latest.md").write_text(md)
    doc = dict(meta=meta, kernels=kern, strokes=strokes, reference_comparison=refcmp, sweep=sweep,
               targets=targets, tolerances=dict(ref_rel=REF_REL_TOL, ref_event_s=REF_EVENT_TOL))
    (args.out / "latest.json").write_text(json.dumps(doc, indent=1, default=_json_default) + "\n")
    print(f"written: {os.path.relpath(args.out / 'latest.md')}, {os.path.relpath(args.out / 'latest.json')}")
    return 0


def _json_default(v):
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, Path):
        return str(v)
    return str(v)


if __name__ == "__main__":
    sys.exit(main())
