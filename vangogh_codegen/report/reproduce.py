"""``reproduce(out_dir)``: simulate the thesis's chapter-5 runs and write a self-contained report.

What is written into ``out_dir``:

- ``REPORT.md``: header (what, the command, the version), Table 5.1 twice (open loop, and with the
  painting speed controlled), Table 5.2, each with the thesis's numbers beside the project's and the
  deviation in percent, the checks the thesis's text makes (trends, directions) stated with the
  numbers, the chapter-5 figure set captioned with the thesis figure each one regenerates, the stroke on
  canvas without and with quality control, a section "Deviations from the thesis" generated from the
  numbers, the outputs of every run and a note on every run that did not end with a dry brush;
- ``figures/*.png``; ``outputs.csv`` (one row per run, the keys of ``OUTPUT_KEYS``);
  ``runs/<name>/`` (each run's ``SimulationResult.write``).

Every number in the report except the thesis's (copied from its text into ``THESIS_TABLE_5_1`` and
``THESIS_TABLE_5_2``) is computed by the run that writes it; nothing is cached between runs. A run that
ends without a dry brush (``t_max``, ``singular``, ``error``) or cannot even be built is reported as
such and never stops the report; undefined values are written as "n/a" (never NaN).
"""

from __future__ import annotations

import csv
import datetime as _dt
import math
import platform
import re
import shutil
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from vangogh_codegen.units import M_PER_S_PER_CM_PER_S, ML_PER_CM_PER_M3_PER_M

from ..results import OUTPUT_KEYS
from ..results import CONTACT_NAMES, CONTACT_PHASES, SimulationResult, first_sample, is_contact

# ----------------------------------------------------------------------------------------------
# The thesis's numbers (copied from thesis.txt, chapter 5)
# ----------------------------------------------------------------------------------------------

#: Table 5.1 columns: (output key, label, unit).
TABLE_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("total_time_s", "total time", "s"),
    ("stroke_length_cm", "stroke length", "cm"),
    ("average_painting_speed_cm_s", "average paint speed", "cm/s"),
    ("paint_area_cm2", "paint area", "cm²"),
    ("paint_consumption_cm2_per_mL", "paint consumption", "cm²/mL"),
)
#: Table 5.2 adds these (the thesis prints neither; see ``_thesis_quality``).
QUALITY_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("paint_quality_mL_per_cm", "paint quality", "mL/cm"),
    ("paint_quality_cv", "paint quality CV", "–"),
)
_DIGITS = {"paint_quality_mL_per_cm": 3, "paint_quality_cv": 2}

#: Table 5.1 (thesis 5.1.3): eta -> (total time, stroke length, average paint speed, area, consumption).
THESIS_TABLE_5_1: dict[float, tuple[float, ...]] = {
    0.2: (5.98, 25.00, 4.17, 52.00, 4.06),
    0.3: (4.68, 16.67, 3.55, 34.66, 2.70),
    0.4: (3.75, 12.50, 3.33, 26.00, 2.03),
}
#: Table 5.2 (thesis 5.3): quality control off ("control (-)") / on ("control (+)").
THESIS_TABLE_5_2: dict[str, tuple[float, ...]] = {
    "off": (5.98, 34.42, 5.75, 71.61, 5.59),
    "on": (5.86, 25.23, 4.29, 52.48, 4.10),
}
#: Deviations larger than this (percent) get a paragraph in "Deviations from the thesis".
DEVIATION_LIMIT_PCT = 10.0
#: With the painting speed controlled, stroke length x eta must be constant within this (relative).
PRODUCT_TOLERANCE = 0.10

# ----------------------------------------------------------------------------------------------
# The runs
# ----------------------------------------------------------------------------------------------

S1, S2, S2_K2, S3_03, S3_04 = "s1", "s2", "s2-k2-0.6", "s3-eta-0.3", "s3-eta-0.4"
S4, S5, S6 = "s4-deformation-control", "s5-speed-control", "s6-quality-control"
ETAS = (0.2, 0.3, 0.4)
#: Table 5.1 open loop: eta -> preset.
OPEN_LOOP = {0.2: S2, 0.3: S3_03, 0.4: S3_04}
#: Friction study (thesis 5.1.6, Figs. 5.19-5.24) on S4: the last run before the speed controller.
FRICTION_BASE = S4
ALPHAS = (0.05, 0.1)
MUS = (0.2, 0.4, 0.6)
#: Quality-loop gains of Fig. 5.30, in the thesis's (cm/s)/(mL/cm) (key control.quality.kp).
QUALITY_GAINS = (25.0, 50.0, 100.0, 200.0)
#: Table 5.2 "control (-)": S6 with the quality loop switched off (everything else S6's).
QUALITY_OFF = f"{S6}+quality-off"
#: Runs the thesis describes as *not* reaching the hard point (every other one does, 5.1.1-5.3).
THESIS_NO_HARD_POINT = {S2_K2}


def _g(v: float) -> str:
    return f"{v:g}"


def speed_eta_run(eta: float) -> str:
    return f"{S5}+eta-{_g(eta)}"


def friction_run(alpha: float, mu: float) -> str:
    return f"{FRICTION_BASE}+alpha-{_g(alpha)}-mu-{_g(mu)}"


def gain_run(kp: float) -> str:
    return f"{S6}+kp-{_g(kp)}"


@dataclass(frozen=True)
class RunSpec:
    """One run of the report: a preset plus overrides (thesis units), under a unique name."""

    name: str
    preset: str
    overrides: tuple[tuple[str, Any], ...] = ()
    purpose: str = ""

    @property
    def overrides_text(self) -> str:
        return ", ".join(f"{k} = {_value_text(v)}" for k, v in self.overrides)


def _value_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return _g(v)
    return str(v)


def run_plan() -> list[RunSpec]:
    """Every run of the report, presets first (all of them, in ``Scenario.presets()`` order)."""
    from vangogh_codegen.scenario import Scenario

    plan = [RunSpec(n, n, (), d) for n, d in Scenario.presets().items()]
    names = {s.name for s in plan}
    for must in (S1, S2, S2_K2, S3_03, S3_04, S4, S5, S6):  # a renamed preset shows up as an error
        if must not in names:
            plan.append(RunSpec(must, must, (), "preset the report needs"))
    plan += [RunSpec(speed_eta_run(e), S5, (("canvas.eta", e),),
                     f"Table 5.1 with the painting speed controlled, eta = {_g(e)}") for e in ETAS]
    plan.append(RunSpec(QUALITY_OFF, S6, (("control.quality.enabled", False),),
                        "Table 5.2 control (-): S6 without the quality loop"))
    plan += [RunSpec(friction_run(a, m), FRICTION_BASE, (("canvas.alpha", a), ("canvas.mu", m)),
                     f"friction study (5.1.6), alpha = {_g(a)}, mu = {_g(m)} N s/cm")
             for a in ALPHAS for m in MUS]
    plan += [RunSpec(gain_run(k), S6, (("control.quality.kp", k),),
                     f"quality-loop gain study (Fig. 5.30), Kp = {_g(k)}") for k in QUALITY_GAINS]
    return plan


@dataclass
class RunRecord:
    """What one run gave: its result (None if it could not be built or run), status and notes."""

    spec: RunSpec
    scenario: Any = None
    result: SimulationResult | None = None
    status: str = "error"
    message: str = ""
    warnings: list[str] = field(default_factory=list)
    same_as: str | None = None  # another run with the identical resolved scenario (simulated once)
    eta: float | None = None

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def ok(self) -> bool:
        return self.result is not None and self.status == "dry"

    @property
    def outputs(self) -> dict[str, Any]:
        if self.result is None:
            return {k: None for k in OUTPUT_KEYS}
        return self.result.outputs

    def status_text(self) -> str:
        """A short phrase: 'dry brush at 5.98 s', 'ended at t_max (...)', 'could not run: ...'."""
        if self.result is None:
            return f"could not run: {_clean(self.message)}"
        if self.status == "dry":
            return f"dry brush at {_num(self.outputs['t_dry_s'], 2)} s"
        return f"ended with status {self.status} ({_clean(self.message) or 'no message'})"


def _clean(text: str) -> str:
    """One line, and no bare 'nan' (the report never shows NaN)."""
    return re.sub(r"\bnan\b", "not-a-number", " ".join(str(text).split()), flags=re.IGNORECASE)


def _resolved_key(scenario: Any) -> tuple:
    return (scenario.model, tuple(sorted((k, repr(v)) for k, v in scenario.values().items())))


def _simulate_one(spec: RunSpec, seen: dict[tuple, RunRecord]) -> RunRecord:
    from vangogh_codegen import simulate
    from vangogh_codegen.runtime.errors import VangoghError
    from vangogh_codegen.scenario import Scenario

    rec = RunRecord(spec)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            sc = Scenario.preset(spec.preset)
            if spec.overrides:
                sc = sc.with_overrides(dict(spec.overrides), name=spec.name)
            rec.scenario = sc
            rec.eta = float(sc.get("canvas.eta"))
            key = _resolved_key(sc)
            if key in seen and seen[key].result is not None:
                twin = seen[key]
                rec.result, rec.status, rec.message, rec.same_as = twin.result, twin.status, twin.message, twin.name
            else:
                try:
                    res = simulate(sc, check=False)
                except VangoghError as exc:  # e.g. the brush starts pressed into the canvas
                    partial = getattr(exc, "result", None)
                    rec.result, rec.status, rec.message = partial, getattr(partial, "status", "error"), str(exc)
                else:
                    rec.result, rec.status, rec.message = res, res.status, res.report_message
                seen.setdefault(key, rec)
        except (ValueError, VangoghError) as exc:  # ScenarioError is a ValueError
            rec.status, rec.message = "error", f"{type(exc).__name__}: {exc}"
        except Exception as exc:  # an internal error in one run must not stop the report
            rec.status, rec.message = "error", f"internal error {type(exc).__name__}: {exc}"
    rec.warnings = list(dict.fromkeys(_clean(str(w.message)) for w in caught))
    rec.message = _clean(rec.message)
    return rec


# ----------------------------------------------------------------------------------------------
# Formatting (the only way numbers get into the report: never NaN)
# ----------------------------------------------------------------------------------------------

NA = "n/a"


def _finite(v: Any) -> float | None:
    if v is None or isinstance(v, bool):
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _num(v: Any, digits: int = 2) -> str:
    f = _finite(v)
    return NA if f is None else f"{f:.{digits}f}"


def _pct(v: float | None, digits: int = 1) -> str:
    f = _finite(v)
    return NA if f is None else f"{f:+.{digits}f} %"


def deviation_pct(project: Any, thesis: Any) -> float | None:
    """100 (project - thesis) / thesis, or None when either is undefined or the thesis's value is 0."""
    p, t = _finite(project), _finite(thesis)
    if p is None or t is None or t == 0:
        return None
    return 100.0 * (p - t) / t


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|")


def _md_table(header: Sequence[str], rows: Iterable[Sequence[str]], align: str | None = None) -> str:
    align = align or "l" + "r" * (len(header) - 1)
    sep = ["---:" if a == "r" else ":---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(_md_escape(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _code(name: str) -> str:
    return f"`{name}`"


# ----------------------------------------------------------------------------------------------
# Known causes of deviations
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Cause:
    id: str
    short: str  # the link text in the deviation paragraphs
    title: str
    text: str


def _calibration_ref() -> str:
    from vangogh_codegen import paths

    if (paths.REPO_DIR / "docs" / "CALIBRATION.md").is_file():
        return "docs/CALIBRATION.md records how they were chosen"
    return ("docs/CALIBRATION.md does not exist yet; the entries are marked `# CALIBRATION:` in the "
            "preset files, vangogh_codegen/scenario/presets/*.toml")


def known_causes() -> dict[str, Cause]:
    """The list of known causes the deviation paragraphs draw from (id -> cause)."""
    causes = [
        Cause("unfinished", "unfinished run", "The run did not end with a dry brush",
              "The run stopped before the brush was dry (status t_max or singular, or it could not run): total "
              "time is the end time, and stroke length, area and consumption count only what was painted until "
              "then. The presets are being calibrated; the entry updates by itself once the run ends dry."),
        Cause("calibration", "unstated choices", "The thesis's unstated choices (calibrated presets and controller gains)",
              "The thesis does not state several values its runs depend on: where the canvas is, whether the "
              "constant torques press the hard brush to its hard point (MODEL_NOTES.md 4), the controllers' "
              "setpoints, integral/derivative gains, saturations and filter (it gives only Kp = 50 and Kp = 100). "
              f"The presets fix them as this project's choices ({_calibration_ref()}); any other choice moves "
              "every output."),
        Cause("typos", "equation typos", "Typos in the thesis's equations",
              "The centre-of-mass arm equations of the thesis carry typos (MODEL_NOTES.md 1: the missing '+' in "
              "M11, θ2 instead of its rate in D11, the missing /2 in g2); the project uses a fresh Lagrangian "
              "derivation. If the thesis's Simulink model ran the printed equations, its arm approached and slid "
              "differently, which changes times and speeds."),
        Cause("units", "unit readings", "Unit readings of the thesis's coefficients",
              "The thesis gives its brush, friction and paint coefficients without consistent units; the project "
              "reads k1, k2 in N/cm, b2, α, μ in N s/cm, η in mL/(mm s) and φ in mL/cm (MODEL_NOTES.md 3). The "
              "deposition rate V̇ = s_w η β, hence the time to a dry brush and the paint per length, scale "
              "directly with the η reading; the friction force with the α, μ reading."),
        Cause("unilateral", "unilateral hard point", "The unilateral hard-point constraint",
              "In the project the canvas can only push: the hard mode is left when the constraint force λ would "
              "have to pull, and contact is lost when the deformation becomes negative (MODEL.md 2). The thesis "
              "fixes the end-effector in x once the hard point is reached (5.1.1). A run that never reaches the "
              "hard point, or bounces off the canvas, paints in intervals and with a narrower, varying width."),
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


# ----------------------------------------------------------------------------------------------
# Tables
# ----------------------------------------------------------------------------------------------


@dataclass
class Entry:
    """One cell comparison: a table row (a run) and an output."""

    table: str  # "Table 5.1 (open loop)" ...
    row: str  # "η = 0.2", "control (-)"
    record: RunRecord | None
    key: str
    label: str
    unit: str
    thesis: float | None
    thesis_note: str = ""  # e.g. "derived"
    row_id: str = ""  # for the anchor (rows like "control (−)" / "control (+)" slug alike)

    @property
    def project(self) -> float | None:
        return None if self.record is None else _finite(self.record.outputs.get(self.key))

    @property
    def deviation(self) -> float | None:
        return deviation_pct(self.project, self.thesis)

    @property
    def digits(self) -> int:
        return _DIGITS.get(self.key, 2)

    @property
    def anchor(self) -> str:
        base = f"dev-{self.table}-{self.row_id or self.row}-{self.key}"
        return re.sub(r"[^a-z0-9]+", "-", base.lower()).strip("-")

    @property
    def flagged(self) -> bool:
        d = self.deviation
        return d is not None and abs(d) > DEVIATION_LIMIT_PCT


def _row_status(rec: RunRecord | None) -> str:
    if rec is None:
        return "not run"
    return rec.status_text()


def _comparison_table(entries: list[Entry], first_col: str) -> str:
    rows = []
    last_row = None
    for e in entries:
        head = e.row if e.row != last_row else ""
        last_row = e.row
        marker = "" if e.record is None or e.record.ok else " ‡"
        dev = _pct(e.deviation)
        if e.flagged:
            dev = f"**[{dev}](#{e.anchor})**"
        thesis = _num(e.thesis, e.digits) if e.thesis is not None else "—"
        if e.thesis is not None and e.thesis_note:
            thesis = f"({thesis})*"
        project = _num(e.project, e.digits)
        rows.append([head, f"{e.label} ({e.unit})", thesis, project + (marker if project != NA else ""), dev])
    return _md_table([first_col, "output", "thesis", "project", "deviation"], rows, "llrrr")


def _run_line(row: str, rec: RunRecord | None, spec_name: str) -> str:
    if rec is None:
        return f"- {row}: run {_code(spec_name)} was not run."
    ident = _code(rec.name) + (f" (identical to {_code(rec.same_as)}, simulated once)" if rec.same_as else "")
    mark = "" if rec.ok else " ‡"
    hard = ""
    if rec.result is not None:
        hard = "; hard point reached" if rec.outputs.get("reached_hard_point") else "; hard point not reached"
    return f"- {row}: run {ident}{mark}: {rec.status_text()}{hard}."


def _eta_check_line(eta: float, rec: RunRecord | None) -> str:
    if rec is None or rec.eta is None or abs(rec.eta - eta) < 1e-12:
        return ""
    return (f"  ⚠ this run's canvas.eta is {_g(rec.eta)}, not the {_g(eta)} of the thesis's row "
            "(a preset was changed).")


def _lengths(records: Sequence[RunRecord | None]) -> list[float | None]:
    return [None if r is None else _finite(r.outputs.get("stroke_length_cm")) for r in records]


def _unfinished_names(records: Sequence[RunRecord | None]) -> list[str]:
    return [r.name for r in records if r is not None and not r.ok]


def _trend_sentence(records: Sequence[RunRecord | None]) -> str:
    """Open loop: does the stroke length fall as eta rises?"""
    L = _lengths(records)
    thesis = " → ".join(_num(THESIS_TABLE_5_1[e][1]) for e in ETAS)
    shown = " → ".join(_num(v) for v in L)
    etas = ", ".join(_g(e) for e in ETAS)
    if any(v is None for v in L):
        verdict = "cannot be checked: a stroke length is undefined"
    else:
        falls = all(b < a for a, b in zip(L, L[1:]))
        verdict = "**holds**" if falls else "**does not hold**"
    s = (f"**Check (thesis 5.1.3): the stroke length falls as η rises** — {verdict}: {shown} cm for η = {etas} "
         f"(thesis: {thesis} cm).")
    return s + _caveat(records)


def _product_sentence(records: Sequence[RunRecord | None], label: str, required: bool) -> str:
    """Is stroke length x eta constant (within PRODUCT_TOLERANCE)?"""
    L = _lengths(records)
    prods = [None if v is None else v * e for v, e in zip(L, ETAS)]
    thesis = ", ".join(_num(THESIS_TABLE_5_1[e][1] * e) for e in ETAS)
    shown = ", ".join(_num(p) for p in prods)
    if any(p is None for p in prods):
        verdict, spread_txt = "cannot be checked: a stroke length is undefined", ""
    else:
        mean = sum(prods) / len(prods)
        spread = (max(prods) - min(prods)) / mean if mean > 0 else float("inf")
        ok = spread <= PRODUCT_TOLERANCE
        verdict = "**holds**" if ok else "**does not hold**"
        spread_txt = (f"; spread (max − min) / mean = {_pct(100 * spread if math.isfinite(spread) else None)[1:]}"
                      f" against the {PRODUCT_TOLERANCE * 100:.0f} % allowed")
    head = (f"**Check ({label}): stroke length × η is constant within {PRODUCT_TOLERANCE * 100:.0f} %**"
            if required else f"For comparison ({label}): stroke length × η")
    s = (f"{head} — {verdict}: {shown} cm·mL/(mm s) for η = {', '.join(_g(e) for e in ETAS)}{spread_txt} "
         f"(thesis: {thesis}, i.e. stroke length ∝ 1/η).")
    return s + _caveat(records)


def _caveat(records: Sequence[RunRecord | None]) -> str:
    bad = _unfinished_names(records)
    if not bad:
        return ""
    return (f" Not conclusive: {', '.join(_code(n) for n in bad)} did not end with a dry brush, so the "
            "numbers are not those of complete strokes.")


def _direction_sentences(off: RunRecord | None, on: RunRecord | None) -> str:
    def get(rec: RunRecord | None, key: str) -> float | None:
        return None if rec is None else _finite(rec.outputs.get(key))

    lines = []
    checks = (
        ("stroke_length_cm", "quality control shortens the stroke", "cm", 1),
        ("average_painting_speed_cm_s", "quality control lowers the average painting speed", "cm/s", 2),
    )
    for key, what, unit, col in checks:
        a, b = get(off, key), get(on, key)
        t_a, t_b = THESIS_TABLE_5_2["off"][col], THESIS_TABLE_5_2["on"][col]
        thesis_txt = f"thesis: {_num(t_a)} → {_num(t_b)} {unit}, {_pct(deviation_pct(t_b, t_a))}"
        if a is None or b is None:
            lines.append(f"- **{what}** — cannot be checked: a value is undefined ({thesis_txt}).")
            continue
        verdict = "**holds**" if b < a else "**does not hold**"
        lines.append(f"- **{what}** — {verdict}: {_num(a)} → {_num(b)} {unit} ({_pct(deviation_pct(b, a))}; "
                     f"{thesis_txt}).")
    a, b = get(off, "paint_quality_cv"), get(on, "paint_quality_cv")
    if a is not None and b is not None:
        verdict = "it does" if b < a else "it does not"
        lines.append(f"- quality control should make the quality uniform (thesis 5.3, Fig. 5.30; no number given) "
                     f"— {verdict}: CV of φ along the stroke {_num(a)} → {_num(b)}.")
    cav = _caveat([off, on])
    if cav:
        lines.append(f"- {cav.strip()}")
    return "\n".join(lines)


def _thesis_quality(row: str, records: Mapping[str, RunRecord]) -> float | None:
    """The thesis prints no paint quality: V_max / its stroke length (Table 4.6's definition)."""
    V_max = None
    for name in (S6, QUALITY_OFF):  # the brush capacity of the scenario (mL), run or not
        rec = records.get(name)
        if rec is not None and rec.scenario is not None:
            V_max = _finite(rec.scenario.get("brush.capacity"))
            if V_max is not None:
                break
    if V_max is None or V_max <= 0:
        return None
    return V_max / THESIS_TABLE_5_2[row][1]


# ----------------------------------------------------------------------------------------------
# Deviation paragraphs
# ----------------------------------------------------------------------------------------------


def _contact_losses(rec: RunRecord) -> int:
    if rec.result is None:
        return 0
    return sum(1 for e in rec.result.events if e.phase == "approach" and e.from_phase in CONTACT_NAMES)


def _losses_text(losses: int) -> str:
    return "never lost contact" if losses == 0 else f"lost contact with the canvas {losses} time{'s' if losses != 1 else ''}"


def _row_facts(rec: RunRecord | None) -> tuple[str, tuple[str, ...], tuple[str, ...]]:
    """One sentence on the run behind a table row, the causes its state implies (most likely first) and
    the causes it rules out."""
    if rec is None:
        return "The run is not in the plan.", ("unfinished",), ()
    if rec.result is None:
        return f"The run {rec.status_text()}.", ("unfinished",), ()
    facts, ids, ruled_out = [], [], []
    o = rec.outputs
    if rec.ok:
        facts.append(f"ended with a dry brush at {_num(o.get('t_dry_s'), 2)} s")
    else:
        facts.append(rec.status_text())
        ids.append("unfinished")
    expects_hard = rec.spec.preset not in THESIS_NO_HARD_POINT
    reached = bool(o.get("reached_hard_point"))
    losses = _contact_losses(rec)
    if reached:
        facts.append(f"reached the hard point at {_num(o.get('t_hard_point_s'), 2)} s")
    elif expects_hard:
        facts.append("never reached the hard point (the thesis's run does)")
        ids.append("unilateral")
    facts.append(_losses_text(losses))
    if reached and losses == 0:
        ruled_out.append("unilateral")
    return "The run " + ", ".join(facts[:-1]) + " and " + facts[-1] + ".", tuple(ids), tuple(ruled_out)


def _deviation_paragraph(e: Entry, row_entries: Mapping[str, Entry], causes: Mapping[str, Cause],
                         row_ids: Sequence[str], ruled_out: Sequence[str] = ()) -> str:
    p = e.project
    size = "larger" if (p or 0) > (e.thesis or 0) else "smaller"
    thesis_txt = _num(e.thesis, e.digits) + (" (derived, see the table's note)" if e.thesis_note else "")
    parts = [f"<a id=\"{e.anchor}\"></a>**{e.label}**: project {_num(p, e.digits)} {e.unit} vs thesis {thesis_txt} "
             f"{e.unit}, {_pct(e.deviation)} ({size})."]
    why, out_ids = OUTPUT_CAUSES.get(e.key, ("", ()))
    if why:
        follows = [row_entries[k] for k in FOLLOWS.get(e.key, ()) if k in row_entries]
        if follows:
            why += " Here: " + ", ".join(f"{f.label} {_pct(f.deviation)}" for f in follows) + "."
        parts.append(why)
    ids = list(row_ids)
    for i in out_ids:
        if (i == "derived" and not e.thesis_note) or i in ruled_out:
            continue
        if i not in ids:
            ids.append(i)
    if ids:
        parts.append("Causes, most likely first: "
                     + ", ".join(f"[{causes[i].short}](#cause-{i})" for i in ids if i in causes) + ".")
    return " ".join(parts)


# ----------------------------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------------------------


@dataclass
class FigureSpec:
    section: str
    numbers: str  # "5.1", "5.15, 5.16"
    file: str
    thesis_caption: str  # the thesis's caption text, or "" when the text has none
    what: str  # what the figure shows (the run and quantity)
    runs: tuple[str, ...]
    draw: Callable[[dict[str, SimulationResult], Path], Path]
    expect: str = ""  # what the thesis's text says it shows
    check: Callable[[Mapping[str, RunRecord]], str] | None = None  # a computed sentence about the figure


def _single(run: str, figure: str) -> Callable[[dict[str, SimulationResult], Path], Path]:
    def draw(results: dict[str, SimulationResult], path: Path) -> Path:
        from . import plots

        return plots.FIGURES[figure](results[run], path)

    return draw


def _overlay(quantity: str, labels: Mapping[str, str], title: str,
             x_axis: str = "t") -> Callable[[dict[str, SimulationResult], Path], Path]:
    def draw(results: dict[str, SimulationResult], path: Path) -> Path:
        from .plots import plot_comparison

        runs = {_status_label(label, results[run]): results[run] for run, label in labels.items() if run in results}
        return plot_comparison(runs, quantity, path, x_axis=x_axis, title=title)

    return draw


def _status_label(label: str, result: SimulationResult) -> str:
    """A legend label that says when the run did not end with a dry brush."""
    if result.status == "dry":
        return label
    t = result.series["t"]
    end = _num(t[-1] if len(t) else None, 2)
    return f"{label} — {result.status} at {end} s"


def _first_contact_speed(rec: RunRecord | None) -> float | None:
    if rec is None or rec.result is None:
        return None
    s = rec.result.series
    i = first_sample(s, CONTACT_PHASES)
    if i is None:
        return None
    return _finite(math.hypot(float(s["dx"][i]), float(s["dy"][i])) / M_PER_S_PER_CM_PER_S)


def _check_approach(recs: Mapping[str, RunRecord]) -> str:
    a, b = _first_contact_speed(recs.get(S1)), _first_contact_speed(recs.get(S2))
    if a is None or b is None:
        return "Speed at first contact: undefined (a run has no contact)."
    verdict = "holds" if b < a else "does not hold"
    return (f"Check: S2 approaches slower than S1 — {verdict}: speed at first contact {_num(a)} cm/s (s1) vs "
            f"{_num(b)} cm/s (s2).")


def _check_hard(run: str, want: bool) -> Callable[[Mapping[str, RunRecord]], str]:
    def check(recs: Mapping[str, RunRecord]) -> str:
        rec = recs.get(run)
        if rec is None or rec.result is None:
            return f"{_code(run)} has no result."
        o = rec.outputs
        reached = bool(o.get("reached_hard_point"))
        losses = _contact_losses(rec)
        state = (f"reached the hard point at t = {_num(o.get('t_hard_point_s'), 3)} s" if reached
                 else "did not reach the hard point")
        verdict = "as in the thesis" if reached == want else "**unlike the thesis**"
        contact = ""
        if not want:  # the thesis: the hard point is not reached, "thus the contact is not maintained"
            contact = " (as in the thesis)" if losses else " (**unlike the thesis**, where contact is not kept)"
        return (f"This run {state} ({verdict}); first contact at t = {_num(o.get('t_contact_s'), 3)} s; it "
                f"{_losses_text(losses)}{contact}.")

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
    return (_finite(np.median(first)) if first.size else None, _finite(np.median(last)) if last.size else None)


def _check_quality_fall(run: str) -> Callable[[Mapping[str, RunRecord]], str]:
    def check(recs: Mapping[str, RunRecord]) -> str:
        a, b = _phi_ends(recs.get(run))
        return (f"This run: φ from {_num(a, 3)} to {_num(b, 3)} mL/cm (median over the first and the last tenth of "
                f"the stroke length; thesis: from 0.5 to 0.2 mL/cm).")

    return check


def _check_gains(recs: Mapping[str, RunRecord]) -> str:
    parts = []
    for k in QUALITY_GAINS:
        rec = recs.get(gain_run(k))
        cv = None if rec is None else rec.outputs.get("paint_quality_cv")
        parts.append(f"Kp = {_g(k)}: CV {_num(cv)}")
    return "CV of φ along the stroke (0 = uniform): " + ", ".join(parts) + " (thesis: uniform at Kp = 100)."


def _check_speed_drop(recs: Mapping[str, RunRecord]) -> str:
    out = []
    for run in (QUALITY_OFF, S6):
        rec = recs.get(run)
        v = None if rec is None else rec.outputs.get("average_painting_speed_cm_s")
        out.append(f"{_code(run)} {_num(v)} cm/s")
    return "Average painting speed: " + ", ".join(out) + " (thesis: from 6 to 3 cm/s with quality control)."


def figure_plan() -> list[FigureSpec]:
    """The chapter-5 figure set: which run(s), which quantity, which thesis figure."""
    eta_labels = {S2: "η = 0.2 (s2)", S3_03: "η = 0.3 (s3-eta-0.3)", S3_04: "η = 0.4 (s3-eta-0.4)"}
    eta_runs = tuple(eta_labels)
    F: list[FigureSpec] = []
    sec = "5.1.1 Robot input parameters"
    F += [
        FigureSpec(sec, "5.1", "fig5_01_position_s1.png", "", "end-effector position x, y of S1 (`s1`)",
                   (S1,), _single(S1, "fig_position.png"),
                   "after the brush is pressed to its hard point the constrained dynamics hold x fixed while the "
                   "end-effector slides in y", _check_hard(S1, True)),
        FigureSpec(sec, "5.2", "fig5_02_trajectory_s1.png", "", "end-effector trajectory of S1 (`s1`)",
                   (S1,), _single(S1, "fig_trajectory.png"), "as Fig. 5.1, in the x-y plane"),
        FigureSpec(sec, "5.3", "fig5_03_speed_s1.png", "Initial Run - End effector speed",
                   "end-effector speed dx/dt, dy/dt of S1 (`s1`)", (S1,), _single(S1, "fig_speed.png"),
                   "the approach speed in y is quite high", _check_approach),
        FigureSpec(sec, "5.4", "fig5_04_speed_s2.png", "Second Run - End effector speed",
                   "end-effector speed of S2 (`s2`), started closer to the canvas", (S2,),
                   _single(S2, "fig_speed.png"), "starting closer to the canvas lowers the approach speed"),
        FigureSpec(sec, "5.5", "fig5_05_forces_s2.png", "S2 - Brush force and Friction force",
                   "F_brush (spring + snubber) and F_friction of S2 (`s2`)", (S2,), _single(S2, "fig_forces.png"),
                   "the snubber's damping is visible on contact; at the hard point F_brush is constant; friction "
                   "follows v_y and σ", _check_hard(S2, True)),
    ]
    sec = "5.1.2 Spring and damper coefficients"
    F += [
        FigureSpec(sec, "5.6", "fig5_06_position_k2.png", "S2 - End Effector Position",
                   "end-effector position of S2 with k2 = 0.6 N/cm (`s2-k2-0.6`)", (S2_K2,),
                   _single(S2_K2, "fig_position.png"),
                   "with k2 = 0.6 the brush is not pressed to its hard point and contact is not kept",
                   _check_hard(S2_K2, False)),
        FigureSpec(sec, "5.7", "fig5_07_trajectory_k2.png", "S2 - End Effector Trajectory",
                   "end-effector trajectory of S2 with k2 = 0.6 N/cm (`s2-k2-0.6`)", (S2_K2,),
                   _single(S2_K2, "fig_trajectory.png"), "as Fig. 5.6"),
    ]
    sec = "5.1.3 Absorption coefficient"
    for num, file, cap, q, what, expect in (
        ("5.8", "fig5_08_volume_eta.png", "S3 - Paint volume", "V", "paint volume V",
         "the paint volume falls faster with larger η"),
        ("5.9", "fig5_09_deposition_eta.png", "S3 - Paint deposition rate", "Vdot", "deposition rate V̇",
         "the deposition rate grows with η"),
        ("5.10", "fig5_10_friction_eta.png", "S3 - Friction force", "F_friction", "friction force",
         "friction rises faster with larger η (σ depends on the paint volume)"),
        ("5.11", "fig5_11_sigma_eta.png", "S3 - Viscous coefficient", "sigma", "viscous coefficient σ",
         "σ rises faster with larger η"),
        ("5.12", "fig5_12_speed_eta.png", "S3 - Painting Speed", "dy", "painting speed v_y",
         "the painting speed varies with η"),
    ):
        F.append(FigureSpec(sec, num, file, cap, f"{what} for η = 0.2, 0.3, 0.4 (open loop)", eta_runs,
                            _overlay(q, eta_labels, f"Fig. {num} — {what}, η sweep (open loop)"), expect))
    sec = "5.1.4 Deformation speed"
    F += [
        FigureSpec(sec, "5.15, 5.16", "fig5_15_16_deformation_s4.png",
                   "S4 - Brush deformation reflected on x-coordinate; S4 - Deformation speed",
                   "deformation δ and deformation speed dx/dt with the deformation-rate PID (`s4-deformation-control`)",
                   (S4,), _single(S4, "fig_deformation.png"),
                   "the brush is deformed at a constant speed until its hard point", _check_hard(S4, True)),
        FigureSpec(sec, "5.17", "fig5_17_width_s4.png", "S4 - Relation between stroke width and z",
                   "stroke width s_w = b_w z and z (`s4-deformation-control`)", (S4,),
                   _single(S4, "fig_stroke_width.png"),
                   "the stroke width grows with the deformation, up to z_max = 1.5 brush widths"),
    ]
    sec = "5.1.5 Paint deposition rate"
    F.append(FigureSpec(sec, "5.18", "fig5_18_volume_beta_s4.png", "Paint volume & deposition rate",
                        "paint volume V, deposition rate V̇ and β (`s4-deformation-control`)", (S4,),
                        _single(S4, "fig_paint_volume.png"), "β goes from 1 (wet brush) to 0.3 (dry brush)"))
    sec = "5.1.6 Friction coefficient"
    n = 19
    for a in ALPHAS:
        labels = {friction_run(a, m): f"μ = {_g(m)} N s/cm" for m in MUS}
        for q, what in (("sigma", "viscous coefficient σ"), ("F_friction", "friction force"),
                        ("dy", "painting speed v_y")):
            F.append(FigureSpec(
                sec, f"5.{n}", f"fig5_{n}_{q.lower()}_alpha{_g(a).replace('.', '')}.png", "",
                f"{what} for α = {_g(a)} N s/cm and μ = 0.2, 0.4, 0.6 N s/cm (base `{FRICTION_BASE}`)",
                tuple(labels), _overlay(q, labels, f"Fig. 5.{n} — {what}, α = {_g(a)} N s/cm"),
                "α = 0.05, μ = 0.2 are chosen because the friction force then rises while painting (Fig. 5.21)"))
            n += 1
    sec = "5.2 Painting speed"
    F += [
        FigureSpec(sec, "5.25", "fig5_25_speed_s4.png", "S4 - Painting speed -without controller",
                   "painting speed v_y without the speed controller (`s4-deformation-control`)", (S4,),
                   _single(S4, "fig_painting_speed.png"), "the painting speed varies greatly"),
        FigureSpec(sec, "5.27", "fig5_27_speed_s5.png", "Painting speed with controller",
                   "painting speed v_y with the speed PID, Kp = 50 (`s5-speed-control`)", (S5,),
                   _single(S5, "fig_painting_speed.png"), "the painting speed is constant"),
    ]
    sec = "5.3 Brushstroke quality"
    onoff = {QUALITY_OFF: "without quality control", S6: "with quality control (Kp = 100)"}
    F += [
        FigureSpec(sec, "5.28", "fig5_28_quality_off.png", "Painting quality - no controller implemented",
                   f"paint quality φ without the quality loop (`{QUALITY_OFF}`)", (QUALITY_OFF,),
                   _single(QUALITY_OFF, "fig_quality.png"),
                   "the quality falls along the stroke although deformation and painting speed are constant",
                   _check_quality_fall(QUALITY_OFF)),
        FigureSpec(sec, "5.30", "fig5_30_quality_gains.png", "Painting quality with different proportional gains",
                   "paint quality φ with the quality loop at Kp = 25, 50, 100, 200 (cm/s)/(mL/cm) (S6)",
                   tuple(gain_run(k) for k in QUALITY_GAINS),
                   _overlay("phi", {gain_run(k): f"Kp = {_g(k)}" for k in QUALITY_GAINS},
                            "Fig. 5.30 — paint quality φ, quality-loop gains Kp [(cm/s)/(mL/cm)]"),
                   "with Kp = 100 the quality is constant along the stroke", _check_gains),
        FigureSpec(sec, "5.31", "fig5_31_speed_onoff.png", "Painting speed comparison",
                   "painting speed v_y without and with the quality loop", tuple(onoff),
                   _overlay("dy", onoff, "Fig. 5.31 — painting speed, without / with quality control"),
                   "quality control lowers the painting speed", _check_speed_drop),
        FigureSpec(sec, "5.32", "fig5_32_deformation_speed_onoff.png", "Deformation speed comparison",
                   "deformation speed dx/dt without and with the quality loop", tuple(onoff),
                   _overlay("dx", onoff, "Fig. 5.32 — deformation speed, without / with quality control"),
                   "quality control raises the deformation speed"),
    ]
    return F


CANVAS_FILE = "canvas_side_by_side.png"
#: Candidate resolutions of the canvas image (px/mm): the finest whose height stays below the limit.
CANVAS_PX_PER_MM = (10.0, 8.0, 5.0, 4.0)
CANVAS_MAX_HEIGHT = 2200


def _status_notes(runs: Sequence[str], recs: Mapping[str, RunRecord]) -> str:
    notes = []
    for r in runs:
        rec = recs.get(r)
        if rec is None:
            notes.append(f"{_code(r)} is not in the run plan")
        elif rec.result is None:
            notes.append(f"{_code(r)} could not run ({rec.message})")
        elif not rec.ok:
            notes.append(f"{_code(r)} {rec.status_text()}")
    twins = [f"{_code(r)} is identical to {_code(recs[r].same_as)} (simulated once; titles name "
             f"{_code(recs[r].same_as)})" for r in runs if r in recs and recs[r].same_as]
    text = ("⚠ " + "; ".join(notes) + ".") if notes else ""
    if twins:
        text = (text + " " if text else "") + "; ".join(twins) + "."
    return text


def _draw_one(spec: FigureSpec, recs: Mapping[str, RunRecord], fig_dir: Path) -> tuple[Path | None, str]:
    results = {r: recs[r].result for r in spec.runs if r in recs and recs[r].result is not None}
    if not results:
        return None, "not drawn: none of its runs has a result"
    try:
        return Path(spec.draw(results, fig_dir / spec.file)), ""
    except Exception as exc:  # a figure that cannot be drawn is reported, not fatal
        return None, f"not drawn: {type(exc).__name__}: {_clean(str(exc))}"


def _draw_canvas(recs: Mapping[str, RunRecord], fig_dir: Path) -> tuple[Path | None, float | None, str]:
    from .canvas import render_side_by_side, stroke_image_size

    pair = {}
    for run, label in ((QUALITY_OFF, "without quality control"), (S6, "with quality control")):
        rec = recs.get(run)
        if rec is not None and rec.result is not None:
            pair[label] = rec.result
    if len(pair) < 2:
        return None, None, "not drawn: a run without or with quality control has no result"
    try:
        ppm = CANVAS_PX_PER_MM[-1]
        for cand in CANVAS_PX_PER_MM:
            if stroke_image_size(pair, cand)[1] <= CANVAS_MAX_HEIGHT:
                ppm = cand
                break
        path = render_side_by_side(pair, fig_dir / CANVAS_FILE, px_per_mm=ppm,
                                   title="Brushstroke without / with quality control (cf. Fig. 1.2)")
        return Path(path), ppm, ""
    except Exception as exc:
        return None, None, f"not drawn: {type(exc).__name__}: {_clean(str(exc))}"


# ----------------------------------------------------------------------------------------------
# Output files
# ----------------------------------------------------------------------------------------------


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return repr(f) if math.isfinite(f) else ""
    return str(v)


def _write_outputs_csv(records: Sequence[RunRecord], path: Path) -> Path:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "preset", "overrides", "status", "same_as", "message", *OUTPUT_KEYS])
        for rec in records:
            o = rec.outputs
            w.writerow([rec.name, rec.spec.preset, rec.spec.overrides_text, rec.status, rec.same_as or "",
                        _clean(rec.message), *(_csv_value(o.get(k)) for k in OUTPUT_KEYS)])
    return path


def _write_one(rec: RunRecord, runs_dir: Path) -> None:
    target = runs_dir / rec.name
    if target.exists():
        shutil.rmtree(target)
    if rec.result is None:
        target.mkdir(parents=True, exist_ok=True)
        (target / "NOT_RUN.txt").write_text(f"{rec.name}: {rec.message}\n")
    else:
        rec.result.write(target)


# ----------------------------------------------------------------------------------------------
# Figures and files, on all cores (forked workers inherit the results; nothing is pickled but paths)
# ----------------------------------------------------------------------------------------------

#: What the forked workers read (set by ``_make_files`` just before the pool starts).
_JOB: dict[str, Any] = {}


def _job(task: tuple[str, int]) -> tuple[str, int, Any, str]:
    """One task: ('fig', i) | ('canvas', 0) | ('write', j) -> (kind, index, value, error)."""
    kind, i = task
    try:
        if kind == "fig":
            return kind, i, _draw_one(_JOB["specs"][i], _JOB["recs"], _JOB["fig_dir"]), ""
        if kind == "canvas":
            return kind, i, _draw_canvas(_JOB["recs"], _JOB["fig_dir"]), ""
        _write_one(_JOB["writes"][i], _JOB["runs_dir"])
        return kind, i, None, ""
    except OSError as exc:
        return kind, i, None, f"OSError:{exc.errno}:{exc.strerror or exc}:{exc.filename or ''}"
    except Exception as exc:
        return kind, i, None, f"{type(exc).__name__}: {_clean(str(exc))}"


def _workers() -> int:
    import multiprocessing
    import os

    if "fork" not in multiprocessing.get_all_start_methods():
        return 1
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    return max(1, min(n, 4))


def _make_files(specs: list[FigureSpec], records: Sequence[RunRecord], fig_dir: Path, runs_dir: Path,
                progress: bool, workers: int | None = None):
    """Draw the figures and the canvas, write runs/<name>/; returns (figures, canvas)."""
    import concurrent.futures as cf
    import multiprocessing

    from tqdm import tqdm

    from . import canvas as _canvas, plots as _plots  # noqa: F401  (imported once, before the workers fork)

    recs = {r.name: r for r in records}
    writes: list[RunRecord] = []
    first_of: dict[int, RunRecord] = {}
    for rec in records:  # identical scenarios are written once and copied
        if rec.result is None or id(rec.result) not in first_of:
            writes.append(rec)
            if rec.result is not None:
                first_of[id(rec.result)] = rec
    _JOB.clear()
    _JOB.update(specs=specs, recs=recs, fig_dir=fig_dir, runs_dir=runs_dir, writes=writes)
    tasks = [("canvas", 0)] + [("write", j) for j in range(len(writes))] + [("fig", i) for i in range(len(specs))]
    done: dict[tuple[str, int], tuple[Any, str]] = {}
    n = _workers() if workers is None else max(1, workers)
    bar = tqdm(total=len(tasks), desc="figures and files", unit="file", disable=not progress, file=sys.stderr)
    try:
        if n > 1:
            try:
                with cf.ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("fork")) as pool:
                    for kind, i, value, err in pool.map(_job, tasks, chunksize=1):
                        done[(kind, i)] = (value, err)
                        bar.update()
            except (cf.process.BrokenProcessPool, OSError, RuntimeError):
                pass  # finish what is left in this process
        for task in tasks:
            if task not in done:
                kind, i, value, err = _job(task)
                done[task] = (value, err)
                bar.update()
    finally:
        bar.close()
        _JOB.clear()
    for (kind, i), (_, err) in done.items():
        if kind == "write" and err:
            if err.startswith("OSError:"):
                _, errno_, msg, fname = err.split(":", 3)
                raise OSError(int(errno_) if errno_.lstrip("-").isdigit() else None, msg, fname or None)
            raise RuntimeError(f"could not write run {writes[i].name}: {err}")
    for rec in records:
        if rec.result is not None and first_of.get(id(rec.result)) is not rec:
            target = runs_dir / rec.name
            if target.exists():
                shutil.rmtree(target)
            shutil.copytree(runs_dir / first_of[id(rec.result)].name, target)
    figures = []
    for i, spec in enumerate(specs):
        value, err = done[("fig", i)]
        figures.append((spec, *(value if value is not None else (None, f"not drawn: {err}"))))
    cvalue, cerr = done[("canvas", 0)]
    canvas = cvalue if cvalue is not None else (None, None, f"not drawn: {cerr}")
    return figures, canvas


# ----------------------------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------------------------


@dataclass
class Summary:
    """What one ``reproduce`` call did (for the CLI's one-line summary)."""

    report: Path
    runs: int
    dry: int
    not_dry: list[str]
    failed: list[str]  # runs without any result (could not be built or run)
    first_failure: str  # the message of the first of them ("" if none)
    figures: int
    figures_missing: int
    flagged: int
    entries: int
    seconds: float

    def line(self) -> str:
        parts = [f"{self.runs} runs ({self.dry} ended with a dry brush"]
        if self.not_dry:
            parts[-1] += f", {len(self.not_dry)} did not"
        if self.failed:
            parts[-1] += f", {len(self.failed)} could not run"
        parts[-1] += ")"
        parts.append(f"{self.figures} figures" + (f" ({self.figures_missing} not drawn)" if self.figures_missing else ""))
        parts.append(f"{self.flagged} of {self.entries} table entries deviate > {DEVIATION_LIMIT_PCT:g} % "
                     "from the thesis")
        parts.append(f"{self.seconds:.1f} s")
        return ", ".join(parts)


def _version_line() -> str:
    import vangogh_codegen
    from vangogh_codegen import paths

    text = f"vangogh-codegen {vangogh_codegen.__version__}"
    try:
        sha = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=paths.REPO_DIR, capture_output=True,
                             text=True, timeout=5)
        if sha.returncode == 0 and sha.stdout.strip():
            dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=paths.REPO_DIR,
                                   capture_output=True, text=True, timeout=5)
            text += f", git commit {sha.stdout.strip()}"
            if dirty.returncode == 0 and dirty.stdout.strip():
                text += " with uncommitted changes"
    except (OSError, subprocess.SubprocessError):
        pass
    import matplotlib

    return (f"{text}; Python {platform.python_version()}, NumPy {np.__version__}, "
            f"matplotlib {matplotlib.__version__}")


def _scenario_text(rec: RunRecord) -> str:
    return rec.spec.preset + (f" with {rec.spec.overrides_text}" if rec.spec.overrides else "")


def _outputs_table(records: Sequence[RunRecord]) -> str:
    header = ["run", "scenario", "status", "T (s)", "L (cm)", "v̄ (cm/s)", "A (cm²)", "C (cm²/mL)", "φ (mL/cm)",
              "CV", "hard point", "contact (s)", "hard (s)"]
    rows = []
    for rec in records:
        o = rec.outputs
        hard = NA
        if rec.result is not None:
            hard = "yes" if o.get("reached_hard_point") else "no"
            want = rec.spec.preset not in THESIS_NO_HARD_POINT
            hard += " (thesis: yes)" if want else " (thesis: no)"
        status = rec.status + (f" = {rec.same_as}" if rec.same_as else "")
        rows.append([_code(rec.name), _scenario_text(rec), status,
                     _num(o.get("total_time_s")), _num(o.get("stroke_length_cm")),
                     _num(o.get("average_painting_speed_cm_s")), _num(o.get("paint_area_cm2")),
                     _num(o.get("paint_consumption_cm2_per_mL")), _num(o.get("paint_quality_mL_per_cm"), 3),
                     _num(o.get("paint_quality_cv")), hard, _num(o.get("t_contact_s"), 3),
                     _num(o.get("t_hard_point_s"), 3)])
    return _md_table(header, rows, "lll" + "r" * 7 + "lrr")


def _run_notes(records: Sequence[RunRecord]) -> list[str]:
    lines = []
    for rec in records:
        if rec.same_as:
            continue  # its twin carries the note
        if not rec.ok:
            lines.append(f"- {_code(rec.name)}: status **{rec.status}** — "
                         f"{_clean(rec.message) or 'no message'}")
        for w in rec.warnings:
            lines.append(f"- {_code(rec.name)}: warning — {w}")
    return lines


def _build_report(*, command: str, records: list[RunRecord], figures: list[tuple[FigureSpec, Path | None, str]],
                  canvas: tuple[Path | None, float | None, str], out_dir: Path, seconds_runs: float,
                  started: _dt.datetime) -> tuple[str, list[Entry]]:
    recs = {r.name: r for r in records}
    causes = known_causes()
    md: list[str] = []
    add = md.append

    # -- header -----------------------------------------------------------------------------------
    n_dry = sum(r.ok for r in records)
    add("# Chapter 5 of the thesis, reproduced by vangogh-codegen")
    add("")
    add("This report re-runs the simulations of chapter 5 of the thesis *Dynamical compliant contact modeling of "
        "Van Gogh robotic manipulator* (`shared/thesis.txt`) on this project's model (`docs/MODEL.md`, with "
        "the readings of `MODEL_NOTES.md`), and sets the results beside the thesis's Tables 5.1 and 5.2 and "
        "figures 5.1–5.32.")
    add("")
    add(f"- Made by: `{command}`")
    add(f"- Version: {_version_line()}")
    distinct = len({id(r.result) for r in records if r.result is not None})
    add(f"- Date: {started.strftime('%Y-%m-%d %H:%M:%S %Z').strip()}; {len(records)} runs ({distinct} distinct "
        f"scenarios simulated, in {seconds_runs:.1f} s); {n_dry} ended with a dry brush.")
    add("- **Every number in this report is computed by this run**, except those in the *thesis* columns, which "
        "are copied from the thesis's text. Runs marked ‡ did not end with a dry brush; their values are those "
        "at the end of the run, and \"n/a\" marks a value that is undefined.")
    add("- Files: `outputs.csv` (the outputs of every run), `runs/<run>/` (time series, outputs and events of "
        "each run), `figures/` (the PNGs below).")
    add("")
    add("Contents: [Table 5.1](#table-51) · [Table 5.2](#table-52) · [Figures](#figures) · "
        "[Stroke on canvas](#stroke-on-canvas) · [Deviations from the thesis](#deviations-from-the-thesis) · "
        "[All runs](#all-runs)")
    add("")

    # -- Table 5.1 --------------------------------------------------------------------------------
    entries: list[Entry] = []
    add('<a id="table-51"></a>')
    add("## Table 5.1 — sensitivity to the absorption coefficient η")
    add("")
    add("η in mL/(mm s) (MODEL_NOTES.md 3). Deviation = (project − thesis) / thesis; deviations beyond "
        f"{DEVIATION_LIMIT_PCT:g} % are in bold and link to their paragraph in "
        "[Deviations from the thesis](#deviations-from-the-thesis).")
    add("")
    blocks = (
        ("Table 5.1 (open loop)", "Open loop: S2 and S3 (constant torques, no controller), as in the thesis",
         OPEN_LOOP),
        ("Table 5.1 (speed control)",
         f"Painting speed controlled: `{S5}` (deformation-rate and painting-speed PIDs) with canvas.eta set "
         "to each value", {e: speed_eta_run(e) for e in ETAS}),
    )
    for table, title, mapping in blocks:
        add(f"### {title}")
        add("")
        block_entries: list[Entry] = []
        run_lines = []
        for eta in ETAS:
            rec = recs.get(mapping[eta])
            row = f"η = {_g(eta)}"
            for (key, label, unit), tv in zip(TABLE_COLUMNS, THESIS_TABLE_5_1[eta]):
                block_entries.append(Entry(table, row, rec, key, label, unit, tv))
            run_lines.append(_run_line(row, rec, mapping[eta]))
            chk = _eta_check_line(eta, rec)
            if chk:
                run_lines.append(chk)
        add(_comparison_table(block_entries, "η"))
        add("")
        add("Runs:")
        md.extend(run_lines)
        add("")
        records3 = [recs.get(mapping[e]) for e in ETAS]
        if table.endswith("(open loop)"):
            add(_trend_sentence(records3))
            add("")
            add(_product_sentence(records3, "open loop", required=False))
        else:
            add(_product_sentence(records3, "speed control", required=True))
            add("")
            add(_trend_sentence(records3))
        add("")
        entries += block_entries

    # -- Table 5.2 --------------------------------------------------------------------------------
    add('<a id="table-52"></a>')
    add("## Table 5.2 — without and with the higher-level quality control")
    add("")
    off_rec, on_rec = recs.get(QUALITY_OFF), recs.get(S6)
    twin_note = ""
    if off_rec is not None and off_rec.scenario is not None and recs.get(S5) is not None \
            and recs[S5].scenario is not None:
        a, b = off_rec.scenario.values(), recs[S5].scenario.values()
        diff = [k for k in a if a[k] != b.get(k)]
        active = [k for k in diff if not k.startswith("control.quality.")]
        if not diff:
            twin_note = f" Resolved, it is identical to `{S5}` (all keys equal)."
        elif not active:
            twin_note = (f" It equals `{S5}` except for the switched-off loop's own settings "
                         f"({', '.join(_code(k) for k in diff)}), which then have no effect.")
        else:
            twin_note = f" It differs from `{S5}` in {', '.join(_code(k) for k in active)}."
    add(f"*Control (−)* is `{S6}` with `control.quality.enabled = false` (run `{QUALITY_OFF}`): S6 without "
        "its quality loop, so the two rows differ only by that loop; the deformation-rate and painting-speed "
        f"PIDs stay on, as in the thesis, where the quality loop is added on top of both (5.3).{twin_note} "
        f"*Control (+)* is `{S6}`. The thesis prints no paint quality; its column shows, in parentheses and "
        "starred, V_max / the thesis's stroke length (Table 4.6's definition); the thesis gives no CV.")
    add("")
    t52: list[Entry] = []
    run_lines = []
    for tag, row, rec, spec_name in (("off", "control (−)", off_rec, QUALITY_OFF), ("on", "control (+)", on_rec, S6)):
        for (key, label, unit), tv in zip(TABLE_COLUMNS, THESIS_TABLE_5_2[tag]):
            t52.append(Entry("Table 5.2", row, rec, key, label, unit, tv, row_id=tag))
        tq = _thesis_quality(tag, recs)
        t52.append(Entry("Table 5.2", row, rec, QUALITY_COLUMNS[0][0], QUALITY_COLUMNS[0][1], QUALITY_COLUMNS[0][2],
                         tq, "derived" if tq is not None else "", row_id=tag))
        t52.append(Entry("Table 5.2", row, rec, QUALITY_COLUMNS[1][0], QUALITY_COLUMNS[1][1], QUALITY_COLUMNS[1][2],
                         None, row_id=tag))
        run_lines.append(_run_line(row, rec, spec_name))
    add(_comparison_table(t52, "quality control"))
    add("")
    add("\\* not printed in the thesis: V_max / its stroke length.")
    add("")
    add("Runs:")
    md.extend(run_lines)
    add("")
    add("**Checks (thesis 5.3):**")
    add("")
    add(_direction_sentences(off_rec, on_rec))
    add("")
    entries += t52

    # -- Figures ----------------------------------------------------------------------------------
    add('<a id="figures"></a>')
    add("## Figures")
    add("")
    add("Each figure regenerates the thesis figure named in its caption, in the thesis's display units; the "
        "phases (approach, spring, snubber, hard) are shaded, dotted lines mark first contact, the hard point and "
        "the dry brush. The thesis's Figs. 5.13 (a drawing of the brush), 5.14, 5.26 and 5.29 (control "
        "schematics) have no counterpart here.")
    add("")
    section = None
    for spec, path, note in figures:
        if spec.section != section:
            section = spec.section
            add(f"### {section}")
            add("")
        nums = spec.numbers
        quote = f" (thesis caption: *{spec.thesis_caption}*)" if spec.thesis_caption else \
            " (the thesis's text gives no caption)"
        cap = f"**Fig. {nums}**{quote} — {spec.what}."
        if spec.expect:
            cap += f" Thesis: {spec.expect}."
        if spec.check is not None:
            try:
                cap += " " + spec.check(recs)
            except Exception as exc:  # a check must not stop the report
                cap += f" (check failed: {type(exc).__name__})"
        st = _status_notes(spec.runs, recs)
        if st:
            cap += " " + st
        if path is not None:
            rel = path.relative_to(out_dir).as_posix()
            add(f"![Fig. {nums}]({rel})")
            add("")
            add(cap)
        else:
            add(f"{cap} *Figure {note}.*")
        add("")

    # -- Canvas -----------------------------------------------------------------------------------
    add('<a id="stroke-on-canvas"></a>')
    add("## Stroke on canvas")
    add("")
    cpath, ppm, cnote = canvas
    intro = (f"The strokes of `{QUALITY_OFF}` (left, without quality control) and `{S6}` (right, with it) as paint "
             "on the canvas — the robot's answer to the thesis's Fig. 1.2 (a non-uniform and a uniform stroke). "
             "Both panels share the y range and the colour scale (paint deposited per area, mL/cm²); the "
             "texture is cosmetic.")
    if cpath is not None:
        add(f"![Stroke on canvas]({cpath.relative_to(out_dir).as_posix()})")
        add("")
        add(intro + f" Rendered at {_g(ppm)} px/mm (the finest of {', '.join(_g(p) for p in CANVAS_PX_PER_MM)} "
            f"px/mm whose height stays within {CANVAS_MAX_HEIGHT} px); printed at {25.4 * ppm:.0f} dpi it has its "
            "physical size.")
    else:
        add(intro + f" *Image {cnote}.*")
    st = _status_notes((QUALITY_OFF, S6), recs)
    if st:
        add("")
        add(st)
    add("")

    # -- Deviations -------------------------------------------------------------------------------
    add('<a id="deviations-from-the-thesis"></a>')
    add("## Deviations from the thesis")
    add("")
    compared = [e for e in entries if e.deviation is not None]
    flagged = [e for e in compared if e.flagged]
    undefined = [e for e in entries if e.thesis is not None and e.deviation is None]
    add(f"{len(flagged)} of the {len(compared)} compared table entries deviate by more than "
        f"{DEVIATION_LIMIT_PCT:g} % from the thesis"
        + (f"; {len(undefined)} could not be compared (undefined project value)" if undefined else "")
        + ". Each paragraph below is generated from the numbers of this run and cites causes from the list of "
          "known causes at the end of this section.")
    add("")
    by_row: dict[tuple[str, str], dict[str, Entry]] = {}
    for e in entries:
        by_row.setdefault((e.table, e.row), {})[e.key] = e
    current, current_row = None, None
    row_ids: tuple[str, ...] = ()
    ruled_out: tuple[str, ...] = ()
    for e in flagged:
        if e.table != current:
            current, current_row = e.table, None
            add(f"### {current}")
            add("")
        if e.row != current_row:
            current_row = e.row
            facts, row_ids, ruled_out = _row_facts(e.record)
            run = _code(e.record.name) if e.record is not None else "(not run)"
            add(f"#### {e.row} — run {run}")
            add("")
            if facts:
                add(facts)
                add("")
        add(_deviation_paragraph(e, by_row[(e.table, e.row)], causes, row_ids, ruled_out))
        add("")
    for e in undefined:
        rec = e.record
        why = "the run could not run" if rec is None or rec.result is None else "the value is undefined"
        add(f"- {e.table}, {e.row}, {e.label}: not compared ({why}; "
            f"{_row_status(rec)}).")
    if undefined:
        add("")
    add("### Known causes")
    add("")
    for c in causes.values():
        add(f'<a id="cause-{c.id}"></a>**{c.title}.** {c.text}')
        add("")

    # -- All runs ---------------------------------------------------------------------------------
    add('<a id="all-runs"></a>')
    add("## All runs")
    add("")
    add("T total time, L stroke length, v̄ average painting speed, A paint area, C paint consumption, φ paint quality "
        "(mean over the stroke), CV its coefficient of variation along the stroke; contact / hard: the first time "
        "the brush touched the canvas / reached its hard point. A status \"dry = X\" means the resolved scenario "
        "is identical to run X, simulated once.")
    add("")
    add(_outputs_table(records))
    add("")
    notes = _run_notes(records)
    add("### Runs that did not finish, and warnings")
    add("")
    if notes:
        md.extend(notes)
    else:
        add("Every run ended with a dry brush; no warnings.")
    add("")
    return "\n".join(md), entries


_RUN_FILES = {"timeseries.csv", "outputs.json", "events.csv", "NOT_RUN.txt"}


def _remove_stale_runs(runs_dir: Path, keep: set[str]) -> None:
    """Drop run folders of an earlier report that this plan no longer has (only folders we wrote)."""
    for d in runs_dir.iterdir():
        if d.is_dir() and d.name not in keep and {f.name for f in d.iterdir()} <= _RUN_FILES:
            shutil.rmtree(d)


def _reproduce(out_dir: str | Path, *, progress: bool = True, command: str | None = None,
               workers: int | None = None) -> Summary:
    from tqdm import tqdm

    started_wall = time.perf_counter()
    started = _dt.datetime.now(_dt.timezone.utc)
    out = Path(out_dir)
    fig_dir, runs_dir = out / "figures", out / "runs"
    out.mkdir(parents=True, exist_ok=True)
    if fig_dir.exists():
        for old in fig_dir.glob("*.png"):  # no stale figures from an earlier report
            old.unlink()
    fig_dir.mkdir(parents=True, exist_ok=True)
    runs_dir.mkdir(parents=True, exist_ok=True)

    plan = run_plan()
    seen: dict[tuple, RunRecord] = {}
    records: list[RunRecord] = []
    for spec in tqdm(plan, desc="runs", unit="run", disable=not progress, file=sys.stderr):
        records.append(_simulate_one(spec, seen))
    seconds_runs = time.perf_counter() - started_wall
    _remove_stale_runs(runs_dir, {r.name for r in records})

    figures, canvas = _make_files(figure_plan(), records, fig_dir, runs_dir, progress, workers)
    _write_outputs_csv(records, out / "outputs.csv")

    if command is None:
        command = f"python -c \"from vangogh_codegen.report.reproduce import reproduce; reproduce('{out}')\""
    text, entries = _build_report(command=command, records=records, figures=figures, canvas=canvas, out_dir=out,
                                  seconds_runs=seconds_runs, started=started)
    seconds = time.perf_counter() - started_wall
    text += f"\n---\n\nReport written in {seconds:.1f} s.\n"
    report = out / "REPORT.md"
    report.write_text(text, encoding="utf-8")
    compared = [e for e in entries if e.deviation is not None]
    return Summary(
        report=report, runs=len(records), dry=sum(r.ok for r in records),
        not_dry=[r.name for r in records if r.result is not None and not r.ok],
        failed=[r.name for r in records if r.result is None],
        first_failure=next((r.message for r in records if r.result is None), ""),
        figures=sum(1 for _, p, _ in figures if p is not None) + (canvas[0] is not None),
        figures_missing=sum(1 for _, p, _ in figures if p is None) + (canvas[0] is None),
        flagged=sum(e.flagged for e in compared), entries=len(compared), seconds=seconds,
    )


def reproduce(out_dir: str | Path, *, progress: bool = True, command: str | None = None) -> Path:
    """Simulate the thesis's chapter-5 runs and write ``out_dir/REPORT.md`` (see the module docstring).

    ``progress`` shows tqdm progress bars (on stderr) over the runs and the figures; ``command`` is the
    command line quoted in the report's header. Returns the report's path.
    """
    return _reproduce(out_dir, progress=progress, command=command).report
