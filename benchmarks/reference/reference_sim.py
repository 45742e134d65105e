"""Independent reference simulation of the model in docs/MODEL.md.

Written "the way a user would write it without this project": its own SymPy Lagrangian derivation of
the 2-link arm (both link models), ``sympy.lambdify`` to NumPy, ``scipy.integrate.solve_ivp`` with
terminal events per mode and the mode switching in a Python loop.  It deliberately does NOT import
``vangogh_codegen``: it is the independent check of it.

Conventions (docs/MODEL.md): everything SI; state ``y`` has the 18 entries of MODEL.md section 2,
the parameter vector ``P`` the 60 entries in MODEL.md order (see ``P_NAMES``); modes
0 approach, 1 spring, 2 snubber, 3 hard.

Hard-point drift: in the hard mode the constrained dynamics (3.15-3.17) are integrated with
Baumgarte stabilisation of the holonomic constraint,
``A ddq + Adot dq = -2 w A dq - w^2 (x(q) - x_hard)`` with ``w = BAUMGARTE_W``; in addition the state
is projected onto ``x(q) = x_hard``, ``A dq = 0`` (Newton on q, M-weighted projection on dq) at the
start and at the end of every hard-mode segment.  With rtol = 1e-10 the drift stays below ~1e-12 m
(``max_hard_drift_m`` in the result), and the Baumgarte terms change lambda by less than that.

The parameter layout, the SymPy derivation and the mode dynamics (``Model``) are in
``reference_model.py``; this file simulates (and re-exports their names).

Run ``python benchmarks/reference/reference_sim.py`` for the calibrated scenarios of
docs/CALIBRATION.md.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

if str(Path(__file__).resolve().parent) not in sys.path:  # reference_model.py, when loaded from elsewhere
    sys.path.insert(0, str(Path(__file__).resolve().parent))

from reference_model import (  # noqa: E402,F401 - the model's names, importable from here as before
    P_NAMES, IDX, Y_NAMES, YI, APPROACH, SPRING, SNUBBER, HARD, MODE_NAMES, VY_FLOOR, BAUMGARTE_W,
    BASELINE, build_P, P_dict, make_y0, arm_functions, _pid, Model,
)


# ----------------------------------------------------------------------------------------------
# Simulation loop
# ----------------------------------------------------------------------------------------------

def simulate_reference(P, y0, mode0=0, t_max=20.0, rtol=1e-10, atol=1e-12, link_model="centre_of_mass",
                       sample_dt=1e-3, method="DOP853", max_events=500, max_step=np.inf,
                       one_sided=None, zeno_count=20, def_in_hard=None):
    """Simulate the hybrid model of docs/MODEL.md.

    P: 56 SI entries (``build_P``); y0: 18-entry state (``make_y0``); mode0: 0..3.
    Returns a dict with the MODEL.md section 3 outputs (``total_time_s``, ``stroke_length_cm``,
    ``average_painting_speed_cm_s``, ``paint_area_cm2``, ``paint_consumption_cm2_per_mL``,
    ``paint_quality_mL_per_cm``, ``phi_cv``), ``reached_hard_point``, ``status`` ('dry', 't_max',
    'singular'; and 'zeno', which MODEL.md does not have: 20 mode switches within 1e-9 s, the run is
    stopped there), ``events`` [(t, from_mode, to_mode_or_status)], the dense series ``t``, ``y``
    (len(t) x 18), ``mode`` sampled every ``sample_dt`` plus the final state, ``obs`` (observables at
    those samples), ``energy`` (the balance W_tau = dKE + dPE_gravity + dPE_springs + E_damp + E_snub
    + E_fric + E_impact and its residual), ``first_contact_s``, ``max_hard_drift_m``, ``wall_s``.

    The hard point's kind is P's ``hard_held``: held (1) never leaves the hard mode and switches the
    deformation-rate PID off there; one-sided (0) leaves it when lambda < 0 and keeps the PID on
    (``def_in_hard``, the fix of docs/CALIBRATION.md 6.1: there dx = 0, so it keeps pressing; without
    it a run whose hard-point lambda crosses zero while def_on = 1 switches hard <-> snubber
    infinitely often at one instant, status 'zeno').  ``one_sided`` and ``def_in_hard`` override
    what P says (None: as P says), for the diagnoses of docs/CALIBRATION.md.
    """
    model = Model(P, link_model)
    if one_sided is not None:
        model.one_sided = one_sided
    if def_in_hard is not None:
        model.def_in_hard = def_in_hard
    p = model.p
    y = np.asarray(y0, dtype=float).copy()
    if y.shape != (18,):
        raise ValueError(f"y0 must have 18 entries, got shape {y.shape}")
    mode = int(mode0)
    t = 0.0
    if mode == HARD:
        y = model.project_hard(y)
    ev0 = model.evaluate(y, mode)
    E0 = dict(KE=ev0["KE"], PEg=ev0["PEg"], PEs=model.spring_pe(ev0["delta"], mode))
    events = []
    ts, ys, ms = [], [], []
    next_sample = 0.0
    status = None
    reached_hard = mode == HARD
    first_contact = 0.0 if mode != APPROACH else None
    hard_drift = 0.0
    t_wall = time.perf_counter()
    while status is None:
        guards = model.guards(mode)
        # a guard already at/over zero and still rising at the segment's start fires at once
        # (solve_ivp only sees sign changes after its first step)
        now = None
        ev = model.evaluate(y, mode, t)
        ddx = ev["J"][0] @ ev["dyn"][2:4] + model.arm_eval(*y[:4])[3][0] @ y[2:4]
        for k, (fn, target, sign) in enumerate(guards):
            g = fn(t, y)
            if sign == 0:
                if g > 0.0:
                    now = k
                    break
                continue
            if g < -1e-12:
                continue
            rate, acc = sign * ev["dx"], sign * ddx
            if g > 1e-12 or rate > 1e-9 or (abs(rate) <= 1e-9 and acc > 1e-6):
                now = k
                break
        if now is not None:
            target = guards[now][1]
            events.append((t, mode, target))
            if isinstance(target, str):
                status = target
                break
            zeno = sum(1 for e in events[-zeno_count:] if t - e[0] < 1e-9)
            if len(events) >= zeno_count and zeno >= zeno_count:
                status = "zeno"
                break
            if target == HARD:
                reached_hard = True
                dq_p, dE = model.impact(y)
                y[2:4] = dq_p
                y[YI["E_impact"]] += dE
                y = model.project_hard(y)
            if target == SPRING and first_contact is None:
                first_contact = t
                if model.p["ap_on"] > 0.5:  # the approach controller hands over (MODEL.md)
                    y = model.handover(t, y, y)
                    model.touched_at = t
            mode = target
            continue
        sol = solve_ivp(lambda tt, yy, m=mode: model.rhs(tt, yy, m), (t, t_max), y, method=method,
                        rtol=rtol, atol=atol,
                        events=[g for g, _, _ in guards], dense_output=True, max_step=max_step)
        if sol.status < 0:
            raise RuntimeError(f"solve_ivp failed in mode {MODE_NAMES[mode]} at t={sol.t[-1]}: {sol.message}")
        # which event (earliest) fired?
        fired = None
        for k, te in enumerate(sol.t_events):
            if len(te) and (fired is None or te[0] < fired[0]):
                fired = (te[0], k)
        t_end = sol.t[-1] if fired is None else fired[0]
        # dense samples of this segment
        while next_sample < t_end - 1e-14:
            ts.append(next_sample)
            ys.append(sol.sol(next_sample))
            ms.append(mode)
            next_sample = round(next_sample + sample_dt, 12)
        y_end = sol.y[:, -1] if fired is None else sol.y_events[fired[1]][0]
        if mode == HARD:
            hard_drift = max(hard_drift, float(np.max(np.abs(
                [model.evaluate(sol.sol(tt), HARD)["x"] - model.x_hard
                 for tt in np.linspace(sol.t[0], t_end, 50)]))))
            y_end = model.project_hard(y_end)
        t, y = float(t_end), np.array(y_end, dtype=float)
        if fired is None:
            status = "t_max"
            break
        target = guards[fired[1]][1]
        if isinstance(target, str):
            status = target
            events.append((t, mode, target))
            break
        events.append((t, mode, target))
        if len(events) >= zeno_count and all(t - e[0] < 1e-9 for e in events[-zeno_count:]):
            status = "zeno"
            break
        if len(events) > max_events:
            raise RuntimeError(f"more than {max_events} mode switches by t={t}: chattering contact?")
        if target == SPRING and mode == APPROACH and first_contact is None:
            first_contact = t
            if model.p["ap_on"] > 0.5:  # the approach controller hands over (MODEL.md)
                y = model.handover(t, y, y)
                model.touched_at = t
        if target == HARD:
            reached_hard = True
            dq_p, dE = model.impact(y)
            y[2:4] = dq_p
            y[YI["E_impact"]] += dE
            y = model.project_hard(y)
        mode = target
    ts.append(t)
    ys.append(y.copy())
    ms.append(mode)
    T = np.array(ts)
    Y = np.array(ys)
    Mo = np.array(ms)
    wall = time.perf_counter() - t_wall

    # energy balance
    evN = model.evaluate(y, mode)
    dKE = evN["KE"] - E0["KE"]
    dPEg = evN["PEg"] - E0["PEg"]
    dPEs = model.spring_pe(evN["delta"], mode) - E0["PEs"]
    W = y[YI["W_tau"]] - y0[YI["W_tau"]]
    diss = sum(y[YI[n]] - y0[YI[n]] for n in ("E_damp", "E_snub", "E_fric", "E_impact"))
    resid = W - (dKE + dPEg + dPEs + diss)
    scale = max(abs(W), abs(dKE), abs(dPEg), abs(dPEs), abs(diss), 1e-300)

    s_len = y[YI["s_len"]]
    area = y[YI["area"]]
    V_end = y[YI["V"]]
    V_max = p["V_max"]
    total_time = t
    res = dict(
        status=status,
        reached_hard_point=bool(reached_hard),
        events=events,
        t=T, y=Y, mode=Mo,
        total_time_s=total_time,
        stroke_length_cm=100.0 * s_len,
        average_painting_speed_cm_s=100.0 * s_len / total_time if total_time > 0 else 0.0,
        paint_area_cm2=1e4 * area,
        paint_consumption_cm2_per_mL=1e4 * area / (1e6 * V_max),
        paint_quality_mL_per_cm=(1e6 * (V_max - V_end)) / (100.0 * s_len) if s_len > 0 else float("nan"),
        first_contact_s=first_contact,
        energy=dict(W_tau=W, dKE=dKE, dPE_gravity=dPEg, dPE_springs=dPEs,
                    E_damp=y[YI["E_damp"]], E_snub=y[YI["E_snub"]], E_fric=y[YI["E_fric"]],
                    E_impact=y[YI["E_impact"]], residual=resid, relative_residual=resid / scale),
        max_hard_drift_m=hard_drift,
        wall_s=wall,
        nfev=model.nfev,
        model=model,
    )
    obs = observables(model, T, Y, Mo)
    res["obs"] = obs
    # coefficient of variation of the quality along the stroke (MODEL.md 3): paint deposited per 1 cm
    # stretch of painted length, from the sampled V and stroke length (last stretch kept if >= 0.5 cm)
    c = Mo != APPROACH
    if c.sum() > 2:
        sv, vv = Y[c, YI["s_len"]], Y[c, YI["V"]]
        # the stroke starts at first contact with a full brush (s = 0, V = V_max), between two samples
        sv, vv = np.concatenate([[0.0], sv]), np.concatenate([[V_max], vv])
        grid = np.arange(sv[0], sv[-1] + 1e-15, 0.01)
        if sv[-1] - grid[-1] >= 0.005:
            grid = np.append(grid, sv[-1])
        if grid.size >= 3:
            V_at = np.interp(grid, sv, vv)  # s_len is non-decreasing along the stroke
            q = -np.diff(V_at) / np.diff(grid)
            res["phi_cv"] = float(q.std() / q.mean()) if q.mean() > 0 else float("nan")
    return res


def observables(model, T, Y, Mo):
    keys = ("x", "y", "dx", "dy", "delta", "F_spring", "F_snubber", "F_brush", "F_friction", "lam",
            "sigma", "beta", "z", "s_w", "Vdot", "phi", "rate_d", "vy_d", "u_def", "u_spd", "u_q",
            "F_tip_x", "F_tip_y", "KE", "PEg")
    o = {k: np.empty(len(T)) for k in keys}
    o["tau1"] = np.empty(len(T))
    o["tau2"] = np.empty(len(T))
    for i in range(len(T)):
        ev = model.evaluate(Y[i], int(Mo[i]), T[i])
        for k in keys:
            o[k][i] = ev[k]
        o["tau1"][i], o["tau2"][i] = ev["tau_total"]
    return o


# ----------------------------------------------------------------------------------------------
# Presets (docs/CALIBRATION.md) and checks
# ----------------------------------------------------------------------------------------------

Q_S1 = (-90.0, 15.0)
Q_S2 = (-75.0, 30.0)

# Controller settings of the controlled presets (SI).  Thesis units: def_rate 20 mm/s, spd_vy 6 cm/s,
# spd_kp 50 1/s, q_phi 0.5 mL/cm, q_kp 100 (cm/s)/(mL/cm) = 1e4 (m/s)/(m^3/m).
DEF_ON = dict(def_on=1.0, def_rate=0.020, tau1=4.0, tau2=1.5)  # the controlled runs' own torques
SPD_ON = dict(spd_on=1.0, spd_vy=0.06)
Q_ON = dict(q_on=1.0, q_phi=5.0e-5)

# name: (initial joint angles in degrees, SI overrides of BASELINE, simulate_reference options)
# The controlled presets hold the hard point (P's hard_held = 1): the deformation PID is off there.
# FIX = the one-sided kind's fix (deformation PID also active in the hard mode), see CALIBRATION.md 6.1.
FIX = dict(def_in_hard=True)
ONE = dict(hard_held=0.0)
PRESETS = {
    "s1": (Q_S1, {}, {}),
    "s2": (Q_S2, {}, {}),
    # the one-sided hard point with the first calibration's torques (docs/CALIBRATION.md 2)
    "s2-one-sided": (Q_S2, dict(hard_held=0.0, tau1=4.33, tau2=1.50), {}),
    # the thesis's own robot input (5.1.1), for the diagnosis in CALIBRATION.md
    "s1-thesis-torques": (Q_S1, dict(tau1=3.0, tau2=2.6), {}),
    "s2-thesis-torques": (Q_S2, dict(tau1=3.0, tau2=2.6), {}),
    "s2-k2-0.6": (Q_S2, dict(k2=60.0), {}),
    "s2-k1-0.5": (Q_S2, dict(k1=50.0), {}),
    "s3-eta-0.3": (Q_S2, dict(eta=0.3e-3), {}),
    "s3-eta-0.4": (Q_S2, dict(eta=0.4e-3), {}),
    "s4-deformation-control": (Q_S2, dict(DEF_ON), {}),
    "s5-speed-control": (Q_S2, dict(DEF_ON, **SPD_ON), {}),
    "s5-eta-0.3": (Q_S2, dict(DEF_ON, **SPD_ON, eta=0.3e-3), {}),
    "s5-eta-0.4": (Q_S2, dict(DEF_ON, **SPD_ON, eta=0.4e-3), {}),
    "s6-quality-control": (Q_S2, dict(DEF_ON, **SPD_ON, **Q_ON), {}),
    # the controlled presets on a one-sided hard point, pressing there (FIX), and without (zeno)
    "s6-one-sided": (Q_S2, dict(DEF_ON, **SPD_ON, **Q_ON, **ONE), FIX),
    "s4-spec": (Q_S2, dict(DEF_ON, **ONE), dict(def_in_hard=False)),
    "s5-spec": (Q_S2, dict(DEF_ON, **SPD_ON, **ONE), dict(def_in_hard=False)),
    "s6-spec": (Q_S2, dict(DEF_ON, **SPD_ON, **Q_ON, **ONE), dict(def_in_hard=False)),
}


def preset_P(name, **extra):
    q0, over, opts = PRESETS[name]
    over = dict(over)
    over.update(extra)
    P = build_P(**over)
    return P, make_y0(q0, P=P), dict(opts)


def run_preset(name, t_max=20.0, sample_dt=1e-3, **extra):
    P, y0, opts = preset_P(name, **extra)
    return simulate_reference(P, y0, t_max=t_max, sample_dt=sample_dt, **opts)


def metrics(res) -> dict:
    """Checks of docs/CALIBRATION.md on one result (time windows and tolerances named in the keys)."""
    p = res["model"].p
    T, M, o = res["t"], res["mode"], res["obs"]
    out = {}
    tc = res["first_contact_s"]
    hard = [t for t, a, b in res["events"] if b == HARD]
    th = hard[0] if hard else None
    out["t_contact_s"] = tc
    out["t_hard_s"] = th
    pre = T <= (tc if tc is not None else T[-1])
    out["peak_approach_speed_m_s"] = float(np.max(np.hypot(o["dx"][pre], o["dy"][pre])))
    contact = M != APPROACH
    if tc is None:
        return out
    # deformation rate: from the first time after contact it is within 5 % until the hard point
    if p["def_on"] > 0.5 and th is not None:
        w = (T > tc) & (T < th) & np.isin(M, (SPRING, SNUBBER))
        rel = np.abs(o["dx"][w] - o["rate_d"][w]) / np.abs(o["rate_d"][w])
        bad = T[w][rel > 0.05]
        t_in = float(bad.max()) if len(bad) else tc
        out["def_settle_after_contact_s"] = t_in - tc  # |err| <= 5 % from here until the hard point
        ww = T[w] >= tc + 0.1
        out["def_rate_max_rel_err_contact+0.1s_to_hard"] = float(rel[ww].max()) if ww.any() else float("nan")
    if p["spd_on"] > 0.5:
        if th is not None:
            w = contact & (T >= th + 0.5)
            rel = np.abs(o["dy"][w] - o["vy_d"][w]) / o["vy_d"][w]
            out["vy_max_rel_err_hard+0.5s_to_dry"] = float(rel.max())
            w = contact & (T >= tc + 0.5) & (T < th)
            if w.any():
                rel = np.abs(o["dy"][w] - o["vy_d"][w]) / o["vy_d"][w]
                out["vy_max_rel_err_contact+0.5s_to_hard"] = float(rel.max())
        w = contact & (T >= tc + 0.5)
        rel = np.abs(o["dy"][w] - o["vy_d"][w]) / o["vy_d"][w]
        out["vy_max_rel_err_contact+0.5s_to_dry"] = float(rel.max())
    # quality along the stroke (weights = stroke length of each sample)
    dt = np.gradient(T)
    wts = np.where(contact, np.abs(o["dy"]) * dt, 0.0)
    i0 = np.searchsorted(T, tc + 0.3)
    if i0 < len(T):
        out["phi_initial_mL_cm(contact+0.3s)"] = 1e4 * float(o["phi"][i0])
        out["phi_final_mL_cm"] = 1e4 * float(o["phi"][-1])
        out["phi_loss"] = 1.0 - float(o["phi"][-1] / o["phi"][i0])
    if p["q_on"] > 0.5:
        inside = np.abs(o["phi"] / p["q_phi"] - 1.0) <= 0.05
        out["phi_within_5pct_stroke_fraction"] = float(np.sum(wts[inside]) / np.sum(wts))
    if th is not None:
        ia = np.searchsorted(T, th + 0.1)
        out["vy_at_hard+0.1s_cm_s"] = 100 * float(o["dy"][min(ia, len(T) - 1)])
    out["vy_at_dry_cm_s"] = 100 * float(o["dy"][-1])
    if "phi_cv" in res:
        out["phi_cv"] = res["phi_cv"]
        w = np.where(T >= tc + 0.3, wts, 0.0)
        if w.sum() > 0:
            m = np.sum(w * o["phi"]) / w.sum()
            out["phi_cv_from_contact+0.3s"] = math.sqrt(np.sum(w * (o["phi"] - m) ** 2) / w.sum()) / m
    out["max_hard_drift_m"] = res["max_hard_drift_m"]
    return out


def summary(res):
    keys = ("total_time_s", "stroke_length_cm", "average_painting_speed_cm_s", "paint_area_cm2",
            "paint_consumption_cm2_per_mL", "paint_quality_mL_per_cm")
    s = {k: round(float(res[k]), 4) for k in keys}
    s.update(status=res["status"], reached_hard_point=res["reached_hard_point"],
             rel_energy_residual=float(f"{res['energy']['relative_residual']:.2e}"),
             wall_s=round(res["wall_s"], 2))
    return s


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("presets", nargs="*", default=[n for n in PRESETS])
    ap.add_argument("--link-model", default="centre_of_mass", choices=("centre_of_mass", "point_mass"))
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="SI override of a P entry, e.g. --set k2=60")
    args = ap.parse_args(argv)
    extra = {}
    for kv in args.set:
        k, v = kv.split("=", 1)
        extra[k] = float(v)
    results = {}
    for name in args.presets:
        P, y0, opts = preset_P(name, **extra)
        res = simulate_reference(P, y0, t_max=20.0, sample_dt=1e-3, link_model=args.link_model, **opts)
        results[name] = res
        print(f"== {name}")
        print("   outputs:", summary(res))
        ev = res["events"]
        evs = [(round(t, 4), a, b) for t, a, b in ev[:8]]
        print(f"   events ({len(ev)}):", evs, "..." if len(ev) > 8 else "")
        print("   checks:", {k: _fmt(v) for k, v in metrics(res).items()})
        e = res["energy"]
        print("   energy [J]:", {k: f"{v:.6g}" for k, v in e.items()})
    sweeps = [("s2", "s3-eta-0.3", "s3-eta-0.4"), ("s5-speed-control", "s5-eta-0.3", "s5-eta-0.4")]
    for trio in sweeps:
        if all(n in results for n in trio):
            etas = [results[n]["model"].p["eta"] * 1e3 for n in trio]
            sl = [results[n]["stroke_length_cm"] for n in trio]
            prod = [a * b for a, b in zip(etas, sl)]
            print(f"== eta sweep {trio}: eta [mL/(mm s)] {etas}, stroke [cm] {[round(float(x), 2) for x in sl]}, "
                  f"stroke*eta {[round(float(x), 3) for x in prod]}, max/min {max(prod) / min(prod):.4f}")
    for line in targets(results):
        print(line)


def targets(R) -> list:
    """The calibration targets of docs/CALIBRATION.md, evaluated on the results that are present."""
    out = ["== targets"]

    def chk(name, ok, detail):
        out.append(f"   [{'PASS' if ok else 'FAIL'}] {name}: {detail}")

    m = {n: metrics(r) for n, r in R.items()}
    if "s1" in R and "s2" in R:
        a, b = m["s1"]["peak_approach_speed_m_s"], m["s2"]["peak_approach_speed_m_s"]
        chk("S1 approach faster than S2", a > b, f"peak tip speed before contact {a:.3f} vs {b:.3f} m/s")
    if "s2" in R:
        r = R["s2"]
        ok = r["reached_hard_point"] and r["status"] == "dry" and 10 <= r["stroke_length_cm"] < 100 \
            and r["total_time_s"] < 10
        chk("s2 reaches the hard point, paints tens of cm until dry in a few s", ok,
            f"hard={r['reached_hard_point']} status={r['status']} stroke={r['stroke_length_cm']:.2f} cm "
            f"time={r['total_time_s']:.3f} s")
    if "s2-k2-0.6" in R:
        r = R["s2-k2-0.6"]
        chk("k2 = 0.6 N/cm does not reach the hard point", not r["reached_hard_point"],
            f"hard={r['reached_hard_point']}")
    if all(n in R for n in ("s2", "s3-eta-0.3", "s3-eta-0.4")):
        sl = [R[n]["stroke_length_cm"] for n in ("s2", "s3-eta-0.3", "s3-eta-0.4")]
        chk("open loop: stroke falls as eta rises", sl[0] > sl[1] > sl[2], f"{[round(float(x), 2) for x in sl]} cm")
    if "s4-deformation-control" in R:
        mm = m["s4-deformation-control"]
        e = mm.get("def_rate_max_rel_err_contact+0.1s_to_hard", float("nan"))
        chk("s4: deformation rate within 5 % from contact + 0.1 s to the hard point",
            e <= 0.05 and R["s4-deformation-control"]["status"] == "dry",
            f"max rel err {100 * e:.2f} %, within 5 % from {1e3 * mm.get('def_settle_after_contact_s', float('nan')):.0f} ms "
            f"after contact; status {R['s4-deformation-control']['status']}")
    if "s5-speed-control" in R:
        mm = m["s5-speed-control"]
        e = mm.get("vy_max_rel_err_hard+0.5s_to_dry", float("nan"))
        chk("s5: v_y within 2 % of 6 cm/s from 0.5 s after the start of sliding (hard point) until dry",
            e <= 0.02, f"max rel err {100 * e:.2f} % (from contact + 0.5 s, impact at the hard point included: "
            f"{100 * mm.get('vy_max_rel_err_contact+0.5s_to_dry', float('nan')):.1f} %)")
    if "s6-quality-control" in R:
        mm = m["s6-quality-control"]
        f = mm.get("phi_within_5pct_stroke_fraction", 0.0)
        chk("s6: phi within 5 % of 0.5 mL/cm over >= 90 % of the stroke", f >= 0.9, f"{100 * f:.1f} % of the stroke")
        if "s5-speed-control" in R:
            loss = m["s5-speed-control"]["phi_loss"]
            chk("s5 (no quality control) loses >= 40 % of its initial quality", loss >= 0.4,
                f"phi {m['s5-speed-control']['phi_initial_mL_cm(contact+0.3s)']:.3f} -> "
                f"{m['s5-speed-control']['phi_final_mL_cm']:.3f} mL/cm, loss {100 * loss:.1f} %")
            a, b = R["s5-speed-control"], R["s6-quality-control"]
            chk("quality control shortens the stroke and lowers the average painting speed",
                b["stroke_length_cm"] < a["stroke_length_cm"] and
                b["average_painting_speed_cm_s"] < a["average_painting_speed_cm_s"],
                f"stroke {a['stroke_length_cm']:.2f} -> {b['stroke_length_cm']:.2f} cm, "
                f"speed {a['average_painting_speed_cm_s']:.2f} -> {b['average_painting_speed_cm_s']:.2f} cm/s")
        v0, v1 = mm.get("vy_at_hard+0.1s_cm_s", float("nan")), mm["vy_at_dry_cm_s"]
        chk("s6: painting speed falls from about 6 to about 3 cm/s", 5 <= v0 <= 7 and 2.3 <= v1 <= 3.5,
            f"{v0:.2f} -> {v1:.2f} cm/s")
    trio = ("s5-speed-control", "s5-eta-0.3", "s5-eta-0.4")
    if all(n in R for n in trio):
        prod = [R[n]["stroke_length_cm"] * R[n]["model"].p["eta"] * 1e3 for n in trio]
        chk("speed controlled: stroke * eta constant within 10 %", max(prod) / min(prod) <= 1.10,
            f"{[round(float(x), 3) for x in prod]} cm mL/(mm s), max/min {max(prod) / min(prod):.4f}")
    worst = max(abs(r["energy"]["relative_residual"]) for r in R.values())
    chk("energy balance, all runs", worst < 1e-6, f"max |relative residual| {worst:.2e}")
    for n in ("s4-spec", "s5-spec", "s6-spec"):
        if n in R:
            out.append(f"   [info] {n} (MODEL.md as written): status {R[n]['status']} at t = "
                       f"{R[n]['total_time_s']:.4f} s, {len(R[n]['events'])} events")
    return out


if __name__ == "__main__":
    main()
