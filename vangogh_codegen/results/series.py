"""The sample table of a run and the names of its phases (mode indices), all SI.

``series`` is a NumPy structured array with one row per recorded sample and the fields of
``SERIES_FIELDS`` (all float64; ``phase`` holds the mode index). At a mode switch the simulator may
record two rows with the same ``t`` (before and after the reset); nothing here assumes strictly
increasing time.
"""

from __future__ import annotations

from functools import cache
from typing import Any, Iterable, Mapping

import numpy as np

from ..model.layout import KIND_LAYOUTS, painting_layout
from ..model.naming import ARM_KINDS, DEFAULT_KIND

#: the painting layout the series of a run follows (model/layout.py; both link models share it); the
#: module's constants are those of the default arm kind, ``series_fields(kind)`` / ``series_dtype(kind)``
#: those of any kind (every kind shares the modes and terminals, and holds every field of the default
#: kind's series: a 3-joint arm adds q3, dq3, tau3 ... after them)
LAYOUT = painting_layout()

# ----------------------------------------------------------------------------------------------
# Phases
# ----------------------------------------------------------------------------------------------

#: Mode index -> phase name (MODEL.md section 2, "Modes").
PHASES: tuple[str, ...] = LAYOUT.mode_names
#: Terminal outcomes, as negative mode indices (they may appear in the last sample's ``phase``).
TERMINAL_PHASES: dict[int, str] = {t.code: t.name for t in LAYOUT.terminals}
#: Mode indices in which the brush touches the canvas (friction and paint transfer active).
CONTACT_PHASES: tuple[int, ...] = LAYOUT.contact_modes
#: ... and their names.
CONTACT_NAMES: tuple[str, ...] = tuple(PHASES[i] for i in CONTACT_PHASES)
#: The ``phase`` of the start event's ``from_phase``.
START = "start"
#: Allowed values of ``SimulationResult.status``: a terminal outcome, t_max reached, or an error.
#: The statuses of a run that did not end in a terminal outcome: t_max reached, or it stopped (every
#: cause of a stop, runtime/simulate.py RUN_FAILURES, has its own message).
RUN_STATUSES: tuple[str, ...] = ("t_max", "error")
STATUSES: tuple[str, ...] = (*(t.name for t in LAYOUT.terminals), *RUN_STATUSES)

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
SERIES_COLUMNS: tuple[tuple[str, str | None], ...] = LAYOUT.series_columns
SERIES_FIELDS: tuple[str, ...] = tuple(name for name, _ in SERIES_COLUMNS)
SERIES_UNITS: dict[str, str | None] = dict(SERIES_COLUMNS)
#: every field float64 (``phase`` holds the mode index as a float), so the compiled run's buffers are
#: turned into a series with one copy and no per-field work
SERIES_DTYPE = np.dtype([(name, np.float64) for name in SERIES_FIELDS])


def phi_share_within(series: np.ndarray, phi_d: float, band: float) -> float:
    """The share of the stroke's length (the contact samples' s_len steps) over which
    ``|phi / phi_d - 1| < band``; 0 without a stroke."""
    c = np.flatnonzero(series["phase"] > 0)
    if len(c) < 2:
        return 0.0
    ds = np.diff(series["s_len"])[c[:-1]]
    phi = series["phi"][c[:-1]]
    total = ds.sum()
    return float(ds[np.abs(phi / phi_d - 1) < band].sum() / total) if total > 0 else 0.0


@cache
def series_columns(kind: str = DEFAULT_KIND) -> tuple[tuple[str, str | None], ...]:
    """:data:`SERIES_COLUMNS` of the painting model of arm kind ``kind`` (its layout's)."""
    return painting_layout(LAYOUT.model, kind).series_columns


@cache
def series_fields(kind: str = DEFAULT_KIND) -> tuple[str, ...]:
    """:data:`SERIES_FIELDS` of arm kind ``kind``."""
    return tuple(name for name, _ in series_columns(kind))


@cache
def series_dtype(kind: str = DEFAULT_KIND) -> np.dtype:
    """:data:`SERIES_DTYPE` of arm kind ``kind``."""
    return np.dtype([(name, np.float64) for name in series_fields(kind)])


def series_from_block(block: np.ndarray, kind: str = DEFAULT_KIND) -> np.ndarray:
    """View a C-contiguous (n, len(series_fields(kind))) float64 array as a series (no copy)."""
    block = np.ascontiguousarray(block, dtype=np.float64)
    n = len(series_fields(kind))
    if block.ndim != 2 or block.shape[1] != n:
        raise ValueError(f"a series block has shape (n, {n}), got {block.shape}")
    return block.view(series_dtype(kind)).reshape(-1)


def series_kind(names: Iterable[str]) -> str:
    """The arm kind whose series has exactly the fields ``names`` (in order); the default kind for any
    other table (one that holds the default kind's fields, in another order or with more)."""
    names = tuple(names)
    return next((k for k in ARM_KINDS if k in KIND_LAYOUTS and series_fields(k) == names), DEFAULT_KIND)


def csv_column_name(name: str, kind: str = DEFAULT_KIND) -> str:
    """Header of a series field in ``timeseries.csv``: ``x`` -> ``x_m``, ``lambda_`` -> ``lambda_N``
    (a field of another arm kind's series, ``q3``: give its ``kind``)."""
    unit = SERIES_UNITS[name] if kind == DEFAULT_KIND else dict(series_columns(kind))[name]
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
