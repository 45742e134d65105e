"""A painting as a section of a Markdown report (``vangogh paint --report REPORT.md``; ``make demo``
puts the example drawing beside the thesis's chapter-5 results).

The section sits between two markers (:data:`BEGIN`, :data:`END`): painting again replaces it, and a
report without one gets it before its closing line (``---`` then "Report written in ..."), or at the
end. The report is rewritten whole (``results.atomic``), so a reader sees it with or without the
section, never half of it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping

import numpy as np

from ..results.atomic import atomic_write
from .paint import Painting
from .runner import OK_STATUSES, PAINTED

BEGIN = "<!-- vangogh paint: begin -->"
END = "<!-- vangogh paint: end -->"


#: what the deviation means, by the runner's model
INTERIM_NOTE = ("The interim 2-link runner paints each stroke straight along its chord, so a curved stroke leaves "
                "its path by about its sagitta; the two-axis model follows the curve.")
TWO_AXIS_NOTE = ("The two-axis model's path follower holds the tip on each curve; between strokes the approach "
                 "controller brings the brush from where the last stroke lifted off to the next start.")


def _rel(path: Path, base: Path) -> str:
    return Path(os.path.relpath(path, base)).as_posix()


def section(painting: Painting, files: Mapping[str, Path], report_dir: Path) -> str:
    """The section's Markdown (links relative to ``report_dir``)."""
    rows = painting.rows()
    ok = [r for r in rows if r["status"] in OK_STATUSES]
    dev = np.array([r["deviation_max_mm"] for r in ok if r["deviation_max_mm"] is not None])
    counts = ", ".join(f"{n} {s}" for s, n in sorted(painting.status_counts().items()))
    lines = [
        BEGIN,
        f"## A painting: {painting.drawing.name}",
        "",
        f"`vangogh paint {painting.drawing.source}` (docs/PAINTING.md): {len(rows)} strokes ({counts}), every "
        f"one simulated on the compiled painting model in {painting.wall_time_s:.2f} s on {painting.workers} "
        f"worker(s), by the runner *{painting.runner}*. The canvas composes the strokes: their width from the "
        "brush's deformation along the path, their density from the paint laid per unit length (phi), a colour "
        "per stroke; the drawn paths are the grey pencil lines.",
        "",
        f"![{painting.drawing.name} on canvas]({_rel(files['canvas.png'], report_dir)})",
        "",
    ]
    if "painting.gif" in files:
        lines += [f"The arm painting it: [{files['painting.gif'].name}]({_rel(files['painting.gif'], report_dir)}); "
                  f"every stroke's outputs: [{files['strokes.csv'].name}]({_rel(files['strokes.csv'], report_dir)}).", ""]
    if dev.size:
        lines += [f"How far the tip left the drawn path (strokes on the canvas): median {np.median(dev):.1f} mm, "
                  f"largest {dev.max():.1f} mm (stroke {ok[int(np.argmax(dev))]['stroke']}). "
                  + (INTERIM_NOTE if painting.runner.startswith("planar2") else TWO_AXIS_NOTE), ""]
    bad = [r for r in rows if r["status"] != PAINTED]
    if bad:
        lines += ["| stroke | status | note |", "|---:|---|---|"]
        lines += [f"| {r['stroke']} | {r['status']} | {r['message'] or '-'} |" for r in bad]
        lines.append("")
    lines.append(END)
    return "\n".join(lines) + "\n"


def insert_section(report: Path, text: str) -> Path:
    """Put ``text`` (a section with its markers) into ``report``: in place of an earlier one, else before
    the report's closing line, else at its end; the file is rewritten whole."""
    old = report.read_text(encoding="utf-8") if report.exists() else ""
    if BEGIN in old and END in old[old.index(BEGIN):]:
        a = old.index(BEGIN)
        b = old.index(END, a) + len(END)
        new = old[:a] + text.rstrip("\n") + old[b:]
    else:
        closing = old.rfind("\n---\n\nReport written")
        if closing >= 0:
            new = old[:closing + 1] + "\n" + text + old[closing:]
        else:
            new = old + ("\n" if old and not old.endswith("\n") else "") + ("\n" if old else "") + text
    atomic_write(report, new)
    return report


__all__ = ["BEGIN", "END", "insert_section", "section"]
