"""The thesis's chapter-5 figure set for one run, and overlays of several runs.

Figures are drawn with matplotlib's object API on the Agg canvas (no pyplot, no display, no global
state) in the thesis's display units: cm, cm/s, mL, mL/s, mL/cm, N, N s/cm. The phases are shaded
in the background; thin dotted lines mark first contact, the hard point and the dry brush.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from vangogh_codegen.units import M3_PER_ML, M_PER_CM, ML_PER_CM_PER_M3_PER_M, NS_PER_CM_PER_NS_PER_M

from ..results import CONTACT_PHASES, PHASES, SimulationResult, first_sample, is_contact, phase_index

#: Background colour of each phase.
PHASE_COLOURS: dict[str, str] = {
    "approach": "#d9d9d9",
    "spring": "#c7e9c0",
    "snubber": "#fdd0a2",
    "hard": "#fcbba1",
}
_EVENT_STYLE = {"color": "0.35", "lw": 0.8, "ls": ":"}
DPI = 120


@dataclass(frozen=True)
class Quantity:
    """A plottable series field in display units: ``display = scale * SI``."""

    field: str
    label: str
    unit: str
    scale: float = 1.0
    contact_only: bool = False  # undefined outside contact (NaN there)
    clip_spikes: bool = False  # a ratio that spikes (phi = Vdot / v_y as v_y -> 0): zoom on its bulk

    @property
    def axis_label(self) -> str:
        return f"{self.label} [{self.unit}]" if self.unit else self.label


_CM = 1.0 / M_PER_CM
_ML = 1.0 / M3_PER_ML

#: Quantities known to ``plot_comparison`` (and used by ``plot_run``), by name.
QUANTITIES: dict[str, Quantity] = {
    "x": Quantity("x", "x", "cm", _CM),
    "y": Quantity("y", "y", "cm", _CM),
    "dx": Quantity("dx", "speed dx/dt", "cm/s", _CM),
    "dy": Quantity("dy", "painting speed v_y", "cm/s", _CM),
    "deformation": Quantity("deformation", "deformation δ", "cm", _CM),
    "F_spring": Quantity("F_spring", "F_spring", "N"),
    "F_snubber": Quantity("F_snubber", "F_snubber", "N"),
    "F_brush": Quantity("F_brush", "F_brush", "N"),
    "F_friction": Quantity("F_friction", "F_friction", "N"),
    "lambda_": Quantity("lambda_", "constraint force λ", "N"),
    "F_tip_x": Quantity("F_tip_x", "tip force x", "N"),
    "F_tip_y": Quantity("F_tip_y", "tip force y", "N"),
    "V": Quantity("V", "paint volume V", "mL", _ML),
    "Vdot": Quantity("Vdot", "deposition rate V̇", "mL/s", _ML),
    "sigma": Quantity("sigma", "viscous coefficient σ", "N s/cm", NS_PER_CM_PER_NS_PER_M),
    "beta": Quantity("beta", "β", ""),
    "z": Quantity("z", "z", "", contact_only=True),  # (3.28) extrapolated off the canvas is meaningless
    "stroke_width": Quantity("stroke_width", "stroke width s_w", "cm", _CM, contact_only=True),
    "phi": Quantity("phi", "paint quality φ", "mL/cm", ML_PER_CM_PER_M3_PER_M, contact_only=True,
                    clip_spikes=True),
    "tau1": Quantity("tau1", "τ1", "N m"),
    "tau2": Quantity("tau2", "τ2", "N m"),
    "rate_d": Quantity("rate_d", "desired deformation speed", "cm/s", _CM),
    "vy_d": Quantity("vy_d", "desired painting speed", "cm/s", _CM),
    "s_len": Quantity("s_len", "stroke length", "cm", _CM),
    "area": Quantity("area", "paint area", "cm²", _CM**2),
    "q1": Quantity("q1", "θ1", "deg", 180.0 / np.pi),
    "q2": Quantity("q2", "θ2", "deg", 180.0 / np.pi),
}
#: Friendlier names for the same quantities.
ALIASES: dict[str, str] = {
    "painting_speed": "dy",
    "v_y": "dy",
    "deformation_speed": "dx",
    "quality": "phi",
    "paint_quality": "phi",
    "volume": "V",
    "paint_volume": "V",
    "deposition_rate": "Vdot",
    "friction": "F_friction",
    "brush_force": "F_brush",
    "viscous_coefficient": "sigma",
    "lambda": "lambda_",
}


def quantity(name: str) -> Quantity:
    """Look up a quantity by field name or alias."""
    key = ALIASES.get(name, name)
    if key not in QUANTITIES:
        raise ValueError(f"unknown quantity {name!r}; known: {sorted(QUANTITIES) + sorted(ALIASES)}")
    return QUANTITIES[key]


def _values(result: SimulationResult, q: Quantity) -> np.ndarray:
    v = np.asarray(result.series[q.field], dtype=float) * q.scale
    if q.contact_only:
        v = np.where(is_contact(result.series["phase"]), v, np.nan)
    return v


# ----------------------------------------------------------------------------------------------
# Figure helpers
# ----------------------------------------------------------------------------------------------


def _new_figure(nrows: int = 1, height: float = 3.4) -> tuple[Figure, list]:
    fig = Figure(figsize=(7.5, 0.6 + height * nrows), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0].tolist()
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.6)
    return fig, axes


def _shade_phases(ax, result: SimulationResult) -> None:
    for name, t0, t1 in result.phase_intervals():
        if name in PHASE_COLOURS and t1 > t0:
            ax.axvspan(t0, t1, color=PHASE_COLOURS[name], alpha=0.55, lw=0, zorder=0)


def _event_marks(result: SimulationResult) -> list[tuple[str, float]]:
    o = result.outputs
    marks = [("contact", o["t_contact_s"]), ("hard point", o["t_hard_point_s"]), ("dry", o["t_dry_s"])]
    return [(label, t) for label, t in marks if t is not None]


def _mark_events(axes: list, result: SimulationResult) -> None:
    marks = _event_marks(result)
    for ax in axes:
        for _, t in marks:
            ax.axvline(t, **_EVENT_STYLE, zorder=1)
    top = axes[0]
    for label, t in marks:
        top.annotate(label, xy=(t, 1.0), xycoords=("data", "axes fraction"), xytext=(0, 2),
                     textcoords="offset points", ha="center", va="bottom", fontsize=7, color="0.3")


def _phase_legend(fig: Figure, result: SimulationResult) -> None:
    present = [n for n in PHASES if n in {p for p, _, _ in result.phase_intervals()}]
    handles = [Patch(facecolor=PHASE_COLOURS[n], alpha=0.55, label=n) for n in present]
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8,
                   title="phase", title_fontsize=8, frameon=False)


def _title(fig: Figure, result: SimulationResult, text: str) -> None:
    name = f"{result.scenario_name}: " if result.scenario_name else ""
    fig.suptitle(f"{name}{text}", fontsize=11)


def _finish(fig: Figure, axes: list, result: SimulationResult, time_axis: bool = True) -> Figure:
    if time_axis:
        for ax in axes:
            _shade_phases(ax, result)
        _mark_events(axes, result)
        axes[-1].set_xlabel("time t [s]")
        t = np.asarray(result.series["t"], dtype=float)
        if t.size and np.all(np.isfinite(t[[0, -1]])) and t[-1] > t[0]:
            axes[-1].set_xlim(t[0], t[-1])
        _phase_legend(fig, result)
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best", framealpha=0.85)
    return fig


#: the file formats the figures are written in (matplotlib's Agg, PDF and SVG backends)
FORMATS: tuple[str, ...] = ("png", "pdf", "svg")


def save_figure(fig: Figure, path: str | Path, format: str | None = None, dpi: float = DPI) -> Path:
    """Write ``fig`` to ``path`` in ``format`` ("png", "pdf" or "svg"; default: the path's suffix when it
    is one of those, else png), with the format's suffix (replacing a png/pdf/svg one, else appended).
    Returns the path written."""
    path = Path(path)
    suffix = path.suffix.lower().lstrip(".")
    fmt = (format or (suffix if suffix in FORMATS else "png")).lower()
    if fmt not in FORMATS:
        raise ValueError(f"format {fmt!r} is not one of {', '.join(FORMATS)}")
    if suffix != fmt:
        path = path.with_suffix(f".{fmt}") if suffix in FORMATS else path.with_name(f"{path.name}.{fmt}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, format=fmt)
    return path


def _plot(ax, result: SimulationResult, name: str, label: str | None = None, **kw) -> None:
    q = QUANTITIES[name]
    ax.plot(result.series["t"], _values(result, q), label=label, **kw)


def _hline(ax, value: float | None, label: str, **kw) -> None:
    if value is not None and np.isfinite(value):
        ax.axhline(value, lw=1.0, ls="--", label=label, **kw)


def _clip_spikes(ax, q: Quantity, arrays: list[np.ndarray]) -> None:
    """Zoom the y axis on the 1st-99th percentile band when a few samples spike far above it (phi at first
    contact, where v_y is near 0), and say so on the axes."""
    if not q.clip_spikes:
        return
    v = np.concatenate([a[np.isfinite(a)] for a in arrays] + [np.zeros(0)])
    if v.size < 50:
        return
    lo, hi = np.percentile(v, [1.0, 99.0])
    span = max(hi - lo, abs(hi) * 0.05, 1e-12)
    peak = float(v.max())
    if peak <= hi + 1.0 * span:
        return
    ax.set_ylim(min(0.0, lo - 0.1 * span), hi + 0.25 * span)
    ax.annotate(f"peak {peak:.3g} {q.unit} off scale (v_y ≈ 0 at first contact)", xy=(0.99, 0.02),
                xycoords="axes fraction", ha="right", va="bottom", fontsize=7, color="0.35")


def _setpoint(ax, result: SimulationResult, name: str, label: str) -> None:
    """Dashed setpoint curve over contact, when it is recorded (finite somewhere)."""
    v = _values(result, QUANTITIES[name])
    v = np.where(is_contact(result.series["phase"]), v, np.nan)
    if np.any(np.isfinite(v)):
        ax.plot(result.series["t"], v, ls="--", lw=1.2, color="k", label=label)


def _geometry(result: SimulationResult) -> dict[str, float | None]:
    """Canvas lines in the arm tip's x (m): first touch, snubber start, hard point."""
    x_c, L_b = result.x_canvas, result.brush_length
    a, h = result.param("a"), result.param("h")
    touch = None if x_c is None or L_b is None else x_c - L_b
    return {
        "x_c": x_c,
        "touch": touch,
        "snubber": None if touch is None or a is None else touch + a,
        "hard": None if x_c is None or h is None else x_c - h,
        "a": a,
        "delta_hard": None if L_b is None or h is None else L_b - h,
    }


# ----------------------------------------------------------------------------------------------
# The figures
# ----------------------------------------------------------------------------------------------


def _fig_position(result: SimulationResult) -> Figure:
    fig, (ax_x, ax_y) = _new_figure(2, 2.6)
    g = _geometry(result)
    _plot(ax_x, result, "x", "x (arm tip)", color="C0")
    _hline(ax_x, None if g["touch"] is None else g["touch"] * _CM, "first touch x_c − L_b", color="C2")
    _hline(ax_x, None if g["hard"] is None else g["hard"] * _CM, "hard point x_c − h", color="C3")
    ax_x.set_ylabel("x [cm]")
    _plot(ax_y, result, "y", "y (arm tip)", color="C1")
    ax_y.set_ylabel("y [cm]")
    _title(fig, result, "End-effector position (cf. Fig. 5.1, 5.6)")
    return _finish(fig, [ax_x, ax_y], result)


def _fig_trajectory(result: SimulationResult) -> Figure:
    fig, (ax,) = _new_figure(1, 5.0)
    s = result.series
    x, y = np.asarray(s["x"]) * _CM, np.asarray(s["y"]) * _CM
    g = _geometry(result)
    ax.plot(x, y, color="C0", lw=1.5, label="arm-tip trajectory")
    if x.size:
        ax.plot(x[0], y[0], "o", color="k", ms=5, label="start")
        ax.plot(x[-1], y[-1], "s", color="k", ms=5, label="end")
    for key, label, colour in (("touch", "first touch x_c − L_b", "C2"), ("hard", "hard point x_c − h", "C3")):
        if g[key] is not None:
            ax.axvline(g[key] * _CM, color=colour, ls="--", lw=1.0, label=label)
    if g["x_c"] is not None:
        xc = g["x_c"] * _CM
        ax.axvline(xc, color="saddlebrown", lw=3, label="canvas plane x_c")
        ax.axvspan(xc, xc + 1.5, color="saddlebrown", alpha=0.15, hatch="//", lw=0)
    i_c = first_sample(result.series, CONTACT_PHASES)
    if i_c is not None:
        ax.plot(x[i_c], y[i_c], "^", color="C2", ms=8, mec="k", label=f"contact (t = {s['t'][i_c]:.3g} s)")
    i_h = first_sample(result.series, (phase_index("hard"),))
    if i_h is not None:
        ax.plot(x[i_h], y[i_h], "D", color="C3", ms=7, mec="k", label=f"hard point (t = {s['t'][i_h]:.3g} s)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("y [cm]")
    _title(fig, result, "End-effector trajectory (cf. Fig. 5.2, 5.7)")
    return _finish(fig, [ax], result, time_axis=False)


def _fig_speed(result: SimulationResult) -> Figure:
    fig, (ax,) = _new_figure(1)
    _plot(ax, result, "dx", "dx/dt", color="C0")
    _plot(ax, result, "dy", "dy/dt", color="C1")
    ax.set_ylabel("end-effector speed [cm/s]")
    _title(fig, result, "End-effector speed (cf. Fig. 5.3, 5.4)")
    return _finish(fig, [ax], result)


def _fig_forces(result: SimulationResult) -> Figure:
    fig, (ax,) = _new_figure(1, 4.0)
    _plot(ax, result, "F_brush", "F_brush = F_spring + F_snubber", color="C0", lw=2.0)
    _plot(ax, result, "F_spring", "F_spring", color="C0", lw=1.0, ls="--")
    _plot(ax, result, "F_snubber", "F_snubber", color="C4", lw=1.0, ls="-.")
    _plot(ax, result, "F_friction", "F_friction", color="C1", lw=1.6)
    ax.set_ylabel("force [N]")
    _title(fig, result, "Brush force and friction force (cf. Fig. 5.5, 5.10)")
    return _finish(fig, [ax], result)


def _fig_paint_volume(result: SimulationResult) -> Figure:
    fig, (ax_v, ax_r, ax_b) = _new_figure(3, 2.2)
    _plot(ax_v, result, "V", "V", color="C0")
    _hline(ax_v, result.V_max * _ML, "V_max", color="0.4")
    ax_v.set_ylabel("paint volume [mL]")
    _plot(ax_r, result, "Vdot", "V̇", color="C1")
    ax_r.set_ylabel("deposition rate [mL/s]")
    _plot(ax_b, result, "beta", "β", color="C2")
    ax_b.set_ylabel("β [–]")
    _title(fig, result, "Paint volume and deposition rate (cf. Fig. 5.8, 5.9, 5.18)")
    return _finish(fig, [ax_v, ax_r, ax_b], result)


def _fig_sigma(result: SimulationResult) -> Figure:
    fig, (ax,) = _new_figure(1)
    _plot(ax, result, "sigma", "σ = (μ − α) gV + α", color="C0")
    ax.set_ylabel("viscous coefficient σ [N s/cm]")
    _title(fig, result, "Viscous friction coefficient (cf. Fig. 5.11)")
    return _finish(fig, [ax], result)


def _fig_painting_speed(result: SimulationResult) -> Figure:
    fig, (ax,) = _new_figure(1)
    _plot(ax, result, "dy", "v_y", color="C1")
    _setpoint(ax, result, "vy_d", "setpoint v_y,d")
    ax.set_ylabel("painting speed v_y [cm/s]")
    _title(fig, result, "Painting speed (cf. Fig. 5.12, 5.25, 5.27)")
    return _finish(fig, [ax], result)


def _fig_deformation(result: SimulationResult) -> Figure:
    fig, (ax_d, ax_r) = _new_figure(2, 2.6)
    g = _geometry(result)
    _plot(ax_d, result, "deformation", "δ = x + L_b − x_c", color="C0")
    _hline(ax_d, None if g["a"] is None else g["a"] * _CM, "snubber starts (a)", color="C4")
    _hline(ax_d, None if g["delta_hard"] is None else g["delta_hard"] * _CM, "hard point (L_b − h)", color="C3")
    ax_d.set_ylabel("deformation δ [cm]")
    _plot(ax_r, result, "dx", "dδ/dt = dx/dt", color="C1")
    _setpoint(ax_r, result, "rate_d", "setpoint")
    ax_r.set_ylabel("deformation speed [cm/s]")
    _title(fig, result, "Brush deformation and deformation speed (cf. Fig. 5.15, 5.16)")
    return _finish(fig, [ax_d, ax_r], result)


def _fig_stroke_width(result: SimulationResult) -> Figure:
    fig, (ax_w, ax_z) = _new_figure(2, 2.6)
    _plot(ax_w, result, "stroke_width", "s_w = b_w z", color="C0")
    ax_w.set_ylabel("stroke width [cm]")
    _plot(ax_z, result, "z", "z", color="C2")
    ax_z.set_ylabel("z [–]")
    _title(fig, result, "Stroke width and z (cf. Fig. 5.17)")
    return _finish(fig, [ax_w, ax_z], result)


def _fig_quality(result: SimulationResult) -> Figure:
    fig, (ax,) = _new_figure(1)
    _plot(ax, result, "phi", "φ = V̇ / v_y", color="C3")
    mean = result.outputs["paint_quality_mL_per_cm"]
    cv = result.outputs["paint_quality_cv"]
    if mean is not None:
        label = f"stroke mean {mean:.3g} mL/cm" + (f", CV {cv:.2f}" if cv is not None else "")
        _hline(ax, mean, label, color="0.3")
    ax.set_ylabel("paint quality φ [mL/cm]")
    _clip_spikes(ax, QUANTITIES["phi"], [_values(result, QUANTITIES["phi"])])
    _title(fig, result, "Paint quality (cf. Fig. 5.28, 5.30)")
    return _finish(fig, [ax], result)


#: figure name -> the function that draws it from one run, in the order plot_run writes them
RUN_FIGURES: dict[str, Callable[[SimulationResult], Figure]] = {
    "fig_position": _fig_position,
    "fig_trajectory": _fig_trajectory,
    "fig_speed": _fig_speed,
    "fig_forces": _fig_forces,
    "fig_paint_volume": _fig_paint_volume,
    "fig_sigma": _fig_sigma,
    "fig_painting_speed": _fig_painting_speed,
    "fig_deformation": _fig_deformation,
    "fig_stroke_width": _fig_stroke_width,
    "fig_quality": _fig_quality,
}


def _writer(draw: Callable[[SimulationResult], Figure]) -> Callable[[SimulationResult, Path], Path]:
    return lambda result, path: save_figure(draw(result), path)


#: PNG file name -> (result, path) -> path: RUN_FIGURES written as PNG files
FIGURES: dict[str, Callable[[SimulationResult, Path], Path]] = {f"{n}.png": _writer(f) for n, f in RUN_FIGURES.items()}


def _figure_name(name: str) -> str:
    stem = name[:-4] if name.endswith(".png") else name
    if stem not in RUN_FIGURES:
        raise ValueError(f"unknown figure {name!r}; known: {list(RUN_FIGURES)}")
    return stem


def run_figure(result: SimulationResult, name: str) -> Figure:
    """One figure of a run as a matplotlib Figure (to restyle or save yourself); ``name`` is a key of
    ``RUN_FIGURES`` (``"fig_position"``) or its file name (``"fig_position.png"``)."""
    return RUN_FIGURES[_figure_name(name)](result)


def plot_run(result: SimulationResult, out_dir: str | Path, figures: list[str] | None = None,
             format: str = "png") -> list[Path]:
    """Write the figure set of one run into ``out_dir`` in ``format`` (png, pdf or svg); returns the
    paths. ``figures`` selects a subset of ``RUN_FIGURES`` by name or file name (default: all)."""
    out = Path(out_dir)
    names = list(RUN_FIGURES) if figures is None else list(figures)
    unknown = [n for n in names if (n[:-4] if n.endswith(".png") else n) not in RUN_FIGURES]
    if unknown:
        raise ValueError(f"unknown figures {unknown}; known: {list(FIGURES)}")
    return [save_figure(run_figure(result, n), out / _figure_name(n), format) for n in names]


def plot_comparison(
    results: Mapping[str, SimulationResult],
    quantity_name: str,
    out_path: str | Path,
    x_axis: str = "t",
    title: str | None = None,
    format: str | None = None,
) -> Path:
    """Write :func:`comparison_figure` to ``out_path`` in ``format`` (png, pdf or svg; default: the
    path's suffix); returns the path."""
    return save_figure(comparison_figure(results, quantity_name, x_axis, title), out_path, format)


def comparison_figure(results: Mapping[str, SimulationResult], quantity_name: str, x_axis: str = "t",
                      title: str | None = None) -> Figure:
    """Overlay one quantity of several runs (e.g. the eta sweep, with/without control, gains).

    ``quantity_name`` is a series field or an alias (``QUANTITIES``, ``ALIASES``); ``x_axis`` is
    ``"t"`` (time, s) or ``"s_len"`` (stroke length, cm; only contact samples are drawn).
    """
    if not results:
        raise ValueError("plot_comparison needs at least one result")
    if x_axis not in ("t", "s_len"):
        raise ValueError(f"x_axis must be 't' or 's_len', got {x_axis!r}")
    q = quantity(quantity_name)
    fig, (ax,) = _new_figure(1, 3.8)
    drawn: list[np.ndarray] = []
    for i, (label, r) in enumerate(results.items()):
        v = _values(r, q)
        if x_axis == "t":
            xs = np.asarray(r.series["t"], dtype=float)
        else:
            xs = np.asarray(r.series["s_len"], dtype=float) * _CM
            v = np.where(is_contact(r.series["phase"]), v, np.nan)
        ax.plot(xs, v, color=f"C{i % 10}", lw=1.6, label=str(label))
        drawn.append(v)
        if x_axis == "t":
            t_c = r.outputs["t_contact_s"]
            if t_c is not None:
                ax.axvline(t_c, color=f"C{i % 10}", **{k: v_ for k, v_ in _EVENT_STYLE.items() if k != "color"})
    ax.set_xlabel("time t [s]" if x_axis == "t" else "stroke length [cm]")
    ax.set_ylabel(q.axis_label)
    _clip_spikes(ax, q, drawn)
    ax.legend(fontsize=8, loc="best", framealpha=0.85)
    fig.suptitle(title or f"{q.label}: comparison", fontsize=11)
    return fig
