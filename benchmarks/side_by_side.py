"""Two checkouts side by side on a shared machine: the s6 rows and a large sweep, alternated.

    python benchmarks/side_by_side.py BASE NEW [--rounds 2] [--n 150] [--sweep 10000] [--out DIR]

BASE and NEW are checkouts (``git worktree add /tmp/base <commit>``); each row runs in a fresh process
with that checkout's package (``PYTHONPATH`` = it, no bytecode written into it), BASE then NEW, for
``--rounds`` rounds; a row is the minimum of ``--n`` timed calls (a loaded machine's preemptions left
out): the RK4 lower bound (benchmarks/c/bench_kernels.c), ``run_raw``, ``simulate()``, ``simulate()``
plus ``.outputs``, ``simulate(series=False).outputs`` where the checkout has it, and a sweep's task
per stroke (256 strokes, eta 0.15-0.5; in chunks of 16 where the checkout runs chunks at once). Then
the CLI sweep ``vangogh sweep --preset s6-quality-control --vary canvas.eta=0.15:0.5:<sweep> --workers 2
--json`` in each, alternated: its wall time, ``run_sweep``'s own (``wall_time_s``) and the CSV's sha256.
Prints every round with the commit, the time and the load average.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve()


def rows(n: int) -> dict:
    """The s6 rows in the current checkout (run with it as the working directory and PYTHONPATH)."""
    import ctypes
    import warnings

    import numpy as np

    sys.path.insert(0, str(Path.cwd() / "benchmarks"))
    from bench_kernels import bench_library

    from vangogh_codegen import Scenario, simulate
    from vangogh_codegen.runtime.simulate import run_raw, run_raw_options
    from vangogh_codegen import sweep as sweep_mod

    warnings.simplefilter("ignore")
    sc = Scenario.preset("s6-quality-control")
    P, y0 = np.asarray(sc.hybrid_parameters(), float), np.asarray(sc.initial_state(), float)
    opts = run_raw_options(sc)
    t_sim = float(simulate(sc).series["t"][-1])
    lib, _ = bench_library()
    dp = ctypes.POINTER(ctypes.c_double)
    Pd = dict(zip(sc.hybrid_parameter_dict(), P))
    p_arm, y4, y_end = np.ascontiguousarray(P[:7]), np.ascontiguousarray(y0[:4]), np.zeros(4)
    rk4_args = (y4.ctypes.data_as(dp), p_arm.ctypes.data_as(dp), float(Pd["tau1"]), float(Pd["tau2"]),
                float(Pd["d"]), 1e-3, int(round(t_sim / 1e-3)), y_end.ctypes.data_as(dp))
    toml = sc.to_toml()
    ov = [{"canvas.eta": round(0.15 + 0.35 * i / 255, 6)} for i in range(256)]
    if hasattr(sweep_mod, "_sweep_runs"):
        chunks = [ov[i:i + 16] for i in range(0, len(ov), 16)]

        def task():
            return [sweep_mod._sweep_runs(toml, c) for c in chunks]
    else:
        def task():
            return [sweep_mod._sweep_run(toml, o) for o in ov]
    fns = {"rk4_bound": lambda: lib.vgb_rk4_free_arm(*rk4_args), "run_raw": lambda: run_raw(sc.model, P, y0, **opts),
           "simulate": lambda: simulate(sc), "simulate_outputs": lambda: simulate(sc).outputs}
    try:
        simulate(sc, series=False)
        fns["outputs_only"] = lambda: simulate(sc, series=False).outputs
    except TypeError:
        pass
    best = dict.fromkeys([*fns, "sweep_task_per_stroke"], float("inf"))
    for f in fns.values():
        f()
    task()
    for r in range(n):
        for k, f in fns.items():
            t = time.perf_counter()
            f()
            best[k] = min(best[k], time.perf_counter() - t)
        if r % 15 == 0:
            t = time.perf_counter()
            task()
            best["sweep_task_per_stroke"] = min(best["sweep_task_per_stroke"], (time.perf_counter() - t) / len(ov))
    return dict(best, t_sim=t_sim)


def _env(checkout: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(checkout), "PYTHONDONTWRITEBYTECODE": "1"}


def _commit(checkout: Path) -> str:
    return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=checkout, capture_output=True,
                          text=True).stdout.strip()


def _load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3]) if Path("/proc/loadavg").exists() else "?"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkouts", nargs="*", type=Path, help="BASE NEW")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--n", type=int, default=150, help="timed calls per row (the minimum is kept)")
    ap.add_argument("--sweep", type=int, default=10000, help="strokes of the CLI sweep (0: none)")
    ap.add_argument("--out", type=Path, default=Path("/tmp/vangogh-side-by-side"))
    ap.add_argument("--rows", type=int, help=argparse.SUPPRESS)  # internal: the rows of the current checkout
    args = ap.parse_args(argv)
    if args.rows:
        print(json.dumps(rows(args.rows)))
        return 0
    if len(args.checkouts) != 2:
        ap.error("give two checkouts: BASE NEW")
    checkouts = [c.resolve() for c in args.checkouts]
    for r in range(args.rounds):
        for c in checkouts:
            start, load = time.strftime("%H:%M:%S", time.gmtime()), _load()
            done = subprocess.run([sys.executable, str(HERE), "--rows", str(args.n)], cwd=c, env=_env(c),
                                  capture_output=True, text=True)
            got = json.loads(done.stdout.strip().splitlines()[-1]) if done.returncode == 0 else done.stderr[-500:]
            print(f"rows {c.name} {_commit(c)} round {r + 1} {start} UTC load {load}: {got}", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    for r in range(args.rounds if args.sweep else 0):
        for c in checkouts:
            out = args.out / f"sweep-{c.name}"
            load, t0 = _load(), time.perf_counter()
            cmd = [sys.executable, "-m", "vangogh_codegen.cli", "sweep", "--preset", "s6-quality-control", "--vary",
                   f"canvas.eta=0.15:0.5:{args.sweep}", "--workers", "2", "--no-progress", "--json", "--out", str(out)]
            done = subprocess.run(cmd, cwd=c, env=_env(c), capture_output=True, text=True)
            wall = time.perf_counter() - t0
            inner = json.loads(done.stdout)["wall_time_s"] if done.returncode == 0 else float("nan")
            sha = hashlib.sha256((out / "sweep.csv").read_bytes()).hexdigest()[:16] if done.returncode == 0 else "-"
            print(f"sweep {c.name} {_commit(c)} round {r + 1}: CLI {wall:.2f} s, run_sweep {inner:.2f} s "
                  f"({args.sweep / inner:.0f} strokes/s), csv sha256 {sha}, load {load} -> {_load()}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
