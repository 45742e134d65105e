"""The stroke as paint on a canvas: a raster at physical scale, framed with a scale bar and colour bar.

The canvas is the plane x = x_c; the stroke runs along y (image up = +y, as on the vertical canvas),
its width (stroke_width, centred) lies across the image. Paint deposited per unit area is
``Vdot / (stroke_width * |v_y|)``: every contact interval of the series is cut into sub-steps no longer
than half a pixel in y, each sub-step's paint ``Vdot dt`` is added to its pixel row, and a row's
density is its paint over (widest stroke width in the row x row height). This is exact for paint
conservation and stays finite where v_y -> 0 (the paint then pools in one row).

Image layout (all integers in pixels; ``ppm`` = px_per_mm):

- painted raster: ``raster_w = ceil(ppm * (w_max_mm + 2 * CANVAS_MARGIN_MM))`` by
  ``raster_h = ceil(ppm * (L_y_mm + 2 * CANVAS_MARGIN_MM))``, where ``w_max_mm`` is the widest
  stroke width and ``L_y_mm`` the stroke's extent in y (contact to dry), both in mm; one raster pixel
  is one image pixel, so the raster is at exactly ``ppm`` px/mm.
- frame: ``MARGIN_LEFT`` (y ticks in cm), ``MARGIN_RIGHT`` (colour bar), ``MARGIN_TOP`` (title,
  outputs), ``MARGIN_BOTTOM`` (scale bar, "N px/mm").
- ``render_stroke``: ``width = MARGIN_LEFT + raster_w + MARGIN_RIGHT``,
  ``height = MARGIN_TOP + raster_h + MARGIN_BOTTOM``.
- ``render_side_by_side``: panels share the y range (union of the strokes, so lengths compare) and
  the colour scale; ``width = MARGIN_LEFT + sum(raster_w_i) + PANEL_GAP * (n - 1) + MARGIN_RIGHT``,
  ``height = MARGIN_TOP_SBS + raster_h + MARGIN_BOTTOM``.

See :func:`stroke_image_size`. The PNG's dpi metadata is ``25.4 * ppm``, so printed at that dpi the
stroke has its physical size. Colour = off-white canvas blended with one paint colour at opacity
``ALPHA_MAX * min(d / d_max, 1) ** GAMMA`` (``d`` in mL/cm^2, ``d_max`` stated on the colour bar,
default the 99th percentile along the stroke); a mild zero-mean bristle texture (stronger where the
paint is thin) and a soft edge are added for the look, not for the data.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import ListedColormap, Normalize
from matplotlib.figure import Figure

from vangogh_codegen.units import M_PER_CM, M_PER_MM

from vangogh_codegen.units import ML_PER_CM2_PER_M

from ..results.outputs import contact_intervals
from ..results import SimulationResult
from .plots import save_figure

CANVAS_MARGIN_MM = 5.0
MARGIN_LEFT = 80
MARGIN_RIGHT = 140
MARGIN_TOP = 80
MARGIN_TOP_SBS = 125
MARGIN_BOTTOM = 70
PANEL_GAP = 40

CANVAS_RGB = np.array([0.965, 0.948, 0.905])  # off-white primed canvas
PAINT_RGB = np.array([0.09, 0.20, 0.50])  # ultramarine-ish blue
ALPHA_MAX = 0.95
GAMMA = 0.7
END_FEATHER_MM = 1.5
DEFAULT_PERCENTILE = 99.0


@dataclass
class _Stroke:
    """Per-row paint of one stroke, in canvas coordinates (m)."""

    y_min: float
    y_max: float
    w_max: float
    row_y: np.ndarray  # y of each sample row centre (m), top to bottom, spacing 1 px
    width: np.ndarray  # stroke width per row (m), 0 where unpainted
    density: np.ndarray  # paint per area per row (mL/cm^2), 0 where unpainted
    y_contact: float | None
    y_end: float | None
    empty: bool


def _paint_samples(result: SimulationResult, px_per_m: float):
    """Sub-steps (y, width, dV) of every contact interval, each at most half a pixel long in y."""
    s = result.series
    if len(s) < 2:
        return None
    mask = contact_intervals(s)
    y = np.asarray(s["y"], dtype=float)
    sw = np.nan_to_num(np.asarray(s["stroke_width"], dtype=float), nan=0.0).clip(min=0.0)
    vd = np.nan_to_num(np.asarray(s["Vdot"], dtype=float), nan=0.0).clip(min=0.0)
    dt = np.diff(np.asarray(s["t"], dtype=float))
    ok = mask & np.isfinite(y[:-1]) & np.isfinite(y[1:]) & np.isfinite(dt) & (dt >= 0)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return None
    dy = y[idx + 1] - y[idx]
    k = np.maximum(1, np.ceil(np.abs(dy) * px_per_m * 2.0)).astype(np.int64)
    rep = np.repeat(np.arange(idx.size), k)
    start = np.repeat(np.cumsum(k) - k, k)
    j = np.arange(rep.size) - start
    frac = (j + 0.5) / k[rep]
    i0 = idx[rep]
    ys = np.stack([y[i0] + (j / k[rep]) * dy[rep], y[i0] + ((j + 1) / k[rep]) * dy[rep]], axis=1)
    ws = sw[i0] + frac * (sw[i0 + 1] - sw[i0])
    dV = (vd[i0] + frac * (vd[i0 + 1] - vd[i0])) * dt[i0] / k[rep]
    ends = np.concatenate([idx, idx + 1])
    extent = (float(y[ends].min()), float(y[ends].max()), float(sw[ends].max()))
    return ys, ws, dV, float(y[idx[0]]), float(y[idx[-1] + 1]), extent


def _stroke(result: SimulationResult, px_per_m: float, y_range: tuple[float, float] | None = None) -> _Stroke:
    smp = _paint_samples(result, px_per_m)
    if smp is None:
        ys, ws, dV = np.zeros((0, 2)), np.zeros(0), np.zeros(0)
        y_c = y_e = None
        extent = (0.0, 0.0, 0.0)
    else:
        ys, ws, dV, y_c, y_e, extent = smp
    empty = dV.size == 0
    if y_range is None:
        y_range = extent[:2]
    y_lo, y_hi = y_range
    margin = CANVAS_MARGIN_MM * M_PER_MM
    n_rows = math.ceil(px_per_m * ((y_hi - y_lo) + 2 * margin) - 1e-9)
    y_top = y_hi + margin
    row_y = y_top - (np.arange(n_rows) + 0.5) / px_per_m
    width = np.zeros(n_rows)
    paint = np.zeros(n_rows)
    if not empty:
        # each sub-step spreads its paint uniformly over the y span it covers (at most two rows)
        u = np.sort((y_top - ys) * px_per_m, axis=1)
        r0 = np.clip(np.floor(u[:, 0]).astype(np.int64), 0, n_rows - 1)
        r1 = np.clip(np.floor(u[:, 1]).astype(np.int64), 0, n_rows - 1)
        span = u[:, 1] - u[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            f0 = np.where((r1 > r0) & (span > 0), (r1 - u[:, 0]) / span, 1.0)
        f0 = np.clip(f0, 0.0, 1.0)
        paint = (np.bincount(r0, weights=dV * f0, minlength=n_rows)
                 + np.bincount(r1, weights=dV * (1.0 - f0), minlength=n_rows))
        np.maximum.at(width, r0, ws)
        np.maximum.at(width, r1, np.where(f0 < 1.0, ws, 0.0))
    row_h = 1.0 / px_per_m
    with np.errstate(divide="ignore", invalid="ignore"):
        dens = np.where(width > 0, paint / (width * row_h), 0.0) * ML_PER_CM2_PER_M
    return _Stroke(extent[0], extent[1], extent[2], row_y, width, dens, y_c, y_e, empty)


def _raster_w(w_max: float, px_per_m: float) -> int:
    return math.ceil(px_per_m * (w_max + 2 * CANVAS_MARGIN_MM * M_PER_MM) - 1e-9)


def stroke_image_size(
    results: SimulationResult | Mapping[str, SimulationResult], px_per_mm: float = 10
) -> tuple[int, int]:
    """(width, height) in pixels of ``render_stroke`` (one result) or ``render_side_by_side`` (a dict)."""
    ppm = _check_ppm(px_per_mm) * 1e3
    if isinstance(results, SimulationResult):
        st = _stroke(results, ppm)
        return MARGIN_LEFT + _raster_w(st.w_max, ppm) + MARGIN_RIGHT, MARGIN_TOP + st.row_y.size + MARGIN_BOTTOM
    strokes = _shared_strokes(results, ppm)
    ws = [_raster_w(st.w_max, ppm) for st in strokes]
    return (MARGIN_LEFT + sum(ws) + PANEL_GAP * (len(ws) - 1) + MARGIN_RIGHT,
            MARGIN_TOP_SBS + strokes[0].row_y.size + MARGIN_BOTTOM)


def _check_ppm(px_per_mm: float) -> float:
    ppm = float(px_per_mm)
    if not (math.isfinite(ppm) and 0.5 <= ppm <= 100):
        raise ValueError(f"px_per_mm = {px_per_mm!r} is outside the allowed range [0.5, 100]")
    return ppm


def _shared_strokes(results: Mapping[str, SimulationResult], px_per_m: float) -> list[_Stroke]:
    if not results:
        raise ValueError("render_side_by_side needs at least one result")
    first = [_stroke(r, px_per_m) for r in results.values()]
    painted = [st for st in first if not st.empty]
    if not painted:
        return first
    y_range = (min(st.y_min for st in painted), max(st.y_max for st in painted))
    return [_stroke(r, px_per_m, y_range) for r in results.values()]


# ----------------------------------------------------------------------------------------------
# Painting the raster
# ----------------------------------------------------------------------------------------------


def _alpha_of(d: np.ndarray, d_max: float) -> np.ndarray:
    return ALPHA_MAX * np.clip(d / d_max, 0.0, 1.0) ** GAMMA


def gaussian_blur(a: np.ndarray, sigma: float, axis: int | None = None, mode: str = "reflect") -> np.ndarray:
    """A Gaussian blur in NumPy, the same as ``scipy.ndimage.gaussian_filter`` (``axis=None``: every
    axis) or ``gaussian_filter1d`` (one axis): kernel radius ``int(4 sigma + 0.5)``, boundary ``mode``
    "reflect" (half-sample symmetric) or "wrap"."""
    out = np.asarray(a, dtype=float)
    radius = int(4.0 * sigma + 0.5)
    if radius == 0:
        return out.copy()
    x = np.arange(-radius, radius + 1)
    weights = np.exp(-0.5 * (x / sigma) ** 2)
    weights /= weights.sum()
    pad_mode = {"reflect": "symmetric", "wrap": "wrap"}[mode]
    for ax in range(out.ndim) if axis is None else (axis,):
        pad = [(0, 0)] * out.ndim
        pad[ax] = (radius, radius)
        padded = np.moveaxis(np.pad(out, pad, mode=pad_mode), ax, 0)
        n = out.shape[ax]
        acc = np.zeros_like(padded[:n])
        for k, w in enumerate(weights):
            acc += w * padded[k : k + n]
        out = np.moveaxis(acc, 0, ax)
    return out


def _smooth_noise(rng: np.random.Generator, n: int, scale_px: float) -> np.ndarray:
    """Zero-mean, unit-std 1-D noise correlated over about ``scale_px`` samples."""
    v = rng.standard_normal(n + 8)
    if scale_px > 0.5:
        v = gaussian_blur(v, scale_px, mode="wrap")
    v = v[4 : 4 + n]
    sd = v.std()
    return (v - v.mean()) / sd if sd > 0 else v * 0


def _paint_raster(st: _Stroke, width_px: int, px_per_m: float, d_max: float, seed: int) -> np.ndarray:
    ppmm = px_per_m * M_PER_MM
    h = st.row_y.size
    rng = np.random.default_rng(seed)
    # canvas: off-white with a faint weave
    rows, cols = np.mgrid[0:h, 0:width_px]
    period = 0.8 * ppmm
    weave = 0.0
    if period >= 3:
        weave = 0.012 * np.sin(2 * np.pi * rows / period) * np.sin(2 * np.pi * cols / period)
    grain = 0.008 * rng.standard_normal((h, width_px))
    canvas = CANVAS_RGB[None, None, :] * (1.0 + weave + grain)[:, :, None]
    if st.empty:
        return np.clip(canvas, 0, 1)

    # coverage across the width: soft edge centred on the nominal edge
    centre = width_px / 2.0
    dist = np.abs(cols + 0.5 - centre) / px_per_m  # m from the stroke's axis
    half = (st.width / 2.0)[:, None]
    soft = np.maximum(0.35 * M_PER_MM, 0.06 * st.width)[:, None]
    u = np.clip((half - dist) / np.where(soft > 0, soft, 1.0) + 0.5, 0.0, 1.0)
    cover = np.where(half > 0, u * u * (3 - 2 * u), 0.0)

    # bristle streaks along y: per-column noise, slowly varying along the stroke
    streak = _smooth_noise(rng, width_px, 0.25 * ppmm)[None, :]
    drift = _smooth_noise(rng, h, 8.0 * ppmm)[:, None]
    thin = 1.0 - np.clip(st.density / d_max, 0.0, 1.0)[:, None]
    texture = 1.0 + (0.06 + 0.22 * thin) * (0.8 * streak + 0.2 * drift * streak)
    # feathered ends: the paint fades in/out over END_FEATHER_MM at the two ends of the stroke
    painted = np.flatnonzero(st.width > 0)
    ramp = np.ones(h)
    if painted.size:
        n_f = max(1.0, END_FEATHER_MM * ppmm)
        k = np.arange(h)
        v = np.clip(np.minimum(k - painted[0] + 0.5, painted[-1] - k + 0.5) / n_f, 0.0, 1.0)
        ramp = v * v * (3 - 2 * v)
    alpha = _alpha_of(st.density, d_max)[:, None] * cover * texture * ramp[:, None]
    alpha = gaussian_blur(alpha, max(0.12 * ppmm, 0.6))
    alpha = np.clip(alpha, 0.0, 1.0)[:, :, None]
    rgb = canvas * (1.0 - alpha) + PAINT_RGB[None, None, :] * alpha
    return np.clip(rgb, 0.0, 1.0)


def _d_max(strokes: list[_Stroke], d_max: float | None) -> float:
    if d_max is not None:
        if not (math.isfinite(d_max) and d_max > 0):
            raise ValueError(f"d_max = {d_max!r} must be a positive paint density in mL/cm^2")
        return float(d_max)
    vals = np.concatenate([st.density[st.density > 0] for st in strokes] + [np.zeros(0)])
    if vals.size == 0:
        return 1.0
    v = float(np.percentile(vals, DEFAULT_PERCENTILE))
    return v if v > 0 else float(vals.max())


# ----------------------------------------------------------------------------------------------
# Framing
# ----------------------------------------------------------------------------------------------


class _Frame:
    """A figure whose axes are placed in exact pixels; fonts given in pixels."""

    def __init__(self, width: int, height: int, px_per_mm: float) -> None:
        self.W, self.H = width, height
        self.dpi = 25.4 * px_per_mm
        self.fig = Figure(figsize=(width / self.dpi, height / self.dpi), dpi=self.dpi, facecolor="white")
        FigureCanvasAgg(self.fig)

    def fs(self, px: float) -> float:
        return px * 72.0 / self.dpi

    def axes(self, left: float, bottom: float, w: float, h: float):
        return self.fig.add_axes((left / self.W, bottom / self.H, w / self.W, h / self.H))

    def text(self, x: float, y: float, s: str, px: float = 12, **kw) -> None:
        self.fig.text(x / self.W, y / self.H, s, fontsize=self.fs(px), **kw)

    def save(self, path: Path, format: str | None = None) -> Path:
        return save_figure(self.fig, path, format, dpi=self.dpi)


def _colormap() -> ListedColormap:
    d = np.linspace(0.0, 1.0, 256)
    a = _alpha_of(d, 1.0)[:, None]
    return ListedColormap(CANVAS_RGB[None, :] * (1 - a) + PAINT_RGB[None, :] * a, name="paint")


def _draw_panel(fr: _Frame, st: _Stroke, left: int, rw: int, px_per_m: float, d_max: float,
                seed: int, y_ticks: bool, result: SimulationResult) -> None:
    rh = st.row_y.size
    ax = fr.axes(left, MARGIN_BOTTOM, rw, rh)
    rgb = _paint_raster(st, rw, px_per_m, d_max, seed)
    half_w_cm = rw / px_per_m / 2 / M_PER_CM
    y_top_cm = (st.row_y[0] + 0.5 / px_per_m) / M_PER_CM
    y_bot_cm = y_top_cm - rh / px_per_m / M_PER_CM
    ax.imshow(rgb, extent=(-half_w_cm, half_w_cm, y_bot_cm, y_top_cm), interpolation="nearest",
              aspect="auto", origin="upper")
    ax.set_xticks([])
    for sp in ax.spines.values():
        sp.set_color("0.7")
        sp.set_linewidth(0.5)
    if y_ticks:
        ax.tick_params(axis="y", labelsize=fr.fs(11), length=fr.fs(6))
        ax.set_ylabel("y on the canvas [cm]", fontsize=fr.fs(12))
    else:
        ax.set_yticks([])
    if st.empty:
        ax.text(0.5, 0.5, "no stroke\n(no contact)", transform=ax.transAxes, ha="center", va="center",
                fontsize=fr.fs(12), color="0.4")
        return
    o = result.outputs
    dry = o["t_dry_s"] is not None
    ends = ((st.y_contact, "contact", o["t_contact_s"]),
            (st.y_end, "dry" if dry else "end", o["t_dry_s"] if dry else o["total_time_s"]))
    for y, label, t in ends:
        if y is None:
            continue
        txt = label if t is None else f"{label}\n{t:.2f} s"
        up = (st.y_end is not None and st.y_contact is not None) and ((y == st.y_end) == (st.y_end > st.y_contact))
        ax.annotate(txt, xy=(st.w_max / 2 / M_PER_CM, y / M_PER_CM), xytext=(4, 2 if up else -2),
                    textcoords="offset pixels", fontsize=fr.fs(10), color="0.35",
                    va="bottom" if up else "top", ha="left")


def _stats_line(result: SimulationResult) -> str:
    o = result.outputs
    parts = []
    if o["stroke_length_cm"] is not None:
        parts.append(f"length {o['stroke_length_cm']:.1f} cm")
    if o["paint_quality_mL_per_cm"] is not None:
        parts.append(f"φ {o['paint_quality_mL_per_cm']:.3f} mL/cm")
    if o["paint_quality_cv"] is not None:
        parts.append(f"CV {o['paint_quality_cv']:.2f}")
    return " · ".join(parts) if parts else "nothing painted"


def _scale_bar(fr: _Frame, left: int, rw: int, px_per_mm: float) -> None:
    ax = fr.axes(left, 0, max(rw, 1), MARGIN_BOTTOM)
    ax.set_xlim(0, max(rw, 1))
    ax.set_ylim(0, MARGIN_BOTTOM)
    ax.axis("off")
    avail_mm = rw / px_per_mm
    length_mm = next((c for c in (50, 20, 10, 5, 2, 1) if c <= 0.6 * avail_mm), 1)
    n = length_mm * px_per_mm
    y = MARGIN_BOTTOM - 22
    ax.fill_between([0, n], y - 3, y + 3, color="0.1", lw=0)
    ax.plot([0, 0], [y - 6, y + 6], color="0.1", lw=fr.fs(1.5))
    ax.plot([n, n], [y - 6, y + 6], color="0.1", lw=fr.fs(1.5))
    label = f"{length_mm / 10:g} cm" if length_mm >= 10 else f"{length_mm:g} mm"
    ax.text(n + 6, y, label, fontsize=fr.fs(11), va="center", ha="left")
    ax.text(0, y - 18, f"{px_per_mm:g} px/mm ({25.4 * px_per_mm:.0f} dpi)", fontsize=fr.fs(10),
            va="top", ha="left", color="0.3")


def _colour_bar(fr: _Frame, left: int, rh: int, d_max: float, clipped: bool) -> None:
    h = max(60, min(rh - 20, 420))
    ax = fr.axes(left + 18, MARGIN_BOTTOM + rh - h, 16, h)
    sm = ScalarMappable(norm=Normalize(0.0, d_max), cmap=_colormap())
    cb = fr.fig.colorbar(sm, cax=ax, extend="max" if clipped else "neither")
    cb.ax.tick_params(labelsize=fr.fs(10), length=fr.fs(4))
    cb.set_label("paint deposited [mL/cm²]", fontsize=fr.fs(11))
    cb.outline.set_linewidth(0.4)


def render_stroke(result: SimulationResult, path: str | Path, px_per_mm: float = 10,
                  title: str | None = None, d_max: float | None = None, format: str | None = None) -> Path:
    """Write :func:`stroke_figure` to ``path`` in ``format`` (png, pdf or svg; default: the path's
    suffix); returns the path."""
    fr = _stroke_frame(result, px_per_mm, title, d_max)
    return fr.save(Path(path), format)


def stroke_figure(result: SimulationResult, px_per_mm: float = 10, title: str | None = None,
                  d_max: float | None = None) -> Figure:
    """One run's stroke as paint on a canvas, a matplotlib Figure (layout in the module docstring; its
    dpi is ``25.4 px_per_mm``). ``d_max`` (mL/cm^2) fixes the top of the colour scale (default: 99th
    percentile of the stroke)."""
    return _stroke_frame(result, px_per_mm, title, d_max).fig


def _stroke_frame(result: SimulationResult, px_per_mm: float, title: str | None, d_max: float | None) -> _Frame:
    ppmm = _check_ppm(px_per_mm)
    ppm = ppmm * 1e3
    st = _stroke(result, ppm)
    rw, rh = _raster_w(st.w_max, ppm), st.row_y.size
    dm = _d_max([st], d_max)
    fr = _Frame(MARGIN_LEFT + rw + MARGIN_RIGHT, MARGIN_TOP + rh + MARGIN_BOTTOM, ppmm)
    _draw_panel(fr, st, MARGIN_LEFT, rw, ppm, dm, 0, True, result)
    _scale_bar(fr, MARGIN_LEFT, rw, ppmm)
    _colour_bar(fr, MARGIN_LEFT + rw, rh, dm, bool(np.any(st.density > dm)))
    name = title
    if name is None:
        name = f"{result.scenario_name}: brushstroke" if result.scenario_name else "brushstroke"
    fr.text(10, fr.H - 12, name, px=16, va="top", ha="left", weight="bold")
    fr.text(10, fr.H - 38, _stats_line(result), px=11, va="top", ha="left", color="0.25")
    return fr


def render_side_by_side(results: Mapping[str, SimulationResult], path: str | Path, px_per_mm: float = 10,
                        title: str | None = None, d_max: float | None = None, format: str | None = None) -> Path:
    """Write :func:`side_by_side_figure` to ``path`` in ``format`` (png, pdf or svg; default: the
    path's suffix); returns the path."""
    return _side_by_side_frame(results, px_per_mm, title, d_max).save(Path(path), format)


def side_by_side_figure(results: Mapping[str, SimulationResult], px_per_mm: float = 10, title: str | None = None,
                        d_max: float | None = None) -> Figure:
    """Strokes of several runs next to each other ("without and with quality control", cf. Fig. 1.2), a
    matplotlib Figure. The panels share the y range and the colour scale; labels are the dict's keys."""
    return _side_by_side_frame(results, px_per_mm, title, d_max).fig


def _side_by_side_frame(results: Mapping[str, SimulationResult], px_per_mm: float, title: str | None,
                        d_max: float | None) -> _Frame:
    ppmm = _check_ppm(px_per_mm)
    ppm = ppmm * 1e3
    strokes = _shared_strokes(results, ppm)
    widths = [_raster_w(st.w_max, ppm) for st in strokes]
    rh = strokes[0].row_y.size
    dm = _d_max(strokes, d_max)
    W = MARGIN_LEFT + sum(widths) + PANEL_GAP * (len(widths) - 1) + MARGIN_RIGHT
    fr = _Frame(W, MARGIN_TOP_SBS + rh + MARGIN_BOTTOM, ppmm)
    left = MARGIN_LEFT
    for i, ((label, r), st, rw) in enumerate(zip(results.items(), strokes, widths)):
        _draw_panel(fr, st, left, rw, ppm, dm, i, i == 0, r)
        chars = max(8, int((rw + PANEL_GAP - 8) / 8.0))  # ~8 px per bold 13 px character
        head = textwrap.fill(str(label), chars, max_lines=2, placeholder="…")
        stats = _stats_line(r) if rw >= 260 else _stats_line(r).replace(" · ", "\n")
        fr.text(left, fr.H - 40, head, px=13, va="top", ha="left", weight="bold", linespacing=1.1)
        y_stats = fr.H - 40 - 16 * (head.count("\n") + 1) - 2
        fr.text(left, y_stats, stats, px=10, va="top", ha="left", color="0.25", linespacing=1.15)
        left += rw + PANEL_GAP
    _scale_bar(fr, MARGIN_LEFT, widths[0], ppmm)
    clipped = any(np.any(st.density > dm) for st in strokes)
    _colour_bar(fr, left - PANEL_GAP, rh, dm, clipped)
    fr.text(10, fr.H - 12, title or "Brushstrokes (cf. Fig. 1.2: non-uniform vs uniform)", px=16,
            va="top", ha="left", weight="bold")
    return fr
