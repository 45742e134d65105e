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

from conftest import needs_cc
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


def _check_report_tables_carry_the_thesis_numbers_and_deviations(report: Path) -> None:
    text = report.read_text(encoding="utf-8")
    t51 = _section(text, "Table 5.1")
    t52 = _section(text, "Table 5.2")
    for section in (t51, t52):
        assert "| thesis | project | deviation |" in section
    # Table 5.1 appears twice (open loop, speed controlled), each with every thesis number
    assert t51.count("| thesis | project | deviation |") == 2
    for row in rp.THESIS_TABLE_5_1.values():
        for v in row:
            assert t51.count(f"| {v:.2f} |") >= 2 or t51.count(f"{v:.2f}") >= 2, v
    for row in rp.THESIS_TABLE_5_2.values():
        for v in row:
            assert f"| {v:.2f} |" in t52, v
    # deviation cells: a signed percentage or n/a, never empty
    devs = re.findall(r"\| ([^|]*) \|$", t51 + t52, re.MULTILINE)
    devs = [d for d in devs if d.strip() not in ("deviation", "---:")]
    assert devs and all(re.search(r"[+-]\d+\.\d %|n/a", d) for d in devs)
    assert "stroke length × η" in t51 and "shortens the stroke" in t52
    assert "## Deviations from the thesis" in text and "### Known causes" in text
    assert "Every number in this report is computed by this run" in text
    assert "vangogh-codegen" in text.split("## Table 5.1")[0]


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
    assert set(Scenario.presets()) <= {r["run"] for r in rows}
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
    _check_report_tables_carry_the_thesis_numbers_and_deviations(path)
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
