"""Painting a drawing: every stroke planned, run by a stroke runner on ``runs.map_runs``, and written.

:func:`paint` plans the drawing (:mod:`.planner`), runs every stroke with a :class:`~.runner.StrokeRunner`
(default :func:`default_runner`) in this process or on ``workers`` processes, and returns a
:class:`Painting`. A stroke that fails (the brush never lands, a singular configuration, a scenario
the model refuses, a worker that died twice) is a row with its status and reason; the painting still
completes. :meth:`Painting.write` puts, as a whole (``results.atomic.staged_folder``):

- ``strokes.csv``: one row per stroke, :data:`STROKE_COLUMNS` then the outputs (``OUTPUT_KEYS``);
- ``canvas.png``: the strokes composed (``report/painting.py``), one pixel per ``px_per_mm``;
- ``painting.gif``: the arm painting (unless ``animation=False``);
- ``painting.json``: the canvas's extent and scale (to find a point's pixel), the runner, the counts.
"""

from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..results import OUTPUT_KEYS
from ..results.atomic import atomic_open, staged_folder
from ..runs import ERROR, LOST, map_runs, one_line, reemit_warnings
from ..runtime.errors import BuildError
from ..units import from_si
from .drawing import Drawing
from .errors import DrawingError
from .planner import PlannedStroke, plan
from .runner import OK_STATUSES, PlanarStrokeRunner, SpatialStrokeRunner, StrokeResult, StrokeRunner, failed

#: the files a painting's folder holds (written together)
PAINT_FILES = ("strokes.csv", "canvas.png", "painting.gif", "painting.json")


def _cm(v: float | None) -> float | None:
    return None if v is None else from_si(float(v), "cm")


def _mm(v: float | None) -> float | None:
    return None if v is None else from_si(float(v), "mm")


#: THE painting's own columns of strokes.csv, before the outputs: name -> value of (planned, result)
STROKE_COLUMNS: tuple[tuple[str, Callable[[PlannedStroke, StrokeResult], Any]], ...] = (
    ("stroke", lambda p, r: p.index),
    ("colour", lambda p, r: p.stroke.colour),
    ("status", lambda p, r: r.status),
    ("message", lambda p, r: r.message),
    ("path_length_cm", lambda p, r: _cm(p.length)),
    ("painted_length_cm", lambda p, r: _cm(r.painted_length)),
    ("deviation_max_mm", lambda p, r: _mm(r.deviation_max)),
    ("deviation_mean_mm", lambda p, r: _mm(r.deviation_mean)),
    ("start_y_cm", lambda p, r: _cm(p.start[0])),
    ("start_z_cm", lambda p, r: _cm(p.start[1])),
    ("travel_cm", lambda p, r: _cm(p.travel)),
)


#: the runner of each arm kind a drawing may name (``[arm] kind``); another kind is the planar runner's
KIND_RUNNERS: dict[str, Callable[[], StrokeRunner]] = {"planar2": PlanarStrokeRunner, "spatial3": SpatialStrokeRunner}


def default_runner(drawing: Drawing) -> StrokeRunner:
    """The runner for ``drawing``'s model, by its arm kind (``[arm] kind``, or ``extends`` a preset of
    that kind): the two-axis runner on ``spatial3``, the interim 2-link runner otherwise."""
    return KIND_RUNNERS.get(drawing.base.kind, PlanarStrokeRunner)()


def check_kinds(drawing: Drawing, runner: StrokeRunner) -> None:
    """Every stroke's arm kind is one the runner paints with, and every point one it can paint (a runner's
    optional ``check(stroke)``); else a DrawingError naming the stroke."""
    kinds = getattr(runner, "kinds", None)
    for st in drawing.strokes if kinds else ():
        if st.scenario.kind not in kinds:
            where = f"{st.source}: " if st.source else ""
            raise DrawingError(f"{where}stroke {st.index}: arm.kind = {st.scenario.kind!r} cannot be painted: "
                               f"the runner {runner.name!r} paints with arm.kind = {', '.join(map(repr, kinds))}")
    check = getattr(runner, "check", None)
    for st in drawing.strokes if check else ():
        check(st)


def _paint_one(item: tuple[StrokeRunner, PlannedStroke]) -> StrokeResult:
    """One stroke; whatever goes wrong in the runner is the stroke's row (``error``), except a BuildError
    (no compiler, a compile error: the environment, not this stroke)."""
    runner, planned = item
    try:
        return runner(planned.stroke.scenario, planned)
    except BuildError:
        raise
    except Exception as exc:  # a stroke that fails is a row with its reason; the painting completes
        return failed(planned, ERROR, one_line(f"{type(exc).__name__}: {exc}"))


def _lost(item: tuple[StrokeRunner, PlannedStroke], message: str) -> StrokeResult:
    return failed(item[1], LOST, message)


@dataclass
class Painting:
    """A painted drawing: its plan, one :class:`StrokeResult` per stroke (painting order), the runner's
    name, the workers and the wall time of the runs."""

    drawing: Drawing
    planned: list[PlannedStroke]
    results: list[StrokeResult]
    runner: str
    workers: int
    wall_time_s: float

    @property
    def columns(self) -> list[str]:
        return [name for name, _ in STROKE_COLUMNS] + list(OUTPUT_KEYS)

    def rows(self) -> list[dict[str, Any]]:
        """strokes.csv's rows as dicts (SI converted to the columns' units; None where undefined)."""
        out = []
        for p, r in zip(self.planned, self.results):
            row = {name: get(p, r) for name, get in STROKE_COLUMNS}
            row.update({k: r.outputs.get(k) for k in OUTPUT_KEYS})
            out.append(row)
        return out

    @property
    def failed(self) -> list[StrokeResult]:
        """The strokes that are not on the canvas."""
        return [r for r in self.results if r.status not in OK_STATUSES]

    @property
    def lost(self) -> list[StrokeResult]:
        return [r for r in self.results if r.status == LOST]

    def status_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for r in self.results:
            counts[r.status] = counts.get(r.status, 0) + 1
        return counts

    def summary(self) -> str:
        """One line: strokes, their statuses, the workers and the time."""
        counts = ", ".join(f"{n} {s}" for s, n in sorted(self.status_counts().items()))
        return (f"{len(self.results)} strokes ({counts}) on {self.workers} worker(s) in "
                f"{self.wall_time_s:.2f} s")

    def to_csv(self, path: str | Path) -> Path:
        """strokes.csv: floats as ``repr`` (exact), None as an empty cell, flags true/false."""
        p = Path(path)
        with atomic_open(p, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(self.columns)
            for row in self.rows():
                w.writerow([_cell(row[c]) for c in self.columns])
        return p

    def canvas(self, px_per_mm: float = 2.0):
        """The composed canvas (``report.painting.Canvas``)."""
        from ..report.painting import compose_canvas

        return compose_canvas(self.results, px_per_mm=px_per_mm, paths=[p.path for p in self.planned])

    def write(self, out: str | Path, *, px_per_mm: float = 2.0, animation: bool = True,
              max_frames: int | None = None) -> dict[str, Path]:
        """Write the painting's files into ``out`` as a whole (see the module docstring); returns them.
        ``max_frames``: of the animation (None: ``report.painting.MAX_FRAMES``)."""
        from ..report.painting import MAX_FRAMES, save_canvas_png, write_animation

        target = Path(out)
        names = [n for n in PAINT_FILES if animation or n != "painting.gif"]
        with staged_folder(target, owned=PAINT_FILES) as staged:
            self.to_csv(staged / "strokes.csv")
            canvas = self.canvas(px_per_mm)
            save_canvas_png(canvas, staged / "canvas.png")
            if animation:
                write_animation(self.results, staged / "painting.gif",
                                canvas_x=float(self.drawing.base.get_si("canvas.x")),
                                paths=[p.path for p in self.planned], title=self.drawing.name,
                                max_frames=max_frames or MAX_FRAMES)
            meta = {"drawing": self.drawing.name, "source": self.drawing.source, "runner": self.runner,
                    "strokes": len(self.results), "status_counts": self.status_counts(),
                    "workers": self.workers, "wall_time_s": self.wall_time_s,
                    "canvas": {"extent_cm": dict(zip(("z_min", "z_max", "y_min", "y_max"),
                                                     (100 * v for v in canvas.extent))),
                               "px_per_mm": px_per_mm, "pixels": list(canvas.image.shape[:2]),
                               "full_opacity_density_mL_per_cm2": canvas.d_ref * 1e2,
                               "origin": "row 0 is y_max, column 0 is z_min"}}
            with atomic_open(staged / "painting.json", "w", encoding="utf-8") as fh:
                json.dump(meta, fh, indent=2)
                fh.write("\n")
        return {n: target / n for n in names}


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(float(v)) if math.isfinite(v) else ""
    return str(v)


def paint(drawing: Drawing, *, runner: StrokeRunner | None = None, workers: int | None = 1,
          progress: bool = False) -> Painting:
    """Plan and run every stroke of ``drawing`` (see the module docstring); ``workers``: processes
    (1: this process; None: the usable cores)."""
    runner = runner or default_runner(drawing)
    check_kinds(drawing, runner)
    planned = plan(drawing)
    t0 = time.perf_counter()
    mapped = map_runs(_paint_one, [(runner, p) for p in planned], workers=workers, progress=progress,
                      desc="strokes", unit="stroke", lost=_lost)
    wall = time.perf_counter() - t0
    results = list(mapped.values)
    reemit_warnings(list(dict.fromkeys(w for r in results for w in r.warnings)), stacklevel=3)
    return Painting(drawing, planned, results, runner.name, mapped.workers, wall)


def strokes_on_canvas(results: Sequence[StrokeResult]) -> np.ndarray:
    """Indices of the strokes that left paint."""
    return np.array([i for i, r in enumerate(results) if r.ok and len(r.tip) >= 2], dtype=int)


__all__ = ["KIND_RUNNERS", "PAINT_FILES", "Painting", "STROKE_COLUMNS", "check_kinds", "default_runner", "paint", "strokes_on_canvas"]
