"""Section 3 of benchmarks/bench.py: loading and running the independent reference, and the
agreement of its outputs and events with the runtime's."""

from __future__ import annotations

import importlib
import math
import sys
import warnings

from bench_common import err_text, pc, REF_EVENT_TOL, REF_REL_TOL, REFERENCE_DIR

# ----------------------------------------------------------------------------------------------
# Section 3: agreement of the reference with the runtime
# ----------------------------------------------------------------------------------------------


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
