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
5. sweep throughput with 1 and 2 workers (``vangogh_codegen.sweep.run_sweep``, if importable);
6. the optimal stroke (benchmarks/bench_optimal.py): the s6 plan's IPOPT solve time and its replay;
7. the C controller library's step time (benchmarks/bench_controller.py);
8. the new models' strokes (s9-two-axis-curve) side by side with RK4 over their own generated forward
   dynamics (benchmarks/bench_models.py).

Targets are printed as PASS/MISS next to the measurements; nothing here asserts on a time.
The report is printed and written to benchmarks/results/latest.md and latest.json.
Only the standard library, NumPy, the project and (for the reference) SciPy/SymPy are used.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:  # the sibling modules, when imported from elsewhere
    sys.path.insert(0, str(HERE))

from bench_common import (  # noqa: E402,F401 - re-exported: `bench.<name>` as before the split
    HERE, REPO, RESULTS_DIR, BENCH_C, REFERENCE_DIR, MODEL, PRESETS, KERNELS, LOOP_N, RK4_H,
    REF_REL_TOL, REF_EVENT_TOL, T_KERNEL_CALL, T_S2_STROKE, T_S6_VS_REF, T_S6_VS_LB, T_SWEEP_1000,
    T_S6_KEPT_VS_LB, T_S6_LEAN_VS_LB, T_SWEEP_RATE, CONFIGS, pc, progress, stats, fmt_t, fmt_x, table,
    timed, err_text, machine_info,
)
from bench_kernels import (  # noqa: E402,F401 - re-exported: `bench.<name>` as before the split
    bench_library, sympy_fd_library, lean_c_call, _prebuilt, kernel_cases, call_loop, calibrate,
    run_kernels,
)
from bench_strokes import (  # noqa: E402,F401 - re-exported: `bench.<name>` as before the split
    stroke_setup, run_raw_kwargs, _TimedRun, breakdown_once, diagnostics_setup, run_strokes,
)
from bench_reference import (  # noqa: E402,F401 - re-exported: `bench.<name>` as before the split
    load_reference, run_reference_once, OUTPUT_MAP, _num, compare_reference,
)
from bench_sweep import (  # noqa: E402,F401 - re-exported: `bench.<name>` as before the split
    sweep_overrides, run_sweep_section,
)
from bench_controller import run_controller_section, report as controller_report  # noqa: E402
from bench_report import (  # noqa: E402,F401 - re-exported: `bench.<name>` as before the split
    verdict, build_report,
)
from bench_optimal import run_optimal_section, optimal_markdown  # noqa: E402
from bench_tilted import run_tilted_safely, tilted_markdown, tilted_target  # noqa: E402
from bench_models import models_report, run_models  # noqa: E402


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
    models = run_models(cfg, bench_library()[0])
    progress("sweep")
    try:
        sweep = run_sweep_section(cfg)
    except Exception as exc:
        sweep = dict(available=False, reason=f"failed: {err_text(exc)}", runs={}, base="s6-quality-control",
                     varied="", serial_loop=dict(strokes=0, wall_s=float("nan"), strokes_per_s=float("nan")))
    optimal = run_optimal_section(cfg)
    progress("controller")
    try:
        controller = run_controller_section()
    except Exception as exc:
        controller = dict(available=False, reason=f"failed: {err_text(exc)}")
    try:
        meta["machine"]["loadavg_end"] = list(os.getloadavg())
    except OSError:
        meta["machine"]["loadavg_end"] = [float("nan")] * 3
    meta["total_s"] = pc() - t_start
    tilted = run_tilted_safely(cfg)
    md, targets = build_report(meta, kern, strokes, refcmp, sweep, ref_note)
    lines, controller_target = controller_report(controller)
    head, sep, tail = md.partition("## Targets")
    md = head + "\n".join(lines) + "\n" + sep + tail
    optimal_md, optimal_target = optimal_markdown(optimal)
    md += "\n" + optimal_md
    targets += [controller_target, optimal_target]
    md += "\n" + "\n".join(tilted_markdown(tilted)) + "\n"
    targets.append(tilted_target(tilted))
    models_md, model_targets = models_report(models)
    md += "\n" + models_md
    targets += model_targets
    print(md)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "latest.md").write_text(md)
    doc = dict(meta=meta, kernels=kern, strokes=strokes, models=models, reference_comparison=refcmp, sweep=sweep,
               optimal=optimal, controller=controller, tilted=tilted,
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
