"""A painting: a drawing of many strokes, each run on the compiled painting model, composed on a canvas.

    from vangogh_codegen.painting import load_drawing, paint
    painting = paint(load_drawing("examples/sunflower.toml"), workers=2)
    painting.write("out/sunflower")        # strokes.csv, canvas.png, painting.gif, painting.json

Modules, imports pointing one way: ``drawing`` (the format and its validation) <- ``svg`` (a small SVG
subset) ; ``planner`` (smoothing, resampling, order) <- ``runner`` (the StrokeRunner interface and the
interim 2-link runner, the two-axis runner) <- ``paint`` (the whole drawing on ``runs.map_runs``, the files). The canvas and
the animation are drawn by ``report/painting.py``. The format and the interim: docs/PAINTING.md.
"""

from __future__ import annotations

from .drawing import Drawing, DrawingError, DrawingStroke, drawing_from_dict, drawing_from_toml_text, load_drawing
from .paint import PAINT_FILES, STROKE_COLUMNS, Painting, default_runner, paint
from .planner import PlannedStroke, plan
from .runner import OFF_PATH, OK_STATUSES, PAINTED, SHORT, PlanarStrokeRunner, SpatialStrokeRunner, StrokeResult, StrokeRunner

__all__ = ["Drawing", "DrawingError", "DrawingStroke", "OFF_PATH", "OK_STATUSES", "PAINTED", "PAINT_FILES", "Painting",
           "PlanarStrokeRunner", "PlannedStroke", "SHORT", "STROKE_COLUMNS", "SpatialStrokeRunner", "StrokeResult",
           "StrokeRunner",
           "default_runner", "drawing_from_dict", "drawing_from_toml_text", "load_drawing", "paint", "plan"]
