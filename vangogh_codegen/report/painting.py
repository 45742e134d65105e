"""A whole painting: its strokes composed on one canvas, and an animation of the arm painting them.

The strokes are any objects with the attributes of ``vangogh_codegen.painting.StrokeResult``: ``tip``
(n, 2) the brush tip on the canvas as (y, z) in m, ``width`` (n,) the stroke width (m), ``phi`` (n,)
the paint laid per unit length (m^3/m), ``colour`` ``"#rrggbb"``; the animation also reads ``tip_t``
(n,), the time of each tip point, and ``arm`` (k, j, 3) / ``t`` (k,), poses of the arm.

Composition (:func:`compose_canvas`): the canvas is a raster at ``px_per_mm`` (image right = +z, up =
+y, as seen facing the canvas from the arm). Each stroke is the union of capsules, one per segment of
its tip path, of the stroke's width there (an anti-aliased edge of one pixel); its opacity is the
paint's areal density ``phi / width`` (m^3/m^2) through the single-stroke canvas's law
(``report/canvas.py``: ``ALPHA_MAX * min(d / d_ref, 1) ** GAMMA``) with one ``d_ref`` for the whole
painting (the 99th percentile of every stroke's density). Strokes are laid in painting order, each
over the ones before ("over" compositing with its colour). ``paths``, the planned paths, are drawn
first as thin grey pencil lines (a stroke that failed leaves only its sketch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .canvas import ALPHA_MAX, CANVAS_RGB, DEFAULT_PERCENTILE, GAMMA

#: the canvas drawn around the strokes (m)
MARGIN = 0.01
#: the pencil sketch's grey and its opacity
SKETCH_RGB = np.array([0.55, 0.55, 0.55])
SKETCH_ALPHA = 0.35
#: most frames of the animation, and its frame rate
MAX_FRAMES = 120
FPS = 12


def rgb(colour: str) -> np.ndarray:
    return np.array([int(colour[i:i + 2], 16) / 255.0 for i in (1, 3, 5)])


@dataclass
class Canvas:
    """A composed canvas: ``image`` (H, W, 3) RGB in [0, 1], row 0 at the top (largest y); ``extent``
    (z_min, z_max, y_min, y_max) in m; ``px_per_m``; ``d_ref`` the density of full opacity (m)."""

    image: np.ndarray
    extent: tuple[float, float, float, float]
    px_per_m: float
    d_ref: float

    def pixel(self, y: float, z: float) -> tuple[int, int]:
        """(row, column) of the canvas point (y, z) (m)."""
        z0, _, _, y1 = self.extent
        return int((y1 - y) * self.px_per_m), int((z - z0) * self.px_per_m)


def _density(st: Any) -> np.ndarray:
    w = np.asarray(st.width, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(w > 0, np.asarray(st.phi, dtype=float) / w, 0.0)


def reference_density(strokes: Sequence[Any], percentile: float = DEFAULT_PERCENTILE) -> float:
    """The density of full opacity: the ``percentile`` of every painted point's density (1 if none)."""
    d = np.concatenate([_density(st) for st in strokes if len(st.tip)] or [np.zeros(0)])
    d = d[np.isfinite(d) & (d > 0)]
    return float(np.percentile(d, percentile)) if d.size else 1.0


def painting_extent(strokes: Sequence[Any], paths: Sequence[np.ndarray] = ()) -> tuple[float, float, float, float]:
    """(z_min, z_max, y_min, y_max) (m) of every tip path and planned path, with their widths and MARGIN."""
    pts = [np.asarray(st.tip, dtype=float) for st in strokes if len(st.tip)] + [np.asarray(p) for p in paths]
    if not pts:
        return (-MARGIN, MARGIN, -MARGIN, MARGIN)
    allp = np.vstack(pts)
    w = max([float(np.max(st.width)) for st in strokes if len(st.width)] or [0.0]) / 2 + MARGIN
    return (float(allp[:, 1].min() - w), float(allp[:, 1].max() + w),
            float(allp[:, 0].min() - w), float(allp[:, 0].max() + w))


#: an opacity layer: (alpha (h, w), first row, first column) of its window in the canvas
Layer = tuple[np.ndarray, int, int]
_EMPTY: Layer = (np.zeros((0, 0)), 0, 0)


def _segments_alpha(shape: tuple[int, int], extent, ppm: float, tip: np.ndarray, half_w: np.ndarray,
                    alpha: np.ndarray) -> Layer:
    """The opacity layer of one polyline, in the window it covers: the max over its segments' capsules
    (radius ``half_w`` at the segment, ``alpha`` its opacity), with a one-pixel anti-aliased edge."""
    h, w = shape
    z0, _, _, y1 = extent
    col = (tip[:, 1] - z0) * ppm - 0.5  # pixel-centre coordinates
    row = (y1 - tip[:, 0]) * ppm - 0.5
    pad = float(np.max(half_w)) * ppm + 2 if len(half_w) else 2.0
    r0, c0 = (int(max(np.floor(v.min() - pad), 0)) for v in (row, col))
    r1, c1 = int(min(np.ceil(row.max() + pad), h - 1)), int(min(np.ceil(col.max() + pad), w - 1))
    if r1 < r0 or c1 < c0:
        return _EMPTY
    layer = np.zeros((r1 - r0 + 1, c1 - c0 + 1))
    for k in range(len(tip) - 1):
        r = half_w[k] * ppm
        if alpha[k] <= 0 or r <= 0:
            continue
        a = np.array([row[k], col[k]])
        b = np.array([row[k + 1], col[k + 1]])
        lo = np.floor(np.minimum(a, b) - r - 1).astype(int).clip([r0, c0], [r1, c1])
        hi = np.ceil(np.maximum(a, b) + r + 1).astype(int).clip([r0, c0], [r1, c1])
        if np.any(hi < lo):
            continue
        rr, cc = np.mgrid[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1]
        ab = b - a
        den = float(ab @ ab)
        t = np.zeros(rr.shape) if den == 0 else np.clip(((rr - a[0]) * ab[0] + (cc - a[1]) * ab[1]) / den, 0, 1)
        d = np.hypot(rr - (a[0] + t * ab[0]), cc - (a[1] + t * ab[1]))
        cover = np.clip(r + 0.5 - d, 0.0, 1.0) * alpha[k]
        view = layer[lo[0] - r0:hi[0] - r0 + 1, lo[1] - c0:hi[1] - c0 + 1]
        np.maximum(view, cover, out=view)
    return layer, r0, c0


def stroke_layer(st: Any, shape: tuple[int, int], extent, ppm: float, d_ref: float,
                 upto: int | None = None) -> Layer:
    """One stroke's opacity layer (its first ``upto`` tip points only, when given)."""
    tip = np.asarray(st.tip, dtype=float)[:upto]
    if len(tip) < 2:
        return _EMPTY
    width = np.asarray(st.width, dtype=float)[:upto]
    dens = _density(st)[:upto]
    # capsules overlap: one per quarter of the width of travel is enough (the width and paint change slowly)
    seg_px = float(np.median(np.hypot(*np.diff(tip, axis=0).T))) * ppm
    step = max(1, int(0.25 * float(np.median(width)) * ppm / max(seg_px, 1e-9)))
    keep = np.unique(np.concatenate([np.arange(0, len(tip), step), [len(tip) - 1]]))
    tip, width, dens = tip[keep], width[keep], dens[keep]
    seg_w = 0.25 * (width[:-1] + width[1:])  # half the segment's mean width
    seg_a = ALPHA_MAX * np.clip(0.5 * (dens[:-1] + dens[1:]) / d_ref, 0.0, 1.0) ** GAMMA
    return _segments_alpha(shape, extent, ppm, tip, seg_w, seg_a)


def _over(image: np.ndarray, layer: Layer, colour: np.ndarray) -> None:
    """``image`` under ``layer`` of ``colour`` ("over" compositing), in the layer's window."""
    alpha, r0, c0 = layer
    if alpha.size == 0:
        return
    view = image[r0:r0 + alpha.shape[0], c0:c0 + alpha.shape[1]]
    view *= (1.0 - alpha)[..., None]
    view += alpha[..., None] * colour[None, None, :]


def blank_canvas(extent, ppm: float, paths: Sequence[np.ndarray] = ()) -> np.ndarray:
    z0, z1, y0, y1 = extent
    shape = (max(int(math.ceil((y1 - y0) * ppm)), 1), max(int(math.ceil((z1 - z0) * ppm)), 1))
    image = np.ones(shape + (3,)) * CANVAS_RGB[None, None, :]
    for p in paths:
        p = np.asarray(p, dtype=float)
        layer = _segments_alpha(shape, extent, ppm, p, np.full(len(p), 0.4 / ppm),
                                np.full(len(p), SKETCH_ALPHA))
        _over(image, layer, SKETCH_RGB)
    return image


def compose_canvas(strokes: Sequence[Any], *, px_per_mm: float = 2.0, paths: Sequence[np.ndarray] = (),
                   extent: tuple[float, float, float, float] | None = None, d_ref: float | None = None) -> Canvas:
    """Every stroke on one canvas (see the module docstring)."""
    if not (math.isfinite(px_per_mm) and 0.1 <= px_per_mm <= 50):
        raise ValueError(f"px_per_mm = {px_per_mm!r} is outside the allowed range [0.1, 50]")
    ppm = px_per_mm * 1e3
    extent = extent or painting_extent(strokes, paths)
    d_ref = d_ref or reference_density(strokes)
    image = blank_canvas(extent, ppm, paths)
    for st in strokes:
        _over(image, stroke_layer(st, image.shape[:2], extent, ppm, d_ref), rgb(st.colour))
    return Canvas(np.clip(image, 0.0, 1.0), extent, ppm, d_ref)


def save_canvas_png(canvas: Canvas, path: str | Path) -> Path:
    """The canvas as a PNG, one pixel per raster pixel, its dpi metadata the physical scale."""
    from matplotlib.image import imsave

    p = Path(path)
    imsave(p, canvas.image, format="png", dpi=canvas.px_per_m * 0.0254)
    return p


def animation_frames(strokes: Sequence[Any], max_frames: int = MAX_FRAMES) -> list[tuple[int, int]]:
    """(stroke position, pose index) of each frame, at most ``max_frames``: every stroke's poses, evenly
    thinned, at least two per stroke; with more strokes than that allows, the last pose of strokes
    picked evenly (the canvas after each)."""
    posed = [i for i, st in enumerate(strokes) if len(st.t)]
    if not posed:
        return []
    if 2 * len(posed) > max_frames:
        pick = np.unique(np.linspace(0, len(posed) - 1, max(max_frames, 1)).round().astype(int))
        return [(posed[k], len(strokes[posed[k]].t) - 1) for k in pick]
    per = max(2, max_frames // len(posed))
    out = []
    for i in posed:
        k = len(strokes[i].t)
        out += [(i, int(j)) for j in np.unique(np.linspace(0, k - 1, min(per, k)).round().astype(int))]
    return out


def write_animation(strokes: Sequence[Any], path: str | Path, *, canvas_x: float, paths: Sequence[np.ndarray] = (),
                    px_per_mm: float = 1.0, max_frames: int = MAX_FRAMES, fps: int = FPS,
                    title: str = "") -> Path:
    """A GIF of the arm painting: the canvas seen from the arm (the paint laid so far, the brush tip)
    beside the arm seen from the side (x, y), one frame per pose. Drawn by matplotlib (Agg) with
    blitting (the axes once, then only what moves), written by Pillow (matplotlib's own image library)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from PIL import Image

    ppm = px_per_mm * 1e3
    extent = painting_extent(strokes, paths)
    d_ref = reference_density(strokes)
    base = blank_canvas(extent, ppm, paths)
    shape = base.shape[:2]
    frames = animation_frames(strokes, max_frames)
    fig = Figure(figsize=(9.0, 4.6), dpi=80)
    agg = FigureCanvasAgg(fig)
    ax_c, ax_s = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.2, 1.0]})
    z0, z1, y0, y1 = extent
    cm = 100.0
    im = ax_c.imshow(np.clip(base, 0, 1), extent=(z0 * cm, z1 * cm, y0 * cm, y1 * cm), interpolation="nearest",
                     animated=True)
    (dot,) = ax_c.plot([], [], "o", ms=6, mfc="none", mec="k", animated=True)
    ax_c.set(xlabel="z (cm)", ylabel="y (cm)", title="canvas (seen from the arm)")
    arms = [np.asarray(st.arm) for st in strokes if len(st.t)]
    allp = np.vstack([a.reshape(-1, 3) for a in arms]) if arms else np.zeros((1, 3))
    ax_s.axvline(canvas_x * cm, color="0.4", lw=3)
    ax_s.set(xlim=(min(allp[:, 0].min(), 0) * cm - 5, canvas_x * cm + 5),
             ylim=(allp[:, 1].min() * cm - 5, allp[:, 1].max() * cm + 5),
             xlabel="x (cm)", ylabel="y (cm)", title="the arm (side view)", aspect="equal")
    (links,) = ax_s.plot([], [], "-o", color="0.15", lw=3, ms=4, animated=True)
    (brush,) = ax_s.plot([], [], "-", color="#8b5a2b", lw=4, animated=True)
    label = fig.text(0.5, 0.96, title, ha="center", va="center", fontsize=12, animated=True)
    agg.draw()
    background = agg.copy_from_bbox(fig.bbox)
    done = base.copy()
    current = -1
    images = []
    for i, j in frames:
        st = strokes[i]
        while current < i - 1:  # the strokes finished before this one
            current += 1
            prev = strokes[current]
            _over(done, stroke_layer(prev, shape, extent, ppm, d_ref), rgb(prev.colour))
        t = float(st.t[j])
        tip_t = np.asarray(getattr(st, "tip_t", np.zeros(0)), dtype=float)
        upto = int(np.searchsorted(tip_t, t, side="right")) if tip_t.size else 0
        frame = done.copy()
        if upto >= 2:
            _over(frame, stroke_layer(st, shape, extent, ppm, d_ref, upto), rgb(st.colour))
        im.set_data(np.clip(frame, 0, 1))
        pose = np.asarray(st.arm[j])
        links.set_data(pose[:-1, 0] * cm, pose[:-1, 1] * cm)
        brush.set_data(pose[-2:, 0] * cm, pose[-2:, 1] * cm)
        dot.set_data([pose[-1, 2] * cm], [pose[-1, 1] * cm])
        label.set_text(f"{title}  stroke {getattr(st, 'index', i + 1)}, t = {t:.2f} s".strip())
        agg.restore_region(background)
        for artist, ax in ((im, ax_c), (dot, ax_c), (links, ax_s), (brush, ax_s)):
            ax.draw_artist(artist)
        fig.draw_artist(label)
        images.append(Image.fromarray(np.asarray(agg.buffer_rgba())[..., :3].copy()).quantize(
            colors=255, method=Image.Quantize.FASTOCTREE))
    p = Path(path)
    if not images:  # nothing posed: the blank canvas, one frame
        images.append(Image.fromarray(np.asarray(agg.buffer_rgba())[..., :3].copy()))
    with open(p, "wb") as fh:
        images[0].save(fh, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    return p


__all__ = ["Canvas", "FPS", "MARGIN", "MAX_FRAMES", "animation_frames", "blank_canvas", "compose_canvas",
           "painting_extent", "reference_density", "rgb", "save_canvas_png", "stroke_layer", "write_animation"]
