"""Deviations measured: every candidate cause of a Table 5.1 / 5.2 deviation changed alone, by runs.

For each table row (a preset plus its row's overrides) and each candidate (one setting the thesis leaves
open or that this project chose), the row's run is repeated with that one change (``runs.run_one``);
the sensitivity table of an entry lists the entry's value under each candidate, largest effect first.
Besides, the thesis's own tables are checked for internal consistency (stroke x eta in Table 5.1,
area / stroke in both), and the torque band in which the thesis's 5.1.2 holds is measured.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from ...results import OUTPUT_COLUMN
from .data import DEVIATION_LIMIT_PCT, TABLE_KEYS, THESIS_TABLE_5_1, THESIS_TABLE_5_2
from .plan import ETAS, OPEN_LOOP, QUALITY_OFF, S2, S5, S6
from .text import deviation_pct, finite, g

#: (id, what changes, overrides in thesis units): each changed alone on a row's run
CANDIDATES: tuple[tuple[str, str, tuple[tuple[str, Any], ...]], ...] = (
    ("one_sided", "hard point one-sided (left when λ < 0) instead of held", (("brush.hard_point", "one_sided"),)),
    ("width", "g = δ / (L_b − h) (5.1.4: z = 1.5 on the hard point) instead of δ / L_b (3.29)",
     (("brush.width_reading", "hard_point"),)),
    ("torques_first", "torques (4.33, 1.50) N m (the first calibration)", (("robot.tau1", 4.33), ("robot.tau2", 1.5))),
    ("torques_thesis", "the thesis's torques (3.0, 2.6) N m (5.1.1)", (("robot.tau1", 3.0), ("robot.tau2", 2.6))),
    ("damping_low", "joint damping 0.5 N m s/rad instead of 0.9 (Table 4.4's low end)", (("robot.damping", 0.5),)),
    ("damping_high", "joint damping 1.0 N m s/rad (Table 4.4's high end)", (("robot.damping", 1.0),)),
    ("approach", "S1's start (brush 29 cm from the canvas) instead of S2's (8 cm)",
     (("robot.q1", -90.0), ("robot.q2", 15.0))),
    ("b2_si", "b2 read as 1 N s/m (0.01 N s/cm) instead of 1 N s/cm", (("brush.b2", 0.01),)),
    ("no_limit", "no torque limit (50 N m) instead of 5 N m", (("robot.tau_max1", 50.0), ("robot.tau_max2", 50.0))),
)

#: the rows of the thesis's tables: (table, row, preset, the row's overrides, thesis values)
ROWS: tuple[tuple[str, str, str, tuple[tuple[str, Any], ...], tuple[float, ...]], ...] = (
    *(("Table 5.1 (open loop)", f"η = {g(eta)}", OPEN_LOOP[eta], (), THESIS_TABLE_5_1[eta]) for eta in ETAS),
    *(("Table 5.1 (speed control)", f"η = {g(eta)}", S5, (("canvas.eta", eta),), THESIS_TABLE_5_1[eta])
      for eta in ETAS),
    ("Table 5.2", "control (−)", S6, (("control.quality.enabled", False),), THESIS_TABLE_5_2["off"]),
    ("Table 5.2", "control (+)", S6, (), THESIS_TABLE_5_2["on"]),
)
assert QUALITY_OFF.startswith(S6) and OPEN_LOOP[0.2] == S2

#: agreements that hold by construction, not by simulation: (table, row, output) -> why
BY_CONSTRUCTION: dict[tuple[str, str, str], str] = {
    ("Table 5.2", "control (+)", "stroke_length_cm"):
        "the quality loop holds φ at its setpoint 0.5 mL/cm, so the stroke is V_max / φ_d = 25.6 cm by construction",
    ("Table 5.2", "control (+)", "paint_area_cm2"): "follows the stroke length, which the setpoint fixes",
    ("Table 5.2", "control (+)", "paint_consumption_cm2_per_mL"): "paint area / V_max, fixed by the setpoint",
}


@dataclass
class Sensitivity:
    table: str
    row: str
    key: str
    thesis: float
    base: float | None
    values: list[tuple[str, float | None, str]]  # (candidate label, value, status)

    @property
    def deviation(self) -> float | None:
        return deviation_pct(self.base, self.thesis)


#: torque pairs (N m) on S2 for the 5.1.2 table: the first calibration, the presets', and neighbours
TORQUE_PAIRS: tuple[tuple[float, float], ...] = (
    (4.33, 1.5), (4.6, 1.6), (5.0, 1.6), (4.6, 1.85), (4.75, 2.05), (4.9, 2.25), (5.0, 2.0),
)
#: the brush stiffer than the thesis's hard brush, each alone (5.1.2: the hard point is then not reached)
STIFFER: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...] = (
    ("k2 = 0.6", (("brush.k2", 0.6),)), ("k1 = 0.5", (("brush.k1", 0.5),)), ("b2 = 1.5", (("brush.b2", 1.5),)),
)


def _contact_task(item: tuple[str, tuple[tuple[str, Any], ...]]) -> tuple[str, dict[str, Any], bool]:
    """(status, outputs, contact lost after first touch) of one run."""
    from ...runs import run_one
    from ...scenario import Scenario

    preset, overrides = item
    out = run_one(Scenario.preset(preset), dict(overrides))
    r = out.result
    lost = r is not None and any(e.from_phase == "spring" and e.phase == "approach" for e in r.events)
    return out.status, dict(out.outputs or {}), lost


def torque_band(*, workers: int | None = 1) -> list[list[Any]]:
    """Per torque pair: S2's time from contact to the hard point, share of the stroke, stroke length
    and average speed; for each stiffer brush whether it reaches the hard point and loses contact."""
    from ...runs import map_runs

    items = []
    for t1, t2 in TORQUE_PAIRS:
        base = (("robot.tau1", t1), ("robot.tau2", t2))
        items.append((S2, base))
        items.extend((S2, (*base, *over)) for _, over in STIFFER)
    done = map_runs(_contact_task, items, workers=workers, progress=False, desc="5.1.2").values
    rows, k = [], 1 + len(STIFFER)
    for i, (t1, t2) in enumerate(TORQUE_PAIRS):
        (st, o, _), *stiff = done[k * i: k * (i + 1)]
        reach = (o["t_hard_point_s"] - o["t_contact_s"]) if o.get("reached_hard_point") else None
        rows.append([t1, t2, st, reach, o.get("stroke_length_cm"), o.get("average_painting_speed_cm_s"),
                     *[(bool(so.get("reached_hard_point")), lost) for _, so, lost in stiff]])
    return rows


def torque_band_lines(rows: Sequence[Sequence[Any]]) -> list[str]:
    md = ["### Which of the thesis's statements hold together (5.1.1, 5.1.2, Table 5.1)", ""]
    md.append("S2 with each torque pair (N m), the hard point held: the time from first contact to the hard "
              "point, the stroke and its average speed; then, for each stiffer brush, whether it reaches the "
              "hard point and whether contact is lost. 5.1.2 wants: reached with the thesis's brush, not "
              "reached and contact lost with each stiffer one; Table 5.1 wants 25 cm at 4.17 cm/s.")
    md.append("")
    md.append("| τ1 | τ2 | status | contact → hard point (s) | stroke (cm) | speed (cm/s) | "
              + " | ".join(n for n, _ in STIFFER) + " |")
    md.append("|---|---|---|---|---|---|" + "---|" * len(STIFFER))
    for t1, t2, st, reach, L, v, *stiff in rows:
        cells = [f"{'reached' if hit else 'not reached'}, {'contact lost' if lost else 'contact kept'}"
                 for hit, lost in stiff]
        md.append(f"| {t1:g} | {t2:g} | {st} | {'never' if reach is None else f'{reach:.2f}'} | "
                  f"{'—' if L is None else f'{L:.1f}'} | {'—' if v is None else f'{v:.2f}'} | " + " | ".join(cells) + " |")
    md.append("")
    md.append("With b2 = 1 N s/cm the snubber's damper brakes the brush within millimetres, so the hard point is "
              "reached only by a static force surplus, and the three brushes differ by 0.15 N (k2) at the hard "
              "point: a stiffer brush is stopped only when the arm's sliding along y takes the surplus away "
              "before it arrives. That happens only with τ2 near 2 N m, above link 2's largest gravity torque "
              "(1.14 N m), and then the stroke runs at 8-9 cm/s: 5.1.2's lost contact and Table 5.1's 25 cm at "
              "4.17 cm/s do not hold together. The presets keep 5.1.1-5.1.2 (the hard point reached and held, "
              "contact lost when stiffer) and report Table 5.1's deviation with the first calibration's torques "
              "in the sensitivity tables above.")
    md.append("")
    return md


def _task(item: tuple[str, tuple[tuple[str, Any], ...]]) -> tuple[str, dict[str, Any]]:
    from ...runs import run_one
    from ...scenario import Scenario

    preset, overrides = item
    out = run_one(Scenario.preset(preset), dict(overrides), keep_result=False)
    return out.status, dict(out.outputs or {})


def measure(*, workers: int | None = 1, progress: bool = False) -> dict[tuple[str, str], dict[str, tuple]]:
    """(table, row) -> {"base" or candidate id: (status, outputs)}: each row's run and its variations."""
    from ...runs import map_runs

    items, where = [], []
    for table, row, preset, row_over, _ in ROWS:
        items.append((preset, row_over))
        where.append((table, row, "base"))
        for cid, _, over in CANDIDATES:
            items.append((preset, (*row_over, *over)))
            where.append((table, row, cid))
    done = map_runs(_task, items, workers=workers, progress=progress, desc="sensitivity").values
    out: dict[tuple[str, str], dict[str, tuple]] = {}
    for (table, row, cid), value in zip(where, done):
        out.setdefault((table, row), {})[cid] = value
    return out


def _capacity_ml(preset: str) -> float:
    from ...scenario import Scenario

    return float(Scenario.preset(preset).get("brush.capacity"))


def sensitivities(measured: Mapping[tuple[str, str], Mapping[str, tuple]]) -> list[Sensitivity]:
    """One :class:`Sensitivity` per table entry off by more than the limit, candidates by effect."""
    labels = {cid: text for cid, text, _ in CANDIDATES}
    found = []
    for table, row, preset, _, thesis in ROWS:
        runs = measured[(table, row)]
        pairs = list(zip(TABLE_KEYS, thesis))
        if table == "Table 5.2":  # the thesis prints no quality: its definition on its numbers (Table 4.6)
            pairs.append(("paint_quality_mL_per_cm", _capacity_ml(preset) / thesis[1]))
        for key, want in pairs:
            base = finite(runs["base"][1].get(key))
            dev = deviation_pct(base, want)
            if dev is None or abs(dev) <= DEVIATION_LIMIT_PCT:
                continue
            vals = [(labels[c], finite(runs[c][1].get(key)), runs[c][0]) for c in labels]
            vals.sort(key=lambda v: -abs(v[1] - base) if v[1] is not None else 0.0)
            found.append(Sensitivity(table, row, key, want, base, vals))
    return found


def consistency_lines() -> list[str]:
    """The thesis's tables checked against themselves (no simulation)."""
    lines = []
    prods = {eta: row[1] * eta for eta, row in THESIS_TABLE_5_1.items()}
    lines.append("- Table 5.1: stroke × η = " + ", ".join(f"{p:.3f}" for p in prods.values())
                 + " cm mL/(mm s) in its three rows: the stroke lengths are 5 / η, a formula rather than "
                   "three simulations (a simulated stroke also depends on η through friction and time).")
    ratios = [r[3] / r[1] for r in (*THESIS_TABLE_5_1.values(), *THESIS_TABLE_5_2.values())]
    lines.append("- Area / stroke = " + ", ".join(f"{x:.3f}" for x in ratios)
                 + " cm in all five rows: a stroke width of 2.08 cm = 1.30 × the 16 mm brush, constant, though "
                   "(3.28) makes it grow with the deformation from 1.0 b_w (first touch) to 1.4 b_w (hard point, "
                   "g = δ / L_b) or 1.5 b_w (g = δ / δ_hard).")
    cons = [r[4] * 12.8 / r[3] for r in (*THESIS_TABLE_5_1.values(), *THESIS_TABLE_5_2.values())]
    lines.append("- Consumption × 12.8 mL / area = " + ", ".join(f"{x:.3f}" for x in cons)
                 + ": consumption is area / V_max, as Table 4.6 defines it.")
    return lines


def _num(v: float | None, key: str) -> str:
    return "—" if v is None else f"{v:.{OUTPUT_COLUMN[key].digits}f}"


def by_entry(found: Sequence[Sensitivity]) -> dict[tuple[str, str, str], Sensitivity]:
    return {(x.table, x.row, x.key): x for x in found}


def causes_text(x: Sensitivity, top: int = 3) -> str:
    """The entry's largest measured effects, for its deviation paragraph."""
    parts = []
    for text, v, status in x.values[:top]:
        if v is None:
            continue
        dev = deviation_pct(v, x.thesis)
        parts.append(f"{text}: {_num(v, x.key)} ({'—' if dev is None else f'{dev:+.1f} %'} from the thesis"
                     + ("" if status == "dry" else f", {status}") + ")")
    why = BY_CONSTRUCTION.get((x.table, x.row, x.key))
    head = f"By construction: {why}. " if why else ""
    return (head + "Measured, each changed alone, largest effect first ([Deviations measured](#deviations-measured)): "
            + "; ".join(parts) + ".")


def section(measured: Mapping[tuple[str, str], Mapping[str, tuple]]) -> list[str]:
    """REPORT.md's "Deviations measured" section."""
    md = ['<a id="deviations-measured"></a>', "## Deviations measured", ""]
    md.append(f"For every Table 5.1 / 5.2 entry off by more than {DEVIATION_LIMIT_PCT:g} %, the row's run repeated "
              "with each candidate cause changed alone (everything else as in the row's run), largest effect "
              "first. Δ is the change from the row's run; a candidate that moves the entry towards the thesis "
              "has a smaller |deviation|.")
    md.append("")
    for s in sensitivities(measured):
        label = OUTPUT_COLUMN[s.key].label
        why = BY_CONSTRUCTION.get((s.table, s.row, s.key))
        md.append(f"### {s.table}, {s.row}: {label} — thesis {_num(s.thesis, s.key)}, "
                  f"here {_num(s.base, s.key)} ({s.deviation:+.1f} %)")
        md.append("")
        if why:
            md.append(f"By construction: {why}.")
            md.append("")
        md.append("| changed alone | value | Δ | deviation from the thesis | status |")
        md.append("|---|---|---|---|---|")
        for text, v, status in s.values:
            dv = "—" if v is None or s.base is None else f"{v - s.base:+.{OUTPUT_COLUMN[s.key].digits}f}"
            dev = deviation_pct(v, s.thesis)
            md.append(f"| {text} | {_num(v, s.key)} | {dv} | {'—' if dev is None else f'{dev:+.1f} %'} | {status} |")
        md.append("")
    agreed = [(t, r, k, why) for (t, r, k), why in BY_CONSTRUCTION.items()]
    md.append("Agreements by construction (not reproductions): "
              + "; ".join(f"{t} {r} {OUTPUT_COLUMN[k].label}: {why}" for t, r, k, why in agreed) + ".")
    md.append("")
    md.append("### The thesis's tables checked against themselves")
    md.append("")
    md.extend(consistency_lines())
    md.append("")
    return md


__all__ = ["CANDIDATES", "ROWS", "Sensitivity", "consistency_lines", "measure", "section", "sensitivities"]
