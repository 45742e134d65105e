"""REPORT.md: one function per section (each returns its Markdown lines), :func:`write_report` joins
them. Every number comes from the records of this run, except the thesis's (``data``)."""

from __future__ import annotations

import datetime as _dt
import platform
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from ...results import OUTPUT_COLUMN
from ...results.atomic import atomic_write
from . import checks, deviations
from .data import DEVIATION_LIMIT_PCT, QUALITY_KEYS, TABLE_KEYS, THESIS_TABLE_5_1, THESIS_TABLE_5_2
from .deviations import Entry, known_causes
from .files import CANVAS_MAX_HEIGHT, CANVAS_PX_PER_MM, FigureSpec
from .plan import ETAS, OPEN_LOOP, QUALITY_OFF, S5, S6, THESIS_NO_HARD_POINT, RunRecord, speed_eta_run
from .text import NA, clean, code, g, md_table, num, pct, unit_text

# ----------------------------------------------------------------------------------------------
# Pieces
# ----------------------------------------------------------------------------------------------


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
        dev = pct(e.deviation)
        if e.flagged:
            dev = f"**[{dev}](#{e.anchor})**"
        thesis = num(e.thesis, e.digits) if e.thesis is not None else "—"
        if e.thesis is not None and e.thesis_note:
            thesis = f"({thesis})*"
        project = num(e.project, e.digits)
        rows.append([head, f"{e.label} ({e.unit})", thesis, project + (marker if project != NA else ""), dev])
    return md_table([first_col, "output", "thesis", "project", "deviation"], rows, "llrrr")


def _run_line(row: str, rec: RunRecord | None, spec_name: str) -> str:
    if rec is None:
        return f"- {row}: run {code(spec_name)} was not run."
    ident = code(rec.name) + (f" (identical to {code(rec.same_as)}, simulated once)" if rec.same_as else "")
    mark = "" if rec.ok else " ‡"
    hard = ""
    if rec.result is not None:
        hard = "; hard point reached" if rec.outputs.get("reached_hard_point") else "; hard point not reached"
    return f"- {row}: run {ident}{mark}: {rec.status_text()}{hard}."


def _eta_check_line(eta: float, rec: RunRecord | None) -> str:
    if rec is None or rec.eta is None or abs(rec.eta - eta) < 1e-12:
        return ""
    return (f"  ⚠ this run's canvas.eta is {g(rec.eta)}, not the {g(eta)} of the thesis's row "
            "(a preset was changed).")


def _status_notes(runs: Sequence[str], recs: Mapping[str, RunRecord]) -> str:
    notes = []
    for r in runs:
        rec = recs.get(r)
        if rec is None:
            notes.append(f"{code(r)} is not in the run plan")
        elif rec.result is None:
            notes.append(f"{code(r)} could not run ({rec.message})")
        elif not rec.ok:
            notes.append(f"{code(r)} {rec.status_text()}")
    twins = [f"{code(r)} is identical to {code(recs[r].same_as)} (simulated once; titles name "
             f"{code(recs[r].same_as)})" for r in runs if r in recs and recs[r].same_as]
    text = ("⚠ " + "; ".join(notes) + ".") if notes else ""
    if twins:
        text = (text + " " if text else "") + "; ".join(twins) + "."
    return text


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
    from importlib.metadata import version

    return (f"{text}; Python {platform.python_version()}, NumPy {version('numpy')}, "
            f"matplotlib {version('matplotlib')}")


def _scenario_text(rec: RunRecord) -> str:
    return rec.spec.preset + (f" with {rec.spec.overrides_text}" if rec.spec.overrides else "")


#: The "All runs" table's short names of the outputs, before and after the hard-point column (units and
#: digits: ``results.OUTPUT_COLUMNS``).
_ALL_RUNS_BEFORE = {"total_time_s": "T", "stroke_length_cm": "L", "average_painting_speed_cm_s": "v̄",
                    "paint_area_cm2": "A", "paint_consumption_cm2_per_mL": "C", "paint_quality_mL_per_cm": "φ",
                    "paint_quality_cv": "CV"}
_ALL_RUNS_AFTER = {"t_contact_s": "contact", "t_hard_point_s": "hard"}


def _short_header(key: str, symbol: str) -> str:
    unit = OUTPUT_COLUMN[key].unit
    return symbol if unit == "1" else f"{symbol} ({unit_text(unit)})"


def _outputs_table(records: Sequence[RunRecord]) -> str:
    header = ["run", "scenario", "status", *(_short_header(k, s) for k, s in _ALL_RUNS_BEFORE.items()), "hard point",
              *(_short_header(k, s) for k, s in _ALL_RUNS_AFTER.items())]
    rows = []
    for rec in records:
        o = rec.outputs
        hard = NA
        if rec.result is not None:
            hard = "yes" if o.get("reached_hard_point") else "no"
            want = rec.spec.preset not in THESIS_NO_HARD_POINT
            hard += " (thesis: yes)" if want else " (thesis: no)"
        status = rec.status + (f" = {rec.same_as}" if rec.same_as else "")
        rows.append([code(rec.name), _scenario_text(rec), status,
                     *(num(o.get(k), OUTPUT_COLUMN[k].digits) for k in _ALL_RUNS_BEFORE), hard,
                     *(num(o.get(k), OUTPUT_COLUMN[k].digits) for k in _ALL_RUNS_AFTER)])
    return md_table(header, rows, "lll" + "r" * len(_ALL_RUNS_BEFORE) + "l" + "r" * len(_ALL_RUNS_AFTER))


def _run_notes(records: Sequence[RunRecord]) -> list[str]:
    lines = []
    for rec in records:
        if rec.same_as:
            continue  # its twin carries the note
        if not rec.ok:
            lines.append(f"- {code(rec.name)}: status **{rec.status}** — "
                         f"{clean(rec.message) or 'no message'}")
        for w in rec.warnings:
            lines.append(f"- {code(rec.name)}: warning — {w}")
    return lines

# ----------------------------------------------------------------------------------------------
# Sections
# ----------------------------------------------------------------------------------------------


def section_header(records: Sequence[RunRecord], command: str, seconds_runs: float,
                   started: _dt.datetime) -> list[str]:
    """Title, how it was made, contents."""
    md: list[str] = []
    add = md.append
    n_dry = sum(r.ok for r in records)
    add("# Chapter 5 of the thesis, reproduced by vangogh-codegen")
    add("")
    add("This report re-runs the simulations of chapter 5 of the thesis *Dynamical compliant contact modeling of "
        "Van Gogh robotic manipulator* on this project's model (`docs/MODEL.md`, with the readings of "
        "docs/CALIBRATION.md), and sets the results beside the thesis's Tables 5.1 and 5.2 and "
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
    return md


def section_table_5_1(recs: Mapping[str, RunRecord]) -> tuple[list[str], list[Entry]]:
    """Table 5.1 twice (open loop, speed controlled), with the runs and the checks."""
    md: list[str] = []
    add = md.append
    entries: list[Entry] = []
    add('<a id="table-51"></a>')
    add("## Table 5.1 — sensitivity to the absorption coefficient η")
    add("")
    add("η in mL/(mm s) (docs/MODEL.md, Units). Deviation = (project − thesis) / thesis; deviations beyond "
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
            row = f"η = {g(eta)}"
            for key, tv in zip(TABLE_KEYS, THESIS_TABLE_5_1[eta]):
                block_entries.append(Entry(table, row, rec, key, tv))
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
            add(checks.trend_sentence(records3))
            add("")
            add(checks.product_sentence(records3, "open loop", required=False))
        else:
            add(checks.product_sentence(records3, "speed control", required=True))
            add("")
            add(checks.trend_sentence(records3))
        add("")
        entries += block_entries
    return md, entries


def section_table_5_2(recs: Mapping[str, RunRecord]) -> tuple[list[str], list[Entry]]:
    """Table 5.2 (without / with quality control), with the runs and the checks."""
    md: list[str] = []
    add = md.append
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
                         f"({', '.join(code(k) for k in diff)}), which then have no effect.")
        else:
            twin_note = f" It differs from `{S5}` in {', '.join(code(k) for k in active)}."
    add(f"*Control (−)* is `{S6}` with `control.quality.enabled = false` (run `{QUALITY_OFF}`): S6 without "
        "its quality loop, so the two rows differ only by that loop; the deformation-rate and painting-speed "
        f"PIDs stay on, as in the thesis, where the quality loop is added on top of both (5.3).{twin_note} "
        f"*Control (+)* is `{S6}`. The thesis prints no paint quality; its column shows, in parentheses and "
        "starred, V_max / the thesis's stroke length (Table 4.6's definition); the thesis gives no CV.")
    add("")
    t52: list[Entry] = []
    run_lines = []
    for tag, row, rec, spec_name in (("off", "control (−)", off_rec, QUALITY_OFF), ("on", "control (+)", on_rec, S6)):
        for key, tv in zip(TABLE_KEYS, THESIS_TABLE_5_2[tag]):
            t52.append(Entry("Table 5.2", row, rec, key, tv, row_id=tag))
        tq = checks.thesis_quality(tag, recs)  # the thesis prints no quality and no CV
        quality, cv = QUALITY_KEYS
        t52.append(Entry("Table 5.2", row, rec, quality, tq, "derived" if tq is not None else "", row_id=tag))
        t52.append(Entry("Table 5.2", row, rec, cv, None, row_id=tag))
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
    add(checks.direction_sentences(off_rec, on_rec))
    add("")
    return md, t52


def section_figures(recs: Mapping[str, RunRecord], figures: Sequence[tuple[FigureSpec, Path | None, str]],
                    out_dir: Path) -> list[str]:
    """The chapter-5 figure set, captioned with the thesis figure and the checks."""
    md: list[str] = []
    add = md.append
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
    return md


def section_canvas(recs: Mapping[str, RunRecord], canvas: tuple[Path | None, float | None, str],
                   out_dir: Path) -> list[str]:
    """The stroke on canvas, without and with quality control."""
    md: list[str] = []
    add = md.append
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
        add(intro + f" Rendered at {g(ppm)} px/mm (the finest of {', '.join(g(p) for p in CANVAS_PX_PER_MM)} "
            f"px/mm whose height stays within {CANVAS_MAX_HEIGHT} px); printed at {25.4 * ppm:.0f} dpi it has its "
            "physical size.")
    else:
        add(intro + f" *Image {cnote}.*")
    st = _status_notes((QUALITY_OFF, S6), recs)
    if st:
        add("")
        add(st)
    add("")
    return md


def section_deviations(entries: Sequence[Entry], measured: Mapping[tuple[str, str, str], str] | None = None) -> list[str]:
    """One paragraph per large deviation, and the known causes; ``measured``: (table, row, output) -> the
    sentence with the entry's measured causes."""
    measured = measured or {}
    causes = known_causes()
    md: list[str] = []
    add = md.append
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
            facts, row_ids, ruled_out = deviations.row_facts(e.record)
            run = code(e.record.name) if e.record is not None else "(not run)"
            add(f"#### {e.row} — run {run}")
            add("")
            if facts:
                add(facts)
                add("")
        add(deviations.deviation_paragraph(e, by_row[(e.table, e.row)], causes, row_ids, ruled_out,
                                           measured.get((e.table, e.row, e.key), "")))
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
    return md


def section_all_runs(records: Sequence[RunRecord]) -> list[str]:
    """The outputs of every run, and the notes on runs that did not finish."""
    md: list[str] = []
    add = md.append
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
    return md


def write_report(path: Path, *, command: str, records: list[RunRecord],
                 figures: list[tuple[FigureSpec, Path | None, str]], canvas: tuple[Path | None, float | None, str],
                 seconds_runs: float, started: _dt.datetime, started_wall: float,
                 measured: Mapping[tuple[str, str], Mapping[str, tuple]] | None = None,
                 band: Sequence[Sequence[Any]] | None = None) -> list[Entry]:
    """Write REPORT.md (every section, then the time it took); returns the table entries. ``measured``:
    ``sensitivity.measure()``'s runs, ``band``: ``sensitivity.torque_band()``'s rows (the section
    "Deviations measured"; left out when None)."""
    from . import sensitivity
    import time

    recs = {r.name: r for r in records}
    out_dir = path.parent
    t51, entries51 = section_table_5_1(recs)
    t52, entries52 = section_table_5_2(recs)
    entries = entries51 + entries52
    md = [*section_header(records, command, seconds_runs, started), *t51, *t52,
          *section_figures(recs, figures, out_dir), *section_canvas(recs, canvas, out_dir),
          *section_deviations(entries, {k: sensitivity.causes_text(x) for k, x in
                                        sensitivity.by_entry(sensitivity.sensitivities(measured)).items()}
                              if measured else None),
          *(sensitivity.section(measured) if measured else []),
          *(sensitivity.torque_band_lines(band) if band else []), *section_all_runs(records)]
    text = "\n".join(md) + f"\n---\n\nReport written in {time.perf_counter() - started_wall:.1f} s.\n"
    atomic_write(path, text)  # last, and whole: a report that is there is complete
    return entries
