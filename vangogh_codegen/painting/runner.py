"""Strokes on a model: the small interface a painting needs (:class:`StrokeRunner`) and its first model.

A stroke runner is a callable ``runner(scenario, planned) -> StrokeResult``: the stroke's scenario (the
drawing's, with the stroke's own keys) and its planned path (:class:`~.planner.PlannedStroke`) in, the
painted stroke out: where the tip went on the canvas, the stroke's width and paint per unit length
along it, its status and its outputs (``results/outputs.py``'s OUTPUT_COLUMNS). The painting
(:mod:`.paint`), the canvas, the CSV and the animation read only a :class:`StrokeResult`, so the model
behind a runner can change.

:class:`PlanarStrokeRunner`, the interim runner on today's 2-link model (docs/PAINTING.md, "The
interim runner"). The 2-link arm paints in its own plane only: its tip moves along a straight line of
the canvas, the line where the arm's plane meets it. A stroke is realised as:

- the arm's base is moved along the canvas, and turned about the canvas normal (``turn=True``, the
  default), so that the arm's plane meets the canvas along the path's chord and the brush lands on the
  path's start. The planar model is invariant under that motion of its base: the canvas is the plane
  x = x_c whatever the base's place, and turning the plane by theta from the vertical leaves gravity
  ``g0 cos(theta)`` in it (the part normal to the plane loads the joints' bearings, not the motion), so
  the stroke is simulated once in the arm's frame with ``arm.g0 = g0 cos(theta)`` and placed. The arm
  paints upwards in its plane (cos(theta) >= 0): a path whose chord points down is painted from its
  end. With ``turn=False`` every stroke is vertical (theta = 0), only moved;
- the run starts from the scenario's start pose with a full brush (V = V_max: the reload) and
  approaches the canvas as the scenario says (its torques, or the approach controller's keys);
- the brush lifts off when the painted length reaches the path's extent along that line (its chord's
  length for a turned base, its arc length for a vertical stroke; the cut: the 2-link automaton
  has no lift-off before the brush is dry, so the run is simulated to the end and its samples after
  that point are not painted; the outputs are those of the run up to the cut); a brush that runs dry
  first gives a shorter stroke, status ``short``.

The tip's distance from the planned path (``deviation_max``, ``deviation_mean``) says how far this is
from the drawn stroke: zero for a straight path, about the path's sagitta for a curved one.

:class:`SpatialStrokeRunner`, on the two-axis model (``arm.kind = "spatial3"``, docs/MODEL.md 6): the
spatial arm's base turns about the vertical, so its tip follows each stroke's smoothed path as the curve
it is. The planned path, resampled at ``PATH_SEGMENTS + 1`` points equally spaced along it, becomes the
stroke's ``stroke.path`` knots (the model's C2 Bezier chain through them); the run starts with a full
brush from the pose that puts the arm's tip ``standoff`` in front of the brush's landing point (the
spatial arm's inverse kinematics, ``scenario.path.start_angles``), the deformation loop brings the brush
to the canvas and the path follower drives it along the path; the brush lifts off where the painted
length (``s_len``, the arc length in the canvas plane) reaches the path's length. A point the arm cannot
paint (its tip, with the brush on its hard point there, beyond the links' reach short of the singular
guard ``sim.sing_eps``) is a one-line error naming the stroke and the point, before any run.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..model.layout import PATH_KEY, PATH_SEGMENTS
from ..model.naming import SPATIAL
from ..results import OUTPUT_KEYS, compute_outputs, is_contact
from ..runs import ERROR, run_one
from ..scenario import Scenario
from ..scenario.approach import start_state
from ..scenario.path import resample, start_angles
from ..units import M_PER_CM, from_si
from .errors import DrawingError
from .planner import SPACING, PlannedStroke, distance_to_path

#: a stroke painted along its whole path
PAINTED = "painted"
#: a stroke whose brush ran dry before the end of its path (painted, shorter)
SHORT = "short"
#: a stroke painted, but its tip left the path by more than the runner's tolerance (the two-axis runner:
#: the arm could not follow it, e.g. a joint's torque at its limit)
OFF_PATH = "off_path"
#: the statuses of a stroke that is on the canvas
OK_STATUSES = (PAINTED, SHORT, OFF_PATH)


@dataclass
class StrokeResult:
    """One stroke as painted (SI). ``tip`` (n, 2): the brush tip on the canvas, (y, z), from landing to
    lift-off, at most ``SPACING`` apart, reached at times ``tip_t`` (n,); ``width`` (n,) the stroke's
    width there; ``phi`` (n,) the paint laid per unit length of path there (m^3/m); ``arm`` (k, j, 3): k poses of the arm for the
    animation, each j points (x, y, z) from the base to the brush tip, at times ``t`` (k,);
    ``outputs``: OUTPUT_KEYS -> Python builtins or None; ``deviation_max``/``mean``: the tip's distance
    from the planned path (m; None when nothing was painted); ``warnings``: (category, text) pairs."""

    index: int
    colour: str
    status: str
    message: str = ""
    outputs: dict[str, Any] = field(default_factory=lambda: dict.fromkeys(OUTPUT_KEYS))
    path_length: float = 0.0
    painted_length: float = 0.0
    deviation_max: float | None = None
    deviation_mean: float | None = None
    tip: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    tip_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    width: np.ndarray = field(default_factory=lambda: np.zeros(0))
    phi: np.ndarray = field(default_factory=lambda: np.zeros(0))
    arm: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    warnings: list[tuple[str, str]] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """On the canvas (its whole path, or shorter when the brush ran dry)."""
        return self.status in OK_STATUSES


class StrokeRunner(Protocol):
    """``runner(scenario, planned) -> StrokeResult``; ``name`` says which model paints (painting.json);
    ``kinds`` the arm kinds (``arm.kind``) it paints with (checked for every stroke before any run)."""

    name: str
    kinds: tuple[str, ...]

    def __call__(self, scenario: Scenario, planned: PlannedStroke) -> StrokeResult: ...


def failed(planned: PlannedStroke, status: str, message: str, outputs: dict[str, Any] | None = None) -> StrokeResult:
    """The result of a stroke that is not on the canvas."""
    out = StrokeResult(planned.index, planned.stroke.colour, status, message, path_length=planned.length)
    if outputs:
        out.outputs = dict(outputs)
    return out


def _clean(v: Any) -> Any:
    if v is None or isinstance(v, (bool, str, int)):
        return v
    if isinstance(v, np.bool_):
        return bool(v)
    f = float(v)
    return f if np.isfinite(f) else None


def _increasing(s: np.ndarray) -> np.ndarray:
    """Indices of the samples where ``s`` (non-decreasing) grows: the first of each run of equal values."""
    return np.flatnonzero(np.concatenate([[True], np.diff(s) > 0]))


@dataclass
class CutRun:
    """A dry run cut where the brush lifts off: ``part`` the samples up to the lift-off, ``outputs`` its
    outputs (OUTPUT_KEYS, of ``part``), ``landing`` the first contact sample, ``lifted`` whether it reached
    the lift-off (else the brush was dry first), ``run_length`` the planned painted length, ``grid`` the
    painted arc lengths every SPACING at most (0 at landing); :meth:`along` a series field on the grid."""

    part: np.ndarray
    outputs: dict[str, Any]
    landing: np.ndarray
    lifted: bool
    run_length: float
    grid: np.ndarray
    _s: np.ndarray
    _rows: np.ndarray

    def along(self, name: str) -> np.ndarray:
        """The series field ``name`` on the painted arc-length grid (linear in the painted length)."""
        return np.interp(self.grid, self._s, np.nan_to_num(np.asarray(self._rows[name], dtype=float)))


def cut_run(res: Any, run_length: float) -> CutRun | None:
    """Cut the run ``res`` where its painted length (``s_len`` from the first contact) reaches
    ``run_length``: the lift-off (the automaton has none before a dry brush); None when the brush never
    touched the canvas."""
    s = res.series
    touched = np.flatnonzero(is_contact(s["phase"]))
    if not touched.size:
        return None
    i0 = int(touched[0])
    s_rel = np.asarray(s["s_len"], dtype=float) - float(s["s_len"][i0])
    beyond = np.flatnonzero((s_rel >= run_length) & (np.arange(len(s)) >= i0))
    lifted = bool(beyond.size)
    i1 = int(beyond[0]) if lifted else len(s) - 1
    part = s[: i1 + 1]
    events = [ev for ev in res.events if ev.t <= float(part["t"][-1])]
    outputs = {k: _clean(v) for k, v in compute_outputs(part, events, res.V_max).items() if k in OUTPUT_KEYS}
    s_c, rows = s_rel[i0: i1 + 1], s[i0: i1 + 1]
    keep = _increasing(s_c)
    painted = min(float(s_c[-1]), run_length)
    grid = np.linspace(0.0, painted, max(int(np.ceil(painted / SPACING)), 1) + 1)
    return CutRun(part, outputs, s[i0], lifted, run_length, grid, s_c[keep], rows[keep])


def failed_outcome(planned: PlannedStroke, outcome: Any) -> StrokeResult:
    """The row of a stroke whose run (a ``runs.RunOutcome``) did not end with a dry brush."""
    out = failed(planned, outcome.status or ERROR, outcome.message, outcome.outputs)
    out.warnings = list(outcome.warnings)
    return out


def traced(planned: PlannedStroke, run: CutRun, tip: np.ndarray, poses: tuple[np.ndarray, np.ndarray],
           notes: list[str], warnings: Any = ()) -> StrokeResult:
    """The result of a painted stroke: ``tip`` (n, 2) on the canvas at ``run.grid``, its width, the paint
    per unit length (the volume lost between two grid points over their distance: conserved), how far
    it left the planned path, its status and notes."""
    width, tip_t, V = run.along("stroke_width"), run.along("t"), run.along("V")
    per_bin = -np.diff(V) / np.maximum(np.diff(run.grid), 1e-300)
    phi = np.concatenate([[per_bin[0]], 0.5 * (per_bin[:-1] + per_bin[1:]), [per_bin[-1]]]) if len(per_bin) > 1 \
        else np.repeat(per_bin, 2)
    dev = distance_to_path(tip, planned.path)
    painted = float(run.grid[-1])
    if not run.lifted:
        notes = [f"the brush was dry after {painted * 100:.1f} cm of the stroke's {run.run_length * 100:.1f} cm "
                 f"({painted / run.run_length:.0%})", *notes]
    return StrokeResult(planned.index, planned.stroke.colour, PAINTED if run.lifted else SHORT, "; ".join(notes),
                        run.outputs, planned.length, painted, float(dev.max()), float(dev.mean()), tip, tip_t,
                        width, np.maximum(phi, 0.0), *poses, warnings=list(warnings))


def stroke_frame(path: np.ndarray, turn: bool) -> tuple[np.ndarray, np.ndarray, bool]:
    """Where the interim runner puts a stroke: (landing point (y, z), unit direction e of the arm's +y on
    the canvas, painted from the path's end). ``turn``: e along the path's chord (from its start to its
    end, or to its farthest point for a closed path), reversed when it points down (the arm paints
    upwards in its plane: e . y >= 0); else e = +y and the path is painted from its start."""
    if not turn:
        return path[0], np.array([1.0, 0.0]), False
    chord = path[-1] - path[0]
    if np.hypot(*chord) < 1e-3 * max(float(np.max(np.hypot(*(path - path[0]).T))), 1e-300):
        chord = path[int(np.argmax(np.hypot(*(path - path[0]).T)))] - path[0]
    e = chord / np.hypot(*chord)
    if e[0] < 0:
        return path[-1], -e, True
    return path[0], e, False


@dataclass(frozen=True)
class PlanarStrokeRunner:
    """The interim runner on the 2-link model (see the module docstring). ``turn``: the arm's base also
    turns about the canvas normal, so the arm's plane meets the canvas along the path's chord (gravity
    in the plane g0 cos theta); False: every stroke vertical. ``frames``: the arm poses kept for the
    animation."""

    turn: bool = True
    frames: int = 24
    kinds: tuple[str, ...] = ("planar2",)

    @property
    def name(self) -> str:
        what = "strokes along the chord, base moved and turned" if self.turn else "vertical strokes, base moved"
        return f"planar2 (interim: {what} between strokes)"

    def __call__(self, scenario: Scenario, planned: PlannedStroke) -> StrokeResult:
        start, e, reverse = stroke_frame(planned.path, self.turn)
        # where the brush lifts off: at the path's extent along the stroke's line (its chord, for a
        # turned base), or at its length (a vertical stroke: the drawn curve's length, painted upwards)
        run_length = float(np.max((planned.path - start) @ e)) if self.turn else planned.length
        if self.turn:  # the arm's plane turned by theta about the canvas normal: gravity g0 cos(theta) in it
            scenario = scenario.with_overrides({"arm.g0": float(scenario.get("arm.g0")) * float(e[0])})
        outcome = run_one(scenario)
        if outcome.result is None or outcome.status != "dry":
            return failed_outcome(planned, outcome)
        run = cut_run(outcome.result, run_length)
        if run is None:  # dry without a touch cannot happen; kept as a row, not an IndexError
            return failed_outcome(planned, outcome)
        y_land = float(run.landing["y"])
        tip = start[None, :] + (run.along("y") - y_land)[:, None] * e[None, :]  # the arm's y on the canvas
        notes = ["painted from its end (the arm paints upwards in its plane)"] if reverse else []
        return traced(planned, run, tip, self._poses(scenario, run.part, start, e, y_land), notes, outcome.warnings)

    def _poses(self, scenario: Scenario, part: np.ndarray, start: np.ndarray, e: np.ndarray,
               y_land: float) -> tuple[np.ndarray, np.ndarray]:
        """``frames`` poses of the arm (base, elbow, link end, brush tip; x, y, z) evenly in time."""
        t = np.asarray(part["t"], dtype=float)
        idx = np.unique(np.searchsorted(t, np.linspace(t[0], t[-1], self.frames)).clip(0, len(t) - 1))
        L1 = float(scenario.get_si("arm.L1"))
        L_b = float(scenario.get_si("brush.length"))
        x_c = float(scenario.get_si("canvas.x"))
        q1 = np.asarray(part["q1"], dtype=float)[idx]
        x = np.asarray(part["x"], dtype=float)[idx]
        y = np.asarray(part["y"], dtype=float)[idx]
        planar = np.stack([np.column_stack([np.zeros_like(x), np.zeros_like(x)]),
                           np.column_stack([L1 * np.cos(q1), L1 * np.sin(q1)]),
                           np.column_stack([x, y]),
                           np.column_stack([np.minimum(x + L_b, x_c), y])], axis=1)  # (k, 4, (x, y'))
        on_canvas = start[None, None, :] + (planar[..., 1:2] - y_land) * e[None, None, :]  # (k, 4, (y, z))
        return np.concatenate([planar[..., :1], on_canvas], axis=2), t[idx]


def _saturated(scenario: Scenario, part: np.ndarray) -> str:
    """", joint i's torque at its limit (robot.tau_max<i> = ... N m) for ... s" for each joint whose torque
    was at its limit during the run ``part`` (its samples), or ""."""
    t = np.asarray(part["t"], dtype=float)
    dt = np.diff(t, append=t[-1])
    notes = []
    for i in range(scenario.layout.links):
        limit = float(scenario.get_si(f"robot.tau_max{i}"))
        at = np.abs(np.asarray(part[f"tau{i}"], dtype=float)) >= limit * (1 - 1e-9)
        if at.any():
            notes.append(f"joint {i}'s torque at its limit (robot.tau_max{i} = {limit:g} N m) for "
                         f"{float(dt[at].sum()):.2f} s")
    return (": " + ", ".join(notes)) if notes else ""


def _spatial_reach(scenario: Scenario) -> tuple[float, float]:
    """The distances from the shoulder (m) the spatial arm's tip reaches in contact: with the elbow bent
    at least as far as the singular guard allows (|sin q2| >= sim.sing_eps), and at most straight back."""
    L1, L2 = (float(scenario.get_si(k)) for k in ("arm.L1", "arm.L2"))
    c2 = np.sqrt(1.0 - float(scenario.get_si("sim.sing_eps")) ** 2)
    return float(np.sqrt(L1 * L1 + L2 * L2 - 2 * L1 * L2 * c2)), float(np.sqrt(L1 * L1 + L2 * L2 + 2 * L1 * L2 * c2))


@dataclass(frozen=True)
class SpatialStrokeRunner:
    """The runner on the two-axis model (see the module docstring): each stroke's path followed as a curve.
    ``approach``: the approach controller brings the brush from where the previous stroke lifted off (the
    drawing's start pose for the first stroke) to the stroke's start, touching at
    ``control.approach.speed_cm_s`` (False: each stroke starts at rest ``standoff`` in front of its start
    and the deformation loop brings the brush to the canvas); ``standoff``: how far in front of the canvas
    the brush tip is when it has lifted off (m); ``travel_speed``: the approach's mean speed on a long
    travel (m/s; its time is at least ``control.approach.time_s``); ``tolerance``: how far the tip may
    leave the path (m) before the stroke is ``off_path``; ``frames``: the arm poses kept for the
    animation. A drawing or a stroke that sets ``control.approach.enabled = false`` starts that stroke in
    front of its own start, as ``approach=False``."""

    approach: bool = True
    standoff: float = 0.02
    travel_speed: float = 0.1
    tolerance: float = 2e-3
    frames: int = 24
    kinds: tuple[str, ...] = (SPATIAL,)

    @property
    def name(self) -> str:
        how = "the approach controller between strokes" if self.approach else "each stroke from rest in front of it"
        return f"{SPATIAL} (two-axis: the path followed as a curve, base turned about the vertical; {how})"

    def check(self, stroke: Any, points: np.ndarray | None = None) -> None:
        """A DrawingError naming the stroke and the first point (``path[i]``) the arm cannot paint: its tip,
        with the brush on its hard point there (x = canvas.x - brush.h), out of :func:`_spatial_reach`."""
        sc = stroke.scenario
        pts = np.asarray(stroke.points if points is None else points, dtype=float)
        x_tip = float(sc.get_si("canvas.x")) - float(sc.get_si("brush.h"))
        d = np.sqrt(x_tip**2 + pts[:, 0] ** 2 + pts[:, 1] ** 2)
        lo, hi = _spatial_reach(sc)
        bad = np.flatnonzero((d >= hi) | (d <= lo))
        if bad.size:
            i = int(bad[0])
            y, z = (pts[i] / M_PER_CM).tolist()
            where = f"{stroke.source}: " if stroke.source else ""
            raise DrawingError(
                f"{where}stroke {stroke.index}: path[{i}] = [{y:g}, {z:g}] cm is out of the spatial arm's reach: "
                f"with the brush on its hard point there the arm's tip is {from_si(d[i], 'cm'):.2f} cm from the "
                f"shoulder, outside the {from_si(lo, 'cm'):.2f} to {from_si(hi, 'cm'):.2f} cm its links reach "
                f"(arm.L1, arm.L2, the elbow off its singular guard sim.sing_eps)")

    def uses_approach(self, scenario: Scenario) -> bool:
        """Whether the approach controller brings the brush to this stroke: the runner's ``approach``,
        unless the stroke's scenario sets ``control.approach.enabled = false`` itself."""
        return self.approach and scenario.spec.get("control.approach.enabled", True) is not False

    def start(self, scenario: Scenario, planned: PlannedStroke) -> dict[str, Any]:
        """The stroke's start, as scenario overrides (thesis units): the stroke's knots, and the pose the
        brush starts from, at rest ``standoff`` in front of the canvas at the previous stroke's end (with
        the approach controller; the drawing's start pose for the first stroke) or at the stroke's start;
        with the approach controller its time, at least ``control.approach.time_s`` and the travel over
        ``travel_speed``, and sim.t_max lengthened by it. A start out of the arm's reach: ValueError."""
        knots = resample(planned.path, PATH_SEGMENTS + 1)
        over: dict[str, Any] = {PATH_KEY: [[float(from_si(y, "cm")), float(from_si(z, "cm"))] for y, z in knots]}
        approach = self.uses_approach(scenario)
        frm = planned.previous_end if approach else knots[0]
        if frm is not None:
            x0 = float(scenario.get_si("canvas.x")) - float(scenario.get_si("brush.length")) - self.standoff
            q = start_angles(x0, float(frm[0]), float(frm[1]),
                             float(scenario.get_si("arm.L1")), float(scenario.get_si("arm.L2")))
            over |= {**{f"robot.q{i}": float(from_si(v, "deg")) for i, v in enumerate(q)},
                     **{f"robot.dq{i}": 0.0 for i in range(3)}}
        if approach:
            tip = frm if frm is not None else np.array(start_state(scenario.values_si())[0][1:])  # (y, z)
            T = max(float(scenario.get("control.approach.time_s")),
                    float(np.hypot(*(knots[0] - tip))) / self.travel_speed)
            over |= {"control.approach.enabled": True, "control.approach.time_s": T,
                     "sim.t_max": float(scenario.get("sim.t_max")) + T}
        return over

    def __call__(self, scenario: Scenario, planned: PlannedStroke) -> StrokeResult:
        try:
            over = self.start(scenario, planned)
        except ValueError as exc:
            return failed(planned, ERROR, f"the stroke's start: {exc}")
        outcome = run_one(scenario.with_overrides(over))
        if outcome.result is None:
            return failed_outcome(planned, outcome)
        run = cut_run(outcome.result, planned.length)
        if run is None or (not run.lifted and outcome.status != "dry"):  # no touch, or ended before the stroke
            return failed_outcome(planned, outcome)
        tip = np.column_stack([run.along("y"), run.along("z_tip")])
        out = traced(planned, run, tip, self._poses(scenario, run.part), [], outcome.warnings)
        if out.deviation_max is not None and out.deviation_max > self.tolerance:
            out.status = OFF_PATH
            out.message = "; ".join([f"the arm could not follow the path within {self.tolerance * 1e3:g} mm"
                                     f"{_saturated(scenario, run.part)}", *filter(None, [out.message])])
        return out

    def _poses(self, scenario: Scenario, part: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``frames`` poses of the arm (base, elbow, link end, brush tip; x, y, z) evenly in time."""
        t = np.asarray(part["t"], dtype=float)
        idx = np.unique(np.searchsorted(t, np.linspace(t[0], t[-1], self.frames)).clip(0, len(t) - 1))
        L1 = float(scenario.get_si("arm.L1"))
        L_b = float(scenario.get_si("brush.length"))
        x_c = float(scenario.get_si("canvas.x"))
        q0, q1, x, y, z = (np.asarray(part[n], dtype=float)[idx] for n in ("q0", "q1", "x", "y", "z_tip"))
        reach1 = L1 * np.cos(q1)  # the elbow's horizontal distance from the shoulder, in the turned plane
        zero = np.zeros_like(x)
        pts = [np.column_stack([zero, zero, zero]),
               np.column_stack([reach1 * np.cos(q0), L1 * np.sin(q1), -reach1 * np.sin(q0)]),
               np.column_stack([x, y, z]),
               np.column_stack([np.minimum(x + L_b, x_c), y, z])]
        return np.stack(pts, axis=1), t[idx]


__all__ = ["CutRun", "OFF_PATH", "OK_STATUSES", "PAINTED", "PlanarStrokeRunner", "SHORT", "SpatialStrokeRunner", "StrokeResult",
           "StrokeRunner", "cut_run", "failed", "failed_outcome", "stroke_frame", "traced"]
