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
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from .atomic import staged_folder
from .outputs import OUTPUT_KEYS, compute_outputs_with_notes
from .series import (
    PHASES,
    SERIES_FIELDS,
    START,
    STATUSES,
    _NAME_TO_INDEX,
    csv_column_name,
    phase_name,
    phase_names,
    series_fields,
    series_kind,
)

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


def _number(value: Any) -> float | None:
    """``value`` as a finite float, else None."""
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


#: The files of a run folder (``SimulationResult.write``), by kind.
RUN_FILE_NAMES: dict[str, str] = {"timeseries": "timeseries.csv", "outputs": "outputs.json", "events": "events.csv",
                                  "stats": "stats.json"}
#: Every file a run folder may hold: these and the note of a run that did not run (the study's).
RUN_FILES: tuple[str, ...] = (*RUN_FILE_NAMES.values(), "NOT_RUN.txt")
#: Solver statistics that differ between identical runs: in ``stats.json`` only, not in ``outputs.json``.
TIMING_STATS: tuple[str, ...] = ("wall_time_s",)

#: the scenario parameters a result reads by name (SI, named as in model/layout.py's parameters)
RESULT_PARAMETERS: tuple[str, ...] = ("V_max", "x_c", "L_b")


class SimulationResult:
    """One run of the hybrid simulation (all SI).

    ``params`` holds the scenario's parameter values (SI, names as in model/layout.py, e.g. ``x_c``,
    ``L_b``, ``b_w``, ``V_max``, ``a``, ``h``); ``V_max``, ``x_canvas`` and ``brush_length`` read it.
    The keywords ``V_max``, ``x_canvas`` and ``brush_length`` are accepted for compatibility: a finite
    value given fills ``params["V_max"]``, ``params["x_c"]``, ``params["L_b"]``. ``stats`` holds
    solver statistics (``steps``, ``rejected``, ``flow_evals``, ``wall_time_s``).

    ``outputs`` is computed once and cached; call :meth:`invalidate` after editing ``series``.
    """

    def __init__(
        self,
        series: np.ndarray,
        events: Iterable[Event],
        status: str,
        message: str = "",
        V_max: float | None = None,
        scenario_name: str = "",
        params: Mapping[str, Any] | None = None,
        stats: Mapping[str, Any] | None = None,
        x_canvas: float | None = None,
        brush_length: float | None = None,
    ) -> None:
        if status not in STATUSES:
            raise ValueError(f"status {status!r} is not one of {STATUSES}")
        names = getattr(getattr(series, "dtype", None), "names", None)
        if names is None:
            raise ValueError("series must be a NumPy structured array (see SERIES_DTYPE)")
        missing = [] if names == SERIES_FIELDS else [f for f in SERIES_FIELDS if f not in names]
        if missing:
            raise ValueError(f"series lacks the fields {missing} (see SERIES_FIELDS)")
        if "\n" in message:
            raise ValueError("message must be one line")
        self.series = series
        self.events: list[Event] = list(events)
        self.status = status
        self.message = message
        self.scenario_name = scenario_name
        self.params: dict[str, Any] = dict(params or {})
        self.stats: dict[str, Any] = dict(stats or {})
        for name, value in zip(RESULT_PARAMETERS, (V_max, x_canvas, brush_length)):
            f = _number(value)
            if f is not None:
                self.params[name] = f
        self._cache: dict[str, Any] = {}

    def __repr__(self) -> str:
        t_end = float(self.series["t"][-1]) if len(self.series) else None
        phases = [e.phase for e in self.events]
        if len(phases) > 12:
            phases = [*phases[:5], f"... {len(phases) - 10} more ...", *phases[-5:]]
        return (f"SimulationResult(scenario={self.scenario_name!r}, status={self.status!r}, "
                f"samples={len(self.series)}, t_end={t_end!r}, phases={' > '.join(phases)!r})")

    # -- scenario parameters ------------------------------------------------------------------
    def param(self, name: str) -> float | None:
        """The parameter ``name`` (SI, a model/layout.py name) from ``params``; None when unknown."""
        return _number(self.params.get(name))

    @property
    def V_max(self) -> float:
        """Brush capacity V_max (m^3) from ``params``; NaN when unknown."""
        f = self.param("V_max")
        return float("nan") if f is None else f

    @property
    def x_canvas(self) -> float | None:
        """Canvas plane x_c (m) from ``params``; None when unknown."""
        return self.param("x_c")

    @property
    def brush_length(self) -> float | None:
        """Brush length L_b (m) from ``params``; None when unknown."""
        return self.param("L_b")

    @property
    def kind(self) -> str:
        """The arm kind (``arm.kind``) of the painting model whose series this is (from its fields)."""
        return series_kind(self.series.dtype.names)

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

    # -- outputs ------------------------------------------------------------------------------
    @property
    def ok(self) -> bool:
        return self.status == "dry"

    @property
    def reached_hard_point(self) -> bool:
        return bool(self.outputs["reached_hard_point"])

    def _computed(self) -> tuple[dict[str, Any], list[str]]:
        if "outputs" not in self._cache:
            source = self._cache.get("source")
            out, notes = source() if source else compute_outputs_with_notes(self.series, self.events, self.V_max)
            self._cache["outputs"] = {**out, "events": self.event_list()}
            self._cache["notes"] = notes
        return self._cache["outputs"], self._cache["notes"]

    def event_list(self) -> list[dict[str, Any]]:
        """The events as ``simulate --json`` prints them: ``[{"phase": ..., "t": ...}, ...]``."""
        return [{"phase": e.phase, "t": e.t} for e in self.events]

    @property
    def outputs(self) -> dict[str, Any]:
        """Table 4.6 outputs (the keys of ``OUTPUT_KEYS``; see ``results.outputs``) and ``"events"``, the
        events as ``simulate --json`` prints them; cached."""
        return self._computed()[0]

    @property
    def output_notes(self) -> list[str]:
        """Why some outputs are None (empty when all are defined)."""
        return self._computed()[1]

    def set_outputs(self, source: Callable[[], tuple[dict[str, Any], list[str]]]) -> None:
        """Where the outputs and notes come from instead of ``series``: ``source()`` -> (outputs, notes),
        called once when they are first read (the run's own, runtime/c/vg_stroke.c: the numbers
        ``compute_outputs_with_notes`` gives from ``series``)."""
        self._cache.clear()
        self._cache["source"] = source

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
        out = dict(self.outputs)
        d: dict[str, Any] = {"scenario_name": self.scenario_name, "status": self.status,
                             "message": self.report_message}
        d.update({k: out[k] for k in OUTPUT_KEYS})
        d["events"] = self.event_list()
        d["V_max_m3"] = self.V_max
        d["params"] = dict(self.params)
        d["stats"] = dict(self.stats)
        return _json_safe(d)

    # -- other tools ----------------------------------------------------------------------------
    def to_pandas(self):
        """The series as a pandas DataFrame: columns named as in ``timeseries.csv`` (``t_s``,
        ``q1_rad``, ...), ``phase`` categorical, ``attrs["units"]`` the SI unit of every column
        (pandas is the optional extra ``pandas``; see ``results.frames``)."""
        from .frames import series_frame

        return series_frame(self)

    def events_to_pandas(self):
        """The events as a pandas DataFrame, the columns of ``events.csv`` (``t_s``, ``phase``, ...)."""
        from .frames import events_frame

        return events_frame(self)

    # -- files --------------------------------------------------------------------------------
    def write(self, out_dir: str | Path) -> dict[str, Path]:
        """Write ``timeseries.csv``, ``outputs.json``, ``events.csv`` and ``stats.json`` into ``out_dir``.

        The folder gets them as a whole (``atomic.staged_folder``): a crash or a signal while writing
        leaves the folder's earlier files as they were, never a mix of two runs; the files of
        :data:`RUN_FILES` an earlier run left that this one does not write are removed. Identical
        runs write identical files except ``stats.json``, which holds the solver statistics with
        the wall time (``outputs.json`` carries them without :data:`TIMING_STATS`).
        """
        out = Path(out_dir)
        with staged_folder(out, owned=RUN_FILES) as staged:
            self.write_files(staged)
        return {kind: out / name for kind, name in RUN_FILE_NAMES.items()}

    def write_files(self, folder: Path) -> dict[str, Path]:
        """Write the run's files into the existing ``folder`` (no staging; :meth:`write` stages)."""
        paths = {kind: Path(folder) / name for kind, name in RUN_FILE_NAMES.items()}
        s = self.series
        with paths["timeseries"].open("w", newline="") as fh:
            kind = self.kind
            fields = series_fields(kind)
            fh.write(",".join(csv_column_name(n, kind) for n in fields) + "\n")
            # one printf-style format per row (%.17g round-trips a double) instead of one repr per value
            numeric = [n for n in fields if n != "phase"]
            buf = io.StringIO()
            if len(s):
                np.savetxt(buf, np.column_stack([s[n] for n in numeric]), fmt="%.17g", delimiter=",")
            at = fields.index("phase")
            for name, line in zip(phase_names(s["phase"]), buf.getvalue().splitlines()):
                cells = line.split(",", at)
                fh.write(",".join([*cells[:at], name, *cells[at:]]) + "\n")
        d = self.to_json_dict()
        d["stats"] = {k: v for k, v in d["stats"].items() if k not in TIMING_STATS}
        with paths["outputs"].open("w") as fh:
            json.dump(d, fh, indent=2, allow_nan=False)
            fh.write("\n")
        with paths["events"].open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["index", "t_s", "phase", "from_phase", "guard"])
            for i, e in enumerate(self.events):
                w.writerow([i, _fmt(e.t), e.phase, e.from_phase, int(e.guard)])
        with paths["stats"].open("w") as fh:
            json.dump(_json_safe({"scenario_name": self.scenario_name, **self.stats}), fh, indent=2,
                      allow_nan=False)
            fh.write("\n")
        return paths
