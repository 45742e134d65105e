"""The result of one hybrid simulation run: samples, events, status, and how to write them.

Everything stored here is SI (MODEL.md); display units (cm, mL, ...) appear only in
``outputs`` (Table 4.6 units), in the plots and on the canvas rendering.

The sample table ``series`` is a NumPy structured array with one row per recorded sample and the
fields of ``SERIES_FIELDS`` (all float64; ``phase`` holds the mode index). At a mode switch the
simulator may record two rows with the same ``t`` (before and after the reset); nothing here assumes
strictly increasing time.

Event convention: ``events[0]`` is the start event, ``Event(phase=<initial phase>, t=t0,
from_phase="start", guard=-1)`` (``Event.start``). Every later event names the phase entered
(``approach``/``spring``/``snubber``/``hard``) or the terminal outcome (``dry``/``singular``), the
phase it left and the index of the guard that fired. Reaching ``t_max`` is a status, not an event.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

# ----------------------------------------------------------------------------------------------
# Phases
# ----------------------------------------------------------------------------------------------

#: Mode index -> phase name (MODEL.md section 2, "Modes").
PHASES: tuple[str, ...] = ("approach", "spring", "snubber", "hard")
#: Terminal outcomes, as negative mode indices (they may appear in the last sample's ``phase``).
TERMINAL_PHASES: dict[int, str] = {-1: "dry", -2: "singular"}
#: Mode indices in which the brush touches the canvas (friction and paint transfer active).
CONTACT_PHASES: tuple[int, ...] = (1, 2, 3)
#: ... and their names.
CONTACT_NAMES: tuple[str, ...] = tuple(PHASES[i] for i in CONTACT_PHASES)
#: The ``phase`` of the start event's ``from_phase``.
START = "start"
#: Allowed values of ``SimulationResult.status``.
STATUSES: tuple[str, ...] = ("dry", "t_max", "singular", "error")

_NAME_TO_INDEX: dict[str, int] = {name: i for i, name in enumerate(PHASES)}
_NAME_TO_INDEX.update({name: i for i, name in TERMINAL_PHASES.items()})


def phase_name(index: int) -> str:
    """Name of a mode index (0..3) or terminal index (-1 dry, -2 singular)."""
    i = int(index)
    if 0 <= i < len(PHASES):
        return PHASES[i]
    if i in TERMINAL_PHASES:
        return TERMINAL_PHASES[i]
    raise ValueError(
        f"phase index {index!r} is not a mode (0..{len(PHASES) - 1}) or a terminal "
        f"outcome ({sorted(TERMINAL_PHASES)})"
    )


def phase_index(name: str) -> int:
    """Mode index of a phase name; inverse of :func:`phase_name`."""
    try:
        return _NAME_TO_INDEX[name]
    except KeyError:
        raise ValueError(
            f"phase name {name!r} is not one of {sorted(_NAME_TO_INDEX, key=_NAME_TO_INDEX.get)}"
        ) from None


def phase_names(phase: np.ndarray) -> list[str]:
    """Phase names of an array of mode indices (e.g. ``series['phase']``)."""
    return [phase_name(i) for i in np.asarray(phase).tolist()]


def is_contact(phase: np.ndarray) -> np.ndarray:
    """Boolean mask of samples in a contact mode (spring, snubber, hard)."""
    return np.isin(np.asarray(phase), CONTACT_PHASES)


def first_sample(series: np.ndarray, phases: Iterable[int]) -> int | None:
    """Index of the first sample whose phase is one of ``phases`` (None if none is)."""
    idx = np.flatnonzero(np.isin(series["phase"], tuple(phases)))
    return int(idx[0]) if idx.size else None


# ----------------------------------------------------------------------------------------------
# The sample table
# ----------------------------------------------------------------------------------------------

#: (field, SI unit suffix used in ``timeseries.csv``; "" for dimensionless, None for ``phase``).
#: The order is the compiled run's sample layout: t, phase, the 18 states, then the observables
#: (MODEL.md), so a whole run's samples are one contiguous float64 block viewed as this dtype.
SERIES_COLUMNS: tuple[tuple[str, str | None], ...] = (
    ("t", "s"),
    ("phase", None),
    # the hybrid state (MODEL.md "State vector y")
    ("q1", "rad"),
    ("q2", "rad"),
    ("dq1", "rad_s"),
    ("dq2", "rad_s"),
    ("V", "m3"),
    ("I_def", "m"),
    ("I_spd", "m"),
    ("I_q", "m2_s"),
    ("f_def", "m_s"),
    ("f_spd", "m_s"),
    ("f_q", "m3_m"),
    ("W_tau", "J"),
    ("E_damp", "J"),
    ("E_snub", "J"),
    ("E_fric", "J"),
    ("E_impact", "J"),
    ("s_len", "m"),
    ("area", "m2"),
    # the observables (MODEL.md "Observables")
    ("x", "m"),
    ("y", "m"),
    ("dx", "m_s"),
    ("dy", "m_s"),
    ("deformation", "m"),
    ("F_spring", "N"),
    ("F_snubber", "N"),
    ("F_brush", "N"),
    ("F_friction", "N"),
    ("lambda_", "N"),
    ("F_tip_x", "N"),
    ("F_tip_y", "N"),
    ("Vdot", "m3_s"),
    ("sigma", "N_s_m"),
    ("beta", ""),
    ("z", ""),
    ("stroke_width", "m"),
    ("phi", "m3_m"),
    ("tau1", "N_m"),
    ("tau2", "N_m"),
    ("rate_d", "m_s"),
    ("vy_d", "m_s"),
    ("E_kin", "J"),
    ("E_pot", "J"),
    ("E_spring", "J"),
)
SERIES_FIELDS: tuple[str, ...] = tuple(name for name, _ in SERIES_COLUMNS)
SERIES_UNITS: dict[str, str | None] = dict(SERIES_COLUMNS)
#: every field float64 (``phase`` holds the mode index as a float), so the compiled run's buffers are
#: turned into a series with one copy and no per-field work
SERIES_DTYPE = np.dtype([(name, np.float64) for name in SERIES_FIELDS])


def series_from_block(block: np.ndarray) -> np.ndarray:
    """View a C-contiguous (n, len(SERIES_FIELDS)) float64 array as a series (no copy)."""
    block = np.ascontiguousarray(block, dtype=np.float64)
    if block.ndim != 2 or block.shape[1] != len(SERIES_FIELDS):
        raise ValueError(f"a series block has shape (n, {len(SERIES_FIELDS)}), got {block.shape}")
    return block.view(SERIES_DTYPE).reshape(-1)


def csv_column_name(name: str) -> str:
    """Header of a series field in ``timeseries.csv``: ``x`` -> ``x_m``, ``lambda_`` -> ``lambda_N``."""
    unit = SERIES_UNITS[name]
    base = name.rstrip("_")
    return base if not unit else f"{base}_{unit}"


def empty_series(n: int) -> np.ndarray:
    """A series of ``n`` rows, every float field NaN and ``phase`` 0 (approach)."""
    s = np.zeros(int(n), dtype=SERIES_DTYPE)
    for name in SERIES_FIELDS:
        if name != "phase":
            s[name] = np.nan
    return s


def series_from_columns(columns: Mapping[str, Any], fill: float = float("nan")) -> np.ndarray:
    """Build a series from a mapping field -> 1-D array (or scalar); missing fields get ``fill``.

    ``phase`` may be given as indices or as phase names. Unknown keys raise ``ValueError``.
    """
    unknown = sorted(set(columns) - set(SERIES_FIELDS))
    if unknown:
        raise ValueError(f"unknown series fields {unknown}; allowed: {list(SERIES_FIELDS)}")
    if "t" not in columns:
        raise ValueError("series_from_columns needs the time column 't'")
    t = np.atleast_1d(np.asarray(columns["t"], dtype=float))
    s = np.zeros(t.shape[0], dtype=SERIES_DTYPE)
    for name in SERIES_FIELDS:
        if name == "phase":
            ph = columns.get("phase", 0)
            ph_arr = np.asarray(ph)
            if ph_arr.dtype.kind in "US":
                ph_arr = np.array([phase_index(str(p)) for p in np.atleast_1d(ph_arr)])
            s["phase"] = np.broadcast_to(ph_arr, t.shape)
        elif name in columns:
            s[name] = np.broadcast_to(np.asarray(columns[name], dtype=float), t.shape)
        else:
            s[name] = fill
    return s


# ----------------------------------------------------------------------------------------------
# Events and the result
# ----------------------------------------------------------------------------------------------


@dataclass
class Event:
    """A mode switch: ``phase`` entered at time ``t`` (s) from ``from_phase`` by guard ``guard``."""

    phase: str
    t: float
    from_phase: str
    guard: int

    @classmethod
    def start(cls, t0: float, phase: str = "approach") -> "Event":
        """The first event of every run: the initial phase at ``t0``."""
        return cls(phase=phase, t=float(t0), from_phase=START, guard=-1)

    @property
    def is_start(self) -> bool:
        return self.from_phase == START or self.phase == START


def _json_safe(value: Any) -> Any:
    """Python builtins only, NaN/inf -> None, numpy scalars/arrays converted."""
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json_safe(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, Path):
        return str(value)
    return str(value)


def _fmt(v: float) -> str:
    return repr(float(v))  # 'nan', 'inf' and '-inf' too


@dataclass
class SimulationResult:
    """One run of the hybrid simulation (all SI).

    ``params`` holds the scenario's key values for reports (SI, names as in MODEL.md's P table,
    e.g. ``x_c``, ``L_b``, ``b_w``, ``V_max``, ``a``, ``h``). ``x_canvas`` (m) and ``brush_length``
    (m) are used by the trajectory plot; when left ``None`` they are looked up in ``params``
    (``x_c``/``x_canvas``, ``L_b``/``brush_length``). ``stats`` holds solver statistics
    (``steps``, ``rejected``, ``flow_evals``, ``wall_time_s``).

    ``outputs`` is computed once and cached; call :meth:`invalidate` after editing ``series``.
    """

    series: np.ndarray
    events: list[Event]
    status: str
    message: str = ""
    V_max: float = float("nan")
    scenario_name: str = ""
    params: dict[str, Any] = field(default_factory=dict)
    stats: dict[str, Any] = field(default_factory=dict)
    x_canvas: float | None = None
    brush_length: float | None = None
    _cache: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status {self.status!r} is not one of {STATUSES}")
        names = getattr(getattr(self.series, "dtype", None), "names", None)
        if names is None:
            raise ValueError("series must be a NumPy structured array (see SERIES_DTYPE)")
        missing = [] if names == SERIES_FIELDS else [f for f in SERIES_FIELDS if f not in names]
        if missing:
            raise ValueError(f"series lacks the fields {missing} (see SERIES_FIELDS)")
        if "\n" in self.message:
            raise ValueError("message must be one line")
        self.events = list(self.events)
        if not math.isfinite(float(self.V_max)) and "V_max" in self.params:
            self.V_max = float(self.params["V_max"])
        self.V_max = float(self.V_max)

    # -- phases -------------------------------------------------------------------------------
    @staticmethod
    def phase_name(index: int) -> str:
        return phase_name(index)

    def phase_names(self) -> list[str]:
        """Phase name of every sample."""
        return phase_names(self.series["phase"])

    def phase_intervals(self) -> list[tuple[str, float, float]]:
        """Runs of equal phase as (name, t_start, t_end); consecutive runs share their boundary."""
        t = np.asarray(self.series["t"], dtype=float)
        ph = np.asarray(self.series["phase"], dtype=int)
        if t.size == 0:
            return []
        out: list[tuple[str, float, float]] = []
        start = 0
        for i in range(1, t.size + 1):
            if i == t.size or ph[i] != ph[start]:
                end_t = t[i] if i < t.size else t[-1]
                out.append((phase_name(ph[start]), float(t[start]), float(end_t)))
                start = i
        return out

    @property
    def initial_phase(self) -> str:
        if self.events:
            e = self.events[0]
            if e.is_start and e.phase != START:
                return e.phase
            if e.is_start and e.from_phase in _NAME_TO_INDEX:
                return e.from_phase
        if len(self.series):
            return phase_name(self.series["phase"][0])
        return PHASES[0]

    # -- canvas geometry ----------------------------------------------------------------------
    def _param(self, *keys: str) -> float | None:
        for k in keys:
            v = self.params.get(k)
            if v is not None:
                try:
                    f = float(v)
                except (TypeError, ValueError):
                    continue
                if math.isfinite(f):
                    return f
        return None

    @property
    def canvas_x(self) -> float | None:
        """Canvas plane x_c (m), from ``x_canvas`` or ``params``."""
        return self.x_canvas if self.x_canvas is not None else self._param("x_c", "x_canvas")

    @property
    def brush_len(self) -> float | None:
        """Brush length L_b (m), from ``brush_length`` or ``params``."""
        return self.brush_length if self.brush_length is not None else self._param("L_b", "brush_length")

    # -- outputs ------------------------------------------------------------------------------
    @property
    def ok(self) -> bool:
        return self.status == "dry"

    @property
    def reached_hard_point(self) -> bool:
        return bool(self.outputs["reached_hard_point"])

    def _computed(self) -> tuple[dict[str, Any], list[str]]:
        if "outputs" not in self._cache:
            from .outputs import compute_outputs_with_notes

            out, notes = compute_outputs_with_notes(self.series, self.events, self.V_max)
            self._cache["outputs"] = out
            self._cache["notes"] = notes
        return self._cache["outputs"], self._cache["notes"]

    @property
    def outputs(self) -> dict[str, Any]:
        """Table 4.6 outputs (see ``report.outputs.compute_outputs``), cached."""
        return self._computed()[0]

    @property
    def output_notes(self) -> list[str]:
        """Why some outputs are None (empty when all are defined)."""
        return self._computed()[1]

    def invalidate(self) -> None:
        """Drop the cached outputs (after editing ``series``/``events``)."""
        self._cache.clear()

    @property
    def report_message(self) -> str:
        """``message`` plus the reasons for undefined outputs, one line."""
        parts = [self.message.strip()] if self.message.strip() else []
        parts += self.output_notes
        return "; ".join(parts)

    def to_json_dict(self) -> dict[str, Any]:
        """Outputs + reached_hard_point + status + message + events, JSON-safe (no NaN)."""
        from .outputs import OUTPUT_KEYS

        out = dict(self.outputs)
        d: dict[str, Any] = {"scenario_name": self.scenario_name, "status": self.status,
                             "message": self.report_message}
        d.update({k: out[k] for k in OUTPUT_KEYS})
        d["events"] = [{"phase": e.phase, "t": e.t} for e in self.events]
        d["V_max_m3"] = self.V_max
        d["params"] = dict(self.params)
        d["stats"] = dict(self.stats)
        return _json_safe(d)

    # -- files --------------------------------------------------------------------------------
    def write(self, out_dir: str | Path) -> dict[str, Path]:
        """Write ``timeseries.csv``, ``outputs.json`` and ``events.csv`` into ``out_dir``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {
            "timeseries": out / "timeseries.csv",
            "outputs": out / "outputs.json",
            "events": out / "events.csv",
        }
        s = self.series
        with paths["timeseries"].open("w", newline="") as fh:
            fh.write(",".join(csv_column_name(n) for n in SERIES_FIELDS) + "\n")
            # one printf-style format per row (%.17g round-trips a double) instead of one repr per value
            numeric = [n for n in SERIES_FIELDS if n != "phase"]
            buf = io.StringIO()
            if len(s):
                np.savetxt(buf, np.column_stack([s[n] for n in numeric]), fmt="%.17g", delimiter=",")
            at = SERIES_FIELDS.index("phase")
            for name, line in zip(phase_names(s["phase"]), buf.getvalue().splitlines()):
                cells = line.split(",", at)
                fh.write(",".join([*cells[:at], name, *cells[at:]]) + "\n")
        with paths["outputs"].open("w") as fh:
            json.dump(self.to_json_dict(), fh, indent=2, allow_nan=False)
            fh.write("\n")
        with paths["events"].open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["index", "t_s", "phase", "from_phase", "guard"])
            for i, e in enumerate(self.events):
                w.writerow([i, _fmt(e.t), e.phase, e.from_phase, int(e.guard)])
        return paths

