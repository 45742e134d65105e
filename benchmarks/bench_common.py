"""Shared parts of benchmarks/bench.py: paths, the configuration and the targets, statistics,
formatting, progress, the machine description."""

from __future__ import annotations

import gc
import math
import os
import platform
import sys
import time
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
