"""``vangogh reproduce``: the chapter-5 report (REPORT.md, figures, outputs.csv, runs/).

The full report takes 15-45 s here, depending on the load (the simulations take under a second; the
figures and the time-series CSVs take the rest), so it is built once, in one test marked slow. A second, small case
runs the machinery on a reduced run plan in which runs fail or never touch the canvas.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest

import report_tables as rt
from conftest import needs_cc, require
from vangogh_codegen.studies import thesis as rp

pytestmark = needs_cc

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
NAN = re.compile(r"\bnan\b", re.IGNORECASE)
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)]+)\)")




def _section(text: str, title: str) -> str:
    """The Markdown from the heading that starts with ``title`` to the next heading of the same level."""
    m = re.search(rf"^(#+) {re.escape(title)}.*$", text, re.MULTILINE)
    assert m, f"no heading {title!r}"
    level = len(m.group(1))
    rest = text[m.end():]
    nxt = re.search(rf"^#{{1,{level}}} ", rest, re.MULTILINE)
    return rest[: nxt.start()] if nxt else rest


def _check_report_structure(report: Path) -> None:
    """The sections and their fixed sentences (the numbers: _check_report_numbers)."""
    text = report.read_text(encoding="utf-8")
    t51 = _section(text, "Table 5.1")
    t52 = _section(text, "Table 5.2")
    assert t51.count("| thesis | project | deviation |") == 2  # open loop, speed controlled
    assert t52.count("| thesis | project | deviation |") == 1
    assert "stroke length × η" in t51 and "shortens the stroke" in t52
    assert "## Deviations from the thesis" in text and "### Known causes" in text
    assert "Every number in this report is computed by this run" in text
    assert "vangogh-codegen" in text.split("## Table 5.1")[0]

#: REPORT.md's "All runs" columns (its legend: T total time, L stroke length, ...) -> output keys
ALL_RUNS_COLUMNS = {
    "T (s)": "total_time_s", "L (cm)": "stroke_length_cm", "v̄ (cm/s)": "average_painting_speed_cm_s",
    "A (cm²)": "paint_area_cm2", "C (cm²/mL)": "paint_consumption_cm2_per_mL",
    "φ (mL/cm)": "paint_quality_mL_per_cm", "CV": "paint_quality_cv", "contact (s)": "t_contact_s",
    "hard (s)": "t_hard_point_s",
}
#: the report's flag: "deviations beyond 10 % are in bold and link to their paragraph" (issue 16)
FLAG_PCT = 10.0


def plan_outputs() -> dict[str, tuple[dict, float]]:
    """Every run of the plan simulated here, independently of the study: name -> (outputs, V_max in mL)."""
    from vangogh_codegen import Scenario, simulate

    out = {}
    for spec in rp.run_plan():
        scenario = Scenario.preset(spec.preset).with_overrides(dict(spec.overrides))
        r = simulate(scenario, check=False)
        out[spec.name] = (r.outputs, r.V_max * 1e6)
    return out


def printed(value, key: str) -> str:
    from vangogh_codegen.results import OUTPUT_COLUMN

    return "n/a" if value is None else f"{value:.{OUTPUT_COLUMN[key].digits}f}"


def _check_report_numbers(report: Path, runs: dict[str, tuple[dict, float]]) -> None:
    """Every project value of the comparison tables is the run's output (to the printed digits), every
    thesis value the thesis's (its text), every deviation (project - thesis) / thesis, and every entry
    beyond 10 % is bold, links to its paragraph, and that paragraph gives its numbers."""
    from vangogh_codegen.results import OUTPUT_COLUMNS

    text = report.read_text(encoding="utf-8")
    thesis_path = rt.thesis_text()
    if thesis_path is None:
        require("thesis")
    thesis = rt.thesis_tables(thesis_path.read_text(encoding="utf-8"))
    assert sorted(thesis) == ["5.1", "5.2"] and len(thesis["5.1"]) == 3 and len(thesis["5.2"]) == 2
    by_label = {c.label: c.key for c in OUTPUT_COLUMNS}
    paragraphs = {m.group(1): line for line in text.splitlines()
                  for m in re.finditer(r'<a id="(dev-[^"]+)"></a>', line)}
    tables = rt.comparison_tables(text)
    chapters = [t.chapter.split(" —")[0] for t in tables]
    assert chapters.count("Table 5.1") == 2 and chapters.count("Table 5.2") == 1, chapters
    compared = flagged = 0
    anchors = set()
    for t in tables:
        m = re.match(r"Table (5\.\d)\b", t.chapter)
        number = m.group(1) if m else None
        group_col = t.header[0]
        assert t.runs and set(t.runs) == {r[group_col] for r in t.rows}, (t.heading, t.runs)
        for row in t.rows:
            group, cell = row[group_col], row["output"]
            key = by_label[cell.rsplit(" (", 1)[0]]
            outputs, v_max_ml = runs[t.runs[group]]
            project = outputs[key]
            assert row["project"] == printed(project, key), (t.heading, group, key, row)
            # the thesis's value: its table (thesis.txt), or derived (starred), or none ("—")
            row_key = group.removeprefix("η = ").replace("−", "-")
            if number in thesis:  # a table of the thesis: its values from its text
                tv = thesis[number][row_key].get(key)
            else:  # a comparison the thesis prints elsewhere: the deviation against the printed value
                tv = None if row["thesis"] == "—" else float(row["thesis"].strip("()*"))
            if row["thesis"] == "—":
                assert tv is None and rt.deviation(row["deviation"]) is None, row
                continue
            if row["thesis"].endswith("*") and number in thesis:  # V_max / the thesis's stroke length (4.6)
                assert tv is None and key == "paint_quality_mL_per_cm", row
                tv = v_max_ml / thesis[number][row_key]["stroke_length_cm"]
                assert row["thesis"] == f"({tv:.3f})*", (row, tv)
            else:
                assert float(row["thesis"].strip("()*")) == tv, (t.heading, group, key, row["thesis"], tv)
            dev = rt.deviation(row["deviation"])
            assert dev is not None, row
            pct, anchor, bold = dev
            want = 100.0 * (project - tv) / tv
            assert pct == pytest.approx(want, abs=0.05 + 1e-9), (t.heading, group, key, pct, want)
            compared += 1
            assert bold == (abs(want) > FLAG_PCT) == (anchor is not None), (t.heading, group, key, row)
            if bold:
                flagged += 1
                anchors.add(anchor)
                para = paragraphs.get(anchor)
                assert para, f"no paragraph for {anchor}"
                assert f"project {row['project']} " in para and f"{pct:+.1f} %" in para, (anchor, para)
                thesis_shown = row["thesis"].strip("()*")
                assert f"thesis {thesis_shown}" in para, (anchor, para)
    # no paragraph without its flagged cell, and the section's count is the tables' count
    assert anchors == {a for a in paragraphs if a.startswith("dev-table-")}, set(paragraphs) ^ anchors
    m = re.search(r"(\d+) of the (\d+) compared table entries deviate by more than 10 %", text)
    assert m and (int(m.group(1)), int(m.group(2))) == (flagged, compared), (m and m.group(0), flagged, compared)
    assert flagged > 0 and compared >= 40

    # the All runs table: every run, its status and every output, to the printed digits
    (all_runs,) = [t for t in rt.tables(text) if t.header[:2] == ["run", "scenario"]]
    unknown = set(all_runs.header) - set(ALL_RUNS_COLUMNS) - {"run", "scenario", "status", "hard point"}
    assert not unknown, f"columns this test does not check: {unknown}"
    assert [r["run"].strip("`") for r in all_runs.rows] == list(runs)
    for r in all_runs.rows:
        outputs, _ = runs[r["run"].strip("`")]
        for col, key in ALL_RUNS_COLUMNS.items():
            assert r[col] == printed(outputs[key], key), (r["run"], col, r[col], outputs[key])
        assert r["hard point"].startswith("yes" if outputs["reached_hard_point"] else "no"), r


def _check_every_figure_exists_as_png(report: Path) -> None:
    text = report.read_text(encoding="utf-8")
    images = IMAGE.findall(text)
    assert len(images) >= 20
    for rel in images:
        p = report.parent / rel
        assert p.is_file(), rel
        assert p.read_bytes()[:8] == PNG_MAGIC, rel
    for number in ("5.1", "5.5", "5.8", "5.12", "5.17", "5.19", "5.24", "5.28", "5.30", "5.32"):
        assert f"**Fig. {number}" in text, number
    canvas = report.parent / "figures" / rp.CANVAS_FILE
    assert f"figures/{rp.CANVAS_FILE}" in images
    assert canvas.read_bytes()[:8] == PNG_MAGIC
    assert re.search(r"Rendered at [\d.]+ px/mm", text)


def _check_outputs_csv_has_a_row_per_run_and_no_nan(report: Path) -> None:
    from vangogh_codegen import Scenario

    plan = rp.run_plan()
    with (report.parent / "outputs.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["run"] for r in rows] == [s.name for s in plan]
    # every preset of the thesis's arm (the other arm kinds' are beyond the thesis)
    assert {n for n in Scenario.presets() if Scenario.preset(n).kind == "planar2"} <= {r["run"] for r in rows}
    assert set(rp.OUTPUT_KEYS) <= set(rows[0])
    for r in rows:
        assert r["status"] in ("dry", "t_max", "singular", "error")
        assert (report.parent / "runs" / r["run"]).is_dir()
    assert not NAN.search((report.parent / "outputs.csv").read_text())
    assert not NAN.search(report.read_text(encoding="utf-8"))


def _check_runs_that_do_not_end_dry_are_reported(report: Path) -> None:
    text = report.read_text(encoding="utf-8")
    with (report.parent / "outputs.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    notes = _section(text, "Runs that did not finish")
    for r in rows:
        if r["status"] != "dry" and not r["same_as"]:
            assert f"`{r['run']}`: status **{r['status']}**" in notes


@pytest.mark.slow
def test_full_report(tmp_path: Path) -> None:
    """One full report (one test, so that pytest-xdist builds it once), checked from several sides."""
    path = rp.reproduce(tmp_path, progress=False).report
    assert path == tmp_path / "REPORT.md"
    _check_report_structure(path)
    _check_report_numbers(path, plan_outputs())
    _check_every_figure_exists_as_png(path)
    _check_outputs_csv_has_a_row_per_run_and_no_nan(path)
    _check_runs_that_do_not_end_dry_are_reported(path)


def test_reproduce_survives_failed_and_empty_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A run that cannot run, one that never touches the canvas: no crash, no NaN, plain notes."""
    from vangogh_codegen.runtime import simulate as simulate_mod
    from vangogh_codegen.runtime.errors import SimulationError

    real = simulate_mod.simulate

    def fake(scenario, **kw):
        if scenario.name == rp.S6:
            raise SimulationError("injected failure")
        if scenario.name == rp.S2:  # stop before the brush reaches the canvas (contact at ~0.3 s)
            return real(scenario.with_overrides({"sim.t_max": 0.05}), **kw)
        return real(scenario, **kw)

    small = [rp.RunSpec(n, n) for n in (rp.S1, rp.S2, rp.S5, rp.S6)]
    small.append(rp.RunSpec("bad-override", rp.S2, (("canvas.eta", -1.0),)))
    monkeypatch.setattr(simulate_mod, "simulate", fake)
    summary = rp.reproduce(tmp_path, progress=False, command="test", plan=small)
    text = summary.report.read_text(encoding="utf-8")
    assert summary.failed == [rp.S6, "bad-override"]
    assert "injected failure" in text and "could not run" in text
    assert "never reached the canvas" in text  # the s2 stand-in's message
    assert not NAN.search(text)
    assert not NAN.search((tmp_path / "outputs.csv").read_text())
    for rel in IMAGE.findall(text):
        assert (tmp_path / rel).is_file()
    with (tmp_path / "outputs.csv").open(newline="") as fh:
        assert len(list(csv.DictReader(fh))) == len(small)


def test_cli_reproduce_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from vangogh_codegen.cli import main

    f = tmp_path / "file"
    f.write_text("x")
    assert main(["reproduce", "--out", str(f), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vangogh: error:")
    assert main(["reproduce", "--bogus"]) == 2
