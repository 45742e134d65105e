"""The planner: a drawn polyline becomes a smooth path sampled by arc length, and each stroke a plan.

- Smoothing (:func:`smooth_path`): a centripetal Catmull-Rom spline through the drawn points (Yuksel,
  Schaefer and Keyser, "Parameterization and applications of Catmull-Rom curves", 2011): it passes
  through every point, has a continuous tangent, and, unlike the uniform spline, makes no cusp or loop
  inside a segment whatever the spacing of the points; the ends are extended by reflection. A path of
  two points stays a straight line.
- Resampling (:func:`resample`): points at equal arc length along the smooth path, at most
  :data:`SPACING` apart (the tip follows them; the canvas and the deviation read them).
- Order: strokes are painted in the drawing's order, which is the painter's layering (a later stroke
  lies over the earlier ones where they cross): the planner keeps it, and keeps each path's direction
  (the drawn first point is where the brush lands).
- Between strokes (:class:`PlannedStroke`): the brush lifts off the canvas, is reloaded (V back to
  V_max, the stroke's colour) and brought to the next start point; the travel is reported (the
  straight distance between the end of one path and the start of the next).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .drawing import Drawing, DrawingStroke

#: the largest distance between two samples of a planned path (m)
SPACING = 1e-3
#: samples of the spline per drawn segment before resampling
SUBDIVISIONS = 32


def path_length(points: np.ndarray) -> float:
    """Arc length of a polyline (n, 2)."""
    return float(np.sum(np.hypot(*np.diff(np.asarray(points, dtype=float), axis=0).T)))


def _dedupe(points: np.ndarray) -> np.ndarray:
    """The points without repeats of the one before (a zero-length segment has no direction)."""
    p = np.asarray(points, dtype=float)
    keep = np.concatenate([[True], np.any(np.diff(p, axis=0) != 0, axis=1)])
    return p[keep]


def smooth_path(points: np.ndarray, subdivisions: int = SUBDIVISIONS) -> np.ndarray:
    """The centripetal Catmull-Rom spline through ``points`` (n, 2), ``subdivisions`` samples per segment
    (the drawn points among them, first and last included)."""
    p = _dedupe(points)
    if len(p) < 2:
        raise ValueError("a path needs two distinct points")
    if len(p) == 2:
        t = np.linspace(0.0, 1.0, subdivisions + 1)[:, None]
        return p[0] + t * (p[1] - p[0])
    ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    out = [p[:1]]
    u = np.linspace(0.0, 1.0, subdivisions + 1)[1:, None]
    for i in range(1, len(ext) - 2):
        p0, p1, p2, p3 = ext[i - 1], ext[i], ext[i + 1], ext[i + 2]
        t0 = 0.0
        t1 = t0 + np.sqrt(np.hypot(*(p1 - p0)))
        t2 = t1 + np.sqrt(np.hypot(*(p2 - p1)))
        t3 = t2 + np.sqrt(np.hypot(*(p3 - p2)))
        t = t1 + u * (t2 - t1)
        a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1
        a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2
        a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3
        b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2
        b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3
        c = (t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2
        out.append(c)
    return np.vstack(out)


def resample(points: np.ndarray, spacing: float = SPACING) -> np.ndarray:
    """Points at equal arc length along the polyline, at most ``spacing`` apart, both ends kept."""
    p = _dedupe(points)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    n = max(int(np.ceil(s[-1] / spacing)), 1)
    si = np.linspace(0.0, s[-1], n + 1)
    return np.column_stack([np.interp(si, s, p[:, 0]), np.interp(si, s, p[:, 1])])


def distance_to_path(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """The distance of every point (m, 2) to the polyline ``path`` (n, 2): to its nearest segment."""
    q = np.asarray(points, dtype=float)[:, None, :]
    a, b = path[:-1][None], path[1:][None]
    ab = b - a
    den = np.maximum(np.sum(ab * ab, axis=2), 1e-300)
    t = np.clip(np.sum((q - a) * ab, axis=2) / den, 0.0, 1.0)
    d = q - (a + t[..., None] * ab)
    return np.sqrt(np.min(np.sum(d * d, axis=2), axis=1))


@dataclass(frozen=True)
class PlannedStroke:
    """A stroke as the runner receives it: the drawn stroke, its smooth path sampled by arc length
    (``path``: (n, 2), (y, z) in m), its ``length`` (m), the travel from the previous stroke's end (m;
    0 for the first) and that end (``previous_end``, (y, z) in m: where the brush lifted off; None for
    the first stroke, which starts from the drawing's start pose)."""

    stroke: DrawingStroke
    path: np.ndarray
    length: float
    travel: float
    previous_end: np.ndarray | None = None

    @property
    def index(self) -> int:
        return self.stroke.index

    @property
    def start(self) -> np.ndarray:
        return self.path[0]


def plan(drawing: Drawing, spacing: float = SPACING) -> list[PlannedStroke]:
    """Every stroke of ``drawing`` planned, in painting order (see the module docstring)."""
    out: list[PlannedStroke] = []
    end = None
    for stroke in drawing.strokes:
        path = resample(smooth_path(stroke.points), spacing)
        travel = 0.0 if end is None else float(np.hypot(*(path[0] - end)))
        out.append(PlannedStroke(stroke, path, path_length(path), travel, end))
        end = path[-1]
    return out


__all__ = ["PlannedStroke", "SPACING", "SUBDIVISIONS", "distance_to_path", "path_length", "plan", "resample",
           "smooth_path"]
