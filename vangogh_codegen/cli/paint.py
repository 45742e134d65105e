"""``vangogh paint DRAWING [--out DIR] [--workers N] [--no-animation] [--px-per-mm X] [--report MD] [--json]``.

Paints a drawing (a TOML drawing or an SVG file; docs/PAINTING.md): every stroke simulated on the
compiled painting model, then ``strokes.csv``, ``canvas.png``, ``painting.gif`` and ``painting.json``
written into ``--out`` as a whole (default ``out/paint/<drawing name>``). stdout: one line per stroke
(its status and how far the tip left the path) and the summary; ``--json`` prints strokes.csv's rows.
``--report REPORT.md`` also puts a section on the painting into that Markdown file (``make demo``).

Exit codes, as ``vangogh sweep``: 0 when every stroke is accounted for, failed strokes included (a
stroke that failed is a row with its status and reason, and the painting still completes; they are
counted on stdout and named in one warning line); 1 when strokes were lost to the infrastructure (a
worker process died twice running them: their rows say ``lost``) or the files could not be written;
2 a bad drawing (an empty path, a point out of reach, a malformed colour, a file that is not TOML, an
unknown key: one line naming the file, the stroke and the field) or bad options, before any run.
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path
from typing import Any

from .common import (EXIT_FAILED, EXIT_OK, UsageError, checked_out, error, json_default, log, progress,
                     write_failed)


def _cmd_paint(args: argparse.Namespace) -> int:
    from vangogh_codegen.painting import load_drawing, paint
    from vangogh_codegen.painting.paint import check_kinds, default_runner

    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers {args.workers}: give a whole number >= 1")
    if not 0.1 <= args.px_per_mm <= 20:
        raise UsageError(f"--px-per-mm {args.px_per_mm:g}: give a number in [0.1, 20]")
    drawing = load_drawing(args.drawing)  # DrawingError (a ScenarioError): exit 2
    check_kinds(drawing, default_runner(drawing))  # its runner's kinds and reach, before --out is made
    out = checked_out(args.out or str(Path("out") / "paint" / Path(args.drawing).stem))
    report = Path(args.report) if args.report else None
    if report is not None and (report.is_dir() or not report.parent.is_dir()):
        raise UsageError(f"--report {report}: give a Markdown file in an existing folder")
    painting = paint(drawing, workers=args.workers, progress=progress(args))
    try:
        files = painting.write(out, px_per_mm=args.px_per_mm, animation=not args.no_animation)
        if report is not None:
            from vangogh_codegen.painting.section import insert_section, section

            insert_section(report, section(painting, files, report.parent))
            files["report"] = report
    except OSError as exc:
        raise write_failed(out, exc) from None
    rows = painting.rows()
    if args.json:
        print(json.dumps({"drawing": drawing.name, "runner": painting.runner, "strokes": len(rows),
                          "failed": len(painting.failed), "status_counts": painting.status_counts(),
                          "workers": painting.workers, "wall_time_s": painting.wall_time_s,
                          "columns": painting.columns, "rows": rows, "files": {k: str(v) for k, v in files.items()}},
                         default=json_default, allow_nan=False))
    else:
        for r in rows:
            dev = "" if r["deviation_max_mm"] is None else f", {r['deviation_max_mm']:.1f} mm off the path at most"
            msg = f": {r['message']}" if r["message"] else ""
            print(f"stroke {r['stroke']:>3} {r['colour']} {r['status']}{dev}{msg}")
        print(painting.summary())
    log.info("wrote %s", ", ".join(str(p) for p in files.values()))
    if painting.failed:
        first = painting.failed[0]
        error_text = (f"{len(painting.failed)} of {len(rows)} strokes are not on the canvas (first: stroke "
                      f"{first.index}, {first.status}: {first.message}); their rows in {files['strokes.csv']} "
                      "give the reason")
        if painting.lost:
            error(error_text)
            return EXIT_FAILED
        warnings.warn(error_text, stacklevel=2)
    return EXIT_OK


def register(sub: Any) -> None:
    """``vangogh paint``'s parser."""
    p = sub.add_parser("paint", help="paint a drawing (TOML or SVG): every stroke simulated, then canvas.png, "
                       "strokes.csv and painting.gif")
    p.add_argument("drawing", metavar="DRAWING", help="a drawing: .toml (docs/PAINTING.md) or .svg")
    p.add_argument("--out", metavar="DIR", help="output folder (default: out/paint/<drawing's file name>)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes (default: all cores; 1 runs in this process)")
    p.add_argument("--px-per-mm", type=float, default=2.0, metavar="X",
                   help="canvas.png's resolution (default 2 pixels per mm)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--no-animation", action="store_true", help="do not write painting.gif")
    p.add_argument("--report", metavar="REPORT.md",
                   help="also put a section on the painting into this Markdown report (make demo: the thesis "
                        "report's REPORT.md); painting again replaces it")
    p.add_argument("--json", action="store_true", help="print strokes.csv's rows as one JSON object")
    p.set_defaults(func=_cmd_paint)
