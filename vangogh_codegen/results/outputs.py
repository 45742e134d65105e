"""The outputs of one run (thesis Table 4.6, MODEL.md section 3), from the SI sample table.

Definitions (SI inside, Table 4.6 units in the returned dict):

- ``total_time_s``: ``t_end - t_0``, start to the end of the run (dry brush, or t_max / singular).
- ``stroke_length_cm``: ``s_len_end - s_len_0`` (``s_len`` integrates ``abs(v_y)`` over the contact
  modes; it starts at 0, so this is "s_len at the end").
- ``average_painting_speed_cm_s``: stroke length / total time (Table 5.1: 25.00 / 5.98 = 4.18).
  None when nothing was painted (no contact, zero stroke length) or the run has zero duration.
- ``paint_area_cm2``: ``area_end - area_0`` (integral of ``s_w * abs(v_y)`` over contact).
- ``paint_consumption_cm2_per_mL``: paint area / V_max. None when V_max is unknown or not positive.
- ``paint_quality_mL_per_cm``: ``(V_max - V_end) / stroke length``, the mean over the stroke.
  None without a stroke.
- ``paint_quality_cv``: coefficient of variation (std / mean) of the paint quality along the stroke:
  the stroke is cut into 1 cm stretches of painted length (``QUALITY_BIN``) and each stretch's quality
  is the paint deposited on it over its length (see ``quality_cv``). 0 for a uniform stroke. None
  without a stroke of at least two stretches or when no paint was deposited.
- ``reached_hard_point``: an event entered ``hard`` (or a sample is in ``hard``).
- ``t_contact_s``, ``t_hard_point_s``, ``t_dry_s``: the first time the run entered a contact mode,
  the hard mode, the dry outcome (from the events; the start event counts when a run starts in
  contact); None if not reached.

Unit constants come from ``vangogh_codegen.units``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from vangogh_codegen.units import M2_PER_CM2, M3_PER_ML, M_PER_CM, ML_PER_CM_PER_M3_PER_M

from .series import CONTACT_NAMES, is_contact, phase_index

@dataclass(frozen=True)
class OutputColumn:
    """One output of a run: its key (with its unit in the name), label, display unit and digits."""

    key: str
    label: str
    unit: str  # the display unit ("" for a flag)
    digits: int | None = 2  # decimals in tables; None for a flag

    @property
    def header(self) -> str:
        """``total time (s)``: the label with its unit, for tables."""
        return f"{self.label} ({self.unit})" if self.unit else self.label


#: THE table of output columns (Table 4.6 and the contact times), in report order: the outputs, the
#: sweep's CSV and Markdown and the reproduction report all read it
OUTPUT_COLUMNS: tuple[OutputColumn, ...] = (
    OutputColumn("total_time_s", "total time", "s"),
    OutputColumn("stroke_length_cm", "stroke length", "cm"),
    OutputColumn("average_painting_speed_cm_s", "avg painting speed", "cm/s"),
    OutputColumn("paint_area_cm2", "paint area", "cm^2"),
    OutputColumn("paint_consumption_cm2_per_mL", "paint consumption", "cm^2/mL"),
    OutputColumn("paint_quality_mL_per_cm", "paint quality", "mL/cm", 3),
    OutputColumn("paint_quality_cv", "quality CV", "1"),
    OutputColumn("reached_hard_point", "hard point reached", "", None),
    OutputColumn("t_contact_s", "t contact", "s", 3),
    OutputColumn("t_hard_point_s", "t hard point", "s", 3),
    OutputColumn("t_dry_s", "t dry", "s", 3),
)
#: The keys of ``compute_outputs``, in report order.
OUTPUT_KEYS: tuple[str, ...] = tuple(c.key for c in OUTPUT_COLUMNS)
#: key -> its column
OUTPUT_COLUMN: dict[str, OutputColumn] = {c.key: c for c in OUTPUT_COLUMNS}

_HARD_INDEX = phase_index("hard")


def _finite(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _entered_phases(events: Sequence[Any]) -> list[tuple[str, float]]:
    """(phase entered, t) for every event; a start event counts as entering the initial phase."""
    out = []
    for e in events:
        phase = e.phase
        if phase == "start":  # tolerate Event("start", t0, <initial phase>, ...)
            phase = e.from_phase
        out.append((phase, float(e.t)))
    return out


def event_time(events: Sequence[Any], phases: Sequence[str]) -> float | None:
    """First time an event entered one of ``phases`` (None if never)."""
    return _first_time(_entered_phases(events), phases)


def _first_time(entered: Sequence[tuple[str, float]], phases: Sequence[str]) -> float | None:
    """:func:`event_time` from the events' ``_entered_phases``."""
    for phase, t in entered:
        if phase in phases:
            return _finite(t)
    return None


def contact_intervals(series: np.ndarray) -> np.ndarray:
    """Mask over the ``len(series) - 1`` sample intervals spent in contact.

    An interval counts when it starts in a contact mode and ends in a contact mode or in a terminal
    outcome (a last sample recorded as dry/singular closes the stroke).
    """
    ph = np.asarray(series["phase"])
    c = is_contact(ph)
    return c[:-1] & (c[1:] | (ph[1:] < 0))


#: length of the stretches of stroke over which the quality's variation is measured (m)
QUALITY_BIN = 0.01


def quality_cv(series: np.ndarray, bin_length: float = QUALITY_BIN) -> tuple[float | None, str]:
    """Coefficient of variation of the paint quality along the stroke, and a note.

    The stroke is cut into stretches of ``bin_length`` (1 cm) of painted length; each stretch's quality
    is the paint deposited on it divided by its length, mL/cm as a camera would measure it. This is
    phi = Vdot / v_y averaged over the stretch, but stays finite where v_y passes through zero (paint
    deposited on the spot). A last stretch shorter than half a bin is left out."""
    if len(series) < 2:
        return None, "paint quality CV undefined: fewer than two samples"
    s_len, V = _bound_points(series)
    if s_len.size < 2:
        return None, NO_STROKE
    edges = stretch_edges(float(s_len[0]), float(s_len[-1]), bin_length)
    if edges.size < 3:
        return None, _short(bin_length)
    return _cv(edges, np.interp(edges, s_len, V))


NO_STROKE = "paint quality CV undefined: no stroke (no contact samples)"


def _short(bin_length: float) -> str:
    return f"paint quality CV undefined: the stroke is shorter than two {100 * bin_length:g} cm stretches"


def _bound_points(series: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(s_len, V) of the finite samples that bound contact intervals, in order (s_len non-decreasing)."""
    mask = contact_intervals(series)
    bounds = np.zeros(len(series), dtype=bool)
    bounds[:-1] |= mask
    bounds[1:] |= mask
    idx = np.flatnonzero(bounds)
    s_len = np.asarray(series["s_len"], dtype=float)[idx]
    V = np.asarray(series["V"], dtype=float)[idx]
    ok = np.isfinite(s_len) & np.isfinite(V)
    return s_len[ok], V[ok]


def stretch_edges(s0: float, s_end: float, bin_length: float = QUALITY_BIN) -> np.ndarray:
    """The stretch edges of a stroke from painted length s0 to s_end: every ``bin_length`` from s0, and
    s_end when the last stretch is at least half a bin (runtime/c/vg_stroke.c follows this exactly)."""
    edges = np.arange(s0, s_end + 1e-15, bin_length)
    if s_end - edges[-1] >= 0.5 * bin_length:
        edges = np.append(edges, s_end)
    return edges


def _cv(edges: np.ndarray, V_at_edges: np.ndarray) -> tuple[float | None, str]:
    # paint left on the brush where each stretch begins: deposited paint per stretch over its length
    # (np.diff's differences). Its mean and standard deviation as ndarray.mean() and .std() compute
    # them (NumPy's pairwise sum, then the division by n; the sum of squared deviations from that
    # mean over n, its square root), bit for bit, without their Python layers: a stroke's ~25
    # stretches took 13 us through them, most of a sweep row's outputs
    quality = -(V_at_edges[1:] - V_at_edges[:-1]) / (edges[1:] - edges[:-1])
    n = quality.size
    mean = float(np.add.reduce(quality)) / n
    if not mean > 0:
        return None, "paint quality CV undefined: no paint deposited along the stroke"
    dev = quality - mean
    return math.sqrt(float(np.add.reduce(dev * dev)) / n) / mean, ""


def quality_cv_from_stroke(st: Any, bin_length: float = QUALITY_BIN) -> tuple[float | None, str]:
    """:func:`quality_cv` from a run's stroke accumulator (``vg_stroke``: ``n``, ``n_bounds``, ``s0``,
    ``s_end``, ``vol_end`` and ``edge_vol``, the volume interpolated at the first ``n_edges`` edges)."""
    if st.n < 2:
        return None, "paint quality CV undefined: fewer than two samples"
    if st.n_bounds < 2:
        return None, NO_STROKE
    edges = stretch_edges(st.s0, st.s_end, bin_length)
    if edges.size < 3:
        return None, _short(bin_length)
    V = np.full(edges.size, st.vol_end)
    k = min(int(st.n_edges), edges.size)
    V[:k] = st.edge_vol[:k]
    return _cv(edges, V)


@dataclass(frozen=True)
class StrokeEnds:
    """What the outputs read of a run's samples besides the quality's stretches: how many, the first
    and last sample's t, s_len, area, V, whether one was in the hard mode."""

    n: int
    t: tuple[float, float] = (math.nan, math.nan)
    s_len: tuple[float, float] = (math.nan, math.nan)
    area: tuple[float, float] = (math.nan, math.nan)
    V_end: float = math.nan
    in_hard: bool = False

    @classmethod
    def of_series(cls, series: np.ndarray) -> "StrokeEnds":
        n = len(series)
        if n == 0:
            return cls(0)
        first, last = series[0], series[-1]
        return cls(n, (first["t"], last["t"]), (first["s_len"], last["s_len"]), (first["area"], last["area"]),
                   last["V"], bool(np.any(np.asarray(series["phase"]) == _HARD_INDEX)))


def compute_outputs_with_notes(
    series: np.ndarray, events: Sequence[Any], V_max: float
) -> tuple[dict[str, Any], list[str]]:
    """:func:`compute_outputs` plus one short note per reason an output is None."""
    return outputs_with_notes(StrokeEnds.of_series(series), lambda: quality_cv(series), events, V_max)


def outputs_with_notes(ends: StrokeEnds, cv: Any, events: Sequence[Any], V_max: float
                       ) -> tuple[dict[str, Any], list[str]]:
    """The outputs and notes from a run's ``StrokeEnds``, its quality CV (``cv()`` -> (value, note),
    called only for a painted stroke) and its events: THE definition of the table."""
    notes: list[str] = []
    out: dict[str, Any] = {k: None for k in OUTPUT_KEYS}

    entered = _entered_phases(events)
    t_contact = _first_time(entered, CONTACT_NAMES)
    t_hard = _first_time(entered, ("hard",))
    out["t_contact_s"] = t_contact
    out["t_hard_point_s"] = t_hard
    out["t_dry_s"] = _first_time(entered, ("dry",))
    n = ends.n
    out["reached_hard_point"] = bool(t_hard is not None or (n and ends.in_hard))
    if n == 0:
        notes.append("no samples recorded: outputs undefined")
        return out, notes

    t0, t1 = _finite(ends.t[0]), _finite(ends.t[1])
    total = None if t0 is None or t1 is None else t1 - t0
    out["total_time_s"] = total

    s0, s1 = _finite(ends.s_len[0]), _finite(ends.s_len[1])
    length_m = None if s1 is None else s1 - (s0 or 0.0)
    a0, a1 = _finite(ends.area[0]), _finite(ends.area[1])
    area_m2 = None if a1 is None else a1 - (a0 or 0.0)
    if length_m is None:
        notes.append("stroke length undefined: s_len not recorded")
    if area_m2 is None:
        notes.append("paint area undefined: area not recorded")
    out["stroke_length_cm"] = None if length_m is None else length_m / M_PER_CM
    out["paint_area_cm2"] = None if area_m2 is None else area_m2 / M2_PER_CM2

    painted = length_m is not None and length_m > 0
    if length_m is not None and not painted:
        why = "no contact" if t_contact is None else "zero stroke length"
        notes.append(f"{why}: nothing painted, so average painting speed, paint quality and its CV are undefined")

    if painted:
        if total is not None and total > 0:
            out["average_painting_speed_cm_s"] = (length_m / total) / M_PER_CM
        else:
            notes.append("average painting speed undefined: zero total time")

    vmax = _finite(V_max)
    if vmax is None or vmax <= 0:
        notes.append(f"V_max = {V_max!r} is not a positive volume: paint consumption and quality undefined")
    else:
        if area_m2 is not None:
            out["paint_consumption_cm2_per_mL"] = (area_m2 / M2_PER_CM2) / (vmax / M3_PER_ML)
        v_end = _finite(ends.V_end)
        if painted:
            if v_end is None:
                notes.append("paint quality undefined: final paint volume V not recorded")
            else:
                out["paint_quality_mL_per_cm"] = (vmax - v_end) / length_m * ML_PER_CM_PER_M3_PER_M

    if painted:
        cv_value, note = cv()
        out["paint_quality_cv"] = cv_value
        if note:
            notes.append(note)
    return out, notes


def compute_outputs(series: np.ndarray, events: Sequence[Any], V_max: float) -> dict[str, Any]:
    """Table 4.6 outputs of one run (keys ``OUTPUT_KEYS``); undefined quantities are None."""
    return compute_outputs_with_notes(series, events, V_max)[0]
