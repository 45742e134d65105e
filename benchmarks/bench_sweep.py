"""Section 5 of benchmarks/bench.py: sweep throughput with 1 and 2 workers."""

from __future__ import annotations

import warnings

from bench_common import err_text, pc, progress
from bench_strokes import stroke_setup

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
