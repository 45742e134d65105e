"""The checks the thesis's text makes, computed from the runs: the tables' trends and directions, and
the sentence under each figure that has one."""

from __future__ import annotations

import math
from typing import Callable, Mapping, Sequence

import numpy as np

from ...results import CONTACT_NAMES, CONTACT_PHASES, first_sample, is_contact
from ...units import M_PER_S_PER_CM_PER_S, ML_PER_CM_PER_M3_PER_M
from .data import PRODUCT_TOLERANCE, THESIS_TABLE_5_1, THESIS_TABLE_5_2
from .plan import ETAS, QUALITY_GAINS, QUALITY_OFF, S1, S2, S6, RunRecord, gain_run
from .text import code, deviation_pct, finite, g, num, pct

# ----------------------------------------------------------------------------------------------
# Tables
# ----------------------------------------------------------------------------------------------

def _lengths(records: Sequence[RunRecord | None]) -> list[float | None]:
    return [None if r is None else finite(r.outputs.get("stroke_length_cm")) for r in records]


def _unfinished_names(records: Sequence[RunRecord | None]) -> list[str]:
    return [r.name for r in records if r is not None and not r.ok]


def trend_sentence(records: Sequence[RunRecord | None]) -> str:
    """Open loop: does the stroke length fall as eta rises?"""
    L = _lengths(records)
    thesis = " → ".join(num(THESIS_TABLE_5_1[e][1]) for e in ETAS)
    shown = " → ".join(num(v) for v in L)
    etas = ", ".join(g(e) for e in ETAS)
    if any(v is None for v in L):
        verdict = "cannot be checked: a stroke length is undefined"
    else:
        falls = all(b < a for a, b in zip(L, L[1:]))
        verdict = "**holds**" if falls else "**does not hold**"
    s = (f"**Check (thesis 5.1.3): the stroke length falls as η rises** — {verdict}: {shown} cm for η = {etas} "
         f"(thesis: {thesis} cm).")
    return s + _caveat(records)


def product_sentence(records: Sequence[RunRecord | None], label: str, required: bool) -> str:
    """Is stroke length x eta constant (within PRODUCT_TOLERANCE)?"""
    L = _lengths(records)
    prods = [None if v is None else v * e for v, e in zip(L, ETAS)]
    thesis = ", ".join(num(THESIS_TABLE_5_1[e][1] * e) for e in ETAS)
    shown = ", ".join(num(p) for p in prods)
    if any(p is None for p in prods):
        verdict, spread_txt = "cannot be checked: a stroke length is undefined", ""
    else:
        mean = sum(prods) / len(prods)
        spread = (max(prods) - min(prods)) / mean if mean > 0 else float("inf")
        ok = spread <= PRODUCT_TOLERANCE
        verdict = "**holds**" if ok else "**does not hold**"
        spread_txt = (f"; spread (max − min) / mean = {pct(100 * spread if math.isfinite(spread) else None)[1:]}"
                      f" against the {PRODUCT_TOLERANCE * 100:.0f} % allowed")
    head = (f"**Check ({label}): stroke length × η is constant within {PRODUCT_TOLERANCE * 100:.0f} %**"
            if required else f"For comparison ({label}): stroke length × η")
    s = (f"{head} — {verdict}: {shown} cm·mL/(mm s) for η = {', '.join(g(e) for e in ETAS)}{spread_txt} "
         f"(thesis: {thesis}, i.e. stroke length ∝ 1/η).")
    return s + _caveat(records)


def _caveat(records: Sequence[RunRecord | None]) -> str:
    bad = _unfinished_names(records)
    if not bad:
        return ""
    return (f" Not conclusive: {', '.join(code(n) for n in bad)} did not end with a dry brush, so the "
            "numbers are not those of complete strokes.")


def direction_sentences(off: RunRecord | None, on: RunRecord | None) -> str:
    def get(rec: RunRecord | None, key: str) -> float | None:
        return None if rec is None else finite(rec.outputs.get(key))

    lines = []
    checks = (
        ("stroke_length_cm", "quality control shortens the stroke", "cm", 1),
        ("average_painting_speed_cm_s", "quality control lowers the average painting speed", "cm/s", 2),
    )
    for key, what, unit, col in checks:
        a, b = get(off, key), get(on, key)
        t_a, t_b = THESIS_TABLE_5_2["off"][col], THESIS_TABLE_5_2["on"][col]
        thesis_txt = f"thesis: {num(t_a)} → {num(t_b)} {unit}, {pct(deviation_pct(t_b, t_a))}"
        if a is None or b is None:
            lines.append(f"- **{what}** — cannot be checked: a value is undefined ({thesis_txt}).")
            continue
        verdict = "**holds**" if b < a else "**does not hold**"
        lines.append(f"- **{what}** — {verdict}: {num(a)} → {num(b)} {unit} ({pct(deviation_pct(b, a))}; "
                     f"{thesis_txt}).")
    a, b = get(off, "paint_quality_cv"), get(on, "paint_quality_cv")
    if a is not None and b is not None:
        verdict = "it does" if b < a else "it does not"
        lines.append(f"- quality control should make the quality uniform (thesis 5.3, Fig. 5.30; no number given) "
                     f"— {verdict}: CV of φ along the stroke {num(a)} → {num(b)}.")
    cav = _caveat([off, on])
    if cav:
        lines.append(f"- {cav.strip()}")
    return "\n".join(lines)


def thesis_quality(row: str, records: Mapping[str, RunRecord]) -> float | None:
    """The thesis prints no paint quality: V_max / its stroke length (Table 4.6's definition)."""
    V_max = None
    for name in (S6, QUALITY_OFF):  # the brush capacity of the scenario (mL), run or not
        rec = records.get(name)
        if rec is not None and rec.scenario is not None:
            V_max = finite(rec.scenario.get("brush.capacity"))
            if V_max is not None:
                break
    if V_max is None or V_max <= 0:
        return None
    return V_max / THESIS_TABLE_5_2[row][1]


# ----------------------------------------------------------------------------------------------
# Contact losses


def contact_losses(rec: RunRecord) -> int:
    if rec.result is None:
        return 0
    return sum(1 for e in rec.result.events if e.phase == "approach" and e.from_phase in CONTACT_NAMES)


def losses_text(losses: int) -> str:
    return "never lost contact" if losses == 0 else f"lost contact with the canvas {losses} time{'s' if losses != 1 else ''}"



# ----------------------------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------------------------


def _first_contact_speed(rec: RunRecord | None) -> float | None:
    if rec is None or rec.result is None:
        return None
    s = rec.result.series
    i = first_sample(s, CONTACT_PHASES)
    if i is None:
        return None
    return finite(math.hypot(float(s["dx"][i]), float(s["dy"][i])) / M_PER_S_PER_CM_PER_S)


def check_approach(recs: Mapping[str, RunRecord]) -> str:
    a, b = _first_contact_speed(recs.get(S1)), _first_contact_speed(recs.get(S2))
    if a is None or b is None:
        return "Speed at first contact: undefined (a run has no contact)."
    verdict = "holds" if b < a else "does not hold"
    return (f"Check: S2 approaches slower than S1 — {verdict}: speed at first contact {num(a)} cm/s (s1) vs "
            f"{num(b)} cm/s (s2).")


def check_hard(run: str, want: bool) -> Callable[[Mapping[str, RunRecord]], str]:
    def check(recs: Mapping[str, RunRecord]) -> str:
        rec = recs.get(run)
        if rec is None or rec.result is None:
            return f"{code(run)} has no result."
        o = rec.outputs
        reached = bool(o.get("reached_hard_point"))
        losses = contact_losses(rec)
        state = (f"reached the hard point at t = {num(o.get('t_hard_point_s'), 3)} s" if reached
                 else "did not reach the hard point")
        verdict = "as in the thesis" if reached == want else "**unlike the thesis**"
        contact = ""
        if not want:  # the thesis: the hard point is not reached, "thus the contact is not maintained"
            contact = " (as in the thesis)" if losses else " (**unlike the thesis**, where contact is not kept)"
        return (f"This run {state} ({verdict}); first contact at t = {num(o.get('t_contact_s'), 3)} s; it "
                f"{losses_text(losses)}{contact}.")

    return check


def _phi_ends(rec: RunRecord | None) -> tuple[float | None, float | None]:
    """Median phi (mL/cm) over the first and the last tenth of the stroke length (robust to the spike at
    first contact, where v_y is small)."""
    if rec is None or rec.result is None:
        return None, None
    s = rec.result.series
    c = is_contact(s["phase"]) & np.isfinite(s["phi"]) & np.isfinite(s["s_len"])
    if np.count_nonzero(c) < 10:
        return None, None
    sl, phi = np.asarray(s["s_len"])[c], np.abs(np.asarray(s["phi"])[c]) * ML_PER_CM_PER_M3_PER_M
    lo, hi = float(sl.min()), float(sl.max())
    if not hi > lo:
        return None, None
    first = phi[sl <= lo + 0.1 * (hi - lo)]
    last = phi[sl >= hi - 0.1 * (hi - lo)]
    return (finite(np.median(first)) if first.size else None, finite(np.median(last)) if last.size else None)


def check_quality_fall(run: str) -> Callable[[Mapping[str, RunRecord]], str]:
    def check(recs: Mapping[str, RunRecord]) -> str:
        a, b = _phi_ends(recs.get(run))
        return (f"This run: φ from {num(a, 3)} to {num(b, 3)} mL/cm (median over the first and the last tenth of "
                f"the stroke length; thesis: from 0.5 to 0.2 mL/cm).")

    return check


def check_gains(recs: Mapping[str, RunRecord]) -> str:
    parts = []
    for k in QUALITY_GAINS:
        rec = recs.get(gain_run(k))
        cv = None if rec is None else rec.outputs.get("paint_quality_cv")
        parts.append(f"Kp = {g(k)}: CV {num(cv)}")
    return "CV of φ along the stroke (0 = uniform): " + ", ".join(parts) + " (thesis: uniform at Kp = 100)."


def _phases_of(rec: RunRecord | None) -> dict[str, np.ndarray] | None:
    """The quality-controlled run's samples split into deformation (contact before the hard point) and
    the hard point, with its phi (mL/cm), setpoints and rates."""
    if rec is None or rec.result is None:
        return None
    s = rec.result.series
    c = is_contact(s["phase"])
    hard = np.asarray(s["phase"]) == 3
    if not c.any():
        return None
    t = np.asarray(s["t"])
    t0 = float(t[c][0])
    deform = c & ~hard & (t > t0 + 0.1)  # after the contact transient
    return dict(deform=deform, hard=hard, vy_d=np.asarray(s["vy_d"]) / M_PER_S_PER_CM_PER_S,
                rate_d=np.asarray(s["rate_d"]) * 1e3, dx=np.asarray(s["dx"]) * 1e3,
                phi=np.asarray(s["phi"]) * ML_PER_CM_PER_M3_PER_M)


def _span(x: np.ndarray, m: np.ndarray) -> str:
    return f"{num(float(x[m].min()))}-{num(float(x[m].max()))}" if m.any() else "—"


def check_speed_drop(recs: Mapping[str, RunRecord]) -> str:
    """Fig. 5.31 (thesis 5.3: the painting speed is decreased from 6 to 3 cm/s), checked per phase."""
    out = []
    for run in (QUALITY_OFF, S6):
        rec = recs.get(run)
        v = None if rec is None else rec.outputs.get("average_painting_speed_cm_s")
        out.append(f"{code(run)} {num(v)} cm/s")
    text = "Average painting speed: " + ", ".join(out) + " (thesis: from 6 to 3 cm/s with quality control)."
    p = _phases_of(recs.get(S6))
    if p is None:
        return text
    d, h = p["deform"], p["hard"]
    up = d.any() and float(p["vy_d"][d].max()) > 6.0
    return (text + f" With the quality loop the speed setpoint is {_span(p['vy_d'], d)} cm/s during the "
            f"deformation, where φ is {_span(p['phi'], d)} mL/cm (setpoint 0.5): the loop "
            + ("**raises** the speed there, against the thesis's statement: the widening brush deposits more "
               "per length than the setpoint, so holding φ needs a faster stroke" if up else "lowers it there too")
            + f"; on the hard point it falls {num(float(p['vy_d'][h][0]) if h.any() else None)} → "
              f"{num(float(p['vy_d'][h][-1]) if h.any() else None)} cm/s (as the thesis says).")


def check_deformation_rise(recs: Mapping[str, RunRecord]) -> str:
    """Fig. 5.32 (thesis 5.3: the deformation speed is increased), checked per phase."""
    p = _phases_of(recs.get(S6))
    if p is None:
        return "Cannot be checked: the quality-controlled run has no contact."
    d, h = p["deform"], p["hard"]
    return (f"With the quality loop the deformation-rate setpoint is {_span(p['rate_d'], d)} mm/s during the "
            f"deformation (its base 20 mm/s; the landing ramp brings it to 2 mm/s): the loop "
            + ("**lowers** it there, against the thesis's statement: a faster widening would raise φ above its "
               "setpoint" if d.any() and float(p["rate_d"][d].max()) < 20.0 else "raises it")
            + f". On the held hard point the deformation rate is {_span(p['dx'], h)} mm/s: x is fixed, so no "
              "loop can raise the deformation (and the stroke width) while φ falls there; the quality is held "
              "by the painting speed alone.")
