"""Section 1 of benchmarks/bench.py: one kernel call from Python per backend, and the C loop."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from bench_common import BENCH_C, err_text, KERNELS, LOOP_N, MODEL, pc, progress, stats, timed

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
