"""The deviation analysis: one comparison per table cell (:class:`Entry`), the known causes of a
deviation, and the paragraph that explains each large one from the numbers of the run."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Mapping, Sequence

from ...results import OUTPUT_COLUMN
from .checks import contact_losses, losses_text
from .data import DEVIATION_LIMIT_PCT
from .plan import THESIS_NO_HARD_POINT, RunRecord
from .text import deviation_pct, finite, num, pct, unit_text


@dataclass(frozen=True)
class Cause:
    id: str
    short: str  # the link text in the deviation paragraphs
    title: str
    text: str


def known_causes() -> dict[str, Cause]:
    """The list of known causes the deviation paragraphs draw from (id -> cause)."""
    causes = [
        Cause("unfinished", "unfinished run", "The run did not end with a dry brush",
              "The run stopped before the brush was dry (status t_max or singular, or it could not run): total "
              "time is the end time, and stroke length, area and consumption count only what was painted until "
              "then."),
        Cause("calibration", "unstated choices", "The thesis's unstated choices (calibrated presets and controller gains)",
              "The thesis does not state several values its runs depend on: where the canvas is, whether the "
              "constant torques press the hard brush to its hard point (docs/CALIBRATION.md 1), the controllers' "
              "setpoints, integral/derivative gains, saturations and filter (it gives only Kp = 50 and Kp = 100). "
              "The presets fix them as this project's choices (docs/CALIBRATION.md records how they were chosen); "
              "any other choice moves every output."),
        Cause("typos", "equation typos", "Typos in the thesis's equations",
              "The centre-of-mass arm equations of the thesis carry typos (docs/MODEL.md 1: the missing '+' in "
              "M11, θ2 instead of its rate in D11, the missing /2 in g2); the project uses a fresh Lagrangian "
              "derivation. If the thesis's Simulink model ran the printed equations, its arm approached and slid "
              "differently, which changes times and speeds."),
        Cause("units", "unit readings", "Unit readings of the thesis's coefficients",
              "The thesis gives its brush, friction and paint coefficients without consistent units; the project "
              "reads k1, k2 in N/cm, b2, α, μ in N s/cm, η in mL/(mm s) and φ in mL/cm (docs/MODEL.md, Units). The "
              "deposition rate V̇ = s_w η β, hence the time to a dry brush and the paint per length, scale "
              "directly with the η reading; the friction force with the α, μ reading."),
        Cause("unilateral", "hard point not reached", "The hard point not reached, or contact lost",
              "The hard point is held once reached, as in the thesis's model (5.1.1-5.1.2), but a run that never "
              "reaches it, or bounces off the canvas (contact is lost when the deformation becomes negative), "
              "paints in intervals and with a narrower, varying width (docs/MODEL.md 2). The section "
              "\"Deviations measured\" gives every entry's value with the hard point one-sided instead."),
        Cause("stroke_length", "stroke-length measure", "Stroke length measured by integrated |v_y| from first contact",
              "The project measures the stroke length as the integral of |v_y| over every contact mode from the "
              "first contact (MODEL.md 2, 3), so sliding before the hard point and back-and-forth motion count; "
              "the thesis says only 'from when the contact is made till the brush tip is dry'. Paint area "
              "(integral of s_w |v_y|) and consumption (area / V_max) inherit this reading."),
        Cause("derived", "derived thesis value", "Derived from the thesis's other numbers",
              "The thesis's Table 5.2 prints no paint quality; the value in the thesis column is its definition "
              "(Table 4.6: paint amount per stroke length) applied to the thesis's own numbers, V_max / stroke "
              "length, so it deviates exactly as the stroke length does, inverted."),
    ]
    return {c.id: c for c in causes}


#: Per output: what it depends on (one sentence) and the causes to cite, most likely first.
OUTPUT_CAUSES: dict[str, tuple[str, tuple[str, ...]]] = {
    "total_time_s": ("Total time runs from the start to the dry brush: approach time plus the time the "
                     "deposition rate needs to empty the brush.", ("calibration", "units", "typos", "unilateral")),
    "stroke_length_cm": ("Stroke length is how far the brush slides in contact before it is dry: the contact "
                         "time times the painting speed.", ("stroke_length", "calibration", "unilateral", "units")),
    "average_painting_speed_cm_s": ("Average painting speed is stroke length / total time, so it follows those "
                                    "two entries.", ("calibration", "typos", "stroke_length")),
    "paint_area_cm2": ("Paint area is the stroke width integrated along the stroke, so it follows the stroke "
                       "length and the deformation (width) reached.", ("stroke_length", "unilateral", "calibration")),
    "paint_consumption_cm2_per_mL": ("Paint consumption is paint area / V_max, so it follows the paint area.",
                                     ("stroke_length", "unilateral", "calibration")),
    "paint_quality_mL_per_cm": ("Paint quality is the paint used per stroke length, so it follows the stroke "
                                "length inversely.", ("derived", "units", "calibration", "stroke_length")),
    "paint_quality_cv": ("The thesis gives no CV.", ()),
}
#: Which other entries of the same row an output follows (their deviations are quoted).
FOLLOWS: dict[str, tuple[str, ...]] = {
    "average_painting_speed_cm_s": ("stroke_length_cm", "total_time_s"),
    "paint_area_cm2": ("stroke_length_cm",),
    "paint_consumption_cm2_per_mL": ("paint_area_cm2",),
    "paint_quality_mL_per_cm": ("stroke_length_cm",),
}


@dataclass
class Entry:
    """One cell comparison: a table row (a run) and an output (its label, unit and digits from
    ``results.OUTPUT_COLUMNS``)."""

    table: str  # "Table 5.1 (open loop)" ...
    row: str  # "η = 0.2", "control (-)"
    record: RunRecord | None
    key: str
    thesis: float | None
    thesis_note: str = ""  # e.g. "derived"
    row_id: str = ""  # for the anchor (rows like "control (−)" / "control (+)" slug alike)

    @property
    def project(self) -> float | None:
        return None if self.record is None else finite(self.record.outputs.get(self.key))

    @property
    def deviation(self) -> float | None:
        return deviation_pct(self.project, self.thesis)

    @property
    def label(self) -> str:
        return OUTPUT_COLUMN[self.key].label

    @property
    def unit(self) -> str:
        return unit_text(OUTPUT_COLUMN[self.key].unit)

    @property
    def digits(self) -> int:
        return OUTPUT_COLUMN[self.key].digits or 0

    @property
    def anchor(self) -> str:
        base = f"dev-{self.table}-{self.row_id or self.row}-{self.key}"
        return re.sub(r"[^a-z0-9]+", "-", base.lower()).strip("-")

    @property
    def flagged(self) -> bool:
        d = self.deviation
        return d is not None and abs(d) > DEVIATION_LIMIT_PCT


def row_facts(rec: RunRecord | None) -> tuple[str, tuple[str, ...], tuple[str, ...]]:
    """One sentence on the run behind a table row, the causes its state implies (most likely first) and
    the causes it rules out."""
    if rec is None:
        return "The run is not in the plan.", ("unfinished",), ()
    if rec.result is None:
        return f"The run {rec.status_text()}.", ("unfinished",), ()
    facts, ids, ruled_out = [], [], []
    o = rec.outputs
    if rec.ok:
        facts.append(f"ended with a dry brush at {num(o.get('t_dry_s'), 2)} s")
    else:
        facts.append(rec.status_text())
        ids.append("unfinished")
    expects_hard = rec.spec.preset not in THESIS_NO_HARD_POINT
    reached = bool(o.get("reached_hard_point"))
    losses = contact_losses(rec)
    if reached:
        facts.append(f"reached the hard point at {num(o.get('t_hard_point_s'), 2)} s")
    elif expects_hard:
        facts.append("never reached the hard point (the thesis's run does)")
        ids.append("unilateral")
    facts.append(losses_text(losses))
    if reached and losses == 0:
        ruled_out.append("unilateral")
    return "The run " + ", ".join(facts[:-1]) + " and " + facts[-1] + ".", tuple(ids), tuple(ruled_out)


def deviation_paragraph(e: Entry, row_entries: Mapping[str, Entry], causes: Mapping[str, Cause],
                         row_ids: Sequence[str], ruled_out: Sequence[str] = (), measured: str = "") -> str:
    """The entry's paragraph; ``measured`` (the candidate causes' measured effects) replaces the list of
    causes, which is then named only as candidates."""
    p = e.project
    size = "larger" if (p or 0) > (e.thesis or 0) else "smaller"
    thesis_txt = num(e.thesis, e.digits) + (" (derived, see the table's note)" if e.thesis_note else "")
    parts = [f"<a id=\"{e.anchor}\"></a>**{e.label}**: project {num(p, e.digits)} {e.unit} vs thesis {thesis_txt} "
             f"{e.unit}, {pct(e.deviation)} ({size})."]
    why, out_ids = OUTPUT_CAUSES.get(e.key, ("", ()))
    if why:
        follows = [row_entries[k] for k in FOLLOWS.get(e.key, ()) if k in row_entries]
        if follows:
            why += " Here: " + ", ".join(f"{f.label} {pct(f.deviation)}" for f in follows) + "."
        parts.append(why)
    ids = list(row_ids)
    for i in out_ids:
        if (i == "derived" and not e.thesis_note) or i in ruled_out:
            continue
        if i not in ids:
            ids.append(i)
    if measured:
        parts.append(measured)
    elif ids:
        parts.append("Candidate causes (not measured for this entry): "
                     + ", ".join(f"[{causes[i].short}](#cause-{i})" for i in ids if i in causes) + ".")
    return " ".join(parts)
