"""The study's files: the figure set (which run, which quantity, which thesis figure), drawing it and
the canvas, ``outputs.csv`` and the run folders ``runs/<name>/``; drawn and written on all cores
(``runs.map_runs``; each task carries the results it needs).

Nothing is half-written (``results.atomic``): a figure is drawn to a temporary name and renamed,
``outputs.csv`` likewise, and a run folder is staged and replaces the old one as a whole."""

from __future__ import annotations

import csv
import math
import os
import shutil
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ...results import OUTPUT_KEYS, SimulationResult
from ...results.atomic import atomic_open, staged_folder
from ...results.result import RUN_FILES
from ...runs import map_runs
from . import checks
from .plan import (ALPHAS, FRICTION_BASE, MUS, QUALITY_GAINS, QUALITY_OFF, S1, S2, S2_K2, S3_03, S3_04, S4, S5, S6,
                   RunRecord, friction_run, gain_run)
from .text import clean, g, num

# ----------------------------------------------------------------------------------------------
# The figure set
# ----------------------------------------------------------------------------------------------


@dataclass
class FigureSpec:
    section: str
    numbers: str  # "5.1", "5.15, 5.16"
    file: str
    thesis_caption: str  # the thesis's caption text, or "" when the text has none
    what: str  # what the figure shows (the run and quantity)
    runs: tuple[str, ...]
    draw: Callable[[dict[str, SimulationResult], Path], Path]
    expect: str = ""  # what the thesis's text says it shows
    check: Callable[[Mapping[str, RunRecord]], str] | None = None  # a computed sentence about the figure


def _single(run: str, figure: str) -> Callable[[dict[str, SimulationResult], Path], Path]:
    def draw(results: dict[str, SimulationResult], path: Path) -> Path:
        from ...report import plots

        return plots.FIGURES[figure](results[run], path)

    return draw


def _overlay(quantity: str, labels: Mapping[str, str], title: str,
             x_axis: str = "t") -> Callable[[dict[str, SimulationResult], Path], Path]:
    def draw(results: dict[str, SimulationResult], path: Path) -> Path:
        from ...report.plots import plot_comparison

        runs = {_status_label(label, results[run]): results[run] for run, label in labels.items() if run in results}
        return plot_comparison(runs, quantity, path, x_axis=x_axis, title=title)

    return draw


def _status_label(label: str, result: SimulationResult) -> str:
    """A legend label that says when the run did not end with a dry brush."""
    if result.status == "dry":
        return label
    t = result.series["t"]
    end = num(t[-1] if len(t) else None, 2)
    return f"{label} — {result.status} at {end} s"


def figure_plan() -> list[FigureSpec]:
    """The chapter-5 figure set: which run(s), which quantity, which thesis figure."""
    eta_labels = {S2: "η = 0.2 (s2)", S3_03: "η = 0.3 (s3-eta-0.3)", S3_04: "η = 0.4 (s3-eta-0.4)"}
    eta_runs = tuple(eta_labels)
    F: list[FigureSpec] = []
    sec = "5.1.1 Robot input parameters"
    F += [
        FigureSpec(sec, "5.1", "fig5_01_position_s1.png", "", "end-effector position x, y of S1 (`s1`)",
                   (S1,), _single(S1, "fig_position.png"),
                   "after the brush is pressed to its hard point the constrained dynamics hold x fixed while the "
                   "end-effector slides in y", checks.check_hard(S1, True)),
        FigureSpec(sec, "5.2", "fig5_02_trajectory_s1.png", "", "end-effector trajectory of S1 (`s1`)",
                   (S1,), _single(S1, "fig_trajectory.png"), "as Fig. 5.1, in the x-y plane"),
        FigureSpec(sec, "5.3", "fig5_03_speed_s1.png", "Initial Run - End effector speed",
                   "end-effector speed dx/dt, dy/dt of S1 (`s1`)", (S1,), _single(S1, "fig_speed.png"),
                   "the approach speed in y is quite high", checks.check_approach),
        FigureSpec(sec, "5.4", "fig5_04_speed_s2.png", "Second Run - End effector speed",
                   "end-effector speed of S2 (`s2`), started closer to the canvas", (S2,),
                   _single(S2, "fig_speed.png"), "starting closer to the canvas lowers the approach speed"),
        FigureSpec(sec, "5.5", "fig5_05_forces_s2.png", "S2 - Brush force and Friction force",
                   "F_brush (spring + snubber) and F_friction of S2 (`s2`)", (S2,), _single(S2, "fig_forces.png"),
                   "the snubber's damping is visible on contact; at the hard point F_brush is constant; friction "
                   "follows v_y and σ", checks.check_hard(S2, True)),
    ]
    sec = "5.1.2 Spring and damper coefficients"
    F += [
        FigureSpec(sec, "5.6", "fig5_06_position_k2.png", "S2 - End Effector Position",
                   "end-effector position of S2 with k2 = 0.6 N/cm (`s2-k2-0.6`)", (S2_K2,),
                   _single(S2_K2, "fig_position.png"),
                   "with k2 = 0.6 the brush is not pressed to its hard point and contact is not kept",
                   checks.check_hard(S2_K2, False)),
        FigureSpec(sec, "5.7", "fig5_07_trajectory_k2.png", "S2 - End Effector Trajectory",
                   "end-effector trajectory of S2 with k2 = 0.6 N/cm (`s2-k2-0.6`)", (S2_K2,),
                   _single(S2_K2, "fig_trajectory.png"), "as Fig. 5.6"),
    ]
    sec = "5.1.3 Absorption coefficient"
    for number, file, cap, q, what, expect in (
        ("5.8", "fig5_08_volume_eta.png", "S3 - Paint volume", "V", "paint volume V",
         "the paint volume falls faster with larger η"),
        ("5.9", "fig5_09_deposition_eta.png", "S3 - Paint deposition rate", "Vdot", "deposition rate V̇",
         "the deposition rate grows with η"),
        ("5.10", "fig5_10_friction_eta.png", "S3 - Friction force", "F_friction", "friction force",
         "friction rises faster with larger η (σ depends on the paint volume)"),
        ("5.11", "fig5_11_sigma_eta.png", "S3 - Viscous coefficient", "sigma", "viscous coefficient σ",
         "σ rises faster with larger η"),
        ("5.12", "fig5_12_speed_eta.png", "S3 - Painting Speed", "dy", "painting speed v_y",
         "the painting speed varies with η"),
    ):
        F.append(FigureSpec(sec, number, file, cap, f"{what} for η = 0.2, 0.3, 0.4 (open loop)", eta_runs,
                            _overlay(q, eta_labels, f"Fig. {number} — {what}, η sweep (open loop)"), expect))
    sec = "5.1.4 Deformation speed"
    F += [
        FigureSpec(sec, "5.15, 5.16", "fig5_15_16_deformation_s4.png",
                   "S4 - Brush deformation reflected on x-coordinate; S4 - Deformation speed",
                   "deformation δ and deformation speed dx/dt with the deformation-rate PID (`s4-deformation-control`)",
                   (S4,), _single(S4, "fig_deformation.png"),
                   "the brush is deformed at a constant speed until its hard point", checks.check_hard(S4, True)),
        FigureSpec(sec, "5.17", "fig5_17_width_s4.png", "S4 - Relation between stroke width and z",
                   "stroke width s_w = b_w z and z (`s4-deformation-control`)", (S4,),
                   _single(S4, "fig_stroke_width.png"),
                   "the stroke width grows with the deformation, up to z_max = 1.5 brush widths"),
    ]
    sec = "5.1.5 Paint deposition rate"
    F.append(FigureSpec(sec, "5.18", "fig5_18_volume_beta_s4.png", "Paint volume & deposition rate",
                        "paint volume V, deposition rate V̇ and β (`s4-deformation-control`)", (S4,),
                        _single(S4, "fig_paint_volume.png"), "β goes from 1 (wet brush) to 0.3 (dry brush)"))
    sec = "5.1.6 Friction coefficient"
    n = 19
    for a in ALPHAS:
        labels = {friction_run(a, m): f"μ = {g(m)} N s/cm" for m in MUS}
        for q, what in (("sigma", "viscous coefficient σ"), ("F_friction", "friction force"),
                        ("dy", "painting speed v_y")):
            F.append(FigureSpec(
                sec, f"5.{n}", f"fig5_{n}_{q.lower()}_alpha{g(a).replace('.', '')}.png", "",
                f"{what} for α = {g(a)} N s/cm and μ = 0.2, 0.4, 0.6 N s/cm (base `{FRICTION_BASE}`)",
                tuple(labels), _overlay(q, labels, f"Fig. 5.{n} — {what}, α = {g(a)} N s/cm"),
                "α = 0.05, μ = 0.2 are chosen because the friction force then rises while painting (Fig. 5.21)"))
            n += 1
    sec = "5.2 Painting speed"
    F += [
        FigureSpec(sec, "5.25", "fig5_25_speed_s4.png", "S4 - Painting speed -without controller",
                   "painting speed v_y without the speed controller (`s4-deformation-control`)", (S4,),
                   _single(S4, "fig_painting_speed.png"), "the painting speed varies greatly"),
        FigureSpec(sec, "5.27", "fig5_27_speed_s5.png", "Painting speed with controller",
                   "painting speed v_y with the speed PID, Kp = 50 (`s5-speed-control`)", (S5,),
                   _single(S5, "fig_painting_speed.png"), "the painting speed is constant"),
    ]
    sec = "5.3 Brushstroke quality"
    onoff = {QUALITY_OFF: "without quality control", S6: "with quality control (Kp = 100)"}
    F += [
        FigureSpec(sec, "5.28", "fig5_28_quality_off.png", "Painting quality - no controller implemented",
                   f"paint quality φ without the quality loop (`{QUALITY_OFF}`)", (QUALITY_OFF,),
                   _single(QUALITY_OFF, "fig_quality.png"),
                   "the quality falls along the stroke although deformation and painting speed are constant",
                   checks.check_quality_fall(QUALITY_OFF)),
        FigureSpec(sec, "5.30", "fig5_30_quality_gains.png", "Painting quality with different proportional gains",
                   "paint quality φ with the quality loop at Kp = 25, 50, 100, 200 (cm/s)/(mL/cm) (S6)",
                   tuple(gain_run(k) for k in QUALITY_GAINS),
                   _overlay("phi", {gain_run(k): f"Kp = {g(k)}" for k in QUALITY_GAINS},
                            "Fig. 5.30 — paint quality φ, quality-loop gains Kp [(cm/s)/(mL/cm)]"),
                   "with Kp = 100 the quality is constant along the stroke", checks.check_gains),
        FigureSpec(sec, "5.31", "fig5_31_speed_onoff.png", "Painting speed comparison",
                   "painting speed v_y without and with the quality loop", tuple(onoff),
                   _overlay("dy", onoff, "Fig. 5.31 — painting speed, without / with quality control"),
                   "quality control lowers the painting speed", checks.check_speed_drop),
        FigureSpec(sec, "5.32", "fig5_32_deformation_speed_onoff.png", "Deformation speed comparison",
                   "deformation speed dx/dt without and with the quality loop", tuple(onoff),
                   _overlay("dx", onoff, "Fig. 5.32 — deformation speed, without / with quality control"),
                   "quality control raises the deformation speed", checks.check_deformation_rise),
    ]
    return F


CANVAS_FILE = "canvas_side_by_side.png"
#: Candidate resolutions of the canvas image (px/mm): the finest whose height stays below the limit.
CANVAS_PX_PER_MM = (10.0, 8.0, 5.0, 4.0)
CANVAS_MAX_HEIGHT = 2200


def _drawn(draw: Callable[[Path], Any], path: Path) -> Path:
    """``draw(tmp)`` to a temporary name beside ``path`` (same suffix: the format), then renamed onto it."""
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        draw(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def draw_figure(spec: FigureSpec, results: dict[str, SimulationResult], fig_dir: Path) -> tuple[Path | None, str]:
    """Draw one figure from the results of its runs: (path, "") or (None, why not)."""
    if not results:
        return None, "not drawn: none of its runs has a result"
    try:
        return _drawn(lambda tmp: spec.draw(results, tmp), fig_dir / spec.file), ""
    except Exception as exc:  # a figure that cannot be drawn is reported, not fatal
        return None, f"not drawn: {type(exc).__name__}: {clean(str(exc))}"


def draw_canvas(pair: dict[str, SimulationResult], fig_dir: Path) -> tuple[Path | None, float | None, str]:
    """The strokes without and with quality control side by side: (path, px/mm, "") or (None, None, why not)."""
    from ...report.canvas import render_side_by_side, stroke_image_size

    if len(pair) < 2:
        return None, None, "not drawn: a run without or with quality control has no result"
    try:
        ppm = CANVAS_PX_PER_MM[-1]
        for cand in CANVAS_PX_PER_MM:
            if stroke_image_size(pair, cand)[1] <= CANVAS_MAX_HEIGHT:
                ppm = cand
                break
        path = _drawn(lambda tmp: render_side_by_side(
            pair, tmp, px_per_mm=ppm, title="Brushstroke without / with quality control (cf. Fig. 1.2)"),
            fig_dir / CANVAS_FILE)
        return path, ppm, ""
    except Exception as exc:
        return None, None, f"not drawn: {type(exc).__name__}: {clean(str(exc))}"


# ----------------------------------------------------------------------------------------------
# Run folders and outputs.csv
# ----------------------------------------------------------------------------------------------

def remove_stale_runs(runs_dir: Path, keep: set[str]) -> None:
    """Drop run folders of an earlier report that this plan no longer has (only folders we wrote)."""
    for d in runs_dir.iterdir():
        if d.is_dir() and not d.name.startswith(".") and d.name not in keep \
                and {f.name for f in d.iterdir()} <= set(RUN_FILES):
            shutil.rmtree(d)


def write_run(name: str, result: SimulationResult | None, message: str, runs_dir: Path) -> None:
    """``runs/<name>/``: the result's files, or NOT_RUN.txt with the message; the folder as a whole."""
    with staged_folder(runs_dir / name, owned=RUN_FILES) as staged:
        if result is None:
            (staged / "NOT_RUN.txt").write_text(f"{name}: {message}\n")
        else:
            result.write_files(staged)


def copy_run(source: Path, target: Path) -> None:
    """``target`` becomes a copy of the run folder ``source`` (a twin run's), as a whole."""
    with staged_folder(target, owned=RUN_FILES) as staged:
        for f in source.iterdir():
            if f.is_file():
                shutil.copy2(f, staged / f.name)


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return repr(f) if math.isfinite(f) else ""
    return str(v)


def write_outputs_csv(records: Sequence[RunRecord], path: Path) -> Path:
    with atomic_open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "preset", "overrides", "status", "same_as", "message", *OUTPUT_KEYS])
        for rec in records:
            o = rec.outputs
            w.writerow([rec.name, rec.spec.preset, rec.spec.overrides_text, rec.status, rec.same_as or "",
                        rec.message, *(_csv_value(o.get(k)) for k in OUTPUT_KEYS)])
    return path


# ----------------------------------------------------------------------------------------------
# Everything, on all cores
# ----------------------------------------------------------------------------------------------


def _task(fig_dir: Path, runs_dir: Path, task: tuple) -> Any:
    """One task: ("fig", i, results) | ("canvas", pair) | ("write", name, result, message)."""
    if task[0] == "fig":
        return draw_figure(figure_plan()[task[1]], task[2], fig_dir)
    if task[0] == "canvas":
        return draw_canvas(task[1], fig_dir)
    return write_run(*task[1:], runs_dir)


def _workers() -> int:
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    return max(1, min(n, 4))


def make_files(records: Sequence[RunRecord], fig_dir: Path, runs_dir: Path, progress: bool,
               workers: int | None = None) -> tuple[list[tuple[FigureSpec, Path | None, str]],
                                                    tuple[Path | None, float | None, str]]:
    """Draw the figures and the canvas, write runs/<name>/ (a twin run's folder is a copy of its
    first run's); returns (figures, canvas). A run folder that cannot be written raises OSError."""
    from ...report import canvas as _canvas, plots as _plots  # noqa: F401  (imported before the workers fork)

    specs = figure_plan()
    recs = {r.name: r for r in records}
    pair = {label: recs[run].result for run, label in ((QUALITY_OFF, "without quality control"),
                                                       (S6, "with quality control"))
            if run in recs and recs[run].result is not None}
    tasks: list[tuple] = [("canvas", pair)]
    tasks += [("write", r.name, r.result, r.message) for r in records if not r.same_as]
    tasks += [("fig", i, {run: recs[run].result for run in spec.runs if run in recs and recs[run].result is not None})
              for i, spec in enumerate(specs)]
    task = partial(_task, fig_dir, runs_dir)
    values = map_runs(task, tasks, workers=workers or _workers(), chunksize=1, progress=progress,
                      desc="figures and files", unit="file", start_method="fork",
                      lost=lambda t, _message: task(t)).values  # a worker that died: done here
    for rec in records:
        if rec.same_as:
            copy_run(runs_dir / rec.same_as, runs_dir / rec.name)
    figures = [(spec, *values[len(values) - len(specs) + i]) for i, spec in enumerate(specs)]
    return figures, values[0]
