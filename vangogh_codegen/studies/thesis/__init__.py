"""The thesis's chapter 5 as a study: ``reproduce(out_dir)`` simulates its runs and writes a
self-contained report.

What is written into ``out_dir``:

- ``REPORT.md``: header (what, the command, the version), Table 5.1 twice (open loop, and with the
  painting speed controlled), Table 5.2, each with the thesis's numbers beside the project's and the
  deviation in percent, the checks the thesis's text makes (trends, directions) stated with the
  numbers, the chapter-5 figure set captioned with the thesis figure each one regenerates, the stroke on
  canvas without and with quality control, a section "Deviations from the thesis" generated from the
  numbers, the outputs of every run and a note on every run that did not end with a dry brush;
- ``figures/*.png``; ``outputs.csv`` (one row per run, the keys of ``OUTPUT_KEYS``);
  ``runs/<name>/`` (each run's ``SimulationResult.write``).

Every number in the report except the thesis's (copied from its text into ``data``) is computed by the
run that writes it; nothing is cached between runs. A run that ends without a dry brush (``t_max``,
``singular``, ``error``) or cannot even be built is reported as such and never stops the report
(``runs.run_one``'s error policy); undefined values are written as "n/a" (never NaN).

Modules: ``data`` (the thesis's numbers), ``plan`` (the run plan, running it), ``checks`` (the checks of
the tables and figures), ``deviations`` (the deviation analysis and its causes), ``files`` (the figure
set, figures, run folders, outputs.csv), ``report`` (REPORT.md, one function per section), ``text``
(formatting).
"""

from __future__ import annotations

import datetime as _dt
import sys
import time
from pathlib import Path
from typing import Sequence

from ...results import OUTPUT_KEYS
from .data import DEVIATION_LIMIT_PCT, THESIS_TABLE_5_1, THESIS_TABLE_5_2
from .files import CANVAS_FILE, figure_plan, make_files, remove_stale_runs, write_outputs_csv
from .plan import (S1, S2, S2_K2, S3_03, S3_04, S4, S5, S6, QUALITY_OFF, RunRecord, RunSpec, run_plan,
                   simulate_plan)
from .report import Summary, write_report

__all__ = ["CANVAS_FILE", "DEVIATION_LIMIT_PCT", "OUTPUT_KEYS", "QUALITY_OFF", "RunRecord", "RunSpec", "S1", "S2",
           "S2_K2", "S3_03", "S3_04", "S4", "S5", "S6", "Summary", "THESIS_TABLE_5_1", "THESIS_TABLE_5_2",
           "figure_plan", "reproduce", "run_plan"]


def reproduce(out_dir: str | Path, *, progress: bool = True, command: str | None = None,
              plan: Sequence[RunSpec] | None = None, workers: int | None = None) -> Summary:
    """Simulate the thesis's chapter-5 runs and write ``out_dir/REPORT.md`` (see the module docstring).

    ``progress`` shows tqdm progress bars (on stderr); ``command`` is the command line quoted in the
    report's header; ``plan`` replaces :func:`run_plan`; ``workers`` draw the figures and write the
    files (None: up to 4). Returns a :class:`Summary` (``.report`` is the path of REPORT.md). A folder
    that cannot be written raises ``OSError``.
    """
    from tqdm import tqdm

    started_wall = time.perf_counter()
    started = _dt.datetime.now(_dt.timezone.utc)
    out = Path(out_dir)
    fig_dir, runs_dir = out / "figures", out / "runs"
    out.mkdir(parents=True, exist_ok=True)
    (out / "REPORT.md").unlink(missing_ok=True)  # written last: while it is missing, the folder is not complete
    if fig_dir.exists():
        for old in fig_dir.glob("*.png"):  # no stale figures from an earlier report
            old.unlink()
    fig_dir.mkdir(parents=True, exist_ok=True)
    runs_dir.mkdir(parents=True, exist_ok=True)

    specs = list(run_plan() if plan is None else plan)
    records = simulate_plan(tqdm(specs, desc="runs", unit="run", disable=not progress, file=sys.stderr))
    seconds_runs = time.perf_counter() - started_wall
    remove_stale_runs(runs_dir, {r.name for r in records})

    figures, canvas = make_files(records, fig_dir, runs_dir, progress, workers)
    write_outputs_csv(records, out / "outputs.csv")

    if command is None:
        command = f"python -c \"from vangogh_codegen.studies.thesis import reproduce; reproduce('{out}')\""
    measured = band = None
    if plan is None:  # the full report: every candidate cause of a deviation changed alone, by runs
        from . import sensitivity

        measured, band = sensitivity.measure(workers=1), sensitivity.torque_band(workers=1)
    entries = write_report(out / "REPORT.md", command=command, records=records, figures=figures, canvas=canvas,
                           seconds_runs=seconds_runs, started=started, started_wall=started_wall,
                           measured=measured, band=band)
    compared = [e for e in entries if e.deviation is not None]
    return Summary(
        report=out / "REPORT.md", runs=len(records), dry=sum(r.ok for r in records),
        not_dry=[r.name for r in records if r.result is not None and not r.ok],
        failed=[r.name for r in records if r.result is None],
        first_failure=next((r.message for r in records if r.result is None), ""),
        figures=sum(1 for _, p, _ in figures if p is not None) + (canvas[0] is not None),
        figures_missing=sum(1 for _, p, _ in figures if p is None) + (canvas[0] is None),
        flagged=sum(e.flagged for e in compared), entries=len(compared),
        seconds=time.perf_counter() - started_wall,
    )
